#include "core/match/dense_proxy.h"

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

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

// Double-precision points (OpenMesh's default traits store floats).
struct DoubleTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

}  // namespace

absl::StatusOr<MeshProxy> MakeMeshProxy(const MeshData& full, const ProxyOptions& options) {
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
  // from_full: multi-source Dijkstra on the full mesh's edges from the survivors.
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  proxy.from_full.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int p = 0; p < kept; ++p) {
    const int v = proxy.to_full[p];
    dist[v] = 0;
    proxy.from_full[v] = p;
    heap.push({0.0, v});
  }
  const MeshTopology& t = full.topology;
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v]) continue;
    for (int k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      const int u = t.neighbors[k];
      const double du = d + (in.vertices.row(u) - in.vertices.row(v)).norm();
      if (du < dist[u]) {
        dist[u] = du;
        proxy.from_full[u] = proxy.from_full[v];
        heap.push({du, u});
      }
    }
  }
  // A vertex on a component the proxy lost (tiny, fully collapsed) takes proxy vertex 0: it
  // has no better image, and every entry stays a valid id.
  for (int v = 0; v < n; ++v) {
    if (proxy.from_full[v] < 0) proxy.from_full[v] = 0;
  }
  return proxy;
}

absl::StatusOr<std::vector<VertexId>> LiftDenseMap(const MeshProxy& source,
                                                   const MeshProxy& target,
                                                   absl::Span<const VertexId> proxy_map) {
  if (static_cast<int>(proxy_map.size()) != source.mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat("the proxy map has ", proxy_map.size(),
                                                   " entries for ", source.mesh.num_vertices(),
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
