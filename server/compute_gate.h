// The heavy lane: at most `slots` heavy computations run at once (the cores); the rest wait
// in a first-come, first-served queue. Heavy is what grows with the mesh (parsing, spectra,
// factorisations, distance solves, intersection configurations, feature detection) and any
// search that outruns the cheap lane's budget (cached_pipeline.h); everything else (health,
// stats, lists, searches on cached data) runs without a slot, so it never queues here.
//
// Admission. A request whose wait would outlast its deadline is refused at once with
// UNAVAILABLE "server busy: N queued ...", not after waiting. The wait is predicted from the
// running mean duration of each kind of work per unit of size (exponentially weighted, over
// completed work only): the holders' expected remaining time, then the queue ahead in order.
// A kind that has not completed yet is predicted from its holds that ended without
// completing (stopped, failed): one that held a slot T seconds at size s says work of size at
// least s takes at least T size / s (costs grow at least linearly), so a server whose first
// computations of a kind were all abandoned still refuses what cannot finish in time. Kinds
// never seen are predicted to take no time (admitted), so a cold server admits and learns.
//
// Priority (opt-in, `--heavy-nice`; off by default because niced heavy work starves next to
// other processes). The cheap lane shares the cores with the slot holders; to keep its
// latency when they are busy, a thread holding a slot runs at a lower CPU priority (nice
// `heavy_nice`, and the threads its kernels start inherit it) and gets its own back when the
// slot is released.
// Lowering a priority is always allowed, restoring it is not: it needs CAP_SYS_NICE or an
// RLIMIT_NICE of at least 20 (systemd LimitNICE=20, podman/docker --ulimit nice=20:20), so
// MayLowerHeavyPriority() tries it once on a probe thread and the server turns the feature
// off (and says so) where it would leave threads at the low priority.
// Work nobody waits for any more gets its priority back: a watcher thread tests each
// lowered holder's stop condition (the `wait` of Acquire) every kAbandonedPoll and restores
// the holder's nice value once it fires, so the abandoned work reaches its next stop check,
// and gives its slot back, at the cheap lane's priority instead of starved by it.
#ifndef FUZZYGEO_SERVER_COMPUTE_GATE_H_
#define FUZZYGEO_SERVER_COMPUTE_GATE_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo::server {

// What a slot is taken for: the kind of work ("spectrum", "search", ...) and its size in the
// kind's unit (mesh vertices, sources x vertices, file bytes; 1 when it does not scale).
struct Work {
  std::string kind;
  double size = 1;
};

class ComputeGate {
  struct Holder;

 public:
  using Clock = std::chrono::steady_clock;

  // heavy_nice: the nice value of slot holders, 1..19; 0 leaves priorities alone.
  explicit ComputeGate(int slots, int heavy_nice = 0);
  ~ComputeGate();
  ComputeGate(const ComputeGate&) = delete;
  ComputeGate& operator=(const ComputeGate&) = delete;

  // Whether this process may give a thread a lower priority and take it back (raises the
  // soft RLIMIT_NICE to its hard limit first). Nothing changes for the calling thread.
  static bool MayLowerHeavyPriority(int heavy_nice);


  // Holds one slot until destroyed.
  class Slot {
   public:
    Slot() = default;  // holds nothing
    Slot(Slot&& o) noexcept : gate_(o.gate_), holder_(o.holder_) { o.gate_ = nullptr; }
    Slot& operator=(Slot&& o) noexcept;
    Slot(const Slot&) = delete;
    ~Slot() { Reset(); }

    bool held() const { return gate_ != nullptr; }
    // The work completed: its duration enters the running mean of its kind (work stopped
    // early would bias it low, so only completed work counts).
    void MarkCompleted();
    // Expected seconds until the work completes (its kind's mean duration minus the time
    // held), or a negative number when the kind has no history yet.
    double ExpectedRemainingSeconds() const;
    // The same or, before any of its kind has completed, the least time its stopped holds
    // imply for work of this size; negative when neither is known.
    double PredictedRemainingSeconds() const;
    void Reset();  // releases the slot now

   private:
    friend class ComputeGate;
    Slot(ComputeGate* gate, std::list<Holder>::iterator holder) : gate_(gate), holder_(holder) {}
    ComputeGate* gate_ = nullptr;
    std::list<Holder>::iterator holder_;
  };

  // Takes a slot for `work`: at once if one is free and nobody queues, else in turn. Waits
  // under `wait` (its status if it fires first). Refuses at once (UNAVAILABLE, "server busy")
  // when the predicted wait ends after `admit`'s deadline (`wait`'s when null).
  absl::StatusOr<Slot> Acquire(const StopCondition& wait, Work work,
                               const StopCondition* admit = nullptr);

  struct Stats {
    int slots = 0;
    int busy = 0;
    int queued = 0;
    int64_t acquired = 0;
    int64_t refused = 0;  // refused at once as busy
    int64_t restored = 0;  // abandoned holders given their priority back (--heavy-nice)
  };
  Stats stats() const;
  int slots() const { return slots_; }

 private:
  // A holder whose priority was lowered, shared with the watcher thread.
  struct Lowered {
    std::mutex mu;
    StopCondition stop;     // a copy of Acquire's `wait`
    int thread = 0;         // the acquiring thread (Linux tid)
    int previous_nice = 0;  // its nice value before
    bool released = false;  // guarded by mu: the slot is gone (the tid may be reused)
    std::atomic<bool> restored{false};  // the watcher gave the priority back
  };
  struct Holder {
    Work work;
    Clock::time_point since;
    bool completed = false;
    std::shared_ptr<Lowered> lowered;  // null unless its priority was lowered
  };
  struct Waiter {
    Work work;
  };

  void Release(std::list<Holder>::iterator holder);
  // Seconds `work` is expected to take, or a negative number when its kind has no history.
  double ExpectedSecondsLocked(const Work& work) const;  // requires mu_
  // ExpectedSecondsLocked or, without a completed history, the least time the kind's
  // stopped holds imply for work of this size; negative when neither is known.
  double PredictedSecondsLocked(const Work& work) const;  // requires mu_
  double PredictedWaitLocked(Clock::time_point now) const;  // requires mu_
  void WatchAbandoned();  // the watcher thread's loop (heavy_nice_ > 0)

  const int slots_;
  const int heavy_nice_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::list<Holder> holders_;                 // guarded by mu_
  std::list<Waiter> queue_;                   // guarded by mu_ (front = next)
  std::map<std::string, double> mean_seconds_per_unit_;  // guarded by mu_
  struct StoppedHold {
    double size;
    double seconds;
  };
  std::map<std::string, std::vector<StoppedHold>> stopped_;  // guarded by mu_; the newest few
  int64_t acquired_ = 0;                      // guarded by mu_
  int64_t refused_ = 0;                       // guarded by mu_
  bool stopping_ = false;                     // guarded by mu_
  std::atomic<int64_t> restored_{0};
  std::thread watcher_;  // started last, when heavy_nice_ > 0
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_COMPUTE_GATE_H_
