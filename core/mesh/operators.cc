#include "core/mesh/operators.h"

#include <Eigen/Geometry>
#include <vector>

namespace fuzzygeo {

SparseMatrix CotanLaplacian(const Mesh& mesh, const MeshTopology& topology) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(12 * static_cast<size_t>(mesh.num_faces()));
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
      triplets.emplace_back(idx[i], idx[j], -w);
      triplets.emplace_back(idx[j], idx[i], -w);
      triplets.emplace_back(idx[i], idx[i], w);
      triplets.emplace_back(idx[j], idx[j], w);
    }
  }
  SparseMatrix L(mesh.num_vertices(), mesh.num_vertices());
  L.setFromTriplets(triplets.begin(), triplets.end());
  return L;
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
