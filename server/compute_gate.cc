#include "server/compute_gate.h"

#include <chrono>

namespace fuzzygeo::server {

absl::StatusOr<ComputeGate::Slot> ComputeGate::Acquire(const StopCondition& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  while (free_ == 0) {
    cv_.wait_for(lock, std::chrono::milliseconds(50));
    if (free_ == 0) {
      if (absl::Status s = stop.Check(); !s.ok()) return s;
    }
  }
  --free_;
  return Slot(this);
}

void ComputeGate::Release() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++free_;
  }
  cv_.notify_one();
}

}  // namespace fuzzygeo::server
