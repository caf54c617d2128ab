#include "server/compute_gate.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <functional>
#include <queue>
#include <thread>
#include <vector>

#include "absl/strings/str_format.h"
#include "spdlog/spdlog.h"

namespace fuzzygeo::server {
namespace {

// Weight of the newest duration in a kind's running mean.
constexpr double kMeanWeight = 0.3;
// How often a queued request checks its cancellation (its deadline wakes it exactly).
constexpr std::chrono::milliseconds kQueuePoll(20);
// How many holds that ended without completing each kind keeps (the newest).
constexpr size_t kStoppedKept = 8;
// How often the watcher tests whether a lowered holder's work was abandoned.
constexpr std::chrono::milliseconds kAbandonedPoll(10);

double SecondsBetween(ComputeGate::Clock::time_point a, ComputeGate::Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// What is left of `total` seconds of work held since `since`: at least 0, or -1 when the total
// is unknown (negative).
double RemainingSeconds(double total, ComputeGate::Clock::time_point since,
                        ComputeGate::Clock::time_point now) {
  return total < 0 ? -1 : std::max(0.0, total - SecondsBetween(since, now));
}

int CurrentThreadId() { return static_cast<int>(syscall(SYS_gettid)); }

// getpriority returns -1 both as a value and as an error: errno tells them apart.
bool GetNice(int tid, int* nice) {
  errno = 0;
  const int n = getpriority(PRIO_PROCESS, static_cast<id_t>(tid));
  if (n == -1 && errno != 0) return false;
  *nice = n;
  return true;
}

bool SetNice(int tid, int nice) {
  return setpriority(PRIO_PROCESS, static_cast<id_t>(tid), nice) == 0;
}

}  // namespace

bool ComputeGate::MayLowerHeavyPriority(int heavy_nice) {
  if (heavy_nice <= 0) return false;
  rlimit limit{};
  if (getrlimit(RLIMIT_NICE, &limit) == 0 && limit.rlim_cur < limit.rlim_max) {
    limit.rlim_cur = limit.rlim_max;
    (void)setrlimit(RLIMIT_NICE, &limit);
  }
  bool restored = false;
  std::thread probe([&] {
    const int tid = CurrentThreadId();
    int before = 0;
    if (!GetNice(tid, &before) || before >= heavy_nice || !SetNice(tid, heavy_nice)) return;
    restored = SetNice(tid, before);
  });
  probe.join();
  return restored;
}

ComputeGate::ComputeGate(int slots, int heavy_nice)
    : slots_(slots < 1 ? 1 : slots), heavy_nice_(heavy_nice) {
  if (heavy_nice_ > 0) watcher_ = std::thread([this] { WatchAbandoned(); });
}

ComputeGate::~ComputeGate() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (watcher_.joinable()) watcher_.join();
}

void ComputeGate::WatchAbandoned() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    std::vector<std::shared_ptr<Lowered>> lowered;
    for (const Holder& h : holders_) {
      if (h.lowered != nullptr && !h.lowered->restored.load()) lowered.push_back(h.lowered);
    }
    if (lowered.empty()) {
      cv_.wait(lock);  // a grant or the destructor wakes it
      continue;
    }
    // The stop conditions call back into other locks (the cache's): tested without ours.
    lock.unlock();
    for (const std::shared_ptr<Lowered>& l : lowered) {
      std::lock_guard<std::mutex> held(l->mu);  // the slot, and so the tid, stays meanwhile
      if (l->released || !l->stop.LimitReached()) continue;
      if (SetNice(l->thread, l->previous_nice)) {
        l->restored.store(true);
        restored_.fetch_add(1);
        spdlog::debug("abandoned heavy work on thread {} gets its priority back", l->thread);
      }
    }
    lock.lock();
    cv_.wait_for(lock, kAbandonedPoll, [&] { return stopping_; });
  }
}

ComputeGate::Slot& ComputeGate::Slot::operator=(Slot&& o) noexcept {
  if (this != &o) {
    Reset();
    gate_ = o.gate_;
    holder_ = o.holder_;
    o.gate_ = nullptr;
  }
  return *this;
}

void ComputeGate::Slot::Reset() {
  if (gate_ != nullptr) gate_->Release(holder_);
  gate_ = nullptr;
}

void ComputeGate::Slot::MarkCompleted() {
  if (gate_ == nullptr) return;
  std::lock_guard<std::mutex> lock(gate_->mu_);
  holder_->completed = true;
}

double ComputeGate::Slot::ExpectedRemainingSeconds() const {
  if (gate_ == nullptr) return -1;
  std::lock_guard<std::mutex> lock(gate_->mu_);
  return RemainingSeconds(gate_->ExpectedSecondsLocked(holder_->work), holder_->since,
                          Clock::now());
}

double ComputeGate::Slot::PredictedRemainingSeconds() const {
  if (gate_ == nullptr) return -1;
  std::lock_guard<std::mutex> lock(gate_->mu_);
  return RemainingSeconds(gate_->PredictedSecondsLocked(holder_->work), holder_->since,
                          Clock::now());
}

double ComputeGate::ExpectedSecondsLocked(const Work& work) const {
  auto it = mean_seconds_per_unit_.find(work.kind);
  return it == mean_seconds_per_unit_.end() ? -1 : it->second * work.size;
}

double ComputeGate::PredictedSecondsLocked(const Work& work) const {
  // A completed history wins: a stopped hold bounds its own size only, and an outlier among
  // them (a large upload stopped late, for a kind whose size does not scale) would otherwise
  // outweigh every completed run for as long as it is kept.
  double predicted = ExpectedSecondsLocked(work);
  if (predicted >= 0) return predicted;
  if (auto it = stopped_.find(work.kind); it != stopped_.end()) {
    for (const StoppedHold& h : it->second) {
      if (h.size <= work.size) predicted = std::max(predicted, h.seconds * work.size / h.size);
    }
  }
  return predicted;
}

double ComputeGate::PredictedWaitLocked(Clock::time_point now) const {
  // When each slot frees (seconds from now): holders by their expected remaining time, then
  // the queue ahead takes the earliest slot in turn.
  std::priority_queue<double, std::vector<double>, std::greater<double>> free_at;
  for (const Holder& h : holders_) {
    free_at.push(std::max(0.0, RemainingSeconds(PredictedSecondsLocked(h.work), h.since, now)));
  }
  for (size_t i = holders_.size(); i < static_cast<size_t>(slots_); ++i) free_at.push(0.0);
  for (const Waiter& w : queue_) {
    const double t = free_at.top();
    free_at.pop();
    free_at.push(t + std::max(0.0, PredictedSecondsLocked(w.work)));
  }
  return free_at.top();
}

absl::StatusOr<ComputeGate::Slot> ComputeGate::Acquire(const StopCondition& wait, Work work,
                                                       const StopCondition* admit) {
  const StopCondition& admission = admit != nullptr ? *admit : wait;
  if (absl::Status s = wait.Check(); !s.ok()) return s;  // no slot for work already stopped
  std::unique_lock<std::mutex> lock(mu_);
  auto grant = [&]() {
    Holder holder{std::move(work), Clock::now(), false, nullptr};
    if (heavy_nice_ > 0) {
      const int tid = CurrentThreadId();
      int before = 0;
      if (GetNice(tid, &before) && before < heavy_nice_ && SetNice(tid, heavy_nice_)) {
        holder.lowered = std::make_shared<Lowered>();
        holder.lowered->stop = wait;
        holder.lowered->thread = tid;
        holder.lowered->previous_nice = before;
        cv_.notify_all();  // the watcher
      }
    }
    holders_.push_back(std::move(holder));
    ++acquired_;
    return Slot(this, std::prev(holders_.end()));
  };
  if (static_cast<int>(holders_.size()) < slots_ && queue_.empty()) return grant();

  if (std::optional<Clock::time_point> deadline = admission.deadline()) {
    const auto now = Clock::now();
    const double predicted = PredictedWaitLocked(now);
    const double left = SecondsBetween(now, *deadline);
    if (predicted > left) {
      ++refused_;
      return absl::UnavailableError(absl::StrFormat(
          "server busy: %d queued for %d compute slots (%d busy); the wait, about %.3g s, "
          "would outlast the deadline (%.3g s left); retry later or with a longer deadline",
          static_cast<int>(queue_.size()), slots_, static_cast<int>(holders_.size()), predicted,
          std::max(0.0, left)));
    }
  }
  auto me = queue_.insert(queue_.end(), Waiter{work});
  while (true) {
    if (queue_.begin() == me && static_cast<int>(holders_.size()) < slots_) {
      queue_.erase(me);
      Slot slot = grant();
      cv_.notify_all();  // another slot may be free for the next in line
      return slot;
    }
    auto wake = Clock::now() + kQueuePoll;
    if (std::optional<Clock::time_point> d = wait.deadline()) wake = std::min(wake, *d);
    cv_.wait_until(lock, wake);
    if (queue_.begin() == me && static_cast<int>(holders_.size()) < slots_) continue;
    // The stop condition may call back into code that takes other locks (the cache's), so it
    // is checked without ours.
    lock.unlock();
    absl::Status s = wait.Check();
    lock.lock();
    if (!s.ok()) {
      queue_.erase(me);
      cv_.notify_all();
      return s;
    }
  }
}

void ComputeGate::Release(std::list<Holder>::iterator holder) {
  // Not under mu_: the watcher holds a Lowered's mu while it tests the stop condition.
  if (Lowered* l = holder->lowered.get(); l != nullptr) {
    std::lock_guard<std::mutex> held(l->mu);
    l->released = true;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    const double held = SecondsBetween(holder->since, Clock::now());
    if (holder->completed) {
      const double sample = held / std::max(holder->work.size, 1e-12);
      auto [it, inserted] = mean_seconds_per_unit_.emplace(holder->work.kind, sample);
      if (!inserted) it->second = (1 - kMeanWeight) * it->second + kMeanWeight * sample;
    } else if (holder->work.size > 0) {
      std::vector<StoppedHold>& stopped = stopped_[holder->work.kind];
      if (stopped.size() == kStoppedKept) stopped.erase(stopped.begin());
      stopped.push_back({holder->work.size, held});
    }
    // Only on the thread that took the slot (today every slot is released there): the tid of
    // a thread that has exited may belong to another thread by now.
    if (const Lowered* l = holder->lowered.get();
        l != nullptr && l->thread == CurrentThreadId()) {
      (void)SetNice(l->thread, l->previous_nice);
    }
    holders_.erase(holder);
  }
  cv_.notify_all();
}

ComputeGate::Stats ComputeGate::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  Stats s;
  s.slots = slots_;
  s.busy = static_cast<int>(holders_.size());
  s.queued = static_cast<int>(queue_.size());
  s.acquired = acquired_;
  s.refused = refused_;
  s.restored = restored_.load();
  return s;
}

}  // namespace fuzzygeo::server
