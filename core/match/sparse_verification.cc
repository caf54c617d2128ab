#include "core/match/sparse_verification.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace fuzzygeo {

FieldSample SampleFields(const MeshData& data, const Eigen::MatrixXd& fields, int count,
                         bool offset) {
  const Mesh& mesh = data.mesh;
  std::vector<int> with_area;
  std::vector<double> areas;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d p0 = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Eigen::Vector3d p1 = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Eigen::Vector3d p2 = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    const double area = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    if (area > 0) {
      with_area.push_back(f);
      areas.push_back(area);
    }
  }
  const double scale = 1.0 / std::sqrt(data.stats.surface_area);
  const size_t total = with_area.size();
  const size_t stride = count > 0 && total > static_cast<size_t>(count)
                            ? (total + static_cast<size_t>(count) - 1) / static_cast<size_t>(count)
                            : 1;
  std::vector<size_t> chosen;
  for (size_t i = offset ? stride / 2 : 0; i < total; i += stride) {
    const int f = with_area[i];
    bool finite = true;
    for (int c = 0; c < 3 && finite; ++c) finite = fields.row(mesh.faces(f, c)).allFinite();
    if (finite) chosen.push_back(i);
  }
  FieldSample s;
  const int n = static_cast<int>(chosen.size());
  s.weights.resize(n);
  s.profiles.resize(n, fields.cols());
  for (int k = 0; k < n; ++k) {
    const int f = with_area[chosen[k]];
    s.weights[k] = areas[chosen[k]];
    if (offset && stride == 1) {  // the same faces: their first edges' midpoints instead
      s.profiles.row(k) =
          (fields.row(mesh.faces(f, 0)) + fields.row(mesh.faces(f, 1))) * (scale / 2.0);
    } else {
      s.profiles.row(k) = (fields.row(mesh.faces(f, 0)) + fields.row(mesh.faces(f, 1)) +
                           fields.row(mesh.faces(f, 2))) *
                          (scale / 3.0);
    }
  }
  const double sum = s.weights.sum();
  if (sum > 0) s.weights /= sum;
  return s;
}

double ProfileResidual(const FieldSample& a, absl::Span<const int> source_columns,
                       const FieldSample& b, absl::Span<const int> map) {
  const int m = static_cast<int>(map.size());
  if (a.size() == 0 || b.size() == 0 || m == 0) return 0.0;
  Eigen::MatrixXd pa(a.size(), m), pb(b.size(), m);
  for (int i = 0; i < m; ++i) {
    pa.col(i) = a.profiles.col(source_columns[i]);
    pb.col(i) = b.profiles.col(map[i]);
  }
  // |a_x - b_y|^2 = |a_x|^2 + |b_y|^2 - 2 a_x . b_y, one product for all pairs.
  Eigen::MatrixXd d2 = -2.0 * pa * pb.transpose();
  d2.colwise() += pa.rowwise().squaredNorm();
  d2.rowwise() += pb.rowwise().squaredNorm().transpose();
  double sum_a = 0.0, sum_b = 0.0;
  for (int x = 0; x < d2.rows(); ++x) {
    sum_a += a.weights[x] * std::sqrt(std::max(0.0, d2.row(x).minCoeff()));
  }
  for (int y = 0; y < d2.cols(); ++y) {
    sum_b += b.weights[y] * std::sqrt(std::max(0.0, d2.col(y).minCoeff()));
  }
  return 0.5 * (sum_a + sum_b) / std::sqrt(static_cast<double>(m));
}

}  // namespace fuzzygeo
