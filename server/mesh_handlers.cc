// RequestHandler: the mesh RPCs (UploadMesh, GetMesh, ListMeshes, DeleteMesh) and
// GetServerStats.
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_io.h"
#include "server/proto_options.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {
namespace {

constexpr char kVersion[] = "fuzzygeo 0.1.0";

void ToProto(const StoredMeshInfo& info, v1::MeshInfo* p) {
  p->set_mesh_id(info.id);
  p->set_name(info.name);
  server::ToProto(info.stats, p->mutable_stats());
  p->set_stored_bytes(info.stored_bytes);
  p->set_created_unix_ms(info.created_unix_ms);
}

}  // namespace

RequestHandler::RequestHandler(MeshStore* store, DerivedCache* cache, int compute_threads,
                               HandlerLimits limits)
    : store_(store), cache_(cache), pipeline_(store, cache, compute_threads), limits_(limits) {}

absl::StatusOr<v1::UploadMeshResponse> RequestHandler::UploadMesh(const v1::UploadHeader& header,
                                                                  absl::string_view bytes,
                                                                  const StopCondition& stop) {
  absl::StatusOr<MeshFormat> format = ParseMeshFormat(header.format());
  if (!format.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("header.format: ", format.status().message()));
  }
  if (static_cast<int>(header.name().size()) > limits_.max_name_bytes) {
    return absl::InvalidArgumentError(absl::StrCat("header.name is ", header.name().size(),
                                                   " bytes; the limit is ",
                                                   limits_.max_name_bytes));
  }
  if (static_cast<int64_t>(bytes.size()) > limits_.max_mesh_bytes) {
    return OverLimit("the mesh's size in bytes", static_cast<int64_t>(bytes.size()),
                     limits_.max_mesh_bytes, "--max-mesh-bytes");
  }
  MeshReadLimits read_limits;
  read_limits.max_vertices = limits_.max_mesh_vertices;
  read_limits.max_faces = limits_.max_mesh_faces;
  // Parsing and preparing grow with the mesh: the heavy lane.
  absl::StatusOr<ComputeGate::Slot> slot =
      pipeline_.gate().Acquire(stop, Work{"upload", static_cast<double>(bytes.size())});
  if (!slot.ok()) return slot.status();
  absl::StatusOr<Mesh> mesh = ReadMeshFromBytes(bytes, *format, read_limits);
  if (!mesh.ok()) {
    if (absl::IsResourceExhausted(mesh.status())) {
      // Core names the count; the flag is the server's.
      const bool faces = absl::StrContains(mesh.status().message(), "triangle faces");
      return absl::ResourceExhaustedError(absl::StrCat(
          mesh.status().message(), " (", faces ? "--max-mesh-faces" : "--max-mesh-vertices", ")"));
    }
    return mesh.status();
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(*std::move(mesh), stop);
  if (!data.ok()) return data.status();
  slot->MarkCompleted();
  slot->Reset();
  StoredMeshInfo info;
  info.id = (*data)->id;
  info.name = header.name();
  info.stats = (*data)->stats;
  absl::StatusOr<bool> added = store_->Put(info, (*data)->mesh);
  if (!added.ok()) return added.status();
  absl::StatusOr<StoredMeshInfo> stored = store_->GetInfo(info.id);
  if (!stored.ok()) return stored.status();
  pipeline_.SeedMesh(*data);
  v1::UploadMeshResponse response;
  ToProto(*stored, response.mutable_mesh());
  response.set_already_stored(!*added);
  return response;
}

absl::StatusOr<v1::GetMeshResponse> RequestHandler::GetMesh(const v1::GetMeshRequest& request) {
  if (absl::Status s = CheckMeshId(request.mesh_id(), "mesh_id"); !s.ok()) return s;
  absl::StatusOr<StoredMeshInfo> info = store_->GetInfo(request.mesh_id());
  if (!info.ok()) return info.status();
  v1::GetMeshResponse response;
  ToProto(*info, response.mutable_mesh());
  if (request.include_geometry()) {
    const MeshStats& st = info->stats;
    if (absl::Status s = CheckResponseBytes(
            limits_, 24 * int64_t{st.num_vertices} + 12 * int64_t{st.num_faces} + 1024,
            "the mesh's geometry");
        !s.ok()) {
      return s;
    }
    absl::StatusOr<std::shared_ptr<const MeshData>> data = LoadMesh(request.mesh_id(), {});
    if (!data.ok()) return data.status();
    const Mesh& m = (*data)->mesh;
    auto* g = response.mutable_geometry();
    g->mutable_vertices()->Add(m.vertices.data(), m.vertices.data() + m.vertices.size());
    g->mutable_faces()->Add(m.faces.data(), m.faces.data() + m.faces.size());
  }
  return response;
}

absl::StatusOr<v1::ListMeshesResponse> RequestHandler::ListMeshes(const v1::ListMeshesRequest&) {
  absl::StatusOr<std::vector<StoredMeshInfo>> list = store_->List();
  if (!list.ok()) return list.status();
  v1::ListMeshesResponse response;
  for (const StoredMeshInfo& info : *list) ToProto(info, response.add_meshes());
  return response;
}

absl::StatusOr<v1::DeleteMeshResponse> RequestHandler::DeleteMesh(
    const v1::DeleteMeshRequest& request) {
  if (absl::Status s = CheckMeshId(request.mesh_id(), "mesh_id"); !s.ok()) return s;
  if (absl::Status s = store_->Delete(request.mesh_id()); !s.ok()) return s;
  pipeline_.Forget(request.mesh_id());
  return v1::DeleteMeshResponse();
}

absl::StatusOr<v1::GetServerStatsResponse> RequestHandler::GetServerStats(
    const v1::GetServerStatsRequest&) {
  v1::GetServerStatsResponse response;
  for (const CacheKindStats& k : cache_->Stats()) {
    v1::CacheKindStats* p = response.add_cache();
    p->set_kind(k.kind);
    p->set_entries(k.entries);
    p->set_bytes(k.bytes);
    p->set_hits(k.hits);
    p->set_misses(k.misses);
    p->set_waits(k.waits);
    p->set_evictions(k.evictions);
  }
  response.set_cache_bytes(cache_->total_bytes());
  response.set_cache_budget_bytes(cache_->budget_bytes());
  response.set_store_meshes(store_->num_meshes());
  response.set_store_bytes(store_->total_bytes());
  response.set_uptime_seconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
  response.set_version(kVersion);
  response.set_requests(requests_.load());
  return response;
}

}  // namespace fuzzygeo::server
