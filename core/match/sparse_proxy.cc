#include "core/match/sparse_proxy.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/match/dense_proxy.h"

namespace fuzzygeo {

std::string SparseProxyOptions::CacheKey() const {
  return absl::StrCat("sparse_proxy:", proxy_vertices);  // min_vertices only picks the meshes
}

size_t SparseProxyMesh::MemoryBytes() const {
  return sizeof(*this) + to_full.size() * sizeof(VertexId) +
         (identity() || data == nullptr ? 0 : data->MemoryBytes());
}

absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> MakeSparseProxy(
    std::shared_ptr<const MeshData> full, const SparseProxyOptions& options,
    const StopCondition& stop) {
  if (full == nullptr) return absl::InvalidArgumentError("MakeSparseProxy: no mesh");
  if (options.min_vertices < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("sparse proxy min_vertices = ", options.min_vertices, " must be >= 0"));
  }
  if (options.proxy_vertices < 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("sparse proxy proxy_vertices = ", options.proxy_vertices, " must be >= 4"));
  }
  auto out = std::make_shared<SparseProxyMesh>();
  out->data = full;
  if (!options.UsesProxy(full->num_vertices())) return out;
  ProxyOptions po;
  po.method = ProxyMethod::kVoronoiDual;
  po.target_vertices = options.proxy_vertices;
  absl::StatusOr<MeshProxy> proxy = MakeMeshProxy(*full, po, stop);
  if (!proxy.ok()) return proxy.status();
  if (proxy->identity) return out;
  if (absl::Status s = stop.Check(); !s.ok()) {
    return StoppedIn("the sparse stage's proxy mesh, before its preparation", s);
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(proxy->mesh, stop);
  if (!data.ok()) {
    if (IsStopStatus(data.status())) return data.status();
    return absl::Status(data.status().code(),
                        absl::StrCat("the sparse stage's proxy mesh: ", data.status().message()));
  }
  // Named after the full mesh, so that everything derived from the proxy is keyed under the
  // full mesh's id (a cache that drops a mesh's keys by their prefix drops these too).
  auto named = std::make_shared<MeshData>(**data);
  named->id = absl::StrCat(full->id, "|", options.CacheKey());
  out->data = std::move(named);
  out->to_full = std::move(proxy->to_full);
  return out;
}

void LiftToFull(const SparseProxyMesh& source, const SparseProxyMesh& target,
                SparseCorrespondence* c) {
  auto lift = [](const SparseProxyMesh& side, VertexId* v) {
    if (!side.identity()) *v = side.to_full[*v];
  };
  for (VertexId& v : c->source_points) lift(source, &v);
  for (VertexId& v : c->target_points) lift(target, &v);
  auto lift_map = [&](SparseMap* map) {
    for (SparseMatch& m : map->matches) {
      lift(source, &m.source);
      lift(target, &m.target);
    }
  };
  lift_map(&c->best);
  for (SparseMap& alt : c->alternatives) lift_map(&alt);
}

}  // namespace fuzzygeo
