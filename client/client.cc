#include "client/client.h"

#include <grpcpp/grpcpp.h>

#include <cstdlib>

#include "absl/strings/ascii.h"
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

absl::Status LoadAccessFiles(AccessFiles files, ClientOptions* options) {
  auto env = [](std::string* field, const char* name) {
    const char* v = std::getenv(name);
    if (field->empty() && v != nullptr) *field = v;
  };
  env(&files.tls_ca_file, "FUZZYGEO_TLS_CA");
  env(&files.tls_cert_file, "FUZZYGEO_TLS_CERT");
  env(&files.tls_key_file, "FUZZYGEO_TLS_KEY");
  env(&files.token_file, "FUZZYGEO_TOKEN_FILE");
  auto read = [](const std::string& path, const char* flag, std::string* out) -> absl::Status {
    if (path.empty()) return absl::OkStatus();
    absl::StatusOr<std::string> text = ReadFileBytes(path);
    if (!text.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(flag, " ", path, ": ", text.status().message()));
    }
    *out = *std::move(text);
    return absl::OkStatus();
  };
  if (files.tls_cert_file.empty() != files.tls_key_file.empty()) {
    return absl::InvalidArgumentError("a client certificate needs both --tls-cert and --tls-key");
  }
  for (absl::Status s : {read(files.tls_ca_file, "--tls-ca", &options->tls_root_certs),
                         read(files.tls_cert_file, "--tls-cert", &options->tls_cert_chain),
                         read(files.tls_key_file, "--tls-key", &options->tls_private_key),
                         read(files.token_file, "--token-file", &options->bearer_token)}) {
    if (!s.ok()) return s;
  }
  options->bearer_token = std::string(absl::StripAsciiWhitespace(options->bearer_token));
  options->tls = files.tls || !files.tls_ca_file.empty() || !files.tls_cert_file.empty();
  options->tls_server_name = files.tls_server_name;
  if (!files.token_file.empty() && options->bearer_token.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("--token-file ", files.token_file, " is empty"));
  }
  if (!options->bearer_token.empty() && !options->tls) {
    return absl::InvalidArgumentError(
        "--token-file needs TLS (--tls-ca, or --tls for the system's roots): a bearer token "
        "sent in plaintext can be read off the network");
  }
  return absl::OkStatus();
}

FuzzyGeoClient::FuzzyGeoClient(const std::string& server, ClientOptions options)
    : options_(options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(static_cast<int>(options_.max_message_bytes));
  args.SetMaxSendMessageSize(static_cast<int>(options_.max_message_bytes));
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options_.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options_.tls_root_certs;
    ssl.pem_cert_chain = options_.tls_cert_chain;
    ssl.pem_private_key = options_.tls_private_key;
    credentials = grpc::SslCredentials(ssl);
    if (!options_.tls_server_name.empty()) {
      args.SetSslTargetNameOverride(options_.tls_server_name);
    }
    if (!options_.bearer_token.empty()) {
      credentials = grpc::CompositeChannelCredentials(
          credentials, grpc::AccessTokenCredentials(options_.bearer_token));
    }
  }
  channel_ = grpc::CreateCustomChannel(server, credentials, args);
  stub_ = v1::FuzzyGeo::NewStub(channel_);
}

void FuzzyGeoClient::Prepare(grpc::ClientContext* ctx) const {
  if (options_.timeout.count() > 0) {
    ctx->set_deadline(std::chrono::system_clock::now() + options_.timeout);
  }
}

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::UploadBytes(
    const std::string& bytes, const std::string& format, const std::string& name,
    const ProgressCallback& progress) {
  grpc::ClientContext ctx;
  Prepare(&ctx);
  v1::UploadMeshResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadMeshRequest>> writer(
      stub_->UploadMesh(&ctx, &response));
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
  grpc::Status status = writer->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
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
      UploadBytes(*bytes, std::string(MeshFormatName(*format)), name, progress);
  if (!up.ok()) return up.status();
  return up->mesh().mesh_id();
}

absl::StatusOr<v1::GetMeshResponse> FuzzyGeoClient::GetMesh(const std::string& id,
                                                            bool include_geometry) {
  grpc::ClientContext ctx;
  Prepare(&ctx);
  v1::GetMeshRequest request;
  request.set_mesh_id(id);
  request.set_include_geometry(include_geometry);
  v1::GetMeshResponse response;
  if (grpc::Status s = stub_->GetMesh(&ctx, request, &response); !s.ok()) return FromGrpcStatus(s);
  return response;
}

absl::StatusOr<v1::ListMeshesResponse> FuzzyGeoClient::ListMeshes() {
  grpc::ClientContext ctx;
  Prepare(&ctx);
  v1::ListMeshesResponse response;
  if (grpc::Status s = stub_->ListMeshes(&ctx, {}, &response); !s.ok()) return FromGrpcStatus(s);
  return response;
}

absl::Status FuzzyGeoClient::DeleteMesh(const std::string& id) {
  grpc::ClientContext ctx;
  Prepare(&ctx);
  v1::DeleteMeshRequest request;
  request.set_mesh_id(id);
  v1::DeleteMeshResponse response;
  return FromGrpcStatus(stub_->DeleteMesh(&ctx, request, &response));
}

#define FUZZYGEO_UNARY(Method, Request, Response)                                      \
  absl::StatusOr<v1::Response> FuzzyGeoClient::Method(const v1::Request& request) {    \
    grpc::ClientContext ctx;                                                           \
    Prepare(&ctx);                                                                     \
    v1::Response response;                                                             \
    if (grpc::Status s = stub_->Method(&ctx, request, &response); !s.ok()) {           \
      return FromGrpcStatus(s);                                                        \
    }                                                                                  \
    return response;                                                                   \
  }

FUZZYGEO_UNARY(DetectFeatures, DetectFeaturesRequest, DetectFeaturesResponse)
FUZZYGEO_UNARY(GetFuzzyGeodesic, GetFuzzyGeodesicRequest, GetFuzzyGeodesicResponse)
FUZZYGEO_UNARY(GetIntersectionConfiguration, GetIntersectionConfigurationRequest,
               GetIntersectionConfigurationResponse)
FUZZYGEO_UNARY(RankPermutations, RankPermutationsRequest, RankPermutationsResponse)
FUZZYGEO_UNARY(BeamSearch, BeamSearchRequest, BeamSearchResponse)
#undef FUZZYGEO_UNARY

absl::StatusOr<std::vector<v1::DistanceField>> FuzzyGeoClient::GetDistanceFields(
    const v1::GetDistanceFieldsRequest& request) {
  grpc::ClientContext ctx;
  Prepare(&ctx);
  std::unique_ptr<grpc::ClientReader<v1::DistanceField>> reader(
      stub_->GetDistanceFields(&ctx, request));
  std::vector<v1::DistanceField> fields;
  v1::DistanceField field;
  while (reader->Read(&field)) fields.push_back(field);
  if (grpc::Status s = reader->Finish(); !s.ok()) return FromGrpcStatus(s);
  return fields;
}

absl::StatusOr<v1::GetServerStatsResponse> FuzzyGeoClient::GetServerStats() {
  grpc::ClientContext ctx;
  Prepare(&ctx);
  v1::GetServerStatsResponse response;
  if (grpc::Status s = stub_->GetServerStats(&ctx, {}, &response); !s.ok()) {
    return FromGrpcStatus(s);
  }
  return response;
}

absl::StatusOr<bool> FuzzyGeoClient::CheckHealth() {
  auto health = grpc::health::v1::Health::NewStub(channel_);
  grpc::ClientContext ctx;
  Prepare(&ctx);
  grpc::health::v1::HealthCheckRequest request;
  grpc::health::v1::HealthCheckResponse response;
  if (grpc::Status s = health->Check(&ctx, request, &response); !s.ok()) {
    return FromGrpcStatus(s);
  }
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

}  // namespace fuzzygeo::client
