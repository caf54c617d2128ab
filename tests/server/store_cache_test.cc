#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <latch>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "core/geodesic/heat_method.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_hash.h"
#include "server/cached_pipeline.h"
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

// One counter of `kind`'s stats, `absent` when the cache has no such kind.
int64_t KindStat(const DerivedCache& cache, const std::string& kind,
                 int64_t CacheKindStats::*counter, int64_t absent) {
  for (const CacheKindStats& k : cache.Stats()) {
    if (k.kind == kind) return k.*counter;
  }
  return absent;
}

// The waits counter of `kind` (how many callers are waiting for a computation in flight).
int64_t Waits(const DerivedCache& cache, const std::string& kind) {
  return KindStat(cache, kind, &CacheKindStats::waits, 0);
}

// Spins until `cache` counts `n` waiters on `kind`; false after a minute (a hang, not a
// timing: the waiters arrive within milliseconds).
bool AwaitWaiters(const DerivedCache& cache, const std::string& kind, int64_t n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (Waits(cache, kind) < n) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// All 16 requests arrive while the first one computes: the computation holds until the other
// 15 are counted as waiting, so they are concurrent by construction, not by a sleep.
TEST(DerivedCacheTest, ConcurrentRequestsComputeOnce) {
  DerivedCache cache(1 << 20);
  std::atomic<int> computations{0};
  std::atomic<bool> all_waiting{false};
  std::vector<std::thread> threads;
  std::vector<int> seen(16, -1);
  for (int t = 0; t < 16; ++t) {
    threads.emplace_back([&, t] {
      auto v = cache.GetOrCompute<Value>("ic", "k", [&] {
        ++computations;
        all_waiting = AwaitWaiters(cache, "ic", 15);
        return Make(42, 100);
      });
      seen[t] = v.ok() ? (**v)[0] : -2;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_TRUE(all_waiting) << "the other 15 requests did not wait for the computation";
  EXPECT_EQ(computations.load(), 1);
  for (int v : seen) EXPECT_EQ(v, 42);
  const auto stats = cache.Stats();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].misses, 1);
  EXPECT_EQ(stats[0].waits, 15);
  EXPECT_EQ(stats[0].hits, 0);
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

// A value evicted while a request still holds it is taken back by the next lookup instead of
// computed a second time (under a budget smaller than the working set, requests in flight
// share one copy); once nobody holds it, an evicted value is computed again. The same for a
// value too large to keep, and a deleted mesh's values are never taken back.
TEST(DerivedCacheTest, AnEvictedValueStillInUseIsTakenBackNotComputedAgain) {
  DerivedCache cache(250);
  int computed = 0;
  auto get = [&](const std::string& key, int v, int64_t bytes) {
    return cache.GetOrCompute<Value>("x", key, [&] {
      ++computed;
      return Make(v, bytes);
    });
  };
  absl::StatusOr<std::shared_ptr<const Value>> held = get("m|a", 1, 100);
  ASSERT_TRUE(held.ok());
  ASSERT_TRUE(get("m|b", 2, 100).ok());
  ASSERT_TRUE(get("m|c", 3, 100).ok());  // evicts a (the least recently used), still held
  EXPECT_EQ(KindStat(cache, "x", &CacheKindStats::evictions, -1), 1);
  EXPECT_EQ(computed, 3);
  EXPECT_EQ(KindStat(cache, "x", &CacheKindStats::evicted_in_use, -1), 1);
  EXPECT_EQ(KindStat(cache, "x", &CacheKindStats::evicted_in_use_bytes, -1), 100);
  absl::StatusOr<std::shared_ptr<const Value>> again = get("m|a", -1, 100);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(computed, 3) << "a was evicted while held and must have been taken back";
  EXPECT_EQ(again->get(), held->get()) << "the same copy, not a second one";
  EXPECT_EQ(KindStat(cache, "x", &CacheKindStats::reclaimed, -1), 1);
  EXPECT_EQ(cache.total_bytes(), 200) << "a is cached again (b evicted for it)";
  EXPECT_EQ(KindStat(cache, "x", &CacheKindStats::evicted_in_use, -1), 0) << "b is held by none";
  // b was evicted unheld: computed again (and that evicts c, unheld too).
  ASSERT_TRUE(get("m|b", 2, 100).ok());
  EXPECT_EQ(computed, 4);
  held = absl::UnknownError("released");
  again = absl::UnknownError("released");
  ASSERT_TRUE(get("m|c", 3, 100).ok());  // evicts a, now held by nobody
  ASSERT_TRUE(get("m|a", 1, 100).ok());
  EXPECT_EQ(computed, 6) << "c and a were evicted unheld and must have been computed again";
  EXPECT_EQ(KindStat(cache, "x", &CacheKindStats::reclaimed, -1), 1);

  // Too large to keep: shared while held, never counted in the budget.
  absl::StatusOr<std::shared_ptr<const Value>> big = get("m|big", 9, 1000);
  ASSERT_TRUE(big.ok());
  absl::StatusOr<std::shared_ptr<const Value>> big2 = get("m|big", -9, 1000);
  ASSERT_TRUE(big2.ok());
  EXPECT_EQ(big2->get(), big->get());
  EXPECT_EQ(computed, 7);
  EXPECT_LE(cache.total_bytes(), 250);
  big = big2 = absl::UnknownError("released");
  ASSERT_TRUE(get("m|big", 9, 1000).ok());
  EXPECT_EQ(computed, 8);

  // Deleting the mesh forgets its evicted values too: a request that still holds one does
  // not bring it back.
  held = get("m|d", 4, 100);
  ASSERT_TRUE(get("m|e", 5, 100).ok());
  ASSERT_TRUE(get("m|f", 6, 100).ok());  // evicts d, held
  cache.EraseKeysWithPrefix("m|");
  cache.Revive("m|");  // the mesh is stored again
  ASSERT_TRUE(get("m|d", 4, 100).ok());
  EXPECT_EQ(computed, 12) << "d belonged to the deleted mesh and must have been computed again";
}

// A caller waiting for another's computation gives up at its own deadline. The owner's
// computation starts (a latch) and then holds until the waiter has given up, so the waiter
// always finds it in flight, whatever the scheduling. (The hold is bounded by a minute, so a
// waiter that ignored its deadline fails the test instead of hanging it.)
TEST(DerivedCacheTest, WaiterGivesUpAtItsDeadline) {
  DerivedCache cache(1000);
  std::latch computing(1);
  std::promise<void> waiter_returned;
  bool owner_released = false;
  std::thread owner([&] {
    (void)cache.GetOrCompute<Value>("x", "slow", [&] {
      computing.count_down();
      owner_released = waiter_returned.get_future().wait_for(std::chrono::seconds(60)) ==
                       std::future_status::ready;
      return Make(1, 10);
    });
  });
  computing.wait();
  StopCondition stop;
  stop.set_timeout(std::chrono::milliseconds(100));
  int computed_by_waiter = 0;
  auto r = cache.GetOrCompute<Value>(
      "x", "slow",
      [&] {
        ++computed_by_waiter;
        return Make(2, 10);
      },
      stop);
  waiter_returned.set_value();
  owner.join();
  EXPECT_TRUE(owner_released) << "the waiter returned only after the computation finished";
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDeadlineExceeded) << r.status();
  EXPECT_EQ(computed_by_waiter, 0);
  EXPECT_EQ(Waits(cache, "x"), 1);
  // The owner's value is cached once it finishes.
  auto after = cache.GetOrCompute<Value>("x", "slow", [] { return Make(3, 10); });
  ASSERT_TRUE(after.ok());
  EXPECT_EQ((**after)[0], 1);
}

// A value that grows after it is stored, as a heat solver does when its intrinsic-Delaunay
// operators are first needed.
struct Growing {
  mutable std::atomic<int64_t> bytes{0};
};

int64_t KindBytes(const DerivedCache& cache, const std::string& kind) {
  return KindStat(cache, kind, &CacheKindStats::bytes, -1);
}

int64_t MeshBytes(const DerivedCache& cache, const std::string& mesh) {
  for (const MeshCacheStats& m : cache.MeshStats()) {
    if (m.mesh_id == mesh) return m.bytes;
  }
  return -1;
}

TEST(DerivedCacheTest, GrowingValuesAreMeasuredAgainAndTheBudgetFollows) {
  DerivedCache cache(500);
  cache.SetMeasure("solver", [](const void* v) {
    return static_cast<const Growing*>(v)->bytes.load();
  });
  auto grow = std::make_shared<Growing>();
  grow->bytes = 100;
  ASSERT_TRUE(cache
                  .GetOrCompute<Growing>("solver", "m|solver",
                                         [&]() -> DerivedCache::Computed<Growing> {
                                           return std::make_pair(grow, int64_t{100});
                                         })
                  .ok());
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(cache.GetOrCompute<Value>("x", absl::StrCat("m|x", k), [&] { return Make(k, 100); })
                    .ok());
  }
  EXPECT_EQ(cache.total_bytes(), 400);
  // It grows; the next hit measures it again, and the least recently used entries go.
  grow->bytes = 250;
  int recomputed = 0;
  ASSERT_TRUE(cache
                  .GetOrCompute<Growing>("solver", "m|solver",
                                         [&]() -> DerivedCache::Computed<Growing> {
                                           ++recomputed;
                                           return std::make_pair(grow, int64_t{1});
                                         })
                  .ok());
  EXPECT_EQ(recomputed, 0);
  EXPECT_EQ(KindBytes(cache, "solver"), 250);
  EXPECT_EQ(MeshBytes(cache, "m"), cache.total_bytes());
  EXPECT_LE(cache.total_bytes(), 500);
  EXPECT_EQ(cache.total_bytes(), 450);  // x0 evicted: 250 + 2 x 100
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "m|x0", [&] { ++recomputed; return Make(0, 100); })
                  .ok());
  EXPECT_EQ(recomputed, 1) << "x0 was the least recently used and must have been evicted";
  // Growth without a hit is measured before the next eviction.
  grow->bytes = 300;
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "m|x3", [&] { return Make(3, 100); }).ok());
  EXPECT_EQ(KindBytes(cache, "solver"), 300);
  EXPECT_LE(cache.total_bytes(), 500);
  EXPECT_EQ(MeshBytes(cache, "m"), cache.total_bytes());
  // Deleting the mesh frees what the value holds now.
  grow->bytes = 320;
  const int64_t before = cache.total_bytes();
  EXPECT_EQ(cache.EraseKeysWithPrefix("m|"), before + 20);
  EXPECT_EQ(cache.total_bytes(), 0);
  EXPECT_EQ(KindBytes(cache, "solver"), 0);
}

// The real case: the server's pipeline stores a heat solver, a later request needs the
// intrinsic-Delaunay operators (a star's obtuse arms, tests/geodesic/stretched_star_test.cc),
// and the cache counts them from the next lookup on.
TEST(CachedPipelineTest, CountsTheHeatSolversOperatorsBuiltAfterItWasStored) {
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  const StarShape star = MakeStar({ico[0], ico[3], ico[4], ico[7], ico[8], ico[11]},
                                  {0.8, 1.0, 1.2, 1.4, 1.6, 1.8}, 0.45, 4);
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = PrepareMesh(star.mesh);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  MemoryMeshStore store;
  DerivedCache cache(int64_t{1} << 30);
  CachedPipeline pipeline(&store, &cache, 1);
  DistanceOptions heat;
  heat.method = DistanceMethod::kHeat;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = pipeline.Solver(*mesh, heat, {});
  ASSERT_TRUE(solver.ok()) << solver.status();
  const std::string kind(DerivedData::kSolver);
  const int64_t stored = KindBytes(cache, kind);
  EXPECT_EQ(stored, static_cast<int64_t>((*solver)->MemoryBytes()));
  ASSERT_TRUE((*solver)->Distances(star.tips).ok());
  const auto* h = dynamic_cast<const HeatDistanceSolver*>(solver->get());
  ASSERT_NE(h, nullptr);
  ASSERT_GT(h->delaunay_sources(), 0) << "the star's tips should need the fallback";
  const int64_t grown = static_cast<int64_t>((*solver)->MemoryBytes());
  ASSERT_GT(grown, stored);
  ASSERT_TRUE(pipeline.Solver(*mesh, heat, {}).ok());  // a hit
  EXPECT_EQ(KindBytes(cache, kind), grown);
  int64_t sum = 0;
  for (const CacheKindStats& k : cache.Stats()) sum += k.bytes;
  EXPECT_EQ(cache.total_bytes(), sum);
}

// The compute gate's estimate of a point-set stage grows with the point count, not only with
// the mesh: taught that 2 sources take 0.2 s, the pipeline does not start 2000 sources
// (about 200 s expected) for a request with 5 s left, and says so at once.
TEST(CachedPipelineTest, APointSetStageIsEstimatedByItsPointCount) {
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = PrepareMesh(MakeIcosphere(4));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const int nv = (*mesh)->num_vertices();
  MemoryMeshStore store;
  DerivedCache cache(int64_t{1} << 30);
  CachedPipeline pipeline(&store, &cache, 1);
  DistanceOptions heat;
  heat.method = DistanceMethod::kHeat;
  ASSERT_TRUE(pipeline.Solver(*mesh, heat, {}).ok());
  {
    const std::string kind(DerivedData::kPointDistances);
    absl::StatusOr<ComputeGate::Slot> taught =
        pipeline.gate().Acquire({}, Work{kind, 2.0 * nv});
    ASSERT_TRUE(taught.ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    taught->MarkCompleted();
  }
  std::vector<VertexId> many(2000);
  for (int i = 0; i < 2000; ++i) many[i] = i;
  StopCondition five_seconds;
  five_seconds.set_timeout(std::chrono::seconds(5));
  const auto refused = pipeline.PointDistances(*mesh, heat, many, five_seconds);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kDeadlineExceeded) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("point_distances's start"));
  // Two sources fit: about 0.2 s expected.
  EXPECT_TRUE(pipeline.PointDistances(*mesh, heat, {0, 1}, five_seconds).ok());
}

// A stage whose own value is cached does not fetch its inputs: under a budget that cannot
// keep the mesh's distance solver, asking again for an intersection configuration (or the
// point-set distances under it) that is cached computes no second solver.
TEST(CachedPipelineTest, ACachedStageDoesNotComputeItsInputsAgain) {
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = PrepareMesh(MakeIcosphere(4));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  DistanceOptions heat;
  heat.method = DistanceMethod::kHeat;
  constexpr int64_t kBudget = 1 << 20;
  {
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
        CreateDistanceSolver(*mesh, heat);
    ASSERT_TRUE(solver.ok()) << solver.status();
    ASSERT_GT(static_cast<int64_t>((*solver)->MemoryBytes()), kBudget)
        << "the test needs a solver the budget cannot keep";
  }
  MemoryMeshStore store;
  DerivedCache cache(kBudget);
  CachedPipeline pipeline(&store, &cache, 1);
  const std::vector<VertexId> points = {0, 100, 200, 300};
  const std::string solver_kind(DerivedData::kSolver);
  ASSERT_TRUE(pipeline.Ic(*mesh, heat, IcOptions{}, points, {}).ok());
  EXPECT_EQ(KindStat(cache, solver_kind, &CacheKindStats::misses, -1), 1);
  EXPECT_EQ(KindStat(cache, solver_kind, &CacheKindStats::entries, -1), 0) << "not kept";
  ASSERT_TRUE(pipeline.Ic(*mesh, heat, IcOptions{}, points, {}).ok());
  ASSERT_TRUE(pipeline.PointDistances(*mesh, heat, points, {}).ok());
  EXPECT_EQ(KindStat(cache, solver_kind, &CacheKindStats::misses, -1), 1)
      << "a cached stage computed its distance solver again";
  EXPECT_EQ(KindStat(cache, std::string(DerivedData::kIc), &CacheKindStats::hits, -1), 1);
  // Bad points are still refused before any lookup.
  EXPECT_EQ(pipeline.Ic(*mesh, heat, IcOptions{}, {0, 999999}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace fuzzygeo::server
