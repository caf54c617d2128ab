// The cache of per-mesh derived data (prepared meshes, distance solvers, point-set distances,
// spectra, intersection configurations), keyed by (mesh id, kind, parameters).
//
// - LRU with a byte budget: each entry declares its size; inserting evicts the least recently
//   used entries until the total fits. An entry larger than the whole budget is returned to
//   its caller but not kept.
// - Single-flight: concurrent requests for one key compute it once; the others wait for that
//   computation (and see its error, which is not cached).
// - Counters per kind: entries, bytes, hits, misses (computations), waits, evictions; and per
//   mesh (the key's prefix before its first '|', a mesh id by convention), which show where a
//   cluster's router sent each mesh's work.
// Values are shared as std::shared_ptr<const T>, so an evicted value stays alive for the
// requests still using it. Behind a small interface so that a shared backend can follow.
#ifndef FUZZYGEO_SERVER_DERIVED_CACHE_H_
#define FUZZYGEO_SERVER_DERIVED_CACHE_H_

#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo::server {

struct CacheKindStats {
  std::string kind;
  int64_t entries = 0;
  int64_t bytes = 0;
  int64_t hits = 0;
  int64_t misses = 0;
  int64_t waits = 0;
  int64_t evictions = 0;
};

struct MeshCacheStats {
  std::string mesh_id;
  int64_t entries = 0;
  int64_t bytes = 0;
  int64_t hits = 0;          // lookups of any kind answered from the cache (waits included)
  int64_t computations = 0;  // derived data computed here: misses of every kind but "mesh"
  int64_t loads = 0;         // "mesh" misses: the mesh read from the store or seeded by upload
};

class DerivedCache {
 public:
  explicit DerivedCache(int64_t budget_bytes) : budget_bytes_(budget_bytes) {}

  template <typename T>
  using Computed = absl::StatusOr<std::pair<std::shared_ptr<const T>, int64_t /*bytes*/>>;

  // Returns the cached value for (kind, key), or runs `compute` (at most once at a time per
  // key, in the calling thread) and caches its result. A waiting caller gives up with the
  // StopCondition's status (deadline or cancellation).
  template <typename T>
  absl::StatusOr<std::shared_ptr<const T>> GetOrCompute(const std::string& kind,
                                                        const std::string& key,
                                                        const std::function<Computed<T>()>& compute,
                                                        const StopCondition& stop = {}) {
    absl::StatusOr<std::shared_ptr<const void>> v = GetOrComputeErased(
        kind, key,
        [&]() -> absl::StatusOr<std::pair<std::shared_ptr<const void>, int64_t>> {
          Computed<T> c = compute();
          if (!c.ok()) return c.status();
          return std::make_pair(std::shared_ptr<const void>(c->first), c->second);
        },
        stop);
    if (!v.ok()) return v.status();
    return std::static_pointer_cast<const T>(*v);
  }

  // Drops every entry whose key starts with `prefix` (e.g. a deleted mesh's id).
  void EraseKeysWithPrefix(const std::string& prefix);

  std::vector<CacheKindStats> Stats() const;  // sorted by kind
  std::vector<MeshCacheStats> MeshStats() const;  // sorted by mesh id
  int64_t total_bytes() const;
  int64_t budget_bytes() const { return budget_bytes_; }

 private:
  using Erased = std::shared_ptr<const void>;
  struct Pending;
  struct Entry {
    std::string kind;
    std::string mesh;  // the key's prefix before '|'
    Erased value;
    int64_t bytes = 0;
    std::list<std::string>::iterator lru;  // position in lru_ (front = most recent)
  };

  absl::StatusOr<Erased> GetOrComputeErased(
      const std::string& kind, const std::string& key,
      const std::function<absl::StatusOr<std::pair<Erased, int64_t>>()>& compute,
      const StopCondition& stop);
  void EvictLocked();                         // requires mu_
  void ForgetEntryLocked(const Entry& e);     // per-mesh entries and bytes; requires mu_

  const int64_t budget_bytes_;
  mutable std::mutex mu_;
  absl::flat_hash_map<std::string, Entry> entries_;                     // guarded by mu_
  absl::flat_hash_map<std::string, std::shared_ptr<Pending>> pending_;  // guarded by mu_
  std::list<std::string> lru_;                                          // guarded by mu_
  int64_t total_bytes_ = 0;                                             // guarded by mu_
  std::map<std::string, CacheKindStats> stats_;                         // guarded by mu_
  std::map<std::string, MeshCacheStats> mesh_stats_;                    // guarded by mu_
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_DERIVED_CACHE_H_
