#include "core/match/dense_orientation.h"

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "core/mesh/operators.h"

namespace fuzzygeo {

Eigen::MatrixXd PairOrientationFields(const MeshData& data, const Eigen::MatrixXd& fields) {
  const int nv = data.num_vertices();
  const int m = static_cast<int>(fields.cols());
  // Per vertex: sum over its faces of (face area) * grad d_i, and of the faces' area vectors.
  Eigen::MatrixXd grad = Eigen::MatrixXd::Zero(nv, 3 * m);  // [x_0 y_0 z_0 x_1 ...]
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(nv, 3);
  const auto& V = data.mesh.vertices;
  const auto& F = data.mesh.faces;
  for (int f = 0; f < F.rows(); ++f) {
    const int c[3] = {F(f, 0), F(f, 1), F(f, 2)};
    const Eigen::Vector3d a = V.row(c[0]).transpose(), b = V.row(c[1]).transpose(),
                          d = V.row(c[2]).transpose();
    const Eigen::Vector3d area_vector = (b - a).cross(d - a);  // 2 A n
    const double twice_area = area_vector.norm();
    if (!(twice_area > 0)) continue;
    // A grad u = A sum_corners u_c grad phi_c.
    const Eigen::Matrix3d area_hat = 0.5 * twice_area * HatGradients(a, b, d);
    for (int i = 0; i < m; ++i) {
      const Eigen::Vector3d g =
          area_hat * Eigen::Vector3d(fields(c[0], i), fields(c[1], i), fields(c[2], i));
      for (int corner = 0; corner < 3; ++corner) grad.block<1, 3>(c[corner], 3 * i) += g;
    }
    for (int corner = 0; corner < 3; ++corner) normal.row(c[corner]) += area_vector.transpose();
  }
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(nv, m * (m - 1) / 2);
  std::vector<Eigen::Vector3d> g(m);
  for (int x = 0; x < nv; ++x) {
    const double nn = normal.row(x).norm();
    if (!(nn > 0)) continue;
    const Eigen::Vector3d n = normal.row(x).transpose() / nn;
    for (int i = 0; i < m; ++i) {
      Eigen::Vector3d v = grad.block<1, 3>(x, 3 * i).transpose();
      v -= v.dot(n) * n;
      // |grad d| = 1 for a distance; the faces' gradients nearly cancel at the point itself and
      // on its cut locus, where the direction is noise: there it is left undefined (0).
      const double len = v.norm();
      const bool defined = std::isfinite(len) && len > 0.25 * 0.5 * nn;  // nn = 2 ring area
      g[i] = defined ? Eigen::Vector3d(v / len) : Eigen::Vector3d::Zero();
    }
    int column = 0;
    for (int i = 0; i < m; ++i) {
      for (int j = i + 1; j < m; ++j) out(x, column++) = n.dot(g[i].cross(g[j]));
    }
  }
  return out;
}

}  // namespace fuzzygeo
