// Scratch buffers reused across calls, shared by all threads and bounded in number.
//
// A kernel whose temporaries are large enough that fresh allocations cost more in page faults
// than the arithmetic (the heat method's batch matrices, CHOLMOD's solve workspace) keeps them
// between calls. Kept per thread (thread_local), they would stay with every thread that ever
// ran the kernel: a gRPC server runs each call on one of up to ~100 threads, and at 2.5k
// vertices the heat method's buffers alone held 19 MB that way under load (issue 16's load
// bench). A pool keeps at most `max_idle` of them between calls, whichever thread returns
// them; a caller that finds none idle makes a new one, and a returned one beyond `max_idle`
// (or one its caller discards: kMaxKeptWorkspaceBytes) is freed. Computations run in at most
// --threads compute slots at once, so the default keeps as many as the machine has cores.
#ifndef FUZZYGEO_CORE_UTIL_WORKSPACE_POOL_H_
#define FUZZYGEO_CORE_UTIL_WORKSPACE_POOL_H_

#include <algorithm>
#include <cstddef>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace fuzzygeo {

// The largest workspace worth keeping between calls (a batch of 32 sources on a 25k-vertex
// mesh needs ~38 MB in the heat method; at 400k vertices it would be 600 MB).
inline constexpr size_t kMaxKeptWorkspaceBytes = size_t{64} << 20;

template <typename T>
class WorkspacePool {
 public:
  explicit WorkspacePool(size_t max_idle = DefaultMaxIdle()) : max_idle_(max_idle) {}

  // A workspace lent to one caller until the lease is destroyed.
  class Lease {
   public:
    Lease(Lease&& other) noexcept
        : pool_(std::exchange(other.pool_, nullptr)),
          value_(std::move(other.value_)),
          discard_(other.discard_) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Lease& operator=(Lease&&) = delete;
    ~Lease() {
      if (pool_ != nullptr && !discard_) pool_->Return(std::move(value_));
    }
    T& operator*() const { return *value_; }
    T* operator->() const { return value_.get(); }
    // Frees the workspace when the lease ends instead of keeping it (a large one, whose page
    // faults are small next to the work that needs it, is not worth holding between calls).
    void Discard() { discard_ = true; }

   private:
    friend class WorkspacePool;
    Lease(WorkspacePool* pool, std::unique_ptr<T> value)
        : pool_(pool), value_(std::move(value)) {}
    WorkspacePool* pool_;
    std::unique_ptr<T> value_;
    bool discard_ = false;
  };

  Lease Acquire() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!idle_.empty()) {
        std::unique_ptr<T> v = std::move(idle_.back());
        idle_.pop_back();
        return Lease(this, std::move(v));
      }
    }
    return Lease(this, std::make_unique<T>());
  }

  size_t idle() const {
    std::lock_guard<std::mutex> lock(mu_);
    return idle_.size();
  }

  static size_t DefaultMaxIdle() {
    return std::max<size_t>(2, std::thread::hardware_concurrency());
  }

 private:
  void Return(std::unique_ptr<T> v) {
    std::unique_ptr<T> drop;  // freed outside the lock
    std::lock_guard<std::mutex> lock(mu_);
    if (idle_.size() < max_idle_) {
      idle_.push_back(std::move(v));
    } else {
      drop = std::move(v);
    }
  }

  const size_t max_idle_;
  mutable std::mutex mu_;
  std::vector<std::unique_ptr<T>> idle_;  // guarded by mu_
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_WORKSPACE_POOL_H_
