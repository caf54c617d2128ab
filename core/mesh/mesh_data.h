// A validated mesh bundled with the derived data every algorithm needs; built once per mesh
// and shared read-only (std::shared_ptr<const MeshData>) by solvers and the server's cache.
#ifndef FUZZYGEO_CORE_MESH_MESH_DATA_H_
#define FUZZYGEO_CORE_MESH_MESH_DATA_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_topology.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

struct MeshData {
  std::string id;  // MeshContentHash(mesh)
  Mesh mesh;
  MeshTopology topology;
  MeshStats stats;
  Eigen::VectorXd vertex_areas;  // #V barycentric areas (mesh length unit squared)

  int num_vertices() const { return mesh.num_vertices(); }
  // Approximate bytes held, for cache budgets.
  size_t MemoryBytes() const;
};

// Validates (ValidateMesh) and derives topology, stats, areas and the content hash. `stop` is
// checked between those steps (each ~40 ms at 100k vertices).
absl::StatusOr<std::shared_ptr<const MeshData>> PrepareMesh(Mesh mesh,
                                                          const StopCondition& stop = {});

// InvalidArgument if an id is out of range (naming `field` and the index), FailedPrecondition
// if the points do not all lie on one connected component (naming two that differ).
absl::Status ValidatePointSet(const MeshData& data, absl::Span<const VertexId> points,
                              const char* field);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_DATA_H_
