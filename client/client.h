// A small client library over the fuzzygeo.v1 service: one method per RPC, absl::Status
// errors (the gRPC code and message kept as they are), mesh arguments given as a file path or
// a mesh id, and uploads streamed in chunks by content hash.
#ifndef FUZZYGEO_CLIENT_CLIENT_H_
#define FUZZYGEO_CLIENT_CLIENT_H_

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "fuzzygeo/v1/service.grpc.pb.h"

namespace fuzzygeo::client {

namespace v1 = ::fuzzygeo::v1;

struct ClientOptions {
  int64_t max_message_bytes = int64_t{64} << 20;
  // Deadline of every call; zero means none (the server then applies its own time limit).
  std::chrono::milliseconds timeout{0};
  size_t upload_chunk_bytes = 256 * 1024;
  // Access (server/access.h): TLS when `tls`, verifying the server against tls_root_certs
  // (PEM; empty: the system's roots), presenting tls_cert_chain / tls_private_key when set
  // (mutual TLS); tls_server_name overrides the name checked in the server's certificate.
  // bearer_token, when set, goes with every call ("authorization: Bearer ..."); it needs TLS.
  bool tls = false;
  std::string tls_root_certs;
  std::string tls_cert_chain;
  std::string tls_private_key;
  std::string tls_server_name;
  std::string bearer_token;
};

// The files behind ClientOptions' access fields; empty fields fall back to the environment:
// FUZZYGEO_TLS_CA, FUZZYGEO_TLS_CERT, FUZZYGEO_TLS_KEY, FUZZYGEO_TOKEN_FILE. TLS is on with a
// CA file, a client certificate or `tls` (the system's roots).
struct AccessFiles {
  bool tls = false;
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string tls_server_name;
  std::string token_file;  // one token; surrounding whitespace is dropped
};
// Reads the files into *options. InvalidArgument naming the flag for an unreadable file, a
// certificate without its key, or a token without TLS (it would travel in plaintext).
absl::Status LoadAccessFiles(AccessFiles files, ClientOptions* options);

// Progress of a long operation: done and total units (bytes for uploads).
using ProgressCallback = std::function<void(int64_t done, int64_t total)>;

class FuzzyGeoClient {
 public:
  explicit FuzzyGeoClient(const std::string& server, ClientOptions options = {});

  // Uploads file bytes in chunks. `format` is the file's format (off, obj, ply, stl).
  absl::StatusOr<v1::UploadMeshResponse> UploadBytes(const std::string& bytes,
                                                     const std::string& format,
                                                     const std::string& name,
                                                     const ProgressCallback& progress = {});
  absl::StatusOr<v1::UploadMeshResponse> UploadFile(const std::string& path,
                                                    const ProgressCallback& progress = {});
  // A MESH argument: a mesh id is returned as it is; a file path is read and hashed locally,
  // and uploaded only if the server does not have that id yet.
  absl::StatusOr<std::string> ResolveMesh(const std::string& mesh_or_path,
                                          const ProgressCallback& progress = {});

  absl::StatusOr<v1::GetMeshResponse> GetMesh(const std::string& id, bool include_geometry);
  absl::StatusOr<v1::ListMeshesResponse> ListMeshes();
  absl::Status DeleteMesh(const std::string& id);
  absl::StatusOr<v1::DetectFeaturesResponse> DetectFeatures(const v1::DetectFeaturesRequest& r);
  absl::StatusOr<std::vector<v1::DistanceField>> GetDistanceFields(
      const v1::GetDistanceFieldsRequest& r);
  absl::StatusOr<v1::GetFuzzyGeodesicResponse> GetFuzzyGeodesic(
      const v1::GetFuzzyGeodesicRequest& r);
  absl::StatusOr<v1::GetIntersectionConfigurationResponse> GetIntersectionConfiguration(
      const v1::GetIntersectionConfigurationRequest& r);
  absl::StatusOr<v1::RankPermutationsResponse> RankPermutations(
      const v1::RankPermutationsRequest& r);
  absl::StatusOr<v1::BeamSearchResponse> BeamSearch(const v1::BeamSearchRequest& r);
  absl::StatusOr<v1::GetServerStatsResponse> GetServerStats();
  // The standard health service (grpc.health.v1), "" = the whole server. True if SERVING.
  absl::StatusOr<bool> CheckHealth();

 private:
  void Prepare(grpc::ClientContext* ctx) const;

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::FuzzyGeo::Stub> stub_;
};

// grpc::Status -> absl::Status, code and message unchanged.
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace fuzzygeo::client

#endif  // FUZZYGEO_CLIENT_CLIENT_H_
