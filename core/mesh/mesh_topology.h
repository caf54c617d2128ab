// Connectivity and per-element geometry derived from a Mesh, built once and shared read-only.
#ifndef FUZZYGEO_CORE_MESH_MESH_TOPOLOGY_H_
#define FUZZYGEO_CORE_MESH_MESH_TOPOLOGY_H_

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/mesh/mesh.h"

namespace fuzzygeo {

// A face is degenerate when twice its area is below kDegenerateRelativeArea times the square
// of its longest edge (or it repeats a vertex). Such faces get zero weight in every operator,
// which is what keeps NaN out of cotangents, gradients and areas.
inline constexpr double kDegenerateRelativeArea = 1e-12;

struct MeshTopology {
  // Unique undirected edges (a < b) of the 1-skeleton, #E.
  std::vector<std::array<int32_t, 2>> edges;
  // CSR vertex adjacency: neighbours of v are neighbors[offsets[v] .. offsets[v+1]), and
  // neighbor_edge[k] is the index into `edges` of the edge to neighbors[k].
  std::vector<int32_t> offsets;
  std::vector<int32_t> neighbors;
  std::vector<int32_t> neighbor_edge;
  // Connected component of every vertex, labels 0 .. num_components - 1 in order of the
  // smallest vertex id. A vertex used by no face is a component of its own.
  std::vector<int32_t> component;
  int num_components = 0;
  int num_isolated_vertices = 0;   // vertices referenced by no face
  int num_boundary_edges = 0;      // edges with exactly one incident face
  int num_nonmanifold_edges = 0;   // edges with three or more incident faces
  int num_boundary_loops = 0;      // connected groups of boundary edges
  std::vector<int32_t> component_boundary_loops;  // boundary loops per component
  std::vector<uint8_t> face_degenerate;  // #F, 1 for degenerate faces
  int num_degenerate_faces = 0;
};

MeshTopology BuildMeshTopology(const Mesh& mesh);

// Area of every face, #F. Degenerate faces report their (tiny or zero) true area.
Eigen::VectorXd FaceAreas(const Mesh& mesh);

// Barycentric vertex areas: one third of the area of every incident face, #V. Sums to the
// surface area. Degenerate faces contribute nothing.
Eigen::VectorXd VertexAreas(const Mesh& mesh, const MeshTopology& topology);

// Euclidean length of every edge in topology.edges, #E.
Eigen::VectorXd EdgeLengths(const Mesh& mesh, const MeshTopology& topology);

struct MeshStats {
  int num_vertices = 0;
  int num_faces = 0;
  int num_edges = 0;
  double surface_area = 0;        // in the mesh's length unit, squared
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();
  double mean_edge_length = 0;    // in the mesh's length unit
  int num_components = 0;         // including isolated vertices
  int num_isolated_vertices = 0;
  // Sum over components with faces of (2 - chi - boundary_loops) / 2; -1 when the mesh has
  // non-manifold edges (genus is then undefined).
  int genus = 0;
  int num_degenerate_faces = 0;
  int num_boundary_loops = 0;
  int num_nonmanifold_edges = 0;
};

MeshStats ComputeMeshStats(const Mesh& mesh, const MeshTopology& topology);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_TOPOLOGY_H_
