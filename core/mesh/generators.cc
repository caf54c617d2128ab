#include "core/mesh/generators.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <utility>

namespace fuzzygeo {
namespace {

Mesh FromVectors(const std::vector<Eigen::Vector3d>& v, const std::vector<Eigen::Vector3i>& f) {
  Mesh m;
  m.vertices.resize(static_cast<int>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) m.vertices.row(i) = v[i].transpose();
  m.faces.resize(static_cast<int>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.faces.row(i) = f[i].transpose().cast<int32_t>();
  return m;
}

}  // namespace

std::vector<Eigen::Vector3d> IcosahedronDirections() {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t},  {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  return v;
}

Mesh MakeIcosphere(int subdivisions, double radius) {
  std::vector<Eigen::Vector3d> v = IcosahedronDirections();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> next;
    next.reserve(4 * f.size());
    for (const auto& t : f) {
      const int a = mid(t[0], t[1]), b = mid(t[1], t[2]), c = mid(t[2], t[0]);
      next.push_back({t[0], a, c});
      next.push_back({t[1], b, a});
      next.push_back({t[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  for (auto& p : v) p *= radius;
  return FromVectors(v, f);
}

Mesh MakeTorus(double major, double minor, int nu, int nv) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  for (int i = 0; i < nu; ++i) {
    const double u = 2 * std::numbers::pi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double w = 2 * std::numbers::pi * j / nv;
      v.push_back({(major + minor * std::cos(w)) * std::cos(u),
                   (major + minor * std::cos(w)) * std::sin(u), minor * std::sin(w)});
    }
  }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return FromVectors(v, f);
}

Mesh MakeGrid(int nx, int ny, double width, double height) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) v.push_back({width * i / nx, height * j / ny, 0.0});
  }
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if ((i + j) % 2 == 0) {
        f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        f.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        f.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  }
  return FromVectors(v, f);
}

Mesh MakeEllipsoid(int subdivisions, double a, double b, double c) {
  Mesh m = MakeIcosphere(subdivisions, 1.0);
  m.vertices.col(0) *= a;
  m.vertices.col(1) *= b;
  m.vertices.col(2) *= c;
  return m;
}

StarShape MakeStar(const std::vector<Eigen::Vector3d>& directions,
                   const std::vector<double>& lengths, double arm_half_angle, int subdivisions) {
  StarShape star;
  star.mesh = MakeIcosphere(subdivisions, 1.0);
  const double c0 = std::cos(arm_half_angle);
  std::vector<Eigen::Vector3d> dirs;
  for (const auto& d : directions) dirs.push_back(d.normalized());
  Mesh& m = star.mesh;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d u = m.vertices.row(v).transpose();
    double r = 1.0;
    for (size_t i = 0; i < dirs.size(); ++i) {
      const double s = (u.dot(dirs[i]) - c0) / (1.0 - c0);
      if (s > 0) r += lengths[i] * s * s * (3.0 - 2.0 * s);  // smoothstep: flat base, round tip
    }
    m.vertices.row(v) = (r * u).transpose();
  }
  for (const auto& d : dirs) {
    int best = 0;
    double best_dot = -2;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const double dot = m.vertices.row(v).normalized().dot(d.transpose());
      if (dot > best_dot) {
        best_dot = dot;
        best = v;
      }
    }
    star.tips.push_back(best);
  }
  return star;
}

Mesh ConcatenateMeshes(const std::vector<Mesh>& meshes) {
  Mesh out;
  int nv = 0, nf = 0;
  for (const auto& m : meshes) {
    nv += m.num_vertices();
    nf += m.num_faces();
  }
  out.vertices.resize(nv, 3);
  out.faces.resize(nf, 3);
  int vo = 0, fo = 0;
  for (const auto& m : meshes) {
    out.vertices.middleRows(vo, m.num_vertices()) = m.vertices;
    out.faces.middleRows(fo, m.num_faces()) = m.faces.array() + vo;
    vo += m.num_vertices();
    fo += m.num_faces();
  }
  return out;
}

Mesh RigidlyMovedAndReindexed(const Mesh& mesh, unsigned seed, double angle,
                              const Eigen::Vector3d& axis, const Eigen::Vector3d& translation,
                              std::vector<VertexId>* perm) {
  const int n = mesh.num_vertices();
  perm->resize(n);
  std::iota(perm->begin(), perm->end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(perm->begin(), perm->end(), rng);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  Mesh out;
  out.vertices.resize(n, 3);
  for (int v = 0; v < n; ++v) {
    out.vertices.row((*perm)[v]) = (r * mesh.vertices.row(v).transpose() + translation).transpose();
  }
  out.faces.resize(mesh.num_faces(), 3);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) out.faces(f, c) = (*perm)[mesh.faces(f, c)];
  }
  return out;
}

}  // namespace fuzzygeo
