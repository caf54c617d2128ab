// The service's logic below the transport, one method per RPC: decode a request message,
// validate it (proto_options.h, limits.h), call core through the cached pipeline
// (cached_pipeline.h), encode the response. No gRPC types appear here, so the same code is
// driven by the gRPC service (service.h), by tests and by fuzzers. The methods are defined by
// RPC group: mesh_handlers.cc (upload, get, list, delete, stats), field_handlers.cc (feature
// points, distance fields, fuzzy geodesics, intersection configurations) and
// search_handlers.cc (permutation ranking, beam search), match_handlers.cc (MatchShapes).
#ifndef FUZZYGEO_SERVER_REQUEST_HANDLER_H_
#define FUZZYGEO_SERVER_REQUEST_HANDLER_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/ic/correspondence_scorer.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"
#include "fuzzygeo/v1/service.pb.h"
#include "server/cached_pipeline.h"
#include "server/derived_cache.h"
#include "server/limits.h"
#include "server/mesh_store.h"

namespace fuzzygeo::server {

namespace v1 = ::fuzzygeo::v1;

// How a streaming RPC's handler hands each response message to the transport (which stops
// the handler by returning an error, e.g. when the client went away).
template <typename Response>
using Emit = std::function<absl::Status(const Response&)>;

// The cache kind of the dense map's per-mesh data (DenseMatchMesh, core/match/dense_match.h).
inline constexpr char kDenseMeshKind[] = "dense_mesh";

class RequestHandler {
 public:
  // heavy_nice: the CPU priority of compute slot holders (compute_gate.h); 0 = unchanged.
  RequestHandler(MeshStore* store, DerivedCache* cache, int compute_threads,
                 HandlerLimits limits = {}, int heavy_nice = 0);

  const HandlerLimits& limits() const { return limits_; }

  // Uploads: the transport collects the chunks (checking limits().max_mesh_bytes as they
  // arrive) and hands over the complete file. Parsing and preparing it takes a compute slot.
  absl::StatusOr<v1::UploadMeshResponse> UploadMesh(const v1::UploadHeader& header,
                                                    absl::string_view bytes,
                                                    const StopCondition& stop = {});
  absl::StatusOr<v1::GetMeshResponse> GetMesh(const v1::GetMeshRequest& request);
  absl::Status GetMeshGeometry(const v1::GetMeshGeometryRequest& request,
                               const StopCondition& stop,
                               const Emit<v1::GetMeshGeometryResponse>& emit);
  absl::StatusOr<v1::ListMeshesResponse> ListMeshes(const v1::ListMeshesRequest& request);
  absl::StatusOr<v1::DeleteMeshResponse> DeleteMesh(const v1::DeleteMeshRequest& request);

  // The streaming RPCs call `emit` for each response message, in order, and stop at the first
  // error it returns.
  absl::Status GetDistanceFields(const v1::GetDistanceFieldsRequest& request,
                                 const StopCondition& stop,
                                 const Emit<v1::GetDistanceFieldsResponse>& emit);
  absl::Status GetFuzzyGeodesic(const v1::GetFuzzyGeodesicRequest& request,
                                const StopCondition& stop,
                                const Emit<v1::GetFuzzyGeodesicResponse>& emit);
  absl::Status GetIntersectionConfiguration(
      const v1::GetIntersectionConfigurationRequest& request, const StopCondition& stop,
      const Emit<v1::GetIntersectionConfigurationResponse>& emit);
  absl::StatusOr<v1::RankPermutationsResponse> RankPermutations(
      const v1::RankPermutationsRequest& request, const StopCondition& stop);
  absl::StatusOr<v1::BeamSearchResponse> BeamSearch(const v1::BeamSearchRequest& request,
                                                    const StopCondition& stop);
  absl::Status DetectFeatures(const v1::DetectFeaturesRequest& request, const StopCondition& stop,
                              const Emit<v1::DetectFeaturesResponse>& emit);
  // MatchShapes (match_handlers.cc): the sparse correspondence, alternatives, optionally the
  // dense map in chunks.
  absl::Status MatchShapes(const v1::MatchShapesRequest& request, const StopCondition& stop,
                           const Emit<v1::MatchShapesResponse>& emit);
  absl::StatusOr<v1::GetServerStatsResponse> GetServerStats(
      const v1::GetServerStatsRequest& request);

  // Counts a request for GetServerStats (called by the transport for every RPC).
  void NoteRequest() { requests_.fetch_add(1, std::memory_order_relaxed); }

  // The prepared mesh for an id (from the cache, or loaded from the store and verified).
  absl::StatusOr<std::shared_ptr<const MeshData>> LoadMesh(const std::string& id,
                                                           const StopCondition& stop) {
    return pipeline_.LoadMesh(id, stop);
  }

 private:
  // The configured scorer of a (source, target) pair (search_handlers.cc): the request's
  // scoring options, the server's limits on the point sets, both meshes, core's factory.
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> Scorer(const v1::PointSet& source,
                                                               const v1::PointSet& target,
                                                               const v1::ScoringOptions& scoring,
                                                               const StopCondition& stop);
  // top_k of a ranking or beam search: 0 means core's default (or max_top_k if smaller);
  // INVALID_ARGUMENT below 0, RESOURCE_EXHAUSTED above limits_.max_top_k.
  absl::StatusOr<int> TopK(int top_k) const;
  // The size of the array chunks of streaming responses (server/array_chunks.h).
  int64_t ChunkBytes() const;

  MeshStore* store_;
  DerivedCache* cache_;
  CachedPipeline pipeline_;
  HandlerLimits limits_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::atomic<int64_t> requests_{0};
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_REQUEST_HANDLER_H_
