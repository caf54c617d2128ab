#include "core/util/workspace_pool.h"

#include <latch>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace fuzzygeo {
namespace {

struct Buffer {
  std::vector<double> data;
};

// A returned workspace is the next caller's, from whichever thread: its buffers survive.
TEST(WorkspacePoolTest, AReturnedWorkspaceIsReusedByTheNextCaller) {
  WorkspacePool<Buffer> pool(2);
  Buffer* first = nullptr;
  {
    auto lease = pool.Acquire();
    lease->data.assign(1000, 1.0);
    first = &*lease;
  }
  EXPECT_EQ(pool.idle(), 1u);
  std::thread([&] {
    auto lease = pool.Acquire();
    EXPECT_EQ(&*lease, first);
    EXPECT_EQ(lease->data.size(), 1000u) << "the buffers were kept";
  }).join();
  EXPECT_EQ(pool.idle(), 1u);
}

// Leases held at once are distinct; however many threads used the pool, at most max_idle
// workspaces stay between calls (per-thread buffers would keep one per thread).
TEST(WorkspacePoolTest, ConcurrentLeasesAreDistinctAndAtMostMaxIdleAreKept) {
  WorkspacePool<Buffer> pool(2);
  constexpr int kThreads = 8;
  std::latch all_hold(kThreads);
  std::vector<Buffer*> seen(kThreads, nullptr);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      auto lease = pool.Acquire();
      lease->data.assign(10, t);
      seen[t] = &*lease;
      all_hold.arrive_and_wait();  // every lease is held at once
      EXPECT_EQ(lease->data[0], t) << "another thread wrote into this workspace";
    });
  }
  for (auto& t : threads) t.join();
  for (int a = 0; a < kThreads; ++a) {
    for (int b = a + 1; b < kThreads; ++b) EXPECT_NE(seen[a], seen[b]);
  }
  EXPECT_EQ(pool.idle(), 2u);
}

// A discarded workspace is freed when its lease ends, not kept for the next caller.
TEST(WorkspacePoolTest, ADiscardedWorkspaceIsNotKept) {
  WorkspacePool<Buffer> pool(2);
  {
    auto lease = pool.Acquire();
    lease->data.assign(1000, 1.0);
    lease.Discard();
  }
  EXPECT_EQ(pool.idle(), 0u);
  auto lease = pool.Acquire();
  EXPECT_TRUE(lease->data.empty()) << "a new workspace, not the discarded one";
}

}  // namespace
}  // namespace fuzzygeo
