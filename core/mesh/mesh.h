// Triangle mesh type shared by every algorithm in fuzzygeo.
//
// A Mesh is plain data: vertex positions in double precision and faces as int32 vertex-index
// triples. Vertex order is significant (landmark ids refer to it), so nothing in core reorders
// vertices. Derived data (edges, areas, components) lives in mesh_topology.h.
#ifndef FUZZYGEO_CORE_MESH_MESH_H_
#define FUZZYGEO_CORE_MESH_MESH_H_

#include <cstdint>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/types/span.h"

namespace fuzzygeo {

using VertexId = int32_t;

// #V x 3 positions and #F x 3 vertex indices, row-major so that a row is one vertex / face.
using VertexMatrix = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using FaceMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct Mesh {
  VertexMatrix vertices;  // #V x 3, any length unit (the unit of every distance computed on it)
  FaceMatrix faces;       // #F x 3, 0-based indices into vertices

  int num_vertices() const { return static_cast<int>(vertices.rows()); }
  int num_faces() const { return static_cast<int>(faces.rows()); }
};

// Checks the invariants every algorithm relies on: at least one vertex and one face, finite
// coordinates, face indices in [0, #V). The error message names the first offending vertex or
// face. Degenerate faces and several components are allowed (they are reported by stats).
absl::Status ValidateMesh(const Mesh& mesh);

// Checks that every id is a vertex of `mesh`. `field` names the request field in the message,
// e.g. "points[3] = 12000 is out of range: the mesh has 9000 vertices (valid ids 0..8999)".
absl::Status ValidateVertexIds(const Mesh& mesh, absl::Span<const VertexId> ids,
                               const char* field);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_H_
