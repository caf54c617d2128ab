// When a long computation (search, evaluation) must stop: a deadline, a cancel flag, or a
// callback (the server passes grpc::ServerContext::IsCancelled). Checking is cheap; searches
// check every few thousand nodes.
#ifndef FUZZYGEO_CORE_UTIL_STOP_CONDITION_H_
#define FUZZYGEO_CORE_UTIL_STOP_CONDITION_H_

#include <atomic>
#include <chrono>
#include <functional>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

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
  // The flag is owned by the caller and must outlive every Check().
  StopCondition& set_cancel_flag(const std::atomic<bool>* flag) {
    cancel_flag_ = flag;
    return *this;
  }
  // Called from the computing thread; must be thread-safe and cheap-ish (called rarely).
  StopCondition& set_cancel_callback(std::function<bool()> cancelled) {
    cancelled_ = std::move(cancelled);
    return *this;
  }

  // OkStatus, or DeadlineExceeded / Cancelled saying which limit stopped the work.
  absl::Status Check() const {
    if ((cancel_flag_ != nullptr && cancel_flag_->load(std::memory_order_relaxed)) ||
        (cancelled_ && cancelled_())) {
      return absl::CancelledError("the request was cancelled");
    }
    if (has_deadline_ && Clock::now() >= deadline_) {
      return absl::DeadlineExceededError(
          absl::StrCat(deadline_what_.empty() ? "the deadline" : deadline_what_,
                       " passed before the computation finished"));
    }
    return absl::OkStatus();
  }
  bool ShouldStop() const { return !Check().ok(); }
  bool active() const { return has_deadline_ || cancel_flag_ != nullptr || cancelled_; }

 private:
  Clock::time_point deadline_{};
  bool has_deadline_ = false;
  std::string deadline_what_;
  const std::atomic<bool>* cancel_flag_ = nullptr;
  std::function<bool()> cancelled_;
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_STOP_CONDITION_H_
