// The cache of per-mesh derived data (prepared meshes, distance solvers, point-set distances,
// spectra, intersection configurations), keyed by (mesh id, kind, parameters).
//
// - LRU with a byte budget: each entry declares its size; inserting evicts the least recently
//   used entries until the total fits. An entry larger than the whole budget is returned to
//   its caller but not kept.
// - Single-flight: concurrent requests for one key compute it once; the others wait for that
//   computation (and see its error, which is not cached).
// - Abandonment: a computation runs for every request that waits for it (the one that started
//   it included) and stops when the last of them gives up (deadline or cancellation), unless
//   it declares itself nearly done (Flight::set_nearly_done), in which case it finishes and is
//   cached for the next request. A request that joined late and finds the computation stopped
//   for the others' limits starts it again under its own. Work that cannot stop once
//   started (a sparse factorisation) is not started when every waiter's deadline falls
//   before its estimated end (StopCondition::CheckAhead on the flight's condition).
// - Deletion: EraseKeysWithPrefix("<mesh id>|") drops the mesh's entries, stops its
//   computations in flight (their waiters get NOT_FOUND) and keeps out what requests that
//   still hold the deleted mesh would compute later, until the mesh is stored again
//   (Revive).
// - Growing values: a kind whose values can grow after they are stored (a heat solver builds
//   its intrinsic-Delaunay operators when a later request first needs them) is given a measure
//   (SetMeasure); such entries are measured again at every hit and before every eviction, so
//   the byte total and the budget follow what they hold now, not what they held when stored.
// - Counters per kind: entries, bytes, hits, misses (computations), waits, evictions; and per
//   mesh (the key's prefix before its first '|', a mesh id by convention), which show where a
//   cluster's router sent each mesh's work.
// - Evicted but in use: values are shared as std::shared_ptr<const T>, so an evicted value
//   stays alive for the requests still using it. The cache remembers it (a weak pointer) and
//   a lookup that misses takes it back instead of computing a second copy (a hit, counted as
//   `reclaimed` too): under a budget smaller than the working set, requests in flight then
//   share one copy of each value rather than each holding its own.
// Behind a small interface so that a shared backend can follow.
#ifndef FUZZYGEO_SERVER_DERIVED_CACHE_H_
#define FUZZYGEO_SERVER_DERIVED_CACHE_H_

#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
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
  int64_t reclaimed = 0;  // hits on an evicted value a request still held (taken back)
  int64_t abandoned = 0;  // computations stopped because every waiting request gave up
  // Evicted values a request still holds (outside `bytes` and the budget), and their bytes.
  int64_t evicted_in_use = 0;
  int64_t evicted_in_use_bytes = 0;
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
  struct Pending;

 public:
  explicit DerivedCache(int64_t budget_bytes) : budget_bytes_(budget_bytes) {}

  template <typename T>
  using Computed = absl::StatusOr<std::pair<std::shared_ptr<const T>, int64_t /*bytes*/>>;

  // What a computation knows of the requests waiting for it.
  class Flight {
   public:
    // Fires when every waiting request has stopped and nearly_done() (if set) is false, or
    // at once when the value's mesh is deleted. Pass it to the kernels.
    const StopCondition& stop() const { return stop_; }
    // Asked when the last waiter has gone: true lets the computation finish and be cached.
    // Called from the computing thread (inside stop().Check()).
    void set_nearly_done(std::function<bool()> nearly_done);

   private:
    friend class DerivedCache;
    Pending* pending_ = nullptr;
    StopCondition stop_;
  };

  // Returns the cached value for (kind, key), or runs `compute` (at most once at a time per
  // key, in the calling thread) and caches its result. A waiting caller gives up with the
  // StopCondition's status (deadline or cancellation); the computation itself runs under its
  // Flight's stop condition, not the caller's.
  template <typename T>
  absl::StatusOr<std::shared_ptr<const T>> GetOrCompute(
      const std::string& kind, const std::string& key,
      const std::function<Computed<T>(Flight&)>& compute, const StopCondition& stop = {}) {
    absl::StatusOr<std::shared_ptr<const void>> v = GetOrComputeErased(
        kind, key,
        [&](Flight& flight) -> absl::StatusOr<std::pair<std::shared_ptr<const void>, int64_t>> {
          Computed<T> c = compute(flight);
          if (!c.ok()) return c.status();
          return std::make_pair(std::shared_ptr<const void>(c->first), c->second);
        },
        stop);
    if (!v.ok()) return v.status();
    return std::static_pointer_cast<const T>(*v);
  }
  // The same for a computation that takes no stop condition (quick, or already computed).
  template <typename T>
  absl::StatusOr<std::shared_ptr<const T>> GetOrCompute(const std::string& kind,
                                                        const std::string& key,
                                                        const std::function<Computed<T>()>& compute,
                                                        const StopCondition& stop = {}) {
    return GetOrCompute<T>(
        kind, key, std::function<Computed<T>(Flight&)>([&](Flight&) { return compute(); }), stop);
  }

  // The cached value of (kind, key), an evicted one a request still holds included, or
  // nullptr: computes nothing, and counts a hit only when it finds one. For a stage whose
  // inputs need not be fetched when its own value is there.
  std::shared_ptr<const void> Lookup(const std::string& kind, const std::string& key);

  // Values of `kind` may grow after they are stored: `measure` (called under the cache's lock,
  // so it must be quick and take no lock of the cache) returns one's current size in bytes.
  // Set it before the first value of the kind is stored.
  void SetMeasure(const std::string& kind, std::function<int64_t(const void*)> measure);

  // Drops every entry whose key starts with `prefix` (a deleted mesh's "<id>|": keys are
  // "<mesh id>|..."), stops the computations in flight under it (their waiters get NOT_FOUND),
  // and refuses to keep values computed under it until Revive(prefix). Returns the bytes freed.
  int64_t EraseKeysWithPrefix(const std::string& prefix);
  // The prefix's mesh is stored again: its values may be cached again. With `flight` (a
  // computation that read the mesh from the store), only if no erase reached that flight, so
  // that a read from before the delete does not undo it.
  void Revive(const std::string& prefix, const Flight* flight = nullptr);

  std::vector<CacheKindStats> Stats() const;  // sorted by kind
  std::vector<MeshCacheStats> MeshStats() const;  // sorted by mesh id
  int64_t total_bytes() const;
  int64_t budget_bytes() const { return budget_bytes_; }
  int64_t computations_in_flight() const;

 private:
  using Erased = std::shared_ptr<const void>;
  struct Entry {
    std::string kind;
    std::string mesh;  // the key's prefix before '|'
    Erased value;
    int64_t bytes = 0;
    std::list<std::string>::iterator lru;  // position in lru_ (front = most recent)
    const std::function<int64_t(const void*)>* measure = nullptr;  // its kind's, if it grows
  };
  // An evicted (or over-budget) value, alive while some request still holds it.
  struct Evicted {
    std::string kind;
    std::weak_ptr<const void> value;
    int64_t bytes = 0;
  };

  absl::StatusOr<Erased> GetOrComputeErased(
      const std::string& kind, const std::string& key,
      const std::function<absl::StatusOr<std::pair<Erased, int64_t>>(Flight&)>& compute,
      const StopCondition& stop);
  // One attempt: false in *retry when the value must be asked for again (the computation this
  // caller waited for stopped for other requests' limits while its own still hold).
  absl::StatusOr<Erased> Attempt(
      const std::string& kind, const std::string& key,
      const std::function<absl::StatusOr<std::pair<Erased, int64_t>>(Flight&)>& compute,
      const StopCondition& stop, bool* retry);
  void EvictLocked();                                // requires mu_
  // The counters a lookup of (kind, key) moves: its kind's and its mesh's (null without one).
  std::pair<CacheKindStats&, MeshCacheStats*> CountersLocked(const std::string& kind,
                                                            const std::string& key);  // mu_
  // The entry or reclaimable evicted value of `key` (counted as a hit), else nullptr.
  Erased HitLocked(const std::string& kind, const std::string& key, CacheKindStats& ks,
                   MeshCacheStats* ms);  // requires mu_
  // Stores a computed or revived value as the most recent entry and evicts to the budget.
  void InsertLocked(const std::string& kind, const std::string& key, Erased value,
                    int64_t bytes);  // requires mu_
  // Remembers a value leaving the cache (evicted, or too large to keep) while it is in use.
  void RememberEvictedLocked(const std::string& kind, const std::string& key,
                             const Erased& value, int64_t bytes);  // requires mu_
  void RemeasureLocked(Entry& e);                    // requires mu_: a growing entry's bytes
  // Removes an entry (its counters included) from entries_ and measured_; not from lru_.
  void DropLocked(absl::flat_hash_map<std::string, Entry>::iterator it);  // requires mu_
  bool RefusedLocked(const std::string& key) const;  // requires mu_: under an erased prefix
  void ForgetEntryLocked(const Entry& e);  // per-mesh entries and bytes; requires mu_

  const int64_t budget_bytes_;
  mutable std::mutex mu_;
  absl::flat_hash_map<std::string, Entry> entries_;                     // guarded by mu_
  absl::flat_hash_map<std::string, std::shared_ptr<Pending>> pending_;  // guarded by mu_
  std::list<std::string> lru_;                                          // guarded by mu_
  std::map<std::string, std::function<int64_t(const void*)>> measures_;  // by kind; mu_
  absl::flat_hash_set<std::string> measured_;  // keys of entries that have one; mu_
  int64_t total_bytes_ = 0;                                             // guarded by mu_
  // Values evicted while in use, by key; expired ones are swept when the map has doubled.
  absl::flat_hash_map<std::string, Evicted> evicted_;                   // guarded by mu_
  size_t evicted_sweep_at_ = 64;                                        // guarded by mu_
  std::map<std::string, CacheKindStats> stats_;                         // guarded by mu_
  // Erased prefixes not yet revived (at most kMaxErasedPrefixes, the oldest forgotten first),
  // with their order; guarded by mu_.
  absl::flat_hash_map<std::string, std::list<std::string>::iterator> erased_;
  std::list<std::string> erased_order_;
  std::map<std::string, MeshCacheStats> mesh_stats_;                    // guarded by mu_
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_DERIVED_CACHE_H_
