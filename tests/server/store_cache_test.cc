#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_hash.h"
#include "server/derived_cache.h"
#include "server/mesh_store.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::server {
namespace {

using ::testing::HasSubstr;

// The mesh store tests are in mesh_store_test.cc (parametrised over the backends).

using Value = std::vector<int>;

DerivedCache::Computed<Value> Make(int v, int64_t bytes) {
  return std::make_pair(std::make_shared<const Value>(1, v), bytes);
}

TEST(DerivedCacheTest, ConcurrentRequestsComputeOnce) {
  DerivedCache cache(1 << 20);
  std::atomic<int> computations{0};
  std::vector<std::thread> threads;
  std::vector<int> seen(16, -1);
  for (int t = 0; t < 16; ++t) {
    threads.emplace_back([&, t] {
      auto v = cache.GetOrCompute<Value>("ic", "k", [&] {
        ++computations;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        return Make(42, 100);
      });
      seen[t] = v.ok() ? (**v)[0] : -2;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(computations.load(), 1);
  for (int v : seen) EXPECT_EQ(v, 42);
  const auto stats = cache.Stats();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].misses, 1);
  EXPECT_EQ(stats[0].hits + stats[0].waits, 15);
  EXPECT_EQ(stats[0].entries, 1);
}

TEST(DerivedCacheTest, LruRespectsTheByteBudget) {
  DerivedCache cache(350);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(cache.GetOrCompute<Value>("x", absl::StrCat("k", k), [&] { return Make(k, 100); }).ok());
  }
  // Touch k0 so that k1 is the least recently used.
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "k0", [&] { return Make(-1, 100); }).ok());
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "k3", [&] { return Make(3, 100); }).ok());
  EXPECT_LE(cache.total_bytes(), 350);
  int recomputed = 0;
  auto v0 = cache.GetOrCompute<Value>("x", "k0", [&] { ++recomputed; return Make(0, 100); });
  EXPECT_EQ(recomputed, 0) << "k0 was used recently and must still be cached";
  auto v1 = cache.GetOrCompute<Value>("x", "k1", [&] { ++recomputed; return Make(1, 100); });
  EXPECT_EQ(recomputed, 1) << "k1 was the least recently used and must have been evicted";
  EXPECT_LE(cache.total_bytes(), 350);
  EXPECT_GE(cache.Stats()[0].evictions, 1);
  // An entry larger than the budget is returned but not kept.
  auto big = cache.GetOrCompute<Value>("x", "big", [&] { return Make(9, 1000); });
  ASSERT_TRUE(big.ok());
  EXPECT_EQ((**big)[0], 9);
  EXPECT_LE(cache.total_bytes(), 350);
}

TEST(DerivedCacheTest, ErrorsAreReturnedNotCachedAndPrefixEraseWorks) {
  DerivedCache cache(1000);
  int calls = 0;
  auto fail = [&]() -> DerivedCache::Computed<Value> {
    ++calls;
    return absl::InvalidArgumentError("bad");
  };
  EXPECT_EQ(cache.GetOrCompute<Value>("x", "e", fail).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(cache.GetOrCompute<Value>("x", "e", fail).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(calls, 2);
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "mesh1|a", [] { return Make(1, 10); }).ok());
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "mesh2|a", [] { return Make(2, 10); }).ok());
  cache.EraseKeysWithPrefix("mesh1|");
  EXPECT_EQ(cache.total_bytes(), 10);
}

TEST(DerivedCacheTest, WaiterGivesUpAtItsDeadline) {
  DerivedCache cache(1000);
  std::thread owner([&] {
    (void)cache.GetOrCompute<Value>("x", "slow", [] {
      std::this_thread::sleep_for(std::chrono::milliseconds(800));
      return Make(1, 10);
    });
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  StopCondition stop;
  stop.set_timeout(std::chrono::milliseconds(100));
  auto r = cache.GetOrCompute<Value>("x", "slow", [] { return Make(2, 10); }, stop);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDeadlineExceeded);
  owner.join();
}

}  // namespace
}  // namespace fuzzygeo::server
