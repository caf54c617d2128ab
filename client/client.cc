#include "client/client.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/mesh_id_cache.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/raw_mesh.h"
#include "core/util/file_util.h"
#include "fuzzygeo/health/v1/health.grpc.pb.h"

namespace fuzzygeo::client {
namespace {

static_assert(std::endian::native == std::endian::little, "the wire's arrays are little-endian");

// A streaming response: its first message (without its chunk) and every array, reassembled.
template <typename Response>
struct Collected {
  Response first;
  std::map<std::string, std::string> arrays;  // by ArrayChunk::array
};

// Reads a whole server stream whose messages carry an ArrayChunk `chunk`, checking that each
// array's chunks arrive in order and add up to its total.
template <typename Response>
grpc::Status Collect(grpc::ClientReader<Response>* reader, Collected<Response>* collected) {
  Collected<Response>& out = *collected;
  out = Collected<Response>();
  Response message;
  bool first = true;
  while (reader->Read(&message)) {
    const v1::ArrayChunk& c = message.chunk();
    if (!c.array().empty()) {
      std::string& bytes = out.arrays[c.array()];
      if (c.offset() != static_cast<int64_t>(bytes.size()) ||
          static_cast<int64_t>(bytes.size() + c.data().size()) > c.total_bytes()) {
        reader->Finish();
        return grpc::Status(grpc::StatusCode::DATA_LOSS,
                            absl::StrCat("array '", c.array(), "': a chunk at offset ",
                                         c.offset(), " arrived after ", bytes.size(), " of ",
                                         c.total_bytes(), " bytes"));
      }
      if (bytes.empty()) bytes.reserve(c.total_bytes());
      bytes += c.data();
    }
    if (first) {
      out.first = message;
      out.first.clear_chunk();
      first = false;
    }
  }
  return reader->Finish();
}

// The array `name` as `count` values of T (little-endian on the wire, as in memory here).
template <typename T>
absl::Status DecodeArray(const std::map<std::string, std::string>& arrays, const std::string& name,
                         int64_t count, T* out) {
  auto it = arrays.find(name);
  const int64_t have = it == arrays.end() ? 0 : static_cast<int64_t>(it->second.size());
  if (have != count * static_cast<int64_t>(sizeof(T))) {
    return absl::DataLossError(absl::StrCat("array '", name, "' has ", have, " bytes, expected ",
                                            count * sizeof(T)));
  }
  if (count > 0) std::memcpy(out, it->second.data(), have);
  return absl::OkStatus();
}

}  // namespace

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

v1::MeshFormat ToProto(MeshFormat format) {
  switch (format) {
    case MeshFormat::kOff: return v1::MESH_FORMAT_OFF;
    case MeshFormat::kObj: return v1::MESH_FORMAT_OBJ;
    case MeshFormat::kPly: return v1::MESH_FORMAT_PLY;
    case MeshFormat::kStl: return v1::MESH_FORMAT_STL;
  }
  return v1::MESH_FORMAT_UNSPECIFIED;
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

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::Upload(const v1::UploadHeader& header,
                                                              const std::string& bytes,
                                                              const ProgressCallback& progress,
                                                              const std::string& route_mesh) {
  v1::UploadMeshResponse response;
  absl::Status status = Call(route_mesh, [&](grpc::ClientContext* ctx) {
    response.Clear();
    std::unique_ptr<grpc::ClientWriter<v1::UploadMeshRequest>> writer(
        stub_->UploadMesh(ctx, &response));
    v1::UploadMeshRequest part;
    *part.mutable_header() = header;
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

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::UploadBytes(
    const std::string& bytes, MeshFormat format, const std::string& name,
    const ProgressCallback& progress, const std::string& mesh_id) {
  v1::UploadHeader header;
  header.set_format(ToProto(format));
  header.set_name(name);
  return Upload(header, bytes, progress, mesh_id);
}

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::UploadFile(const std::string& path,
                                                                  const ProgressCallback& progress) {
  absl::StatusOr<MeshFormat> format = MeshFormatFromPath(path);
  if (!format.ok()) return format.status();
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  const std::string name = path.substr(path.find_last_of('/') + 1);
  return UploadBytes(*bytes, *format, name, progress);
}

absl::StatusOr<v1::UploadMeshResponse> FuzzyGeoClient::UploadMesh(
    const Mesh& mesh, const std::string& name, const ProgressCallback& progress) {
  v1::UploadHeader header;
  header.set_format(v1::MESH_FORMAT_RAW);
  header.set_name(name);
  header.set_num_vertices(mesh.num_vertices());
  header.set_num_faces(mesh.num_faces());
  return Upload(header, EncodeRawMesh(mesh), progress, MeshContentHash(mesh));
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
  // A file hashed before with the same stamp: only ask the server whether it has the id.
  const MeshIdCache cache(options_.mesh_id_cache_path);
  const std::optional<FileStamp> stamp = StampOf(mesh_or_path);
  if (stamp.has_value()) {
    if (std::optional<std::string> id = cache.Lookup(*stamp)) {
      absl::StatusOr<v1::GetMeshResponse> known = GetMesh(*id);
      if (known.ok()) return *id;
      if (known.status().code() != absl::StatusCode::kNotFound) return known.status();
    }
  }
  const std::time_t read_time = std::time(nullptr);
  absl::StatusOr<std::string> bytes = ReadFileBytes(mesh_or_path);
  if (!bytes.ok()) return bytes.status();
  // Remembered only if the file did not change while it was read.
  const std::optional<FileStamp> after = StampOf(mesh_or_path);
  const bool unchanged = stamp.has_value() && after.has_value() && stamp->size == after->size &&
                         stamp->mtime_ns == after->mtime_ns && stamp->inode == after->inode;
  // Hash locally: the server's id is the hash of the canonical arrays, so an upload is only
  // needed when the server lacks it.
  absl::StatusOr<Mesh> mesh = ReadMeshFromBytes(*bytes, *format);
  if (!mesh.ok()) {
    return absl::Status(mesh.status().code(),
                        absl::StrCat(mesh_or_path, ": ", mesh.status().message()));
  }
  const std::string id = MeshContentHash(*mesh);
  if (unchanged) cache.Remember(*stamp, id, read_time);
  absl::StatusOr<v1::GetMeshResponse> known = GetMesh(id);
  if (known.ok()) return id;
  if (known.status().code() != absl::StatusCode::kNotFound) return known.status();
  const std::string name = mesh_or_path.substr(mesh_or_path.find_last_of('/') + 1);
  absl::StatusOr<v1::UploadMeshResponse> up = UploadBytes(*bytes, *format, name, progress, id);
  if (!up.ok()) return up.status();
  return up->mesh().mesh_id();
}

absl::StatusOr<v1::GetMeshResponse> FuzzyGeoClient::GetMesh(const std::string& id) {
  v1::GetMeshRequest request;
  request.set_mesh_id(id);
  v1::GetMeshResponse response;
  absl::Status s = Call(id, [&](grpc::ClientContext* ctx) {
    return stub_->GetMesh(ctx, request, &response);
  });
  if (!s.ok()) return s;
  return response;
}

absl::StatusOr<Mesh> FuzzyGeoClient::GetMeshGeometry(const std::string& id) {
  v1::GetMeshGeometryRequest request;
  request.set_mesh_id(id);
  Collected<v1::GetMeshGeometryResponse> collected;
  absl::Status status = Call(id, [&](grpc::ClientContext* ctx) {
    auto reader = stub_->GetMeshGeometry(ctx, request);
    return Collect(reader.get(), &collected);
  });
  if (!status.ok()) return status;
  Collected<v1::GetMeshGeometryResponse>* c = &collected;
  Mesh mesh;
  mesh.vertices.resize(c->first.num_vertices(), 3);
  mesh.faces.resize(c->first.num_faces(), 3);
  if (absl::Status s = DecodeArray(c->arrays, "positions", mesh.vertices.size(),
                                   mesh.vertices.data());
      !s.ok()) {
    return s;
  }
  if (absl::Status s = DecodeArray(c->arrays, "faces", mesh.faces.size(), mesh.faces.data());
      !s.ok()) {
    return s;
  }
  return mesh;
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

absl::StatusOr<DetectedFeatures> FuzzyGeoClient::DetectFeatures(
    const v1::DetectFeaturesRequest& request) {
  Collected<v1::DetectFeaturesResponse> collected;
  absl::Status status = Call(request.mesh_id(), [&](grpc::ClientContext* ctx) {
    auto reader = stub_->DetectFeatures(ctx, request);
    return Collect(reader.get(), &collected);
  });
  if (!status.ok()) return status;
  Collected<v1::DetectFeaturesResponse>* c = &collected;
  DetectedFeatures out;
  out.response = std::move(c->first);
  if (request.include_hks_field()) {
    out.hks_field.resize(out.response.num_vertices());
    if (absl::Status s = DecodeArray(c->arrays, "hks", out.hks_field.size(), out.hks_field.data());
        !s.ok()) {
      return s;
    }
  }
  return out;
}

absl::StatusOr<ShapeMatch> FuzzyGeoClient::MatchShapes(const v1::MatchShapesRequest& request) {
  Collected<v1::MatchShapesResponse> collected;
  absl::Status status = Call(request.source_mesh_id(), [&](grpc::ClientContext* ctx) {
    auto reader = stub_->MatchShapes(ctx, request);
    return Collect(reader.get(), &collected);
  });
  if (!status.ok()) return status;
  ShapeMatch out;
  out.response = std::move(collected.first);
  if (request.dense()) {
    const int64_t nv = out.response.source_num_vertices();
    out.dense_map.resize(nv);
    out.dense_confidence.resize(nv);
    if (absl::Status s = DecodeArray(collected.arrays, "dense_map", nv, out.dense_map.data());
        !s.ok()) {
      return s;
    }
    if (absl::Status s =
            DecodeArray(collected.arrays, "dense_confidence", nv, out.dense_confidence.data());
        !s.ok()) {
      return s;
    }
  }
  return out;
}

absl::StatusOr<Eigen::MatrixXd> FuzzyGeoClient::GetDistanceFields(
    const v1::GetDistanceFieldsRequest& request) {
  Collected<v1::GetDistanceFieldsResponse> collected;
  absl::Status status = Call(request.mesh_id(), [&](grpc::ClientContext* ctx) {
    auto reader = stub_->GetDistanceFields(ctx, request);
    return Collect(reader.get(), &collected);
  });
  if (!status.ok()) return status;
  Collected<v1::GetDistanceFieldsResponse>* c = &collected;
  // (num_sources, #V) in C order is #V x num_sources in Eigen's column-major order.
  Eigen::MatrixXd fields(c->first.num_vertices(), c->first.num_sources());
  if (absl::Status s = DecodeArray(c->arrays, "distances", fields.size(), fields.data()); !s.ok()) {
    return s;
  }
  return fields;
}

absl::StatusOr<FuzzyGeodesicField> FuzzyGeoClient::GetFuzzyGeodesic(
    const v1::GetFuzzyGeodesicRequest& request) {
  Collected<v1::GetFuzzyGeodesicResponse> collected;
  absl::Status status = Call(request.mesh_id(), [&](grpc::ClientContext* ctx) {
    auto reader = stub_->GetFuzzyGeodesic(ctx, request);
    return Collect(reader.get(), &collected);
  });
  if (!status.ok()) return status;
  Collected<v1::GetFuzzyGeodesicResponse>* c = &collected;
  FuzzyGeodesicField out;
  out.sigma = c->first.sigma();
  out.values.resize(c->first.num_vertices());
  if (absl::Status s = DecodeArray(c->arrays, "values", out.values.size(), out.values.data());
      !s.ok()) {
    return s;
  }
  return out;
}

absl::StatusOr<IntersectionConfigurationMatrix> FuzzyGeoClient::GetIntersectionConfiguration(
    const v1::GetIntersectionConfigurationRequest& request) {
  Collected<v1::GetIntersectionConfigurationResponse> collected;
  absl::Status status = Call(request.mesh_id(), [&](grpc::ClientContext* ctx) {
    auto reader = stub_->GetIntersectionConfiguration(ctx, request);
    return Collect(reader.get(), &collected);
  });
  if (!status.ok()) return status;
  Collected<v1::GetIntersectionConfigurationResponse>* c = &collected;
  IntersectionConfigurationMatrix out;
  out.m = c->first.m();
  out.sigma = c->first.sigma();
  const int P = c->first.num_pairs();
  out.matrix.resize(P, P);  // symmetric: either order reads the same
  if (absl::Status s = DecodeArray(c->arrays, "matrix", out.matrix.size(), out.matrix.data());
      !s.ok()) {
    return s;
  }
  return out;
}

absl::StatusOr<v1::RankPermutationsResponse> FuzzyGeoClient::RankPermutations(
    const v1::RankPermutationsRequest& request) {
  v1::RankPermutationsResponse response;
  absl::Status s = Call(request.source().mesh_id(), [&](grpc::ClientContext* ctx) {
    return stub_->RankPermutations(ctx, request, &response);
  });
  if (!s.ok()) return s;
  return response;
}

absl::StatusOr<v1::BeamSearchResponse> FuzzyGeoClient::BeamSearch(
    const v1::BeamSearchRequest& request) {
  v1::BeamSearchResponse response;
  absl::Status s = Call(request.source().mesh_id(), [&](grpc::ClientContext* ctx) {
    return stub_->BeamSearch(ctx, request, &response);
  });
  if (!s.ok()) return s;
  return response;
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
