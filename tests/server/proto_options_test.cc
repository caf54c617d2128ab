// The wire's unset fields take core's defaults (server/proto_options.h): a scoring request takes
// a default-constructed ScoringOptions' (the cross-validated defaults), an IC request IcOptions'
// own (the paper's Definition 4.2), and a field that is set overrides only itself.
#include <gtest/gtest.h>

#include "server/proto_options.h"

namespace fuzzygeo::server {
namespace {

constexpr int kMaxEigenpairs = 300;

TEST(ProtoOptionsTest, AnUnsetScoringRequestGetsScoringOptionsDefaults) {
  const absl::StatusOr<ScoringOptions> o = FromProto(v1::ScoringOptions(), kMaxEigenpairs);
  ASSERT_TRUE(o.ok()) << o.status();
  const ScoringOptions defaults;
  EXPECT_EQ(o->CacheKey(), defaults.CacheKey());
  EXPECT_EQ(o->ic.CacheKey(), defaults.ic.CacheKey());
  EXPECT_EQ(o->distance.CacheKey(), defaults.distance.CacheKey());
  // The scoring defaults are not the IC's own (which are the paper's), so the test above can
  // tell whether the scoring path reads them.
  EXPECT_NE(defaults.ic.CacheKey(), IcOptions().CacheKey());
}

TEST(ProtoOptionsTest, TheEigenpairLimitBindsTheHksTermOnlyWhenItIsOn) {
  const int small = HksDescriptorOptions().num_eigenpairs - 1;
  EXPECT_TRUE(FromProto(v1::ScoringOptions(), small).ok());  // hks_weight 0: unused
  v1::ScoringOptions on;
  on.set_hks_weight(0.1);
  const absl::StatusOr<ScoringOptions> o = FromProto(on, small);
  EXPECT_EQ(o.status().code(), absl::StatusCode::kResourceExhausted) << o.status();
  EXPECT_NE(o.status().message().find("scoring.hks.num_eigenpairs"), std::string::npos)
      << o.status();
}

TEST(ProtoOptionsTest, AnUnsetIcRequestGetsIcOptionsDefaults) {
  const absl::StatusOr<IcOptions> ic = FromProto(v1::IcOptions());
  ASSERT_TRUE(ic.ok()) << ic.status();
  EXPECT_EQ(ic->CacheKey(), IcOptions().CacheKey());
}

TEST(ProtoOptionsTest, AFieldThatIsSetOverridesOnlyItself) {
  const ScoringOptions defaults;
  v1::ScoringOptions p;
  p.mutable_ic()->set_p_norm(defaults.ic.p + 1);
  p.mutable_distance()->set_method(v1::DISTANCE_METHOD_DIJKSTRA);
  const absl::StatusOr<ScoringOptions> o = FromProto(p, kMaxEigenpairs);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->ic.p, defaults.ic.p + 1);
  EXPECT_EQ(o->ic.sigma.kind, defaults.ic.sigma.kind);
  EXPECT_EQ(o->ic.sigma.value, defaults.ic.sigma.value);
  EXPECT_EQ(o->ic.normalization, defaults.ic.normalization);
  EXPECT_EQ(o->ic.weighting, defaults.ic.weighting);
  EXPECT_EQ(o->distance.method, DistanceMethod::kDijkstra);
  // An unset sigma in a fully spelled request still takes the scoring default.
  p.mutable_ic()->mutable_sigma()->set_fraction_of_diameter(0.3);
  const absl::StatusOr<ScoringOptions> q = FromProto(p, kMaxEigenpairs);
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->ic.sigma.value, 0.3);
  EXPECT_EQ(q->ic.normalization, defaults.ic.normalization);
}

}  // namespace
}  // namespace fuzzygeo::server
