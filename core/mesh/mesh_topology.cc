#include "core/mesh/mesh_topology.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>

namespace fuzzygeo {
namespace {

class UnionFind {
 public:
  explicit UnionFind(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<int> parent_;
};

bool IsDegenerate(const Mesh& mesh, int f) {
  const int a = mesh.faces(f, 0), b = mesh.faces(f, 1), c = mesh.faces(f, 2);
  if (a == b || b == c || a == c) return true;
  const Eigen::Vector3d pa = mesh.vertices.row(a), pb = mesh.vertices.row(b),
                        pc = mesh.vertices.row(c);
  const double longest2 = std::max({(pb - pa).squaredNorm(), (pc - pb).squaredNorm(),
                                    (pa - pc).squaredNorm()});
  const double twice_area = (pb - pa).cross(pc - pa).norm();
  return !(longest2 > 0) || twice_area <= kDegenerateRelativeArea * longest2;
}

}  // namespace

MeshTopology BuildMeshTopology(const Mesh& mesh) {
  MeshTopology t;
  const int nv = mesh.num_vertices();
  const int nf = mesh.num_faces();

  // Half-edge keys (min, max) of every face side, sorted, give unique edges and face counts.
  std::vector<uint64_t> keys;
  keys.reserve(3 * static_cast<size_t>(nf));
  std::vector<uint8_t> used(nv, 0);
  for (int f = 0; f < nf; ++f) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = mesh.faces(f, c), b = mesh.faces(f, (c + 1) % 3);
      used[a] = 1;
      if (a == b) continue;
      keys.push_back((static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b));
    }
  }
  std::sort(keys.begin(), keys.end());
  std::vector<int32_t> boundary_edges;
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    const int count = static_cast<int>(j - i);
    t.edges.push_back({static_cast<int32_t>(keys[i] >> 32),
                       static_cast<int32_t>(keys[i] & 0xffffffffu)});
    if (count == 1) boundary_edges.push_back(static_cast<int32_t>(t.edges.size() - 1));
    if (count >= 3) ++t.num_nonmanifold_edges;
    i = j;
  }
  t.num_boundary_edges = static_cast<int>(boundary_edges.size());

  // CSR adjacency.
  t.offsets.assign(nv + 1, 0);
  for (const auto& e : t.edges) {
    ++t.offsets[e[0] + 1];
    ++t.offsets[e[1] + 1];
  }
  for (int v = 0; v < nv; ++v) t.offsets[v + 1] += t.offsets[v];
  t.neighbors.resize(t.offsets[nv]);
  t.neighbor_edge.resize(t.offsets[nv]);
  std::vector<int32_t> fill(t.offsets.begin(), t.offsets.end() - 1);
  for (int32_t e = 0; e < static_cast<int32_t>(t.edges.size()); ++e) {
    const auto [a, b] = t.edges[e];
    t.neighbors[fill[a]] = b;
    t.neighbor_edge[fill[a]++] = e;
    t.neighbors[fill[b]] = a;
    t.neighbor_edge[fill[b]++] = e;
  }

  // Components: faces join their vertices (a face with a repeated vertex still joins them).
  UnionFind uf(nv);
  for (int f = 0; f < nf; ++f) {
    uf.Union(mesh.faces(f, 0), mesh.faces(f, 1));
    uf.Union(mesh.faces(f, 0), mesh.faces(f, 2));
  }
  t.component.assign(nv, -1);
  std::vector<int32_t> label_of_root(nv, -1);
  for (int v = 0; v < nv; ++v) {
    const int r = uf.Find(v);
    if (label_of_root[r] < 0) label_of_root[r] = t.num_components++;
    t.component[v] = label_of_root[r];
    if (!used[v]) ++t.num_isolated_vertices;
  }

  // Boundary loops: components of the boundary-edge graph.
  t.component_boundary_loops.assign(t.num_components, 0);
  if (!boundary_edges.empty()) {
    UnionFind bl(nv);
    std::vector<uint8_t> on_boundary(nv, 0);
    for (int32_t e : boundary_edges) {
      bl.Union(t.edges[e][0], t.edges[e][1]);
      on_boundary[t.edges[e][0]] = on_boundary[t.edges[e][1]] = 1;
    }
    for (int v = 0; v < nv; ++v) {
      if (on_boundary[v] && bl.Find(v) == v) {
        ++t.num_boundary_loops;
        ++t.component_boundary_loops[t.component[v]];
      }
    }
  }

  t.face_degenerate.assign(nf, 0);
  for (int f = 0; f < nf; ++f) {
    if (IsDegenerate(mesh, f)) {
      t.face_degenerate[f] = 1;
      ++t.num_degenerate_faces;
    }
  }
  return t;
}

Eigen::VectorXd FaceAreas(const Mesh& mesh) {
  Eigen::VectorXd areas(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d pa = mesh.vertices.row(mesh.faces(f, 0));
    const Eigen::Vector3d pb = mesh.vertices.row(mesh.faces(f, 1));
    const Eigen::Vector3d pc = mesh.vertices.row(mesh.faces(f, 2));
    areas[f] = 0.5 * (pb - pa).cross(pc - pa).norm();
  }
  return areas;
}

Eigen::VectorXd VertexAreas(const Mesh& mesh, const MeshTopology& topology) {
  const Eigen::VectorXd face_areas = FaceAreas(mesh);
  Eigen::VectorXd areas = Eigen::VectorXd::Zero(mesh.num_vertices());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (topology.face_degenerate[f]) continue;
    for (int c = 0; c < 3; ++c) areas[mesh.faces(f, c)] += face_areas[f] / 3.0;
  }
  return areas;
}

Eigen::VectorXd EdgeLengths(const Mesh& mesh, const MeshTopology& topology) {
  Eigen::VectorXd lengths(topology.edges.size());
  for (size_t e = 0; e < topology.edges.size(); ++e) {
    lengths[e] = (mesh.vertices.row(topology.edges[e][0]) - mesh.vertices.row(topology.edges[e][1]))
                     .norm();
  }
  return lengths;
}

MeshStats ComputeMeshStats(const Mesh& mesh, const MeshTopology& topology) {
  MeshStats s;
  s.num_vertices = mesh.num_vertices();
  s.num_faces = mesh.num_faces();
  s.num_edges = static_cast<int>(topology.edges.size());
  s.surface_area = FaceAreas(mesh).sum();
  if (s.num_vertices > 0) {
    s.bbox_min = mesh.vertices.colwise().minCoeff().transpose();
    s.bbox_max = mesh.vertices.colwise().maxCoeff().transpose();
  }
  s.mean_edge_length = s.num_edges > 0 ? EdgeLengths(mesh, topology).mean() : 0.0;
  s.num_components = topology.num_components;
  s.num_isolated_vertices = topology.num_isolated_vertices;
  s.num_degenerate_faces = topology.num_degenerate_faces;
  s.num_boundary_loops = topology.num_boundary_loops;
  s.num_nonmanifold_edges = topology.num_nonmanifold_edges;

  if (topology.num_nonmanifold_edges > 0) {
    s.genus = -1;
    return s;
  }
  // Per component: V - E + F and boundary loops; genus = sum (2 - chi - b) / 2.
  const int nc = topology.num_components;
  std::vector<long> chi(nc, 0), loops(nc, 0);
  std::vector<uint8_t> has_face(nc, 0);
  for (int v = 0; v < s.num_vertices; ++v) ++chi[topology.component[v]];
  for (const auto& e : topology.edges) --chi[topology.component[e[0]]];
  for (int f = 0; f < s.num_faces; ++f) {
    ++chi[topology.component[mesh.faces(f, 0)]];
    has_face[topology.component[mesh.faces(f, 0)]] = 1;
  }
  for (int c = 0; c < nc; ++c) loops[c] = topology.component_boundary_loops[c];
  long genus2 = 0;
  for (int c = 0; c < nc; ++c) {
    if (has_face[c]) genus2 += 2 - chi[c] - loops[c];
  }
  s.genus = static_cast<int>(genus2 / 2);
  return s;
}

}  // namespace fuzzygeo
