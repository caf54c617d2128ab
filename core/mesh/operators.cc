#include "core/mesh/operators.h"

#include <Eigen/Geometry>
#include <vector>

namespace fuzzygeo {

SparseMatrix CotanLaplacian(const Mesh& mesh, const MeshTopology& topology) {
  // Assembled on the adjacency's pattern (sorted neighbours, so each column comes out in
  // order) rather than through triplets: at 100k vertices the 2.4M triplets took ~0.2 s to
  // sort, this one pass ~0.02 s. Entries exist where the triplet assembly had them (edges and
  // vertices of non-degenerate faces) and are summed in the same order (face by face, corner
  // by corner), so the matrix is the same to the bit (tests/mesh/operators_test.cc).
  const int nv = mesh.num_vertices();
  const size_t ne = topology.edges.size();
  std::vector<double> edge_value(ne, 0.0), diagonal(nv, 0.0);
  std::vector<uint8_t> edge_used(ne, 0), vertex_used(nv, 0);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (topology.face_degenerate[f]) continue;
    const int idx[3] = {mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2)};
    const Eigen::Vector3d p[3] = {mesh.vertices.row(idx[0]), mesh.vertices.row(idx[1]),
                                  mesh.vertices.row(idx[2])};
    const double twice_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    for (int c = 0; c < 3; ++c) {
      // The angle at corner c is opposite the edge (c+1, c+2).
      const int i = (c + 1) % 3, j = (c + 2) % 3;
      const double cot = (p[i] - p[c]).dot(p[j] - p[c]) / twice_area;
      const double w = 0.5 * cot;
      const int a = idx[i], b = idx[j];
      int e = -1;
      for (int k = topology.offsets[a]; k < topology.offsets[a + 1]; ++k) {
        if (topology.neighbors[k] == b) {
          e = topology.neighbor_edge[k];
          break;
        }
      }
      // A side that is no edge (a repeated vertex) only occurs in a degenerate face.
      if (e < 0) continue;
      // Each sum starts at its first term, as setFromTriplets' does (0 + -0 would be +0).
      edge_value[e] = edge_used[e] ? edge_value[e] - w : -w;
      edge_used[e] = 1;
      diagonal[a] = vertex_used[a] ? diagonal[a] + w : w;
      vertex_used[a] = 1;
      diagonal[b] = vertex_used[b] ? diagonal[b] + w : w;
      vertex_used[b] = 1;
    }
  }
  std::vector<int> outer(nv + 1, 0), inner;
  std::vector<double> values;
  inner.reserve(topology.neighbors.size() + nv);
  values.reserve(topology.neighbors.size() + nv);
  for (int v = 0; v < nv; ++v) {
    bool diagonal_done = !vertex_used[v];
    for (int k = topology.offsets[v]; k < topology.offsets[v + 1]; ++k) {
      const int u = topology.neighbors[k];
      if (!diagonal_done && u > v) {
        inner.push_back(v);
        values.push_back(diagonal[v]);
        diagonal_done = true;
      }
      if (!edge_used[topology.neighbor_edge[k]]) continue;
      inner.push_back(u);
      values.push_back(edge_value[topology.neighbor_edge[k]]);
    }
    if (!diagonal_done) {
      inner.push_back(v);
      values.push_back(diagonal[v]);
    }
    outer[v + 1] = static_cast<int>(inner.size());
  }
  return Eigen::Map<const SparseMatrix>(nv, nv, static_cast<int>(inner.size()), outer.data(),
                                        inner.data(), values.data());
}

Eigen::Matrix3d HatGradients(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                             const Eigen::Vector3d& p2) {
  const Eigen::Vector3d p[3] = {p0, p1, p2};
  const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
  const double twice_area = n.norm();
  const Eigen::Vector3d unit_n = n / twice_area;
  Eigen::Matrix3d g;
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d e = p[(c + 2) % 3] - p[(c + 1) % 3];  // counter-clockwise
    g.col(c) = unit_n.cross(e) / twice_area;
  }
  return g;
}

SparseMatrix FaceGradient(const Mesh& mesh, const MeshTopology& topology) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(9 * static_cast<size_t>(mesh.num_faces()));
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (topology.face_degenerate[f]) continue;
    const Eigen::Matrix3d g =
        HatGradients(mesh.vertices.row(mesh.faces(f, 0)), mesh.vertices.row(mesh.faces(f, 1)),
                     mesh.vertices.row(mesh.faces(f, 2)));
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) triplets.emplace_back(3 * f + k, mesh.faces(f, c), g(k, c));
    }
  }
  SparseMatrix G(3 * mesh.num_faces(), mesh.num_vertices());
  G.setFromTriplets(triplets.begin(), triplets.end());
  return G;
}

}  // namespace fuzzygeo
