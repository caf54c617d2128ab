#include "core/util/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

namespace fuzzygeo {

absl::Status ParallelFor(int n, int jobs, const std::function<absl::Status(int)>& fn) {
  std::atomic<int> next{0};
  std::mutex mu;
  absl::Status first = absl::OkStatus();
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(1, std::min(jobs, n)); ++t) {
    threads.emplace_back([&] {
      for (int i = next++; i < n; i = next++) {
        absl::Status s = fn(i);
        if (!s.ok()) {
          std::lock_guard<std::mutex> lock(mu);
          if (first.ok()) first = s;
          next = n;  // stop handing out work
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  return first;
}

}  // namespace fuzzygeo
