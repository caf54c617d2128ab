#include "core/match/dense_proxy.h"

#include <algorithm>
#include <array>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModAspectRatioT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "core/match/dense_sampling.h"

namespace fuzzygeo {
namespace {

// Double-precision points (OpenMesh's default traits store floats).
struct DoubleTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

// from_full by a multi-source Dijkstra on the full mesh's edges from the proxy's vertices.
void AssignNearest(const MeshData& full, MeshProxy* proxy) {
  const int n = full.num_vertices();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  proxy->from_full.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (size_t p = 0; p < proxy->to_full.size(); ++p) {
    const int v = proxy->to_full[p];
    dist[v] = 0;
    proxy->from_full[v] = static_cast<VertexId>(p);
    heap.push({0.0, v});
  }
  const MeshTopology& t = full.topology;
  const VertexMatrix& x = full.mesh.vertices;
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v]) continue;
    for (int k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      const int u = t.neighbors[k];
      const double du = d + (x.row(u) - x.row(v)).norm();
      if (du < dist[u]) {
        dist[u] = du;
        proxy->from_full[u] = proxy->from_full[v];
        heap.push({du, u});
      }
    }
  }
  // A vertex on a component the proxy lost (tiny, fully collapsed) takes proxy vertex 0: it
  // has no better image, and every entry stays a valid id.
  for (int v = 0; v < n; ++v) {
    if (proxy->from_full[v] < 0) proxy->from_full[v] = 0;
  }
}

// Where four or more cells meet (or a cell is not a disk), the dual can overlap itself (an
// edge with three or more triangles) and leave small holes. Overlaps lose their extra
// triangles (later ones first), then boundary loops of up to kMaxHole edges are filled by a fan
// with the orientation of their neighbours. What is left is rare (a few edges per mesh).
constexpr size_t kMaxHole = 12;

void RepairDual(std::vector<std::array<int32_t, 3>>* faces) {
  auto key = [](int32_t a, int32_t b) {
    return (static_cast<int64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
  };
  absl::flat_hash_map<int64_t, int> uses;
  std::vector<std::array<int32_t, 3>> kept;
  for (const auto& f : *faces) {
    bool ok = true;
    for (int c = 0; c < 3; ++c) ok &= uses[key(f[c], f[(c + 1) % 3])] < 2;
    if (!ok) continue;
    for (int c = 0; c < 3; ++c) ++uses[key(f[c], f[(c + 1) % 3])];
    kept.push_back(f);
  }
  // Hole edges b -> a for each triangle edge a -> b used once, walked into loops (at a vertex
  // with several, any unused one continues the loop).
  absl::flat_hash_map<int32_t, std::vector<int32_t>> next;
  for (const auto& f : kept) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = f[c], b = f[(c + 1) % 3];
      if (uses[key(a, b)] == 1) next[b].push_back(a);
    }
  }
  std::vector<int32_t> starts;
  for (const auto& [v, outs] : next) starts.push_back(v);
  std::sort(starts.begin(), starts.end());  // deterministic
  for (int32_t start : starts) {
    while (!next[start].empty()) {
      std::vector<int32_t> loop = {start};
      int32_t at = next[start].back();
      next[start].pop_back();
      while (at != start && loop.size() <= 4 * kMaxHole) {
        std::vector<int32_t>& outs = next[at];
        if (outs.empty()) break;
        loop.push_back(at);
        at = outs.back();
        outs.pop_back();
      }
      if (at != start || loop.size() < 3 || loop.size() > kMaxHole) continue;
      for (size_t i = 1; i + 1 < loop.size(); ++i) kept.push_back({loop[0], loop[i], loop[i + 1]});
    }
  }
  *faces = std::move(kept);
}

// The repair can cut off a few triangles (a fold's far side); keep the largest connected
// component (by faces, through shared vertices), whose vertices then absorb the rest.
void KeepLargestComponent(std::vector<std::array<int32_t, 3>>* faces, int num_vertices) {
  std::vector<int32_t> parent(num_vertices);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int32_t(int32_t)> find = [&](int32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& f : *faces) {
    parent[find(f[1])] = find(f[0]);
    parent[find(f[2])] = find(f[0]);
  }
  std::vector<int> count(num_vertices, 0);
  for (const auto& f : *faces) ++count[find(f[0])];
  const int32_t largest =
      static_cast<int32_t>(std::max_element(count.begin(), count.end()) - count.begin());
  std::vector<std::array<int32_t, 3>> kept;
  for (const auto& f : *faces) {
    if (find(f[0]) == largest) kept.push_back(f);
  }
  *faces = std::move(kept);
}

absl::StatusOr<MeshProxy> VoronoiDual(const MeshData& full, const ProxyOptions& options,
                                      const StopCondition& stop) {
  absl::StatusOr<VertexSamples> samples =
      FarthestPointSamples(full, options.target_vertices, {}, stop);
  if (!samples.ok()) return samples.status();
  const Mesh& in = full.mesh;
  // Proxy triangles over sample indices, oriented as the first full triangle that makes them.
  absl::flat_hash_set<std::array<int32_t, 3>> seen;
  std::vector<std::array<int32_t, 3>> faces;
  for (int f = 0; f < in.num_faces(); ++f) {
    if (full.topology.face_degenerate[f]) continue;
    const int32_t c0 = samples->cell[in.faces(f, 0)];
    const int32_t c1 = samples->cell[in.faces(f, 1)];
    const int32_t c2 = samples->cell[in.faces(f, 2)];
    if (c0 < 0 || c1 < 0 || c2 < 0 || c0 == c1 || c1 == c2 || c0 == c2) continue;
    std::array<int32_t, 3> key = {c0, c1, c2};
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) faces.push_back({c0, c1, c2});
  }
  RepairDual(&faces);
  KeepLargestComponent(&faces, static_cast<int>(samples->vertices.size()));
  if (faces.empty()) return absl::InternalError("the Voronoi dual has no faces");
  // Samples no triangle uses (a cell with fewer than three neighbours) are left out.
  std::vector<int32_t> index(samples->vertices.size(), -1);
  MeshProxy proxy;
  for (const auto& face : faces) {
    for (int32_t c : face) {
      if (index[c] < 0) {
        index[c] = static_cast<int32_t>(proxy.to_full.size());
        proxy.to_full.push_back(samples->vertices[c]);
      }
    }
  }
  proxy.mesh.vertices.resize(static_cast<int>(proxy.to_full.size()), 3);
  for (size_t p = 0; p < proxy.to_full.size(); ++p) {
    proxy.mesh.vertices.row(static_cast<int>(p)) = in.vertices.row(proxy.to_full[p]);
  }
  proxy.mesh.faces.resize(static_cast<int>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int c = 0; c < 3; ++c) proxy.mesh.faces(static_cast<int>(f), c) = index[faces[f][c]];
  }
  AssignNearest(full, &proxy);
  return proxy;
}

}  // namespace

absl::StatusOr<MeshProxy> MakeMeshProxy(const MeshData& full, const ProxyOptions& options,
                                        const StopCondition& stop) {
  if (options.target_vertices < 4) {
    return absl::InvalidArgumentError(absl::StrCat("proxy target_vertices = ",
                                                   options.target_vertices, " must be >= 4"));
  }
  if (!(options.max_normal_deviation > 0 && options.max_normal_deviation <= 180)) {
    return absl::InvalidArgumentError(absl::StrCat("proxy max_normal_deviation = ",
                                                   options.max_normal_deviation,
                                                   " must be in (0, 180] degrees"));
  }
  if (!(options.max_aspect_ratio == 0 || options.max_aspect_ratio >= 1)) {
    return absl::InvalidArgumentError(absl::StrCat("proxy max_aspect_ratio = ",
                                                   options.max_aspect_ratio,
                                                   " must be 0 (no limit) or >= 1"));
  }
  const Mesh& in = full.mesh;
  const int n = in.num_vertices();
  MeshProxy proxy;
  if (n <= options.target_vertices) {
    proxy.mesh = in;
    proxy.to_full.resize(n);
    std::iota(proxy.to_full.begin(), proxy.to_full.end(), 0);
    proxy.from_full = proxy.to_full;
    proxy.identity = true;
    return proxy;
  }
  if (options.method == ProxyMethod::kVoronoiDual) return VoronoiDual(full, options, stop);
  OmMesh om;
  om.request_vertex_status();
  om.request_edge_status();
  om.request_face_status();
  om.request_face_normals();
  OpenMesh::VPropHandleT<int> original;
  om.add_property(original);
  std::vector<OmMesh::VertexHandle> vh(n);
  for (int v = 0; v < n; ++v) {
    vh[v] = om.add_vertex(OmMesh::Point(in.vertices(v, 0), in.vertices(v, 1), in.vertices(v, 2)));
    om.property(original, vh[v]) = v;
  }
  for (int f = 0; f < in.num_faces(); ++f) {
    if (full.topology.face_degenerate[f]) continue;
    // Faces OpenMesh cannot add (non-manifold) are left out of the proxy.
    om.add_face(vh[in.faces(f, 0)], vh[in.faces(f, 1)], vh[in.faces(f, 2)]);
  }
  om.update_face_normals();
  {
    OpenMesh::Decimater::DecimaterT<OmMesh> decimater(om);
    OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
    decimater.add(quadric);
    OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle flipping;
    decimater.add(flipping);
    decimater.module(flipping).set_max_normal_deviation(options.max_normal_deviation);
    OpenMesh::Decimater::ModAspectRatioT<OmMesh>::Handle aspect;
    if (options.max_aspect_ratio > 0) {
      decimater.add(aspect);
      decimater.module(aspect).set_aspect_ratio(static_cast<float>(options.max_aspect_ratio));
    }
    decimater.initialize();
    decimater.decimate_to(static_cast<size_t>(options.target_vertices));
  }
  om.garbage_collection();
  if (om.n_faces() == 0) return absl::InternalError("decimation left no faces");
  // Vertices no face uses (isolated in the input, or left by the decimater) are dropped.
  std::vector<int> index(om.n_vertices(), -1);
  int kept = 0;
  for (const auto& v : om.vertices()) {
    if (!om.is_isolated(v)) index[v.idx()] = kept++;
  }
  proxy.mesh.vertices.resize(kept, 3);
  proxy.to_full.resize(kept);
  for (const auto& v : om.vertices()) {
    if (index[v.idx()] < 0) continue;
    const auto p = om.point(v);
    proxy.mesh.vertices.row(index[v.idx()]) << p[0], p[1], p[2];
    proxy.to_full[index[v.idx()]] = om.property(original, v);
  }
  proxy.mesh.faces.resize(static_cast<int>(om.n_faces()), 3);
  for (const auto& f : om.faces()) {
    int c = 0;
    for (const auto& v : om.fv_range(f)) proxy.mesh.faces(f.idx(), c++) = index[v.idx()];
  }
  AssignNearest(full, &proxy);
  return proxy;
}

absl::StatusOr<std::vector<VertexId>> LiftDenseMap(const MeshProxy& source,
                                                   const MeshProxy& target,
                                                   absl::Span<const VertexId> proxy_map) {
  // to_full, not mesh: a holder may drop an identity proxy's copy of the mesh (dense_match.cc).
  if (proxy_map.size() != source.to_full.size()) {
    return absl::InvalidArgumentError(absl::StrCat("the proxy map has ", proxy_map.size(),
                                                   " entries for ", source.to_full.size(),
                                                   " proxy vertices"));
  }
  const int nt = static_cast<int>(target.to_full.size());
  std::vector<VertexId> out(source.from_full.size());
  for (size_t x = 0; x < out.size(); ++x) {
    const VertexId p = proxy_map[source.from_full[x]];
    if (p < 0 || p >= nt) {
      return absl::InvalidArgumentError(absl::StrCat("proxy_map[", source.from_full[x], "] = ", p,
                                                     " is not a target proxy vertex"));
    }
    out[x] = target.to_full[p];
  }
  return out;
}

}  // namespace fuzzygeo
