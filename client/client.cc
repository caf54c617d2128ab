#include "client/client.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <thread>

#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace fuzzygeo::client {

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

FuzzyGeoClient::FuzzyGeoClient(const std::string& server, ClientOptions options)
    : options_(options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(static_cast<int>(options_.max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(options_.max_message_bytes));
  channel_ = grpc::CreateCustomChannel(server, grpc::InsecureChannelCredentials(), args);
  stub_ = v1::FuzzyGeo::NewStub(channel_);
}

absl::Status FuzzyGeoClient::Call(
    const std::string& route_mesh,
    const std::function<grpc::Status(grpc::ClientContext*)>& attempt) {
  using Clock = std::chrono::system_clock;
  const bool has_deadline = options_.timeout.count() > 0;
  const Clock::time_point deadline = Clock::now() + options_.timeout;
  std::chrono::milliseconds backoff = options_.retry_backoff;
  for (int n = 1;; ++n) {
    grpc::ClientContext ctx;
    if (has_deadline) ctx.set_deadline(deadline);
    // Only a well-formed id: anything else is not a valid header value, and the server
    // refuses it anyway (INVALID_ARGUMENT naming the field).
    if (IsMeshId(route_mesh)) ctx.AddMetadata(kRouteMetadataKey, route_mesh);
    const grpc::Status status = attempt(&ctx);
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE || n >= options_.max_attempts) {
      return FromGrpcStatus(status);
    }
    auto wait = std::chrono::duration_cast<Clock::duration>(backoff);
    if (has_deadline && Clock::now() + wait >= deadline) return FromGrpcStatus(status);
    std::this_thread::sleep_for(wait);
    backoff = std::min(options_.max_retry_backoff, backoff * 2);
    retries_.fetch_add(1, std::memory_order_relaxed);
  }
}

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::UploadBytes(
    const std::string& bytes, const std::string& format, const std::string& name,
    const ProgressCallback& progress, const std::string& mesh_id) {
  v1::UploadMeshResponse response;
  absl::Status status = Call(mesh_id, [&](grpc::ClientContext* ctx) {
    response.Clear();
    std::unique_ptr<grpc::ClientWriter<v1::UploadMeshRequest>> writer(
        stub_->UploadMesh(ctx, &response));
    v1::UploadMeshRequest part;
    part.mutable_header()->set_format(format);
    part.mutable_header()->set_name(name);
    part.mutable_header()->set_total_bytes(bytes.size());
    bool ok = writer->Write(part);
    for (size_t offset = 0; ok && offset < bytes.size(); offset += options_.upload_chunk_bytes) {
      part.set_chunk(bytes.substr(offset, options_.upload_chunk_bytes));
      ok = writer->Write(part);
      if (progress) {
        progress(static_cast<int64_t>(std::min(bytes.size(), offset + options_.upload_chunk_bytes)),
                 static_cast<int64_t>(bytes.size()));
      }
    }
    writer->WritesDone();
    return writer->Finish();
  });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::UploadFile(const std::string& path,
                                                                  const ProgressCallback& progress) {
  absl::StatusOr<MeshFormat> format = MeshFormatFromPath(path);
  if (!format.ok()) return format.status();
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  const std::string name = path.substr(path.find_last_of('/') + 1);
  return UploadBytes(*bytes, std::string(MeshFormatName(*format)), name, progress);
}

absl::StatusOr<std::string> FuzzyGeoClient::ResolveMesh(const std::string& mesh_or_path,
                                                        const ProgressCallback& progress) {
  if (IsMeshId(mesh_or_path)) return mesh_or_path;
  absl::StatusOr<MeshFormat> format = MeshFormatFromPath(mesh_or_path);
  if (!format.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "'", mesh_or_path, "' is neither a mesh id (64 hex digits) nor a mesh file: ",
        format.status().message()));
  }
  absl::StatusOr<std::string> bytes = ReadFileBytes(mesh_or_path);
  if (!bytes.ok()) return bytes.status();
  // Hash locally: the server's id is the hash of the canonical arrays, so an upload is only
  // needed when the server lacks it.
  absl::StatusOr<Mesh> mesh = ReadMeshFromBytes(*bytes, *format);
  if (!mesh.ok()) {
    return absl::Status(mesh.status().code(),
                        absl::StrCat(mesh_or_path, ": ", mesh.status().message()));
  }
  const std::string id = MeshContentHash(*mesh);
  absl::StatusOr<v1::GetMeshResponse> known = GetMesh(id, false);
  if (known.ok()) return id;
  if (known.status().code() != absl::StatusCode::kNotFound) return known.status();
  const std::string name = mesh_or_path.substr(mesh_or_path.find_last_of('/') + 1);
  absl::StatusOr<v1::UploadMeshResponse> up =
      UploadBytes(*bytes, std::string(MeshFormatName(*format)), name, progress, id);
  if (!up.ok()) return up.status();
  return up->mesh().mesh_id();
}

absl::StatusOr<v1::GetMeshResponse> FuzzyGeoClient::GetMesh(const std::string& id,
                                                            bool include_geometry) {
  v1::GetMeshRequest request;
  request.set_mesh_id(id);
  request.set_include_geometry(include_geometry);
  v1::GetMeshResponse response;
  absl::Status s = Call(id, [&](grpc::ClientContext* ctx) {
    return stub_->GetMesh(ctx, request, &response);
  });
  if (!s.ok()) return s;
  return response;
}

absl::StatusOr<v1::ListMeshesResponse> FuzzyGeoClient::ListMeshes() {
  v1::ListMeshesResponse response;
  absl::Status s = Call("", [&](grpc::ClientContext* ctx) {
    return stub_->ListMeshes(ctx, {}, &response);
  });
  if (!s.ok()) return s;
  return response;
}

absl::Status FuzzyGeoClient::DeleteMesh(const std::string& id) {
  v1::DeleteMeshRequest request;
  request.set_mesh_id(id);
  v1::DeleteMeshResponse response;
  return Call(id, [&](grpc::ClientContext* ctx) {
    return stub_->DeleteMesh(ctx, request, &response);
  });
}

// `route` is the mesh the request works on (the routing key).
#define FUZZYGEO_UNARY(Method, Request, Response, route)                            \
  absl::StatusOr<v1::Response> FuzzyGeoClient::Method(const v1::Request& request) { \
    v1::Response response;                                                          \
    absl::Status s = Call(route, [&](grpc::ClientContext* ctx) {                    \
      return stub_->Method(ctx, request, &response);                                \
    });                                                                             \
    if (!s.ok()) return s;                                                          \
    return response;                                                                \
  }

FUZZYGEO_UNARY(DetectFeatures, DetectFeaturesRequest, DetectFeaturesResponse, request.mesh_id())
FUZZYGEO_UNARY(GetFuzzyGeodesic, GetFuzzyGeodesicRequest, GetFuzzyGeodesicResponse,
               request.mesh_id())
FUZZYGEO_UNARY(GetIntersectionConfiguration, GetIntersectionConfigurationRequest,
               GetIntersectionConfigurationResponse, request.mesh_id())
FUZZYGEO_UNARY(RankPermutations, RankPermutationsRequest, RankPermutationsResponse,
               request.source().mesh_id())
FUZZYGEO_UNARY(BeamSearch, BeamSearchRequest, BeamSearchResponse, request.source().mesh_id())
#undef FUZZYGEO_UNARY

absl::StatusOr<std::vector<v1::DistanceField>> FuzzyGeoClient::GetDistanceFields(
    const v1::GetDistanceFieldsRequest& request) {
  std::vector<v1::DistanceField> fields;
  absl::Status s = Call(request.mesh_id(), [&](grpc::ClientContext* ctx) {
    fields.clear();
    std::unique_ptr<grpc::ClientReader<v1::DistanceField>> reader(
        stub_->GetDistanceFields(ctx, request));
    v1::DistanceField field;
    while (reader->Read(&field)) fields.push_back(field);
    return reader->Finish();
  });
  if (!s.ok()) return s;
  return fields;
}

absl::StatusOr<v1::GetServerStatsResponse> FuzzyGeoClient::GetServerStats(bool include_meshes) {
  v1::GetServerStatsRequest request;
  request.set_include_meshes(include_meshes);
  v1::GetServerStatsResponse response;
  absl::Status s = Call("", [&](grpc::ClientContext* ctx) {
    return stub_->GetServerStats(ctx, request, &response);
  });
  if (!s.ok()) return s;
  return response;
}

absl::StatusOr<bool> FuzzyGeoClient::CheckHealth() {
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::health::v1::HealthCheckRequest request;
  grpc::health::v1::HealthCheckResponse response;
  absl::Status s = Call("", [&](grpc::ClientContext* ctx) {
    return health->Check(ctx, request, &response);
  });
  if (!s.ok()) return s;
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

}  // namespace fuzzygeo::client
