#include "core/features/heat_kernel_signature.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>
#include <vector>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "tests/spectral/spectrum_test_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

using testing::Spectrum;

class HksTest : public ::testing::Test {
 protected:
  static std::shared_ptr<const LaplaceBeltramiSpectrum> Ellipsoid() {
    static const auto s = Spectrum(MakeEllipsoid(3, 2.0, 1.0, 0.7));
    return s;
  }
};

TEST_F(HksTest, IsTheTruncatedEigenSum) {
  const auto s = Ellipsoid();
  const double t = 0.05;
  absl::StatusOr<Eigen::VectorXd> hks = HeatKernelSignature(*s, t);
  ASSERT_TRUE(hks.ok()) << hks.status();
  ASSERT_EQ(hks->size(), s->mesh_data().num_vertices());
  for (int v : {0, 17, 300, 641}) {
    double sum = 0;
    for (int i = 0; i < s->num_eigenpairs(); ++i) {
      sum += std::exp(-s->eigenvalues()[i] * t) * std::pow(s->eigenvectors()(v, i), 2);
    }
    EXPECT_NEAR((*hks)[v], sum, 1e-12 * sum);
  }
}

TEST_F(HksTest, SeveralTimesAreColumnsOfSingleTimes) {
  const auto s = Ellipsoid();
  const std::vector<double> times = {0.01, 0.1, 1.0};
  absl::StatusOr<Eigen::MatrixXd> all = HeatKernelSignature(*s, times);
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->cols(), 3);
  for (int j = 0; j < 3; ++j) {
    const Eigen::VectorXd one = *HeatKernelSignature(*s, times[j]);
    EXPECT_LT((all->col(j) - one).cwiseAbs().maxCoeff(), 1e-12 * one.maxCoeff());
  }
}

TEST_F(HksTest, TendsToOneAtLargeTimeAndDecreasesInTime) {
  // At unit area the constant mode is phi_1 = 1, so HKS(x, t) -> 1 as t -> infinity, and
  // every term decays, so HKS(x, .) is decreasing.
  const auto s = Ellipsoid();
  const Eigen::VectorXd late = *HeatKernelSignature(*s, 100 / s->eigenvalues()[1]);
  EXPECT_LT((late.array() - 1).abs().maxCoeff(), 1e-9);
  const Eigen::MatrixXd h = *HeatKernelSignature(*s, std::vector<double>{0.01, 0.02, 0.05, 0.2});
  for (int j = 1; j < h.cols(); ++j) EXPECT_TRUE((h.col(j).array() < h.col(j - 1).array()).all());
}

TEST_F(HksTest, IsInvariantUnderRigidMotionAndScale) {
  Mesh m = MakeEllipsoid(3, 2.0, 1.0, 0.7);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Mesh moved = m;
  moved.vertices = (2.5 * moved.vertices * r.transpose()).rowwise() + Eigen::RowVector3d(4, -1, 2);
  const auto a = Ellipsoid();
  const auto b = Spectrum(moved);
  const double t = *HksTime(*a);
  const Eigen::VectorXd ha = *HeatKernelSignature(*a, t);
  const Eigen::VectorXd hb = *HeatKernelSignature(*b, *HksTime(*b));
  EXPECT_NEAR(*HksTime(*b), t, 1e-9 * t);
  EXPECT_LT((ha - hb).cwiseAbs().maxCoeff(), 1e-7 * ha.maxCoeff());
}

TEST_F(HksTest, DefaultTimeAndSog09Range) {
  const auto s = Ellipsoid();
  const Eigen::VectorXd& lambda = s->eigenvalues();
  EXPECT_DOUBLE_EQ(*HksTime(*s), kDefaultHksTimeFactor / lambda[1]);
  EXPECT_DOUBLE_EQ(*HksTime(*s, 3.0), 3.0 / lambda[1]);
  const std::vector<double> t = *LogSpacedHksTimes(*s, 5);
  ASSERT_EQ(t.size(), 5u);
  EXPECT_NEAR(t.front(), 4 * std::numbers::ln10 / lambda[lambda.size() - 1], 1e-12);
  EXPECT_NEAR(t.back(), 4 * std::numbers::ln10 / lambda[1], 1e-12);
  for (int j = 1; j < 5; ++j) {
    EXPECT_GT(t[j], t[j - 1]);
    EXPECT_NEAR(t[j] / t[j - 1], t[1] / t[0], 1e-9);
  }
  EXPECT_NEAR(HksTruncationWeight(*s, 0.1), std::exp(-lambda[lambda.size() - 1] * 0.1), 1e-15);
}

TEST_F(HksTest, RejectsBadTimesNamingTheEntry) {
  const auto s = Ellipsoid();
  for (double t : {0.0, -1.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
    auto h = HeatKernelSignature(*s, t);
    EXPECT_EQ(h.status().code(), absl::StatusCode::kInvalidArgument) << t;
    EXPECT_THAT(h.status().message(), HasSubstr("t = "));
  }
  auto h = HeatKernelSignature(*s, std::vector<double>{0.1, -2});
  EXPECT_THAT(h.status().message(), HasSubstr("times[1] = -2"));
  EXPECT_EQ(HeatKernelSignature(*s, std::vector<double>{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(HksTime(*s, 0).status().message(), HasSubstr("time_factor = 0"));
  EXPECT_EQ(LogSpacedHksTimes(*s, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(HksTest, ConcurrentQueriesOnOneSpectrumAgree) {
  const auto s = Ellipsoid();
  const Eigen::VectorXd want = *HeatKernelSignature(*s, 0.1);
  std::vector<Eigen::VectorXd> got(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      for (int r = 0; r < 20; ++r) got[i] = *HeatKernelSignature(*s, 0.1);
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& g : got) EXPECT_EQ(g, want);
}

}  // namespace
}  // namespace fuzzygeo
