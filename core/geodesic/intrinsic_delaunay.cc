#include "core/geodesic/intrinsic_delaunay.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace fuzzygeo {
namespace {

// Twice the area of the triangle with sides a, b, c (Kahan's stable Heron formula), or 0.
double TwiceArea(double a, double b, double c) {
  // Sort so that a >= b >= c.
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return p > 0 ? 0.5 * std::sqrt(p) : 0.0;
}

}  // namespace

double OppositeCotangent(double a, double b, double c) {
  const double twice_area = TwiceArea(a, b, c);
  if (!(twice_area > 0)) return 0.0;
  return (b * b + c * c - a * a) / (2.0 * twice_area);
}

std::array<Eigen::Vector3d, 3> LayoutTriangle(double l01, double l12, double l20) {
  const double x = (l01 * l01 + l20 * l20 - l12 * l12) / (2.0 * l01);
  const double y = std::sqrt(std::max(0.0, l20 * l20 - x * x));
  return {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(l01, 0, 0), Eigen::Vector3d(x, y, 0)};
}

IntrinsicTriangulation IntrinsicDelaunay(const Mesh& mesh, const MeshTopology& topology) {
  IntrinsicTriangulation out;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (topology.face_degenerate[f]) continue;
    std::array<int32_t, 3> v = {mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2)};
    std::array<double, 3> l;
    for (int c = 0; c < 3; ++c) {
      l[c] = (mesh.vertices.row(v[(c + 1) % 3]) - mesh.vertices.row(v[c])).norm();
    }
    out.faces.push_back(v);
    out.lengths.push_back(l);
  }
  auto& faces = out.faces;
  auto& lengths = out.lengths;
  const int nh = 3 * static_cast<int>(faces.size());
  auto tail = [&](int h) { return faces[h / 3][h % 3]; };
  auto head = [&](int h) { return faces[h / 3][(h % 3 + 1) % 3]; };
  auto next = [](int h) { return 3 * (h / 3) + (h % 3 + 1) % 3; };
  auto prev = [](int h) { return 3 * (h / 3) + (h % 3 + 2) % 3; };
  auto length = [&](int h) -> double& { return lengths[h / 3][h % 3]; };

  // Twins: an edge with exactly two incident faces, traversed in opposite directions.
  std::vector<int> twin(nh, -1);
  {
    std::unordered_map<uint64_t, std::vector<int>> by_edge;
    by_edge.reserve(nh);
    for (int h = 0; h < nh; ++h) {
      const uint32_t a = static_cast<uint32_t>(std::min(tail(h), head(h)));
      const uint32_t b = static_cast<uint32_t>(std::max(tail(h), head(h)));
      by_edge[(static_cast<uint64_t>(a) << 32) | b].push_back(h);
    }
    for (const auto& [key, hs] : by_edge) {
      if (hs.size() == 2 && tail(hs[0]) == head(hs[1]) && head(hs[0]) == tail(hs[1]) &&
          tail(hs[0]) != head(hs[0])) {
        twin[hs[0]] = hs[1];
        twin[hs[1]] = hs[0];
      }
    }
  }
  // Cotangent weight of the edge of h (both opposite angles); negative = not Delaunay.
  auto weight = [&](int h) {
    const int t = twin[h];
    return OppositeCotangent(length(h), length(next(h)), length(prev(h))) +
           OppositeCotangent(length(t), length(next(t)), length(prev(t)));
  };
  // Relative tolerance: near-ties (cocircular quads) are left alone.
  constexpr double kTolerance = 1e-10;

  std::vector<int> queue;
  std::vector<uint8_t> queued(nh, 0);
  for (int h = 0; h < nh; ++h) {
    if (twin[h] > h) {
      queue.push_back(h);
      queued[h] = 1;
      if (weight(h) < -kTolerance) ++out.non_delaunay_edges;
    }
  }
  const long max_flips = 50L * (nh / 2 + 1);
  while (!queue.empty() && out.flips < max_flips) {
    const int h = queue.back();
    queue.pop_back();
    queued[h] = 0;
    const int t = twin[h];
    if (t < 0 || !(weight(h) < -kTolerance)) continue;
    // Face A = (i, j, k) holds h: i -> j; face B = (j, i, l) holds t: j -> i.
    const int hn = next(h), hp = prev(h), tn = next(t), tp = prev(t);
    const int32_t i = tail(h), j = head(h), k = tail(hp), l = tail(tp);
    if (k == l) continue;  // the flipped edge would be a loop
    const double lij = length(h), ljk = length(hn), lki = length(hp), lil = length(tn),
                 llj = length(tp);
    // Lay the quad out in the plane: i at 0, j on the x axis, k above, l below.
    const double kx = (lij * lij + lki * lki - ljk * ljk) / (2 * lij);
    const double ky = std::sqrt(std::max(0.0, lki * lki - kx * kx));
    const double lx = (lij * lij + lil * lil - llj * llj) / (2 * lij);
    const double ly = -std::sqrt(std::max(0.0, lil * lil - lx * lx));
    const double lkl = std::hypot(kx - lx, ky - ly);
    const int fa = h / 3, fb = t / 3;
    // New faces A = (k, i, l), B = (l, j, k): halfedges A0 k->i, A1 i->l, A2 l->k and
    // B0 l->j, B1 j->k, B2 k->l.
    const int a0 = 3 * fa, a1 = a0 + 1, a2 = a0 + 2, b0 = 3 * fb, b1 = b0 + 1, b2 = b0 + 2;
    const int old_of[4] = {hp, tn, tp, hn};  // the old halfedges of A0, A1, B0, B1
    const int new_of[4] = {a0, a1, b0, b1};
    int outer_twin[4];
    for (int q = 0; q < 4; ++q) outer_twin[q] = twin[old_of[q]];
    faces[fa] = {k, i, l};
    faces[fb] = {l, j, k};
    lengths[fa] = {lki, lil, lkl};
    lengths[fb] = {llj, ljk, lkl};
    twin[a2] = b2;
    twin[b2] = a2;
    for (int q = 0; q < 4; ++q) {
      int o = outer_twin[q];
      for (int r = 0; r < 4; ++r) {
        if (o == old_of[r]) {  // the quad is glued to itself (a Delta-complex)
          o = new_of[r];
          break;
        }
      }
      twin[new_of[q]] = o;
      if (o >= 0) twin[o] = new_of[q];
    }
    ++out.flips;
    for (int q = 0; q < 4; ++q) {
      const int e = twin[new_of[q]] >= 0 ? std::min(new_of[q], twin[new_of[q]]) : -1;
      if (e >= 0 && !queued[e]) {
        queued[e] = 1;
        queue.push_back(e);
      }
    }
  }
  return out;
}

}  // namespace fuzzygeo
