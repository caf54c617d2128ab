#include "core/features/hks_descriptor.h"

#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/features/heat_kernel_signature.h"
#include "core/mesh/generators.h"
#include "tests/spectral/spectrum_test_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using testing::Spectrum;

// x -> -x is a symmetry of the ellipsoid: the mirrored vertex of v.
int Mirror(const Mesh& m, int v) {
  int best = 0;
  double best_d = 1e300;
  for (int u = 0; u < m.num_vertices(); ++u) {
    const double d = (m.vertices.row(u) - Eigen::RowVector3d(-m.vertices(v, 0), m.vertices(v, 1),
                                                             m.vertices(v, 2)))
                         .squaredNorm();
    if (d < best_d) best_d = d, best = u;
  }
  return best;
}

TEST(HksDescriptorTest, TimesAreLogSpacedOverLambda2) {
  auto s = Spectrum(MakeEllipsoid(3, 2.0, 1.0, 0.8), 40);
  HksDescriptorOptions o;
  o.num_times = 5;
  o.min_time_factor = 0.5;
  o.max_time_factor = 8.0;
  const std::vector<double> t = *HksDescriptorTimes(*s, o);
  ASSERT_EQ(t.size(), 5u);
  const double l2 = s->eigenvalues()[1];
  EXPECT_NEAR(t.front(), 0.5 / l2, 1e-12 / l2);
  EXPECT_NEAR(t.back(), 8.0 / l2, 1e-12 / l2);
  for (int j = 1; j < 5; ++j) EXPECT_NEAR(t[j] / t[j - 1], 2.0, 1e-12);
}

TEST(HksDescriptorTest, IsTheLogOfTheScaledSignature) {
  auto s = Spectrum(MakeEllipsoid(3, 2.0, 1.0, 0.8), 40);
  const std::vector<VertexId> pts = {0, 11, 300};
  const Eigen::MatrixXd d = *HksDescriptors(*s, pts);
  const std::vector<double> times = *HksDescriptorTimes(*s);
  for (size_t j = 0; j < times.size(); ++j) {
    const Eigen::VectorXd hks = *HeatKernelSignature(*s, times[j]);
    const double trace = (-s->eigenvalues().array() * times[j]).exp().sum();
    for (size_t i = 0; i < pts.size(); ++i) {
      EXPECT_NEAR(d(i, j), std::log(hks[pts[i]] / trace), 1e-12);
    }
  }
}

TEST(HksDescriptorTest, InvariantToScaleAndRigidMotionAndSymmetry) {
  const Mesh a = MakeEllipsoid(3, 2.0, 1.0, 0.8);
  Mesh b = a;
  Eigen::Matrix3d rot;
  rot << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  for (int v = 0; v < b.num_vertices(); ++v) {
    b.vertices.row(v) = 3.0 * (rot * a.vertices.row(v).transpose()).transpose() +
                        Eigen::RowVector3d(1, 2, 3);
  }
  auto sa = Spectrum(a, 40), sb = Spectrum(b, 40);
  const std::vector<VertexId> pts = {0, 17, 250, 600};
  std::vector<VertexId> mirrored;
  for (VertexId v : pts) mirrored.push_back(Mirror(a, v));
  const Eigen::MatrixXd da = *HksDescriptors(*sa, pts), db = *HksDescriptors(*sb, pts);
  const Eigen::MatrixXd dm = *HksDescriptors(*sa, mirrored);
  const Eigen::MatrixXd cross = HksDescriptorDistances(da, db);
  const Eigen::MatrixXd self = HksDescriptorDistances(da, da);
  const Eigen::MatrixXd sym = HksDescriptorDistances(da, dm);
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_LT(cross(i, i), 1e-6);
    EXPECT_EQ(self(i, i), 0.0);
    EXPECT_LT(sym(i, i), 1e-3);  // up to the mesh's own asymmetry
    for (size_t j = 0; j < pts.size(); ++j) {
      EXPECT_EQ(self(i, j), self(j, i));
      if (i != j) {
        EXPECT_GT(self(i, j), 10 * sym(i, i));
      }
    }
  }
}

TEST(HksDescriptorTest, RejectsBadOptions) {
  auto s = Spectrum(MakeEllipsoid(2, 2.0, 1.0, 0.8), 20);
  HksDescriptorOptions o;
  o.num_times = 0;
  EXPECT_THAT(HksDescriptors(*s, {0}, o).status().message(), HasSubstr("num_times = 0"));
  o = {};
  o.min_time_factor = -1;
  EXPECT_THAT(HksDescriptors(*s, {0}, o).status().message(), HasSubstr("min_time_factor = -1"));
  o = {};
  o.max_time_factor = 0.1;
  EXPECT_THAT(HksDescriptors(*s, {0}, o).status().message(), HasSubstr("max_time_factor = 0.1"));
  EXPECT_FALSE(HksDescriptors(*s, {100000}).ok());
}

}  // namespace
}  // namespace fuzzygeo
