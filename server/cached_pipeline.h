// The server's cached pipeline: prepared meshes loaded from the store and verified, and core's
// pipeline stages (core/pipeline/derived_data.h: spectra, distance solvers, point-set
// distances, intersection configurations) memoised in the DerivedCache — byte-budgeted LRU,
// single-flight — and computed in ComputeGate slots, so concurrent requests share one
// computation per key and at most `compute_threads` run at once. Cache keys start with
// "<mesh id>|", which is how a deleted mesh's entries are dropped.
//
// Lanes. A computation of a missing value (the store read of a mesh included) takes a compute
// slot: the heavy lane. A request's own work on cached values (a search, a fuzzy-geodesic sum,
// feature points from a cached spectrum) starts in the cheap lane, without a slot; once it has
// used kCheapLaneCpuSeconds of its thread's CPU time it must take one (CheapLane), so cheap
// calls never queue behind heavy ones and heavy searches still count against the cores.
//
// Abandonment. A computation runs under its Flight's stop condition: it stops when every
// request waiting for it has given up, unless its slot's expected remaining time (the running
// mean of its kind, compute_gate.h) is at most kNearlyDoneSeconds — then it completes and is
// cached for the next request. Nor is a computation started that would not end before every
// waiting request's deadline: once its slot is granted, kStartCountedShare of its expected
// duration (the same running mean, or before one of its kind has completed the least that
// its stopped holds imply; unknown, and so started, before either) is looked ahead
// (StopCondition::CheckAhead), and the slot goes back at once.
#ifndef FUZZYGEO_SERVER_CACHED_PIPELINE_H_
#define FUZZYGEO_SERVER_CACHED_PIPELINE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/mesh/mesh_data.h"
#include "core/pipeline/derived_data.h"
#include "core/util/stop_condition.h"
#include "server/compute_gate.h"
#include "server/derived_cache.h"
#include "server/mesh_store.h"

namespace fuzzygeo::server {

// CPU time a request's own work may use without a compute slot.
inline constexpr double kCheapLaneCpuSeconds = 0.02;
// An abandoned computation expected to finish within this is completed and cached.
inline constexpr double kNearlyDoneSeconds = 0.05;
// The share of a computation's expected duration that must fit before its waiters' deadlines
// for it to start: half, so that the estimate errs short (a kind's mean is per unit of size,
// vertices or vertices x points, and costs grow faster than the vertex count, so a mean learnt
// on larger meshes overestimates).
inline constexpr double kStartCountedShare = 0.5;

class CachedPipeline final : public DerivedData {
 public:
  // Registers the solvers as growing values of the cache (DerivedCache::SetMeasure).
  CachedPipeline(MeshStore* store, DerivedCache* cache, int compute_threads, int heavy_nice = 0);

  // The prepared mesh for an id: from the cache, or read from the store and verified against
  // its id (DataLoss if it hashes to another), in a compute slot. InvalidArgument for a
  // malformed id.
  absl::StatusOr<std::shared_ptr<const MeshData>> LoadMesh(const std::string& id,
                                                           const StopCondition& stop);
  // Caches a mesh just stored from an upload, so its first request does not re-read it (and
  // values of its id may be cached again if it had been deleted).
  void SeedMesh(const std::shared_ptr<const MeshData>& mesh);
  // Drops the mesh and every value derived from it, stops its computations in flight; the
  // bytes freed.
  int64_t Forget(const std::string& mesh_id);

  ComputeGate& gate() { return gate_; }

  // A value of a kind beyond the pipeline's stages (core/match's feature sets and dense-map
  // proxies), memoised and computed in a slot like them. Keys start with "<mesh id>|".
  // `compute` gets the condition the computation runs under (it stops when no request wants
  // the value any more); `mesh` is the value's mesh, `units` its size for the slot's estimate
  // (DerivedData::GetOrCompute).
  absl::StatusOr<std::shared_ptr<const void>> Memoised(absl::string_view kind,
                                                       const std::string& key,
                                                       const MeshData& mesh, double units,
                                                       Compute compute,
                                                       const StopCondition& stop) {
    return GetOrCompute(kind, key, mesh, units, compute, stop);
  }
  // The value memoised under `key`, or nullptr (DerivedData::Cached).
  std::shared_ptr<const void> CachedValue(absl::string_view kind, const std::string& key) {
    return Cached(kind, key);
  }

 protected:
  absl::StatusOr<std::shared_ptr<const void>> GetOrCompute(absl::string_view kind,
                                                           const std::string& key,
                                                           const MeshData& mesh, double units,
                                                           Compute compute,
                                                           const StopCondition& stop) override;
  std::shared_ptr<const void> Cached(absl::string_view kind, const std::string& key) override {
    return cache_->Lookup(std::string(kind), key);
  }

 private:
  MeshStore* store_;
  DerivedCache* cache_;
  ComputeGate gate_;
};

// A request's own work in the cheap lane (see above): give the work stop(), the request's
// stop condition with a checkpoint that takes a compute slot (waiting in turn, or refused as
// busy) once the thread has used kCheapLaneCpuSeconds of CPU since construction. Not movable:
// stop() refers to it.
class CheapLane {
 public:
  CheapLane(ComputeGate* gate, const StopCondition& request, Work work);
  CheapLane(const CheapLane&) = delete;
  CheapLane& operator=(const CheapLane&) = delete;

  const StopCondition& stop() const { return stop_; }
  bool promoted() const { return slot_.held(); }
  // The work completed (its slot's time, if any, enters the running mean of its kind).
  void MarkCompleted() { slot_.MarkCompleted(); }

 private:
  absl::Status Checkpoint();

  ComputeGate* gate_;
  const StopCondition& request_;
  Work work_;
  double cpu_start_;
  ComputeGate::Slot slot_;
  StopCondition stop_;
};

// InvalidArgument unless `id` is a mesh id (64 lower-case hex digits); `field` names it.
absl::Status CheckMeshId(const std::string& id, absl::string_view field);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_CACHED_PIPELINE_H_
