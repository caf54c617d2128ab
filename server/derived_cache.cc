#include "server/derived_cache.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>

#include "absl/strings/str_cat.h"

namespace fuzzygeo::server {
namespace {

// Erased prefixes remembered (~100 bytes each): more deletions forget the oldest, whose
// requests have long finished.
constexpr size_t kMaxErasedPrefixes = 65536;
// A caller that finds the shared computation stopped for other requests asks again, at most
// this often (each time it is, or joins, the next computation).
constexpr int kMaxAttempts = 8;
// How often a waiting caller checks its cancellation (its deadline wakes it exactly).
constexpr std::chrono::milliseconds kWaitPoll(20);

// The starter's own reason for stopping (its deadline, its cancellation), with the stage the
// shared computation stopped in, if it says.
absl::Status OwnStop(const absl::Status& own, const absl::Status& computed) {
  const absl::string_view m = computed.message();
  const size_t at = m.find(" (stopped in ");
  return absl::Status(own.code(),
                      absl::StrCat(own.message(), at == absl::string_view::npos ? "" : m.substr(at)));
}

// "<mesh id>|" of a key "<mesh id>|...", or "" without a '|'.
std::string PrefixOf(const std::string& key) {
  const size_t bar = key.find('|');
  return bar == std::string::npos ? std::string() : key.substr(0, bar + 1);
}

}  // namespace

struct DerivedCache::Pending {
  std::mutex mu;
  std::condition_variable done_cv;
  bool done = false;                                                  // guarded by mu
  absl::StatusOr<Erased> result = absl::UnknownError("not computed");  // guarded by mu
  // The result stopped for other requests' limits: a caller whose own limits hold asks again.
  bool retry_others = false;                                          // guarded by mu
  // The requests waiting for the value, the one computing it included: each stays registered
  // until it stops waiting (so the pointers are valid while listed).
  std::vector<const StopCondition*> waiters;  // guarded by mu
  std::function<bool()> nearly_done;          // guarded by mu (Flight::set_nearly_done)
  // The key's mesh was deleted while computing (set under the cache's mu_).
  std::atomic<bool> forgotten{false};

  // Whether every waiter has stopped and the computation is not nearly done.
  bool Abandoned() {
    std::lock_guard<std::mutex> lock(mu);
    for (const StopCondition* w : waiters) {
      if (!w->ShouldStop()) return false;
    }
    return !(nearly_done && nearly_done());
  }
  // Whether every waiter will have stopped by `t` (for work that cannot stop once started).
  bool AbandonedBy(StopCondition::Clock::time_point t) {
    std::lock_guard<std::mutex> lock(mu);
    for (const StopCondition* w : waiters) {
      if (!w->WillHaveStoppedBy(t)) return false;
    }
    return !(nearly_done && nearly_done());
  }
  void Leave(const StopCondition* w) {  // requires mu
    waiters.erase(std::remove(waiters.begin(), waiters.end(), w), waiters.end());
  }
};

void DerivedCache::Flight::set_nearly_done(std::function<bool()> nearly_done) {
  std::lock_guard<std::mutex> lock(pending_->mu);
  pending_->nearly_done = std::move(nearly_done);
}

namespace {

std::string MeshOfKey(const std::string& key) {
  const size_t bar = key.find('|');
  return bar == std::string::npos ? std::string() : key.substr(0, bar);
}

}  // namespace

absl::StatusOr<DerivedCache::Erased> DerivedCache::GetOrComputeErased(
    const std::string& kind, const std::string& key,
    const std::function<absl::StatusOr<std::pair<Erased, int64_t>>(Flight&)>& compute,
    const StopCondition& stop) {
  absl::StatusOr<Erased> result = absl::UnknownError("not computed");
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    bool retry = false;
    result = Attempt(kind, key, compute, stop, &retry);
    if (!retry) break;
  }
  return result;
}

std::pair<CacheKindStats&, MeshCacheStats*> DerivedCache::CountersLocked(
    const std::string& kind, const std::string& key) {
  CacheKindStats& ks = stats_[kind];
  ks.kind = kind;
  const std::string mesh = MeshOfKey(key);
  MeshCacheStats* ms = mesh.empty() ? nullptr : &mesh_stats_[mesh];
  if (ms != nullptr) ms->mesh_id = mesh;
  return {ks, ms};
}

DerivedCache::Erased DerivedCache::HitLocked(const std::string& kind, const std::string& key,
                                             CacheKindStats& ks, MeshCacheStats* ms) {
  auto it = entries_.find(key);
  if (it != entries_.end()) {
    ++ks.hits;
    if (ms != nullptr) ++ms->hits;
    lru_.splice(lru_.begin(), lru_, it->second.lru);
    Erased value = it->second.value;
    if (it->second.measure != nullptr) {
      RemeasureLocked(it->second);
      EvictLocked();  // may drop this entry if it outgrew the budget: the caller has it
    }
    return value;
  }
  auto ev = evicted_.find(key);
  if (ev == evicted_.end()) return nullptr;
  Erased value = ev->second.value.lock();
  if (value == nullptr || RefusedLocked(key)) {
    evicted_.erase(ev);
    return nullptr;
  }
  int64_t bytes = ev->second.bytes;
  if (auto m = measures_.find(kind); m != measures_.end()) {
    bytes = m->second(value.get());  // it may have grown while it was out
  }
  ++ks.hits;
  ++ks.reclaimed;
  if (ms != nullptr) ++ms->hits;
  if (bytes > budget_bytes_) return value;  // too large to keep: it stays remembered
  evicted_.erase(ev);
  InsertLocked(kind, key, value, bytes);
  return value;
}

std::shared_ptr<const void> DerivedCache::Lookup(const std::string& kind,
                                                 const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  auto [ks, ms] = CountersLocked(kind, key);
  return HitLocked(kind, key, ks, ms);
}

absl::StatusOr<DerivedCache::Erased> DerivedCache::Attempt(
    const std::string& kind, const std::string& key,
    const std::function<absl::StatusOr<std::pair<Erased, int64_t>>(Flight&)>& compute,
    const StopCondition& stop, bool* retry) {
  std::shared_ptr<Pending> pending;
  bool owner = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto [ks, ms] = CountersLocked(kind, key);
    if (Erased value = HitLocked(kind, key, ks, ms); value != nullptr) return value;
    auto p = pending_.find(key);
    if (p != pending_.end()) {
      ++ks.waits;
      if (ms != nullptr) ++ms->hits;
      pending = p->second;
    } else {
      ++ks.misses;
      if (ms != nullptr) ++(kind == "mesh" ? ms->loads : ms->computations);
      pending = std::make_shared<Pending>();
      pending_.emplace(key, pending);
      owner = true;
    }
    std::lock_guard<std::mutex> plock(pending->mu);
    pending->waiters.push_back(&stop);
  }

  if (!owner) {
    std::unique_lock<std::mutex> lock(pending->mu);
    while (!pending->done) {
      auto wake = std::chrono::steady_clock::now() + kWaitPoll;
      if (std::optional<StopCondition::Clock::time_point> d = stop.deadline()) {
        wake = std::min(wake, *d);
      }
      pending->done_cv.wait_until(lock, wake);
      if (!pending->done) {
        if (absl::Status s = stop.Check(); !s.ok()) {
          pending->Leave(&stop);  // the computation may now be abandoned
          return s;
        }
      }
    }
    *retry = pending->retry_others && !pending->result.ok() && !stop.ShouldStop();
    return pending->result;
  }

  Flight flight;
  flight.pending_ = pending.get();
  Pending* p = pending.get();
  flight.stop_
      .set_cancel_flag(&pending->forgotten,
                       absl::StrCat("the mesh was deleted while its ", kind, " was computed"))
      .set_cancel_callback([p] { return p->Abandoned(); },
                           absl::StrCat("every request waiting for this ", kind, " gave up"))
      .set_stopped_by_callback(
          [p](StopCondition::Clock::time_point t) { return p->AbandonedBy(t); },
          absl::StrCat("the deadline of every request waiting for this ", kind,
                       " would pass before the computation finished"));
  absl::StatusOr<std::pair<Erased, int64_t>> computed = compute(flight);
  const bool forgotten = pending->forgotten.load();
  absl::StatusOr<Erased> result =
      computed.ok() ? absl::StatusOr<Erased>(computed->first) : computed.status();
  if (forgotten) {
    result = absl::NotFoundError(
        absl::StrCat("the mesh ", PrefixOf(key).substr(0, 12), ".. was deleted while its ",
                     kind, " was computed"));
  }
  // Stopped for every waiter's limits, or refused for the one that started it: another
  // caller still waiting, or joining now, computes it under its own.
  const bool for_others =
      !forgotten && !computed.ok() &&
      (IsStopStatus(computed.status()) || absl::IsUnavailable(computed.status()));
  {
    std::lock_guard<std::mutex> lock(mu_);
    pending_.erase(key);
    CacheKindStats& ks = stats_[kind];
    if (for_others && IsStopStatus(computed.status())) ++ks.abandoned;
    if (computed.ok() && !forgotten && !RefusedLocked(key)) {
      if (computed->second <= budget_bytes_) {
        InsertLocked(kind, key, computed->first, computed->second);
      } else {
        RememberEvictedLocked(kind, key, computed->first, computed->second);
      }
    }
  }
  {
    std::lock_guard<std::mutex> lock(pending->mu);
    pending->nearly_done = nullptr;  // it refers to the computation's scope, which ends here
    pending->result = result;
    pending->retry_others = for_others;
    pending->done = true;
  }
  pending->done_cv.notify_all();
  if (for_others && IsStopStatus(computed.status())) {
    if (absl::Status own = stop.Check(); !own.ok()) return OwnStop(own, computed.status());
  }
  return result;
}

void DerivedCache::SetMeasure(const std::string& kind,
                              std::function<int64_t(const void*)> measure) {
  std::lock_guard<std::mutex> lock(mu_);
  measures_[kind] = std::move(measure);
}

void DerivedCache::RemeasureLocked(Entry& e) {
  const int64_t now = std::max<int64_t>((*e.measure)(e.value.get()), 1);
  const int64_t growth = now - e.bytes;
  if (growth == 0) return;
  e.bytes = now;
  total_bytes_ += growth;
  stats_[e.kind].bytes += growth;
  if (!e.mesh.empty()) {
    if (auto it = mesh_stats_.find(e.mesh); it != mesh_stats_.end()) it->second.bytes += growth;
  }
}

void DerivedCache::DropLocked(absl::flat_hash_map<std::string, Entry>::iterator it) {
  CacheKindStats& ks = stats_[it->second.kind];
  --ks.entries;
  ks.bytes -= it->second.bytes;
  ForgetEntryLocked(it->second);
  total_bytes_ -= it->second.bytes;
  if (it->second.measure != nullptr) measured_.erase(it->first);
  entries_.erase(it);
}

void DerivedCache::InsertLocked(const std::string& kind, const std::string& key, Erased value,
                                int64_t bytes) {
  Entry e;
  e.kind = kind;
  e.mesh = MeshOfKey(key);
  e.value = std::move(value);
  e.bytes = std::max<int64_t>(bytes, 1);
  if (auto m = measures_.find(kind); m != measures_.end()) {
    e.measure = &m->second;
    measured_.insert(key);
    e.bytes = std::max<int64_t>((*e.measure)(e.value.get()), 1);  // what it holds now
  }
  lru_.push_front(key);
  e.lru = lru_.begin();
  total_bytes_ += e.bytes;
  CacheKindStats& ks = stats_[kind];
  ++ks.entries;
  ks.bytes += e.bytes;
  if (!e.mesh.empty()) {
    MeshCacheStats& ms = mesh_stats_[e.mesh];
    ++ms.entries;
    ms.bytes += e.bytes;
  }
  entries_.emplace(key, std::move(e));
  EvictLocked();
}

void DerivedCache::RememberEvictedLocked(const std::string& kind, const std::string& key,
                                         const Erased& value, int64_t bytes) {
  if (value == nullptr || value.use_count() <= 1) return;  // the cache held the last reference
  if (evicted_.size() >= evicted_sweep_at_) {
    absl::erase_if(evicted_, [](const auto& kv) { return kv.second.value.expired(); });
    evicted_sweep_at_ = std::max<size_t>(64, 2 * evicted_.size());
  }
  evicted_[key] = Evicted{kind, value, bytes};
}

void DerivedCache::EvictLocked() {
  // What the growing entries hold now (a handful: one solver per mesh and method).
  for (const std::string& key : measured_) {
    if (auto it = entries_.find(key); it != entries_.end()) RemeasureLocked(it->second);
  }
  while (total_bytes_ > budget_bytes_ && !lru_.empty()) {
    const std::string key = lru_.back();
    lru_.pop_back();
    auto it = entries_.find(key);
    if (it == entries_.end()) continue;
    ++stats_[it->second.kind].evictions;
    RememberEvictedLocked(it->second.kind, key, it->second.value, it->second.bytes);
    DropLocked(it);
  }
}

bool DerivedCache::RefusedLocked(const std::string& key) const {
  return !erased_.empty() && erased_.contains(PrefixOf(key));
}

int64_t DerivedCache::EraseKeysWithPrefix(const std::string& prefix) {
  std::lock_guard<std::mutex> lock(mu_);
  int64_t freed = 0;
  for (auto it = lru_.begin(); it != lru_.end();) {
    if (it->compare(0, prefix.size(), prefix) == 0) {
      auto e = entries_.find(*it);
      if (e != entries_.end()) {
        if (e->second.measure != nullptr) RemeasureLocked(e->second);
        freed += e->second.bytes;
        DropLocked(e);
      }
      it = lru_.erase(it);
    } else {
      ++it;
    }
  }
  absl::erase_if(evicted_, [&](const auto& kv) {
    return kv.first.compare(0, prefix.size(), prefix) == 0;
  });
  // Computations in flight stop at their next check, and nothing computed under the prefix
  // is kept until it is revived: a request that loaded the mesh before the delete may still
  // ask for more of its stages.
  for (auto& [key, pending] : pending_) {
    if (key.compare(0, prefix.size(), prefix) == 0) pending->forgotten = true;
  }
  if (!prefix.empty()) {
    if (auto it = erased_.find(prefix); it != erased_.end()) {
      erased_order_.erase(it->second);
      erased_.erase(it);
    }
    erased_order_.push_back(prefix);
    erased_.emplace(prefix, std::prev(erased_order_.end()));
    if (erased_order_.size() > kMaxErasedPrefixes) {
      erased_.erase(erased_order_.front());
      erased_order_.pop_front();
    }
  }
  return freed;
}

void DerivedCache::Revive(const std::string& prefix, const Flight* flight) {
  std::lock_guard<std::mutex> lock(mu_);
  if (flight != nullptr && flight->pending_->forgotten.load()) return;
  if (auto it = erased_.find(prefix); it != erased_.end()) {
    erased_order_.erase(it->second);
    erased_.erase(it);
  }
}

std::vector<CacheKindStats> DerivedCache::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<std::string, CacheKindStats> out = stats_;
  for (const auto& [key, e] : evicted_) {
    if (e.value.expired()) continue;
    CacheKindStats& s = out[e.kind];
    s.kind = e.kind;
    ++s.evicted_in_use;
    s.evicted_in_use_bytes += e.bytes;
  }
  std::vector<CacheKindStats> list;
  for (auto& [kind, s] : out) list.push_back(std::move(s));
  return list;
}

void DerivedCache::ForgetEntryLocked(const Entry& e) {
  if (e.mesh.empty()) return;
  auto it = mesh_stats_.find(e.mesh);
  if (it == mesh_stats_.end()) return;
  --it->second.entries;
  it->second.bytes -= e.bytes;
}

std::vector<MeshCacheStats> DerivedCache::MeshStats() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<MeshCacheStats> out;
  for (const auto& [mesh, s] : mesh_stats_) out.push_back(s);
  return out;
}

int64_t DerivedCache::total_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_bytes_;
}

int64_t DerivedCache::computations_in_flight() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int64_t>(pending_.size());
}

}  // namespace fuzzygeo::server
