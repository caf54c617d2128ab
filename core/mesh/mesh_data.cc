#include "core/mesh/mesh_data.h"

#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_hash.h"

namespace fuzzygeo {

size_t MeshData::MemoryBytes() const {
  const size_t nv = mesh.num_vertices(), nf = mesh.num_faces(), ne = topology.edges.size();
  return sizeof(MeshData) + nv * (3 * sizeof(double) + 2 * sizeof(int32_t) + sizeof(double)) +
         nf * (3 * sizeof(int32_t) + 1) + ne * (2 * sizeof(int32_t)) +
         topology.neighbors.size() * 2 * sizeof(int32_t);
}

absl::StatusOr<std::shared_ptr<const MeshData>> PrepareMesh(Mesh mesh, const StopCondition& stop) {
  auto stopped = [&](const char* after) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s : StoppedIn(absl::StrCat("the mesh's preparation, after ", after), s);
  };
  if (absl::Status s = ValidateMesh(mesh); !s.ok()) return s;
  if (absl::Status s = stopped("its validation"); !s.ok()) return s;
  auto data = std::make_shared<MeshData>();
  data->id = MeshContentHash(mesh);
  data->mesh = std::move(mesh);
  if (absl::Status s = stopped("its content hash"); !s.ok()) return s;
  data->topology = BuildMeshTopology(data->mesh);
  if (absl::Status s = stopped("its topology"); !s.ok()) return s;
  data->stats = ComputeMeshStats(data->mesh, data->topology);
  data->vertex_areas = VertexAreas(data->mesh, data->topology);
  return std::shared_ptr<const MeshData>(std::move(data));
}

absl::Status ValidatePointSet(const MeshData& data, absl::Span<const VertexId> points,
                              const char* field) {
  if (absl::Status s = ValidateVertexIds(data.mesh, points, field); !s.ok()) return s;
  for (size_t i = 1; i < points.size(); ++i) {
    const int c0 = data.topology.component[points[0]];
    const int ci = data.topology.component[points[i]];
    if (ci != c0) {
      return absl::FailedPreconditionError(absl::StrCat(
          field, "[0] = ", points[0], " and ", field, "[", i, "] = ", points[i],
          " lie on different connected components (", c0, " and ", ci, " of ",
          data.topology.num_components, "): no path joins them, so their geodesic distance "
          "is infinite"));
    }
  }
  return absl::OkStatus();
}

}  // namespace fuzzygeo
