// When a long computation must stop: a deadline, a cancel flag, or a callback (the server
// passes grpc::ServerContext::IsCancelled, and the single-flight cache a test of whether any
// request still waits for the value). Checking is cheap: a clock read and the callback.
//
// The rule for core's kernels. Every function that can run longer than about 50 ms on a
// 100k-vertex mesh takes `const StopCondition& stop = {}` as its last argument (the searches:
// RankOptions::stop, BeamOptions::stop), checks it between units of work of at most about
// 50 ms there, or at the finest grain that leaves the arithmetic as it is, and returns the
// status of the first check that fails, its code unchanged (Cancelled or DeadlineExceeded)
// and the stage named after the reason (StoppedIn). A check never changes what is computed:
// with a condition that does not fire, every result is bit-identical to an unchecked run.
// What cannot be interrupted (a sparse factorisation's symbolic analysis, a simplicial
// factorisation, one block of a dense product) is bounded by the server's limits; the README
// lists those stages with their measured cost. Where such a stage can estimate its duration
// (a numeric factorisation: from its flop count), it asks CheckAhead first and is not started
// when the condition would stop before it ends.
#ifndef FUZZYGEO_CORE_UTIL_STOP_CONDITION_H_
#define FUZZYGEO_CORE_UTIL_STOP_CONDITION_H_

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace fuzzygeo {

class StopCondition {
 public:
  using Clock = std::chrono::steady_clock;

  StopCondition() = default;  // never stops

  // `what` names the deadline in the DeadlineExceeded message, e.g. "the server's time limit
  // of 600 s per request (--request-time-limit)"; it defaults to "the deadline".
  StopCondition& set_deadline(Clock::time_point deadline, std::string what = "") {
    deadline_ = deadline;
    has_deadline_ = true;
    deadline_what_ = std::move(what);
    return *this;
  }
  StopCondition& set_timeout(std::chrono::nanoseconds timeout) {
    return set_deadline(Clock::now() + timeout);
  }
  // The flag is owned by the caller and must outlive every Check(). `what` is the Cancelled
  // message (default "the request was cancelled").
  StopCondition& set_cancel_flag(const std::atomic<bool>* flag, std::string what = "") {
    cancel_flag_ = flag;
    flag_what_ = std::move(what);
    return *this;
  }
  // Called from the computing thread; must be thread-safe and cheap-ish (called rarely).
  StopCondition& set_cancel_callback(std::function<bool()> cancelled, std::string what = "") {
    cancelled_ = std::move(cancelled);
    callback_what_ = std::move(what);
    return *this;
  }

  // For work that cannot be interrupted once it starts (CheckAhead): whether this condition
  // will have stopped by time `t` whatever happens meanwhile. The single-flight cache passes
  // "every request waiting for the value has a deadline before t". Called from the computing
  // thread; must be thread-safe. `what` is the DeadlineExceeded message (only deadlines can
  // be foreseen).
  StopCondition& set_stopped_by_callback(std::function<bool(Clock::time_point)> stopped_by,
                                         std::string what = "") {
    stopped_by_ = std::move(stopped_by);
    stopped_by_what_ = std::move(what);
    return *this;
  }

  // A point where the work may be held back, run first by every Check(): the server makes a
  // search that has outrun its cheap lane wait here for a compute slot. A status other than
  // OK is Check()'s. Called from the computing thread; it may block.
  StopCondition& set_checkpoint(std::function<absl::Status()> checkpoint) {
    checkpoint_ = std::move(checkpoint);
    return *this;
  }

  // This condition, and also Cancelled(`what`) once `*flag` is set (owned by the caller, it
  // must outlive every Check()): one part of a request stops when another part has failed.
  // It wraps the checkpoint: a later set_checkpoint on the result replaces the flag's test.
  StopCondition AlsoStoppedBy(const std::atomic<bool>* flag, std::string what) const {
    StopCondition s = *this;
    s.checkpoint_ = [inner = checkpoint_, flag, what = std::move(what)]() -> absl::Status {
      if (flag->load(std::memory_order_acquire)) return absl::CancelledError(what);
      return inner ? inner() : absl::OkStatus();
    };
    return s;
  }

  // OkStatus, or DeadlineExceeded / Cancelled saying which limit stopped the work.
  absl::Status Check() const {
    if (checkpoint_) {
      if (absl::Status s = checkpoint_(); !s.ok()) return s;
    }
    return CheckLimits();
  }
  bool ShouldStop() const { return !Check().ok(); }
  // From a thread other than the computing one: whether the flag, the callback or the
  // deadline has stopped the work (the checkpoint, which may block, is not run).
  bool LimitReached() const { return !CheckLimits().ok(); }

  // Before uninterruptible work expected to end at `finish`: Check(), then DeadlineExceeded
  // when the deadline falls before `finish`, or when the stopped-by callback says the
  // condition will have stopped by then. Work whose result could not be used is then not
  // started, and its thread is free at once instead of after the deadline. An estimate that
  // is too short only stops as late as Check() would; one that is too long refuses work that
  // could have finished in time, so estimates should err short.
  absl::Status CheckAhead(Clock::time_point finish) const {
    if (absl::Status s = Check(); !s.ok()) return s;
    if (has_deadline_ && finish > deadline_) {
      return absl::DeadlineExceededError(
          absl::StrCat(deadline_what_.empty() ? "the deadline" : deadline_what_,
                       " would pass before the computation finished"));
    }
    if (stopped_by_ && stopped_by_(finish)) {
      return absl::DeadlineExceededError(
          stopped_by_what_.empty() ? "the deadline would pass before the computation finished"
                                   : stopped_by_what_);
    }
    return absl::OkStatus();
  }
  bool WillHaveStoppedBy(Clock::time_point t) const { return !CheckAhead(t).ok(); }
  bool active() const {
    return has_deadline_ || cancel_flag_ != nullptr || cancelled_ || checkpoint_ || stopped_by_;
  }
  // The deadline, if one is set (for callers that plan around it, e.g. a queue that refuses
  // work which could not start in time).
  std::optional<Clock::time_point> deadline() const {
    return has_deadline_ ? std::optional<Clock::time_point>(deadline_) : std::nullopt;
  }

 private:
  absl::Status CheckLimits() const {
    if (cancel_flag_ != nullptr && cancel_flag_->load(std::memory_order_relaxed)) {
      return absl::CancelledError(flag_what_.empty() ? "the request was cancelled" : flag_what_);
    }
    if (cancelled_ && cancelled_()) {
      return absl::CancelledError(callback_what_.empty() ? "the request was cancelled"
                                                         : callback_what_);
    }
    if (has_deadline_ && Clock::now() >= deadline_) {
      return absl::DeadlineExceededError(
          absl::StrCat(deadline_what_.empty() ? "the deadline" : deadline_what_,
                       " passed before the computation finished"));
    }
    return absl::OkStatus();
  }

  Clock::time_point deadline_{};
  bool has_deadline_ = false;
  std::string deadline_what_;
  const std::atomic<bool>* cancel_flag_ = nullptr;
  std::string flag_what_;
  std::function<bool()> cancelled_;
  std::string callback_what_;
  std::function<absl::Status()> checkpoint_;
  std::function<bool(Clock::time_point)> stopped_by_;
  std::string stopped_by_what_;
};

// `status` (a failed Check) with the stage that noticed it: same code, "<reason> (stopped in
// <stage>)", e.g. "the client's deadline passed before the computation finished (stopped in
// the Lanczos eigensolver after 3 restarts)".
inline absl::Status StoppedIn(absl::string_view stage, const absl::Status& status) {
  return absl::Status(status.code(), absl::StrCat(status.message(), " (stopped in ", stage, ")"));
}

// Whether a status is a StopCondition's: the caller's limits, not a fault of the work.
inline bool IsStopStatus(const absl::Status& status) {
  return absl::IsCancelled(status) || absl::IsDeadlineExceeded(status);
}

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_STOP_CONDITION_H_
