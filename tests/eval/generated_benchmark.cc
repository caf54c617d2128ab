#include "tests/eval/generated_benchmark.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo::testing {

StarShape MakeTestStar() {
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  return MakeStar({ico[0], ico[3], ico[4], ico[7], ico[8], ico[11]},
                  {0.8, 1.0, 1.2, 1.4, 1.6, 1.8}, 0.45, 4);
}

Mesh MovedAndReindexed(const Mesh& mesh, std::vector<VertexId>* perm) {
  return RigidlyMovedAndReindexed(mesh, 11, 1.1, Eigen::Vector3d(0.3, -1, 2),
                                  Eigen::Vector3d(-2, 5, 1), perm);
}

absl::StatusOr<GeneratedBenchmark> WriteGeneratedBenchmark(const std::string& parent) {
  GeneratedBenchmark g;
  g.root = parent + "/data";
  const std::string shrec = g.root + "/shrec07";
  std::error_code error;
  for (const char* sub : {"/meshes", "/gt", "/manifests"}) {
    std::filesystem::create_directories(shrec + sub, error);
    if (error) return absl::InternalError(absl::StrCat(shrec, sub, ": ", error.message()));
  }
  g.star = MakeTestStar();
  const Mesh moved = MovedAndReindexed(g.star.mesh, &g.perm);
  const Mesh ellipsoid = MakeEllipsoid(3, 3.0, 1.0, 0.8);
  std::vector<VertexId> tips_moved;
  for (VertexId t : g.star.tips) tips_moved.push_back(g.perm[t]);
  const std::vector<VertexId> some = {0, 1, 2, 3, 4, 5};
  const struct {
    int id;
    const Mesh* mesh;
    const std::vector<VertexId>* landmarks;
  } meshes[] = {{1, &g.star.mesh, &g.star.tips}, {2, &moved, &tips_moved}, {3, &ellipsoid, &some}};
  for (const auto& m : meshes) {
    if (absl::Status s = WriteMeshFile(*m.mesh, absl::StrCat(shrec, "/meshes/", m.id, ".off"));
        !s.ok()) {
      return s;
    }
    std::string vts;
    for (VertexId v : *m.landmarks) {
      const Eigen::RowVector3d p = m.mesh->vertices.row(v);
      absl::StrAppend(&vts, v, " ", p.x(), " ", p.y(), " ", p.z(), "\n");
    }
    if (absl::Status s = WriteFileAtomically(absl::StrCat(shrec, "/gt/", m.id, ".vts"), vts);
        !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = WriteFileAtomically(shrec + "/gt/1.sym.info", "0 1\n"); !s.ok()) return s;
  g.manifest = shrec + "/manifests/stars.json";
  if (absl::Status s = WriteFileAtomically(g.manifest, R"({
 "name": "stars",
 "task": "permutation",
 "category": "Star",
 "mesh": "meshes/{id}.off",
 "landmarks": "gt/{id}.vts",
 "ids": [1, 2, 3],
 "excluded": [],
 "points": [0, 1, 2, 3, 4, 5],
 "correct": [[0, 1, 2, 3, 4, 5], [1, 0, 2, 3, 4, 5]],
 "pairs": "all-unordered",
 "note": "generated: 1-2 is a rigid, re-indexed copy; 3 has too few features"
}
)");
      !s.ok()) {
    return s;
  }
  return g;
}

}  // namespace fuzzygeo::testing
