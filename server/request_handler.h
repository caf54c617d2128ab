// The service's logic below the transport: decode a request message, validate it, call core
// (through the store and the cache), encode the response. No gRPC types appear here, so the
// same code is driven by the gRPC service (service.h), by tests and by fuzzers.
#ifndef FUZZYGEO_SERVER_REQUEST_HANDLER_H_
#define FUZZYGEO_SERVER_REQUEST_HANDLER_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "core/features/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/correspondence_scorer.h"
#include "core/ic/intersection_configuration.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"
#include "fuzzygeo/v1/service.pb.h"
#include "server/derived_cache.h"
#include "server/mesh_store.h"

namespace fuzzygeo::server {

namespace v1 = ::fuzzygeo::v1;

// Limits that keep one request from taking the server down, each with the fuzzygeo-server flag
// that sets it. A request over a limit is refused with RESOURCE_EXHAUSTED naming the value,
// the limit and the flag; a value that is wrong whatever the limits (a negative count, m' < m)
// is INVALID_ARGUMENT. The time a request may take is the transport's (service.h).
struct HandlerLimits {
  int64_t max_mesh_bytes = int64_t{512} << 20;  // --max-mesh-bytes: largest upload, file bytes
  int max_mesh_vertices = 5'000'000;            // --max-mesh-vertices
  // --max-mesh-faces: triangles after fan triangulation (a mesh with few vertices can still
  // declare many faces).
  int max_mesh_faces = 10'000'000;
  int max_distance_sources = 4096;  // --max-distance-sources: per GetDistanceFields call
  // --max-ic-points: points of an intersection configuration (m^2 (m+1)^2 / 4 entries), of a
  // fuzzy-geodesic sum, and of either side of an ICD ranking or beam search.
  int max_ic_points = 64;
  int max_exhaustive_points = 11;  // --max-exhaustive-points: m! permutations (11! = 4e7)
  int max_exact_points = 16;       // --max-exact-points: branch and bound, exponential worst case
  int max_beam_target_points = 256;            // --max-beam-target-points: m'
  int64_t max_beam_width = 2'000'000;          // --max-beam-width: nodes kept per level
  // --max-beam-level-nodes: nodes generated on one level (about 8 + 4 * level bytes each),
  // which bounds the unpruned levels before prune_from_level.
  int64_t max_beam_level_nodes = 10'000'000;
  int max_top_k = 10'000;        // --max-top-k: maps returned by a ranking or beam search
  int max_feature_count = 1000;  // --max-feature-count
  int max_eigenpairs = 500;      // --max-eigenpairs: Laplace-Beltrami eigenpairs per spectrum
  int max_name_bytes = 1024;     // header.name of an upload
  // The largest response message (the server sets it to --max-message-bytes): responses that
  // would be larger (a big mesh's geometry or per-vertex fields) are refused before they are
  // computed.
  int64_t max_response_bytes = int64_t{64} << 20;
};

// Bounds how many heavy computations run at once (a worker pool sized to the cores); other
// requests wait for a slot, honouring their deadline.
class ComputeGate {
 public:
  explicit ComputeGate(int slots) : free_(std::max(1, slots)) {}
  class Slot {
   public:
    explicit Slot(ComputeGate* gate) : gate_(gate) {}
    Slot(Slot&& o) noexcept : gate_(o.gate_) { o.gate_ = nullptr; }
    Slot(const Slot&) = delete;
    ~Slot() {
      if (gate_ != nullptr) gate_->Release();
    }

   private:
    ComputeGate* gate_;
  };
  absl::StatusOr<Slot> Acquire(const StopCondition& stop);

 private:
  void Release();
  std::mutex mu_;
  std::condition_variable cv_;
  int free_;
};

class RequestHandler {
 public:
  RequestHandler(MeshStore* store, DerivedCache* cache, int compute_threads,
                 HandlerLimits limits = {});

  const HandlerLimits& limits() const { return limits_; }

  // Uploads: the transport collects the chunks (checking limits().max_mesh_bytes as they
  // arrive) and hands over the complete file.
  absl::StatusOr<v1::UploadMeshResponse> UploadMesh(const v1::UploadHeader& header,
                                                    absl::string_view bytes);
  absl::StatusOr<v1::GetMeshResponse> GetMesh(const v1::GetMeshRequest& request);
  absl::StatusOr<v1::ListMeshesResponse> ListMeshes(const v1::ListMeshesRequest& request);
  absl::StatusOr<v1::DeleteMeshResponse> DeleteMesh(const v1::DeleteMeshRequest& request);

  // Calls `emit` once per source, in order; stops at the first error `emit` returns.
  absl::Status GetDistanceFields(const v1::GetDistanceFieldsRequest& request,
                                 const StopCondition& stop,
                                 const std::function<absl::Status(const v1::DistanceField&)>& emit);
  absl::StatusOr<v1::GetFuzzyGeodesicResponse> GetFuzzyGeodesic(
      const v1::GetFuzzyGeodesicRequest& request, const StopCondition& stop);
  absl::StatusOr<v1::GetIntersectionConfigurationResponse> GetIntersectionConfiguration(
      const v1::GetIntersectionConfigurationRequest& request, const StopCondition& stop);
  absl::StatusOr<v1::RankPermutationsResponse> RankPermutations(
      const v1::RankPermutationsRequest& request, const StopCondition& stop);
  absl::StatusOr<v1::BeamSearchResponse> BeamSearch(const v1::BeamSearchRequest& request,
                                                    const StopCondition& stop);
  absl::StatusOr<v1::DetectFeaturesResponse> DetectFeatures(
      const v1::DetectFeaturesRequest& request, const StopCondition& stop);
  absl::StatusOr<v1::GetServerStatsResponse> GetServerStats(
      const v1::GetServerStatsRequest& request);

  // Counts a request for GetServerStats (called by the transport for every RPC).
  void NoteRequest() { requests_.fetch_add(1, std::memory_order_relaxed); }

  // The prepared mesh for an id (from the cache, or loaded from the store and verified).
  absl::StatusOr<std::shared_ptr<const MeshData>> LoadMesh(const std::string& id,
                                                           const StopCondition& stop);

 private:
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> Solver(
      const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
      const StopCondition& stop);
  // The Laplace-Beltrami spectrum of a mesh, computed once per (mesh, options) and cached (for
  // DetectFeatures, the spectral distances and the HKS descriptors).
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> Spectrum(
      const std::shared_ptr<const MeshData>& mesh, const SpectrumOptions& options,
      const StopCondition& stop);
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> PointDistances(
      const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
      const std::vector<VertexId>& points, const StopCondition& stop);

  // The ICD or GDD scorer of a (source, target) pair, from cached tensors or distances (the
  // scorer copies what it needs).
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> Scorer(const v1::PointSet& source, const v1::PointSet& target,
                                        const v1::ScoringOptions& scoring,
                                        const StopCondition& stop);
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> Ic(
      const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& distance,
      const IcOptions& ic, const std::vector<VertexId>& points, const StopCondition& stop);
  absl::StatusOr<IcOptions> IcFromProto(const v1::IcOptions& p) const;
  // top_k of a ranking or beam search: 0 means min(16, max_top_k); INVALID_ARGUMENT below 0,
  // RESOURCE_EXHAUSTED above limits_.max_top_k.
  absl::Status CheckTopK(int top_k) const;
  // RESOURCE_EXHAUSTED when a response of about `bytes` would exceed max_response_bytes.
  absl::Status CheckResponseBytes(int64_t bytes, absl::string_view what) const;

  MeshStore* store_;
  DerivedCache* cache_;
  ComputeGate gate_;
  HandlerLimits limits_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::atomic<int64_t> requests_{0};
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_REQUEST_HANDLER_H_
