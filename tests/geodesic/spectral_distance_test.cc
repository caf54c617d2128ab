#include "core/geodesic/spectral_distance.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "tests/spectral/spectrum_test_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using testing::Prepare;

// An elongated ellipsoid (no repeated eigenvalues among the first few) and its spectrum.
class SpectralDistanceTest : public ::testing::Test {
 protected:
  static constexpr int kEigenpairs = 60;
  static std::shared_ptr<const LaplaceBeltramiSpectrum> Spectrum() {
    static const std::shared_ptr<const LaplaceBeltramiSpectrum> s = [] {
      SpectrumOptions o;
      o.num_eigenpairs = kEigenpairs;
      return *LaplaceBeltramiSpectrum::Compute(Prepare(MakeEllipsoid(4, 3.0, 1.0, 0.7)), o);
    }();
    return s;
  }
  static std::shared_ptr<const DistanceSolver> Solver(DistanceMethod method, int k = kEigenpairs,
                                                      double time_factor = 0.1) {
    DistanceOptions o;
    o.method = method;
    o.spectral_eigenpairs = k;
    o.diffusion_time_factor = time_factor;
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> s =
        CreateDistanceSolver(Spectrum()->mesh_data_ptr(), o, Spectrum());
    EXPECT_TRUE(s.ok()) << s.status();
    return *s;
  }
  // Sample vertices, fixed seed.
  static std::vector<VertexId> Samples(int n) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> pick(0, Spectrum()->mesh_data().num_vertices() - 1);
    std::vector<VertexId> v(n);
    for (VertexId& x : v) x = pick(rng);
    return v;
  }
};

TEST_F(SpectralDistanceTest, BothAreMetricsOnSamples) {
  const std::vector<VertexId> pts = Samples(40);
  for (DistanceMethod method : {DistanceMethod::kBiharmonic, DistanceMethod::kDiffusion}) {
    SCOPED_TRACE(DistanceMethodName(method));
    const Eigen::MatrixXd d = *Solver(method)->Distances(pts);
    const double scale = d.maxCoeff();
    ASSERT_GT(scale, 0);
    for (size_t i = 0; i < pts.size(); ++i) {
      EXPECT_EQ(d(pts[i], i), 0.0);  // zero on the diagonal, exactly
      for (size_t j = 0; j < pts.size(); ++j) {
        EXPECT_EQ(d(pts[j], i), d(pts[i], j));  // symmetric, bitwise
        EXPECT_GE(d(pts[j], i), 0.0);
        for (size_t k = 0; k < pts.size(); ++k) {  // triangle inequality
          EXPECT_LE(d(pts[k], i), d(pts[j], i) + d(pts[k], j) + 1e-12 * scale);
        }
      }
    }
  }
}

TEST_F(SpectralDistanceTest, DiffusionMatchesItsSpectralDefinition) {
  const auto& s = *Spectrum();
  const std::vector<VertexId> pts = Samples(5);
  for (double factor : {0.05, 0.5, 2.0}) {
    auto solver = Solver(DistanceMethod::kDiffusion, kEigenpairs, factor);
    const double t = factor / s.eigenvalues()[1];
    EXPECT_DOUBLE_EQ(static_cast<const SpectralDistanceSolver&>(*solver).diffusion_time(), t);
    const Eigen::MatrixXd d = *solver->Distances(pts);
    for (size_t j = 0; j < pts.size(); ++j) {
      for (int x = 0; x < s.mesh_data().num_vertices(); x += 97) {
        // d_t(x, y)^2 = sum_i exp(-2 lambda_i t) (phi_i(x) - phi_i(y))^2, at unit area, times A.
        double sum = 0;
        for (int i = 0; i < s.num_eigenpairs(); ++i) {
          const double diff = s.eigenvectors()(x, i) - s.eigenvectors()(pts[j], i);
          sum += std::exp(-2 * s.eigenvalues()[i] * t) * diff * diff;
        }
        EXPECT_NEAR(d(x, j), std::sqrt(s.surface_area() * sum), 1e-12 * d.maxCoeff());
      }
    }
  }
}

TEST_F(SpectralDistanceTest, BiharmonicMatchesItsSpectralDefinitionInLengthUnits) {
  const auto& s = *Spectrum();
  const std::vector<VertexId> pts = Samples(3);
  const Eigen::MatrixXd d = *Solver(DistanceMethod::kBiharmonic)->Distances(pts);
  // In the mesh's units: phi = phi^ / sqrt(A), lambda = lambda^ / A.
  const double a = s.surface_area();
  for (size_t j = 0; j < pts.size(); ++j) {
    for (int x = 0; x < s.mesh_data().num_vertices(); x += 101) {
      double sum = 0;
      for (int i = 1; i < s.num_eigenpairs(); ++i) {
        const double diff =
            (s.eigenvectors()(x, i) - s.eigenvectors()(pts[j], i)) / std::sqrt(a);
        const double lambda = s.eigenvalues()[i] / a;
        sum += diff * diff / (lambda * lambda);
      }
      EXPECT_NEAR(d(x, j), std::sqrt(sum), 1e-10 * d.maxCoeff());
    }
  }
}

// Biharmonic distance is "nearly geodesic at mid range" (Lipman et al.): on a sphere it must
// grow with the great-circle distance (it is a function of the angle only, by symmetry).
TEST(SpectralDistanceSphereTest, BiharmonicGrowsWithTheGeodesicDistance) {
  const double r = 1.5;
  std::shared_ptr<const MeshData> data = Prepare(MakeIcosphere(4, r));
  DistanceOptions o;
  o.method = DistanceMethod::kBiharmonic;
  o.spectral_eigenpairs = 50;
  auto solver = *CreateDistanceSolver(data, o);
  const Eigen::VectorXd d = solver->Distances({0})->col(0);
  const Eigen::Vector3d s = data->mesh.vertices.row(0).normalized();
  std::vector<std::pair<double, double>> by_angle;
  for (int v = 0; v < data->num_vertices(); ++v) {
    const Eigen::Vector3d p = data->mesh.vertices.row(v).normalized();
    by_angle.emplace_back(std::atan2(s.cross(p).norm(), s.dot(p)), d[v]);
  }
  std::sort(by_angle.begin(), by_angle.end());
  // Monotone up to the truncation's ripple: compare points 0.3 rad apart.
  for (size_t i = 0, j = 0; i < by_angle.size(); ++i) {
    while (j < by_angle.size() && by_angle[j].first < by_angle[i].first + 0.3) ++j;
    if (j < by_angle.size()) {
      EXPECT_LT(by_angle[i].second, by_angle[j].second);
    }
  }
}

TEST(SpectralDistanceSphereTest, BiharmonicScalesLikeALength) {
  DistanceOptions o;
  o.method = DistanceMethod::kBiharmonic;
  o.spectral_eigenpairs = 20;
  const std::vector<VertexId> pts = {0, 5, 77};
  const Eigen::MatrixXd d1 =
      *(*CreateDistanceSolver(Prepare(MakeIcosphere(3, 1.0)), o))->Distances(pts);
  const Eigen::MatrixXd d3 =
      *(*CreateDistanceSolver(Prepare(MakeIcosphere(3, 3.0)), o))->Distances(pts);
  EXPECT_LT((d3 - 3.0 * d1).cwiseAbs().maxCoeff(), 1e-6 * d3.maxCoeff());
}

TEST_F(SpectralDistanceTest, RejectsBadOptions) {
  DistanceOptions o;
  o.method = DistanceMethod::kBiharmonic;
  o.spectral_eigenpairs = kEigenpairs + 1;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> s =
      CreateDistanceSolver(Spectrum()->mesh_data_ptr(), o, Spectrum());
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("spectral_eigenpairs = 61"));
  o.spectral_eigenpairs = 1;
  EXPECT_FALSE(CreateDistanceSolver(Spectrum()->mesh_data_ptr(), o, Spectrum()).ok());
  o.method = DistanceMethod::kDiffusion;
  o.spectral_eigenpairs = 10;
  o.diffusion_time_factor = -1;
  s = CreateDistanceSolver(Spectrum()->mesh_data_ptr(), o, Spectrum());
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("diffusion_time_factor = -1"));
  o.diffusion_time_factor = 0.1;
  s = CreateDistanceSolver(Prepare(MakeIcosphere(1)), o, Spectrum());
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("another mesh"));
}

TEST(SpectralDistanceNamesTest, ParseAndCacheKeys) {
  EXPECT_EQ(*ParseDistanceMethod("Biharmonic"), DistanceMethod::kBiharmonic);
  EXPECT_EQ(*ParseDistanceMethod("diffusion"), DistanceMethod::kDiffusion);
  DistanceOptions o;
  o.method = DistanceMethod::kDiffusion;
  o.diffusion_time_factor = 0.5;
  o.spectral_eigenpairs = 80;
  EXPECT_EQ(o.CacheKey(), "diffusion:k=80:t=0.5");
  o.method = DistanceMethod::kBiharmonic;
  EXPECT_EQ(o.CacheKey(), "biharmonic:k=80");
  EXPECT_TRUE(IsSpectralDistance(DistanceMethod::kBiharmonic));
  EXPECT_FALSE(IsSpectralDistance(DistanceMethod::kHeat));
}

}  // namespace
}  // namespace fuzzygeo
