// The cache's abandonment and deletion rules (derived_cache.h) and the compute gate's lanes
// and admission (compute_gate.h, cached_pipeline.h), in process. Ordering comes from the
// cache's and the gate's own counters, not from sleeps; no assertion is on a duration.
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <latch>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server/cached_pipeline.h"
#include "server/compute_gate.h"
#include "server/derived_cache.h"

namespace fuzzygeo::server {
namespace {

using ::testing::HasSubstr;
using Value = std::vector<int>;
using Flight = DerivedCache::Flight;
using Clock = std::chrono::steady_clock;

DerivedCache::Computed<Value> Make(int v, int64_t bytes) {
  return std::make_pair(std::make_shared<const Value>(1, v), bytes);
}

// A computation that runs until its flight's stop fires (or `limit` checks, 1 ms apart),
// counting its checks.
std::function<DerivedCache::Computed<Value>(Flight&)> UntilStopped(std::atomic<int>* checks,
                                                                 int limit = 20000) {
  return [checks, limit](Flight& f) -> DerivedCache::Computed<Value> {
    for (int i = 0; i < limit; ++i) {
      ++*checks;
      if (absl::Status s = f.stop().Check(); !s.ok()) return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return Make(7, 10);
  };
}

void WaitFor(const std::function<bool()>& condition) {
  while (!condition()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

StopCondition Timeout(int ms) {
  StopCondition s;
  s.set_timeout(std::chrono::milliseconds(ms));
  return s;
}

int64_t Abandoned(const DerivedCache& cache, const std::string& kind) {
  for (const CacheKindStats& k : cache.Stats()) {
    if (k.kind == kind) return k.abandoned;
  }
  return -1;
}

TEST(AbandonmentTest, AComputationStopsWhenItsOnlyWaiterGivesUp) {
  DerivedCache cache(1000);
  std::atomic<int> checks{0};
  const auto r = cache.GetOrCompute<Value>("x", "m|k", UntilStopped(&checks), Timeout(30));
  // The request gets its own reason.
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDeadlineExceeded) << r.status();
  EXPECT_LT(checks.load(), 20000) << "it ran to the end";
  EXPECT_EQ(Abandoned(cache, "x"), 1);
  EXPECT_EQ(cache.total_bytes(), 0);
}

TEST(AbandonmentTest, ASharedComputationGoesOnWhileAnyWaiterRemains) {
  DerivedCache cache(1000);
  std::atomic<int> checks{0};
  absl::StatusOr<std::shared_ptr<const Value>> owner_result, waiter_result;
  std::thread owner([&] {
    // Gives up after 200 ms; the computation (600 checks) must outlive it for the waiter.
    owner_result =
        cache.GetOrCompute<Value>("x", "m|k", UntilStopped(&checks, 600), Timeout(200));
  });
  WaitFor([&] { return checks.load() > 0; });
  waiter_result = cache.GetOrCompute<Value>(
      "x", "m|k", std::function<DerivedCache::Computed<Value>()>([] { return Make(-1, 10); }));
  owner.join();
  ASSERT_TRUE(waiter_result.ok()) << waiter_result.status();
  EXPECT_EQ((**waiter_result)[0], 7);
  EXPECT_EQ(checks.load(), 600);
  EXPECT_EQ(Abandoned(cache, "x"), 0);
  EXPECT_EQ(cache.total_bytes(), 10) << "the value is cached";
}

// Work that cannot stop once started asks the flight ahead: refused when every waiter's
// deadline falls before its estimated end, started when one waiter could still use it.
TEST(AbandonmentTest, UninterruptibleWorkIsNotStartedWhenEveryWaiterWouldGiveUpFirst) {
  auto ahead = [](std::chrono::minutes work) {
    return std::function<DerivedCache::Computed<Value>(Flight&)>(
        [work](Flight& f) -> DerivedCache::Computed<Value> {
          if (absl::Status s = f.stop().CheckAhead(Clock::now() + work); !s.ok()) return s;
          return Make(3, 10);
        });
  };
  DerivedCache cache(1000);
  const StopCondition hour = Timeout(3600 * 1000);
  const auto refused =
      cache.GetOrCompute<Value>("x", "m|k", ahead(std::chrono::minutes(120)), hour);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kDeadlineExceeded) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()),
              HasSubstr("the deadline of every request waiting for this x would pass"));
  EXPECT_EQ(Abandoned(cache, "x"), 1);
  EXPECT_EQ(cache.total_bytes(), 0);
  // Within the deadline, or for a request with none, the work is done and cached.
  EXPECT_TRUE(cache.GetOrCompute<Value>("x", "m|k", ahead(std::chrono::minutes(30)), hour).ok());
  EXPECT_TRUE(
      cache.GetOrCompute<Value>("y", "m|k2", ahead(std::chrono::minutes(600)), StopCondition{})
          .ok());
  EXPECT_EQ(cache.total_bytes(), 20);
}

// With two waiters, the look ahead asks for both: a request with an hour left and one with no
// deadline; work expected to take two hours starts for the second and both get the value.
TEST(AbandonmentTest, UninterruptibleWorkStartsWhenAnyWaiterCouldUseIt) {
  DerivedCache cache(1000);
  std::atomic<bool> looked{false};
  absl::Status ahead = absl::UnknownError("not asked");
  absl::StatusOr<std::shared_ptr<const Value>> owner_result;
  std::thread owner([&] {
    owner_result = cache.GetOrCompute<Value>(
        "x", "m|k",
        std::function<DerivedCache::Computed<Value>(Flight&)>(
            [&](Flight& f) -> DerivedCache::Computed<Value> {
              WaitFor([&] {  // until the second request waits too
                for (const CacheKindStats& k : cache.Stats()) {
                  if (k.kind == "x" && k.waits == 1) return true;
                }
                return false;
              });
              ahead = f.stop().CheckAhead(Clock::now() + std::chrono::hours(2));
              looked = true;
              if (!ahead.ok()) return ahead;
              return Make(5, 10);
            }),
        Timeout(3600 * 1000));
  });
  WaitFor([&] {  // the first request's computation is in flight
    for (const CacheKindStats& k : cache.Stats()) {
      if (k.kind == "x" && k.misses == 1) return true;
    }
    return false;
  });
  const auto waiter_result = cache.GetOrCompute<Value>(
      "x", "m|k", std::function<DerivedCache::Computed<Value>()>([] { return Make(-1, 10); }));
  owner.join();
  ASSERT_TRUE(looked.load());
  EXPECT_TRUE(ahead.ok()) << ahead;
  ASSERT_TRUE(owner_result.ok()) << owner_result.status();
  ASSERT_TRUE(waiter_result.ok()) << waiter_result.status();
  EXPECT_EQ((**waiter_result)[0], 5) << "the waiter got the shared computation's value";
}

TEST(AbandonmentTest, ANearlyDoneComputationFinishesAndIsCached) {
  DerivedCache cache(1000);
  std::atomic<int> checks{0};
  const auto r = cache.GetOrCompute<Value>(
      "x", "m|k",
      std::function<DerivedCache::Computed<Value>(Flight&)>([&](Flight& f) {
        f.set_nearly_done([] { return true; });
        return UntilStopped(&checks, 100)(f);
      }),
      Timeout(20));
  EXPECT_TRUE(r.ok()) << r.status();  // its own deadline passed, but the value was finished
  EXPECT_EQ(checks.load(), 100);
  int recomputed = 0;
  ASSERT_TRUE(cache
                  .GetOrCompute<Value>("x", "m|k",
                                       std::function<DerivedCache::Computed<Value>()>([&] {
                                         ++recomputed;
                                         return Make(0, 10);
                                       }))
                  .ok());
  EXPECT_EQ(recomputed, 0) << "the finished value must have been cached";
}

TEST(AbandonmentTest, AWaiterAsksAgainWhenTheComputationStoppedForAnotherRequest) {
  DerivedCache cache(1000);
  std::latch joined(1);
  std::atomic<int> computations{0};
  std::thread owner([&] {
    // The first computation is refused for its own request (as the gate refuses a request
    // whose deadline is too short), after the second request has joined it.
    (void)cache.GetOrCompute<Value>(
        "x", "m|k", std::function<DerivedCache::Computed<Value>()>([&] {
          ++computations;
          joined.wait();
          return DerivedCache::Computed<Value>(absl::UnavailableError("server busy: test"));
        }));
  });
  WaitFor([&] { return computations.load() == 1; });
  std::thread releaser([&] {
    WaitFor([&] {
      for (const CacheKindStats& k : cache.Stats()) {
        if (k.kind == "x" && k.waits == 1) return true;
      }
      return false;
    });
    joined.count_down();
  });
  const auto r = cache.GetOrCompute<Value>(
      "x", "m|k", std::function<DerivedCache::Computed<Value>()>([&] {
        ++computations;
        return Make(5, 10);
      }));
  owner.join();
  releaser.join();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ((**r)[0], 5);
  EXPECT_EQ(computations.load(), 2);
}

TEST(DeletionTest, EraseStopsComputationsInFlightAndKeepsLaterValuesOut) {
  DerivedCache cache(1000);
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "m|a", [] { return Make(1, 100); }).ok());
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "n|a", [] { return Make(2, 50); }).ok());
  std::atomic<int> checks{0};
  absl::StatusOr<std::shared_ptr<const Value>> in_flight;
  std::thread t([&] { in_flight = cache.GetOrCompute<Value>("x", "m|b", UntilStopped(&checks)); });
  WaitFor([&] { return checks.load() > 0; });
  EXPECT_EQ(cache.EraseKeysWithPrefix("m|"), 100) << "the bytes freed";
  t.join();
  EXPECT_EQ(in_flight.status().code(), absl::StatusCode::kNotFound) << in_flight.status();
  EXPECT_THAT(std::string(in_flight.status().message()), HasSubstr("was deleted"));
  EXPECT_EQ(cache.total_bytes(), 50);
  // A request that still holds the deleted mesh computes more of it: answered, not kept.
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "m|c", [] { return Make(3, 100); }).ok());
  EXPECT_EQ(cache.total_bytes(), 50);
  // Stored again: cached again.
  cache.Revive("m|");
  ASSERT_TRUE(cache.GetOrCompute<Value>("x", "m|c", [] { return Make(3, 100); }).ok());
  EXPECT_EQ(cache.total_bytes(), 150);
}

// Teaches the gate that `kind` takes about `seconds` per unit (one completed hold).
void Teach(ComputeGate& gate, const std::string& kind, double seconds) {
  absl::StatusOr<ComputeGate::Slot> slot = gate.Acquire({}, Work{kind, 1});
  ASSERT_TRUE(slot.ok());
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  slot->MarkCompleted();
}

TEST(ComputeGateTest, AWaitThatWouldOutlastTheDeadlineIsRefusedAtOnce) {
  ComputeGate gate(1);
  Teach(gate, "heavy", 0.2);
  absl::StatusOr<ComputeGate::Slot> held = gate.Acquire({}, Work{"heavy", 10});  // ~2 s
  ASSERT_TRUE(held.ok());
  const StopCondition short_deadline = Timeout(500);
  const auto refused = gate.Acquire(short_deadline, Work{"heavy", 1});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("server busy: "));
  // Refused, not timed out: the deadline has not passed yet.
  EXPECT_TRUE(short_deadline.Check().ok());
  EXPECT_EQ(gate.stats().refused, 1);
}

// A kind whose every hold so far was stopped (abandoned spectra on a fresh server) is
// predicted from those holds: work of the same or a larger size takes at least as long per
// unit, so a request that cannot wait that long is refused; smaller work learns nothing.
TEST(ComputeGateTest, AKindThatOnlyEverStoppedIsPredictedFromItsStoppedHolds) {
  ComputeGate gate(1);
  {
    absl::StatusOr<ComputeGate::Slot> stopped = gate.Acquire({}, Work{"spectrum", 100});
    ASSERT_TRUE(stopped.ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }  // released without MarkCompleted: at least 0.2 s at size 100
  absl::StatusOr<ComputeGate::Slot> larger = gate.Acquire({}, Work{"spectrum", 1000});
  ASSERT_TRUE(larger.ok());
  EXPECT_LT(larger->ExpectedRemainingSeconds(), 0) << "no completed history";
  EXPECT_GT(larger->PredictedRemainingSeconds(), 1.0) << "at least 2 s, less the time held";
  // Waiting behind it (about 2 s) would outlast a 500 ms deadline: refused at once.
  const auto refused = gate.Acquire(Timeout(500), Work{"spectrum", 1000});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable) << refused.status();
  EXPECT_EQ(gate.stats().refused, 1);
  larger->Reset();
  absl::StatusOr<ComputeGate::Slot> smaller = gate.Acquire({}, Work{"spectrum", 50});
  ASSERT_TRUE(smaller.ok());
  EXPECT_LT(smaller->PredictedRemainingSeconds(), 0) << "a larger stopped hold bounds nothing";
  smaller->Reset();
  absl::StatusOr<ComputeGate::Slot> other = gate.Acquire({}, Work{"ic", 1000});
  ASSERT_TRUE(other.ok());
  EXPECT_LT(other->PredictedRemainingSeconds(), 0) << "another kind";
  other->Reset();
  // Once one has completed, its mean predicts (about 0 s per unit here), not the stopped hold.
  Teach(gate, "spectrum", 0);
  absl::StatusOr<ComputeGate::Slot> taught = gate.Acquire({}, Work{"spectrum", 1000});
  ASSERT_TRUE(taught.ok());
  EXPECT_GE(taught->PredictedRemainingSeconds(), 0);
  EXPECT_LT(taught->PredictedRemainingSeconds(), 1.0) << "the completed history wins";
}

TEST(ComputeGateTest, UnknownWorkIsAdmittedAndWaitsInTurn) {
  ComputeGate gate(1);
  absl::StatusOr<ComputeGate::Slot> held = gate.Acquire({}, Work{"new", 1});
  ASSERT_TRUE(held.ok());
  std::vector<int> order;
  std::mutex mu;
  std::vector<std::thread> waiters;
  for (int i = 0; i < 3; ++i) {
    WaitFor([&] { return gate.stats().queued == i; });
    waiters.emplace_back([&, i] {
      absl::StatusOr<ComputeGate::Slot> s = gate.Acquire(Timeout(60000), Work{"new", 1});
      ASSERT_TRUE(s.ok()) << s.status();
      std::lock_guard<std::mutex> lock(mu);
      order.push_back(i);
    });
  }
  WaitFor([&] { return gate.stats().queued == 3; });
  held->Reset();
  for (std::thread& t : waiters) t.join();
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2})) << "first come, first served";
  EXPECT_EQ(gate.stats().refused, 0);
}

int ThreadNice() {
  errno = 0;
  return getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
}

TEST(ComputeGateTest, ASlotHolderRunsAtTheHeavyPriorityUntilItReleases) {
  if (!ComputeGate::MayLowerHeavyPriority(7)) {
    GTEST_SKIP() << "this process may not restore a thread's priority (needs CAP_SYS_NICE or "
                    "RLIMIT_NICE 20)";
  }
  ComputeGate gate(2, 7);
  std::thread worker([&] {
    const int before = ThreadNice();
    ASSERT_LT(before, 7);
    {
      absl::StatusOr<ComputeGate::Slot> slot = gate.Acquire({}, Work{"w", 1});
      ASSERT_TRUE(slot.ok());
      EXPECT_EQ(ThreadNice(), 7);
      // A thread the holder starts inherits the priority (a kernel's helper threads).
      int child = -1;
      std::thread([&] { child = ThreadNice(); }).join();
      EXPECT_EQ(child, 7);
      // A nested slot on the same thread leaves it as it is, and so does its release.
      {
        absl::StatusOr<ComputeGate::Slot> inner = gate.Acquire({}, Work{"w", 1});
        ASSERT_TRUE(inner.ok());
        EXPECT_EQ(ThreadNice(), 7);
      }
      EXPECT_EQ(ThreadNice(), 7);
    }
    EXPECT_EQ(ThreadNice(), before);
  });
  worker.join();
  // Off (0): nothing changes.
  ComputeGate off(1, 0);
  std::thread([&] {
    const int before = ThreadNice();
    absl::StatusOr<ComputeGate::Slot> slot = off.Acquire({}, Work{"w", 1});
    ASSERT_TRUE(slot.ok());
    EXPECT_EQ(ThreadNice(), before);
  }).join();
}

TEST(ComputeGateTest, AbandonedWorkGetsItsPriorityBackBeforeItReleases) {
  if (!ComputeGate::MayLowerHeavyPriority(7)) {
    GTEST_SKIP() << "this process may not restore a thread's priority (needs CAP_SYS_NICE or "
                    "RLIMIT_NICE 20)";
  }
  ComputeGate gate(2, 7);
  std::atomic<bool> abandoned{false};
  std::thread worker([&] {
    const int before = ThreadNice();
    ASSERT_LT(before, 7);
    StopCondition wait;
    wait.set_cancel_flag(&abandoned);
    absl::StatusOr<ComputeGate::Slot> slot = gate.Acquire(wait, Work{"w", 1});
    ASSERT_TRUE(slot.ok());
    // Still wanted: the watcher leaves the low priority alone.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_EQ(ThreadNice(), 7);
    EXPECT_EQ(gate.stats().restored, 0);
    // Abandoned, the slot still held (the work has not reached its next check): the watcher
    // gives the thread its priority back.
    abandoned = true;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (ThreadNice() != before && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_EQ(ThreadNice(), before);
    EXPECT_EQ(gate.stats().restored, 1);
    EXPECT_EQ(gate.stats().busy, 1);
    slot->Reset();
    EXPECT_EQ(ThreadNice(), before);
  });
  worker.join();
  // A condition that fires after its slot was released is not acted on (the thread's tid
  // may belong to another thread by then).
  std::thread([&] {
    std::atomic<bool> later{false};
    StopCondition wait;
    wait.set_cancel_flag(&later);
    { ASSERT_TRUE(gate.Acquire(wait, Work{"w", 1}).ok()); }
    later = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_EQ(gate.stats().restored, 1);
  }).join();
}

TEST(CheapLaneTest, CheapWorkNeedsNoSlotAndLongWorkTakesOne) {
  ComputeGate gate(1);
  absl::StatusOr<ComputeGate::Slot> held = gate.Acquire({}, Work{"heavy", 1});
  ASSERT_TRUE(held.ok());
  const StopCondition request = Timeout(60000);
  {
    CheapLane lane(&gate, request, Work{"search", 1});
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(lane.stop().Check().ok());  // no CPU spent
    EXPECT_FALSE(lane.promoted());
  }
  std::atomic<bool> promoted{false};
  std::thread worker([&] {
    CheapLane lane(&gate, request, Work{"search", 1});
    // Burn the lane's CPU budget, then check: the check waits for the held slot.
    const double budget_end = 2 * kCheapLaneCpuSeconds;
    timespec t0{}, t{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    volatile double x = 0;
    do {
      for (int i = 0; i < 100000; ++i) x = x + 1e-9 * i;
      ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    } while ((t.tv_sec - t0.tv_sec) + 1e-9 * (t.tv_nsec - t0.tv_nsec) < budget_end);
    EXPECT_TRUE(lane.stop().Check().ok());
    promoted = lane.promoted();
  });
  WaitFor([&] { return gate.stats().queued == 1; });  // the lane queues behind the holder
  held->Reset();
  worker.join();
  EXPECT_TRUE(promoted.load());
}

}  // namespace
}  // namespace fuzzygeo::server
