#include "core/match/sparse_orientation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <Eigen/Geometry>

namespace fuzzygeo {

TripleOrientations::TripleOrientations(const MeshData& data, const Eigen::MatrixXd& fields,
                                       int n)
    : n_(n), o_(static_cast<size_t>(n) * n * n, 0.0) {
  if (n < 3 || fields.cols() < n || fields.rows() != data.num_vertices()) return;
  // 1. Each triple's Fermat point x (the vertex of least d_i + d_j + d_k).
  struct Triple {
    int i, j, k;
    int x = -1;
    Eigen::Vector3d grad[3] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                               Eigen::Vector3d::Zero()};
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  };
  std::vector<Triple> triples;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Eigen::VectorXd dij = fields.col(i) + fields.col(j);
      for (int k = j + 1; k < n; ++k) {
        Triple t{i, j, k};
        Eigen::Index x = -1;
        const double least = (dij + fields.col(k)).minCoeff(&x);
        if (!std::isfinite(least)) continue;
        // The Fermat point at one of the three: the directions there are not defined.
        if (fields(x, i) == 0 || fields(x, j) == 0 || fields(x, k) == 0) continue;
        t.x = static_cast<int>(x);
        triples.push_back(t);
      }
    }
  }
  // 2. At each x, the three fields' gradients and the normal, summed over x's faces (each
  // face's gradient times its area; the normal as the faces' area vectors).
  std::unordered_multimap<int, int> at;  // vertex -> triples whose Fermat point it is
  for (size_t t = 0; t < triples.size(); ++t) at.emplace(triples[t].x, static_cast<int>(t));
  const auto& V = data.mesh.vertices;
  const auto& F = data.mesh.faces;
  for (int f = 0; f < F.rows(); ++f) {
    const std::array<int, 3> c = {F(f, 0), F(f, 1), F(f, 2)};
    if (!at.count(c[0]) && !at.count(c[1]) && !at.count(c[2])) continue;
    const Eigen::Vector3d a = V.row(c[0]).transpose(), b = V.row(c[1]).transpose(),
                          d = V.row(c[2]).transpose();
    const Eigen::Vector3d area_vector = (b - a).cross(d - a);  // 2 A n
    const double twice_area = area_vector.norm();
    if (!(twice_area > 0)) continue;
    const Eigen::Vector3d unit = area_vector / twice_area;
    // A grad u = (1/2) sum_corners u_c (n x opposite edge), the edges counter-clockwise.
    const Eigen::Vector3d e[3] = {unit.cross(d - b), unit.cross(a - d), unit.cross(b - a)};
    for (int corner = 0; corner < 3; ++corner) {
      auto [first, last] = at.equal_range(c[corner]);
      for (auto it = first; it != last; ++it) {
        Triple& t = triples[it->second];
        const int cols[3] = {t.i, t.j, t.k};
        for (int q = 0; q < 3; ++q) {
          t.grad[q] += 0.5 * (fields(c[0], cols[q]) * e[0] + fields(c[1], cols[q]) * e[1] +
                              fields(c[2], cols[q]) * e[2]);
        }
        t.normal += area_vector;
      }
    }
  }
  // 3. o(i, j, k) from the directions towards the points, and its permutations.
  const double full = 3.0 * std::sqrt(3.0) / 2.0;
  for (const Triple& t : triples) {
    const double nn = t.normal.norm();
    if (!(nn > 0)) continue;
    const Eigen::Vector3d normal = t.normal / nn;
    Eigen::Vector3d g[3];
    bool ok = true;
    for (int q = 0; q < 3; ++q) {
      g[q] = -(t.grad[q] - t.grad[q].dot(normal) * normal);
      const double len = g[q].norm();
      ok &= len > 0 && std::isfinite(len);
      if (ok) g[q] /= len;
    }
    if (!ok) continue;
    const double o = std::clamp(
        normal.dot(g[0].cross(g[1]) + g[1].cross(g[2]) + g[2].cross(g[0])) / full, -1.0, 1.0);
    const int i = t.i, j = t.j, k = t.k;
    auto set = [&](int a, int b, int c, double v) { o_[(a * n_ + b) * n_ + c] = v; };
    set(i, j, k, o);
    set(j, k, i, o);
    set(k, i, j, o);
    set(j, i, k, -o);
    set(i, k, j, -o);
    set(k, j, i, -o);
  }
}

double OrientationAgreement(const TripleOrientations& a, absl::Span<const int> source_columns,
                            const TripleOrientations& b, absl::Span<const int> map) {
  const int m = static_cast<int>(map.size());
  double agree = 0, weight = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      for (int k = j + 1; k < m; ++k) {
        const double oa = a(source_columns[i], source_columns[j], source_columns[k]);
        const double ob = b(map[i], map[j], map[k]);
        agree += oa * ob;
        weight += std::abs(oa) * std::abs(ob);
      }
    }
  }
  return weight > 0 ? agree / weight : 0.0;
}

}  // namespace fuzzygeo
