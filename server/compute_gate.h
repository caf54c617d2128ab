// Bounds how many heavy computations run at once (a worker pool sized to the cores); other
// requests wait for a slot, honouring their deadline.
#ifndef FUZZYGEO_SERVER_COMPUTE_GATE_H_
#define FUZZYGEO_SERVER_COMPUTE_GATE_H_

#include <algorithm>
#include <condition_variable>
#include <mutex>

#include "absl/status/statusor.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo::server {

class ComputeGate {
 public:
  explicit ComputeGate(int slots) : free_(std::max(1, slots)) {}

  // Holds one slot until destroyed.
  class Slot {
   public:
    explicit Slot(ComputeGate* gate) : gate_(gate) {}
    Slot(Slot&& o) noexcept : gate_(o.gate_) { o.gate_ = nullptr; }
    Slot(const Slot&) = delete;
    ~Slot() {
      if (gate_ != nullptr) gate_->Release();
    }

   private:
    ComputeGate* gate_;
  };

  // Waits for a free slot; the stop condition's status if it fires first.
  absl::StatusOr<Slot> Acquire(const StopCondition& stop);

 private:
  void Release();

  std::mutex mu_;
  std::condition_variable cv_;
  int free_;  // guarded by mu_
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_COMPUTE_GATE_H_
