// Orientation of triples of points (core/match/sparse_orientation.h) on generated stars: exact
// answers for the identity, a reflection of the mesh, and a map that swaps two arms.
#include "core/match/sparse_orientation.h"

#include <vector>

#include <gtest/gtest.h>

#include "core/geodesic/distance_solver.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

struct Oriented {
  StarShape star;
  std::shared_ptr<const MeshData> data;
  TripleOrientations o;
};

Oriented Make(const Mesh& mesh, const std::vector<VertexId>& tips) {
  Oriented out;
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(mesh);
  EXPECT_TRUE(data.ok()) << data.status();
  out.data = *data;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = CreateDistanceSolver(*data, {});
  EXPECT_TRUE(solver.ok()) << solver.status();
  absl::StatusOr<Eigen::MatrixXd> fields = (*solver)->Distances(tips);
  EXPECT_TRUE(fields.ok()) << fields.status();
  out.o = TripleOrientations(**data, *fields, static_cast<int>(tips.size()));
  return out;
}

StarShape FiveArms() {
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  return MakeStar({ico[0], ico[3], ico[4], ico[7], ico[8]}, {0.8, 1.0, 1.2, 1.4, 1.6}, 0.45, 3);
}

TEST(SparseOrientationTest, TheIdentityKeepsEveryTripleAndAReflectionReversesEvery) {
  const StarShape star = FiveArms();
  const Oriented a = Make(star.mesh, star.tips);
  ASSERT_EQ(a.o.size(), 5);
  const std::vector<int> identity = {0, 1, 2, 3, 4};
  int reliable = 0;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k) {
        EXPECT_DOUBLE_EQ(a.o(i, j, k), -a.o(j, i, k));
        EXPECT_DOUBLE_EQ(a.o(i, j, k), a.o(j, k, i));
        reliable += std::abs(a.o(i, j, k)) > 0.5;
      }
    }
  }
  EXPECT_GT(reliable, 0);
  EXPECT_NEAR(OrientationAgreement(a.o, identity, a.o, identity), 1.0, 1e-12);
  // The mirror image x -> -x, faces rewound so that they face outwards again: every triple
  // turns the other way.
  Mesh mirror = star.mesh;
  mirror.vertices.col(0) *= -1;
  mirror.faces.col(1).swap(mirror.faces.col(2));
  const Oriented b = Make(mirror, star.tips);
  EXPECT_LT(OrientationAgreement(a.o, identity, b.o, identity), -0.9);
  // Rewinding the faces without moving anything reverses the normals: the same.
  Mesh inside_out = star.mesh;
  inside_out.faces.col(1).swap(inside_out.faces.col(2));
  EXPECT_LT(OrientationAgreement(a.o, identity, Make(inside_out, star.tips).o, identity), -0.9);
  // Swapping two arms' tips reverses some triples, not all.
  const std::vector<int> swapped = {1, 0, 2, 3, 4};
  const double o = OrientationAgreement(a.o, identity, a.o, swapped);
  EXPECT_LT(o, 0.9);
  EXPECT_GT(o, -0.9);
}

}  // namespace
}  // namespace fuzzygeo
