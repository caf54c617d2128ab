// The server's cached pipeline: prepared meshes loaded from the store and verified, and core's
// pipeline stages (core/pipeline/derived_data.h: spectra, distance solvers, point-set
// distances, intersection configurations) memoised in the DerivedCache — byte-budgeted LRU,
// single-flight — and computed in ComputeGate slots, so concurrent requests share one
// computation per key and at most `compute_threads` run at once. Cache keys start with
// "<mesh id>|", which is how a deleted mesh's entries are dropped.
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

class CachedPipeline final : public DerivedData {
 public:
  CachedPipeline(MeshStore* store, DerivedCache* cache, int compute_threads)
      : store_(store), cache_(cache), gate_(compute_threads) {}

  // The prepared mesh for an id: from the cache, or read from the store and verified against
  // its id (DataLoss if it hashes to another). InvalidArgument for a malformed id.
  absl::StatusOr<std::shared_ptr<const MeshData>> LoadMesh(const std::string& id,
                                                           const StopCondition& stop);
  // Caches a mesh just prepared from an upload, so its first request does not re-read it.
  void SeedMesh(const std::shared_ptr<const MeshData>& mesh);
  // Drops the mesh and every value derived from it.
  void Forget(const std::string& mesh_id);

  ComputeGate& gate() { return gate_; }

 protected:
  absl::StatusOr<std::shared_ptr<const void>> GetOrCompute(
      absl::string_view kind, const std::string& key, absl::FunctionRef<Computed()> compute,
      const StopCondition& stop) override;

 private:
  MeshStore* store_;
  DerivedCache* cache_;
  ComputeGate gate_;
};

// InvalidArgument unless `id` is a mesh id (64 lower-case hex digits); `field` names it.
absl::Status CheckMeshId(const std::string& id, absl::string_view field);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_CACHED_PIPELINE_H_
