// StopCondition::CheckAhead: work that cannot stop once started is refused when the
// condition would stop before its estimated end. The clock is only compared with deadlines
// set an hour away, so nothing here depends on how fast the machine is.
#include "core/util/stop_condition.h"

#include <atomic>
#include <chrono>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using Clock = StopCondition::Clock;
using std::chrono::hours;
using std::chrono::minutes;

TEST(StopConditionTest, CheckAheadRefusesWorkThatWouldEndAfterTheDeadline) {
  StopCondition stop;
  stop.set_deadline(Clock::now() + hours(1), "the test's deadline");
  EXPECT_TRUE(stop.Check().ok());
  EXPECT_TRUE(stop.CheckAhead(Clock::now() + minutes(59)).ok());
  const absl::Status late = stop.CheckAhead(Clock::now() + minutes(61));
  EXPECT_EQ(late.code(), absl::StatusCode::kDeadlineExceeded) << late;
  EXPECT_THAT(std::string(late.message()),
              HasSubstr("the test's deadline would pass before the computation finished"));
  EXPECT_TRUE(stop.WillHaveStoppedBy(Clock::now() + minutes(61)));
  EXPECT_FALSE(stop.WillHaveStoppedBy(Clock::now() + minutes(59)));
}

TEST(StopConditionTest, WithoutADeadlineNothingIsForeseen) {
  std::atomic<bool> cancelled{false};
  StopCondition stop;
  stop.set_cancel_flag(&cancelled);
  EXPECT_TRUE(stop.CheckAhead(Clock::time_point::max()).ok());
  // A cancellation is Check()'s, now, whatever the estimate.
  cancelled = true;
  EXPECT_EQ(stop.CheckAhead(Clock::now()).code(), absl::StatusCode::kCancelled);
}

TEST(StopConditionTest, TheStoppedByCallbackIsAskedWithTheEstimatedEnd) {
  const Clock::time_point limit = Clock::now() + hours(1);
  Clock::time_point asked{};
  StopCondition stop;
  stop.set_stopped_by_callback(
      [&](Clock::time_point t) {
        asked = t;
        return t > limit;
      },
      "every waiter's deadline would pass first");
  const Clock::time_point soon = Clock::now() + minutes(1);
  EXPECT_TRUE(stop.CheckAhead(soon).ok());
  EXPECT_EQ(asked, soon);
  EXPECT_TRUE(stop.Check().ok()) << "Check() does not look ahead";
  const absl::Status s = stop.CheckAhead(limit + minutes(1));
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded) << s;
  EXPECT_EQ(s.message(), "every waiter's deadline would pass first");
  EXPECT_TRUE(stop.active());
}

// A condition derived by AlsoStoppedBy keeps looking ahead.
TEST(StopConditionTest, AlsoStoppedByKeepsTheDeadline) {
  std::atomic<bool> failed{false};
  StopCondition base;
  base.set_deadline(Clock::now() + hours(1));
  const StopCondition derived = base.AlsoStoppedBy(&failed, "the other side failed");
  EXPECT_TRUE(derived.CheckAhead(Clock::now() + minutes(1)).ok());
  EXPECT_EQ(derived.CheckAhead(Clock::now() + hours(2)).code(),
            absl::StatusCode::kDeadlineExceeded);
  failed = true;
  EXPECT_EQ(derived.CheckAhead(Clock::now()).code(), absl::StatusCode::kCancelled);
}

}  // namespace
}  // namespace fuzzygeo
