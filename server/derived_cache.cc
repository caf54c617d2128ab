#include "server/derived_cache.h"

#include <chrono>
#include <condition_variable>

namespace fuzzygeo::server {

struct DerivedCache::Pending {
  std::mutex mu;
  std::condition_variable done_cv;
  bool done = false;
  absl::StatusOr<Erased> result = absl::UnknownError("not computed");
};

namespace {

std::string MeshOfKey(const std::string& key) {
  const size_t bar = key.find('|');
  return bar == std::string::npos ? std::string() : key.substr(0, bar);
}

}  // namespace

absl::StatusOr<DerivedCache::Erased> DerivedCache::GetOrComputeErased(
    const std::string& kind, const std::string& key,
    const std::function<absl::StatusOr<std::pair<Erased, int64_t>>()>& compute,
    const StopCondition& stop) {
  std::shared_ptr<Pending> pending;
  bool owner = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    CacheKindStats& ks = stats_[kind];
    ks.kind = kind;
    const std::string mesh = MeshOfKey(key);
    MeshCacheStats* ms = mesh.empty() ? nullptr : &mesh_stats_[mesh];
    if (ms != nullptr) ms->mesh_id = mesh;
    auto it = entries_.find(key);
    if (it != entries_.end()) {
      ++ks.hits;
      if (ms != nullptr) ++ms->hits;
      lru_.splice(lru_.begin(), lru_, it->second.lru);
      return it->second.value;
    }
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
  }

  if (!owner) {
    std::unique_lock<std::mutex> lock(pending->mu);
    while (!pending->done) {
      pending->done_cv.wait_for(lock, std::chrono::milliseconds(50));
      if (!pending->done) {
        if (absl::Status s = stop.Check(); !s.ok()) return s;
      }
    }
    return pending->result;
  }

  absl::StatusOr<std::pair<Erased, int64_t>> computed = compute();
  absl::StatusOr<Erased> result =
      computed.ok() ? absl::StatusOr<Erased>(computed->first) : computed.status();
  {
    std::lock_guard<std::mutex> lock(mu_);
    pending_.erase(key);
    if (computed.ok() && computed->second <= budget_bytes_) {
      Entry e;
      e.kind = kind;
      e.mesh = MeshOfKey(key);
      e.value = computed->first;
      e.bytes = std::max<int64_t>(computed->second, 1);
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
  }
  {
    std::lock_guard<std::mutex> lock(pending->mu);
    pending->result = result;
    pending->done = true;
  }
  pending->done_cv.notify_all();
  return result;
}

void DerivedCache::EvictLocked() {
  while (total_bytes_ > budget_bytes_ && !lru_.empty()) {
    const std::string key = lru_.back();
    lru_.pop_back();
    auto it = entries_.find(key);
    if (it == entries_.end()) continue;
    CacheKindStats& ks = stats_[it->second.kind];
    --ks.entries;
    ks.bytes -= it->second.bytes;
    ++ks.evictions;
    ForgetEntryLocked(it->second);
    total_bytes_ -= it->second.bytes;
    entries_.erase(it);
  }
}

void DerivedCache::EraseKeysWithPrefix(const std::string& prefix) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = lru_.begin(); it != lru_.end();) {
    if (it->compare(0, prefix.size(), prefix) == 0) {
      auto e = entries_.find(*it);
      if (e != entries_.end()) {
        CacheKindStats& ks = stats_[e->second.kind];
        --ks.entries;
        ks.bytes -= e->second.bytes;
        ForgetEntryLocked(e->second);
        total_bytes_ -= e->second.bytes;
        entries_.erase(e);
      }
      it = lru_.erase(it);
    } else {
      ++it;
    }
  }
}

std::vector<CacheKindStats> DerivedCache::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<CacheKindStats> out;
  for (const auto& [kind, s] : stats_) out.push_back(s);
  return out;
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

}  // namespace fuzzygeo::server
