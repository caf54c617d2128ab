// RequestHandler: the mesh RPCs (UploadMesh, GetMesh, ListMeshes, DeleteMesh) and
// GetServerStats.
#include <optional>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/match/dense_match.h"
#include "core/mesh/mesh_io.h"
#include "core/mesh/raw_mesh.h"
#include "server/array_chunks.h"
#include "server/process_memory.h"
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
                               HandlerLimits limits, int heavy_nice)
    : store_(store),
      cache_(cache),
      pipeline_(store, cache, compute_threads, heavy_nice),
      limits_(limits) {
  // A dense-map proxy's heat solver grows like any other (CachedPipeline's constructor).
  cache_->SetMeasure(kDenseMeshKind, [](const void* v) {
    return static_cast<int64_t>(static_cast<const DenseMatchMesh*>(v)->MemoryBytes());
  });
}

int64_t RequestHandler::ChunkBytes() const {
  return ArrayChunkBytes(limits_.max_response_bytes);
}

absl::StatusOr<v1::UploadMeshResponse> RequestHandler::UploadMesh(const v1::UploadHeader& header,
                                                                  absl::string_view bytes,
                                                                  const StopCondition& stop) {
  std::optional<MeshFormat> format;
  switch (header.format()) {
    case v1::MESH_FORMAT_OFF: format = MeshFormat::kOff; break;
    case v1::MESH_FORMAT_OBJ: format = MeshFormat::kObj; break;
    case v1::MESH_FORMAT_PLY: format = MeshFormat::kPly; break;
    case v1::MESH_FORMAT_STL: format = MeshFormat::kStl; break;
    case v1::MESH_FORMAT_RAW: break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "header.format = ", v1::MeshFormat_Name(header.format()),
          header.format() == v1::MESH_FORMAT_UNSPECIFIED ? "" : absl::StrCat(" (", header.format(), ")"),
          ": the format must be MESH_FORMAT_OFF, _OBJ, _PLY, _STL or _RAW"));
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
  absl::StatusOr<Mesh> mesh =
      format.has_value()
          ? ReadMeshFromBytes(bytes, *format, read_limits)
          : DecodeRawMesh(bytes, header.num_vertices(), header.num_faces(), read_limits);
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
  return response;
}

absl::Status RequestHandler::GetMeshGeometry(const v1::GetMeshGeometryRequest& request,
                                             const StopCondition& stop,
                                             const Emit<v1::GetMeshGeometryResponse>& emit) {
  absl::StatusOr<std::shared_ptr<const MeshData>> data = LoadMesh(request.mesh_id(), stop);
  if (!data.ok()) return data.status();
  const Mesh& m = (*data)->mesh;
  v1::GetMeshGeometryResponse response;
  response.set_num_vertices(m.num_vertices());
  response.set_num_faces(m.num_faces());
  auto send = [&](const v1::ArrayChunk& chunk) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    *response.mutable_chunk() = chunk;
    return emit(response);
  };
  if (absl::Status s = ForEachArrayChunk("positions", m.vertices.data(),
                                         8 * int64_t{m.vertices.size()}, ChunkBytes(), send);
      !s.ok()) {
    return s;
  }
  return ForEachArrayChunk("faces", m.faces.data(), 4 * int64_t{m.faces.size()}, ChunkBytes(),
                           send);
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
    const v1::GetServerStatsRequest& request) {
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
    p->set_reclaimed(k.reclaimed);
    p->set_evicted_in_use(k.evicted_in_use);
    p->set_evicted_in_use_bytes(k.evicted_in_use_bytes);
  }
  response.set_cache_bytes(cache_->total_bytes());
  response.set_cache_budget_bytes(cache_->budget_bytes());
  response.set_store_meshes(store_->num_meshes());
  response.set_store_bytes(store_->total_bytes());
  response.set_uptime_seconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
  response.set_version(kVersion);
  response.set_requests(requests_.load());
  const ProcessMemory memory = ReadProcessMemory();
  v1::ProcessMemoryStats* pm = response.mutable_memory();
  pm->set_resident_bytes(memory.resident_bytes);
  pm->set_peak_resident_bytes(memory.peak_resident_bytes);
  pm->set_file_backed_bytes(memory.file_backed_bytes);
  pm->set_thread_stack_bytes(memory.thread_stack_bytes);
  pm->set_anonymous_bytes(memory.anonymous_bytes);
  pm->set_threads(memory.threads);
  pm->set_allocator_in_use_bytes(memory.allocator_in_use_bytes);
  pm->set_allocator_free_bytes(memory.allocator_free_bytes);
  if (request.include_meshes()) {
    for (const MeshCacheStats& m : cache_->MeshStats()) {
      v1::MeshCacheStats* p = response.add_meshes();
      p->set_mesh_id(m.mesh_id);
      p->set_entries(m.entries);
      p->set_bytes(m.bytes);
      p->set_hits(m.hits);
      p->set_computations(m.computations);
      p->set_loads(m.loads);
    }
  }
  return response;
}

}  // namespace fuzzygeo::server
