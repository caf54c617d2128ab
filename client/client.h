// A small client library over the fuzzygeo.v1 service: one method per RPC, absl::Status
// errors (the gRPC code and message kept as they are), mesh arguments given as a file path or
// a mesh id, uploads streamed in chunks by content hash, and the chunked arrays of streaming
// responses reassembled into Eigen / core types.
#ifndef FUZZYGEO_CLIENT_CLIENT_H_
#define FUZZYGEO_CLIENT_CLIENT_H_

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"
#include "fuzzygeo/v1/service.grpc.pb.h"

namespace fuzzygeo::client {

namespace v1 = ::fuzzygeo::v1;

// The metadata key a cluster's router hashes on (docker/nginx.conf.template): the id of the
// mesh a call works on (for a pair, the source mesh), so that all work on one mesh goes to one
// replica and its derived data is cached once. Every call that names a mesh sets it; calls that
// name none (uploads of files not hashed yet, list, stats) may go to any replica. Other clients
// (Python, grpcurl) should set it the same way; the server itself ignores it.
inline constexpr char kRouteMetadataKey[] = "x-fuzzygeo-mesh";

struct ClientOptions {
  // gRPC's default receive limit: every response of the service fits in it (large arrays
  // arrive in chunks).
  int64_t max_message_bytes = int64_t{4} << 20;
  // Deadline of every call, retries included; zero means none (the server then applies its
  // own time limit).
  std::chrono::milliseconds timeout{0};
  size_t upload_chunk_bytes = 256 * 1024;
  // File of the path -> mesh id cache (client/mesh_id_cache.h) ResolveMesh consults; "" = none.
  // The CLI uses MeshIdCache::DefaultPath().
  std::string mesh_id_cache_path;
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
  // Attempts per call while it fails with UNAVAILABLE (a replica restarting behind a router,
  // a store briefly away); 1 = no retry. Every fuzzygeo RPC may be repeated (uploads are
  // content addressed). Waits between attempts start at retry_backoff and double up to
  // max_retry_backoff, and never pass the call's deadline.
  int max_attempts = 1;
  std::chrono::milliseconds retry_backoff{100};
  std::chrono::milliseconds max_retry_backoff{2000};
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

// DetectFeatures: the feature points (and time) and, if asked for, HKS at every vertex.
struct DetectedFeatures {
  v1::DetectFeaturesResponse response;  // features, time_scale, num_maxima (no chunk)
  Eigen::VectorXd hks_field;            // #V, empty unless include_hks_field
};

// MatchShapes: the sparse correspondence and its alternatives, and with `dense` the map.
struct ShapeMatch {
  v1::MatchShapesResponse response;  // best, alternatives, counts, seconds (no chunk)
  std::vector<int32_t> dense_map;    // #V_source target vertex ids; empty unless dense
  Eigen::VectorXd dense_confidence;  // #V_source in (0, 1]; empty unless dense
};

// GetFuzzyGeodesic: one value per vertex and the absolute sigma used.
struct FuzzyGeodesicField {
  Eigen::VectorXd values;  // #V
  double sigma = 0;
};

// GetIntersectionConfiguration: the P x P matrix over unordered pairs (P = m (m + 1) / 2).
struct IntersectionConfigurationMatrix {
  int m = 0;
  double sigma = 0;
  Eigen::MatrixXd matrix;  // P x P, symmetric
};

class FuzzyGeoClient {
 public:
  explicit FuzzyGeoClient(const std::string& server, ClientOptions options = {});

  // Uploads a file's bytes in chunks. `mesh_id`, when the caller knows it (it has hashed the
  // mesh), routes the upload to the replica that will serve that mesh, whose cache the upload
  // seeds.
  absl::StatusOr<v1::UploadMeshResponse> UploadBytes(const std::string& bytes, MeshFormat format,
                                                     const std::string& name,
                                                     const ProgressCallback& progress = {},
                                                     const std::string& mesh_id = "");
  absl::StatusOr<v1::UploadMeshResponse> UploadFile(const std::string& path,
                                                    const ProgressCallback& progress = {});
  // Uploads the arrays themselves (MESH_FORMAT_RAW).
  absl::StatusOr<v1::UploadMeshResponse> UploadMesh(const Mesh& mesh, const std::string& name,
                                                    const ProgressCallback& progress = {});
  // A MESH argument: a mesh id is returned as it is; a file path is read and hashed locally
  // (unless options.mesh_id_cache_path remembers its id for the file's current size, mtime and
  // inode), and uploaded only if the server does not have that id yet.
  absl::StatusOr<std::string> ResolveMesh(const std::string& mesh_or_path,
                                          const ProgressCallback& progress = {});

  absl::StatusOr<v1::GetMeshResponse> GetMesh(const std::string& id);
  absl::StatusOr<Mesh> GetMeshGeometry(const std::string& id);
  absl::StatusOr<v1::ListMeshesResponse> ListMeshes();
  absl::Status DeleteMesh(const std::string& id);
  absl::StatusOr<DetectedFeatures> DetectFeatures(const v1::DetectFeaturesRequest& r);
  absl::StatusOr<ShapeMatch> MatchShapes(const v1::MatchShapesRequest& r);
  // #V x k: column j = the distances to r.source_vertex_ids(j).
  absl::StatusOr<Eigen::MatrixXd> GetDistanceFields(const v1::GetDistanceFieldsRequest& r);
  absl::StatusOr<FuzzyGeodesicField> GetFuzzyGeodesic(const v1::GetFuzzyGeodesicRequest& r);
  absl::StatusOr<IntersectionConfigurationMatrix> GetIntersectionConfiguration(
      const v1::GetIntersectionConfigurationRequest& r);
  absl::StatusOr<v1::RankPermutationsResponse> RankPermutations(
      const v1::RankPermutationsRequest& r);
  absl::StatusOr<v1::BeamSearchResponse> BeamSearch(const v1::BeamSearchRequest& r);
  absl::StatusOr<v1::GetServerStatsResponse> GetServerStats(bool include_meshes = false);
  // The standard health service (grpc.health.v1), "" = the whole server. True if SERVING.
  absl::StatusOr<bool> CheckHealth();

  // Attempts repeated after UNAVAILABLE so far (all calls of this client).
  int64_t retries() const { return retries_.load(); }

 private:
  // Runs `attempt` with a fresh context per attempt (deadline, routing key) and retries it on
  // UNAVAILABLE as options_ say. `route_mesh` is the mesh id for kRouteMetadataKey, or "".
  absl::Status Call(const std::string& route_mesh,
                    const std::function<grpc::Status(grpc::ClientContext*)>& attempt);
  absl::StatusOr<v1::UploadMeshResponse> Upload(const v1::UploadHeader& header,
                                                const std::string& bytes,
                                                const ProgressCallback& progress,
                                                const std::string& route_mesh);

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::FuzzyGeo::Stub> stub_;
  std::atomic<int64_t> retries_{0};
};

// grpc::Status -> absl::Status, code and message unchanged.
absl::Status FromGrpcStatus(const grpc::Status& status);

// The wire's MeshFormat of a core format.
v1::MeshFormat ToProto(MeshFormat format);

}  // namespace fuzzygeo::client

#endif  // FUZZYGEO_CLIENT_CLIENT_H_
