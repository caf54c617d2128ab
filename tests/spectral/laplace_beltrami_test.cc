#include "core/spectral/laplace_beltrami.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "tests/spectral/spectrum_test_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

using testing::Prepare;
using testing::Spectrum;

// Neumann eigenvalues of the W x H rectangle, pi^2 (a^2 / W^2 + b^2 / H^2), ascending.
std::vector<double> RectangleEigenvalues(double w, double h, int count) {
  std::vector<double> v;
  for (int a = 0; a < 40; ++a) {
    for (int b = 0; b < 40; ++b) {
      v.push_back(std::numbers::pi * std::numbers::pi * (a * a / (w * w) + b * b / (h * h)));
    }
  }
  std::sort(v.begin(), v.end());
  v.resize(count);
  return v;
}

// Largest relative error of eigenvalues 2..count (in the mesh's own units) on an nx x ny grid.
double RectangleError(int nx, int ny, double w, double h, int count) {
  SpectrumOptions o;
  o.num_eigenpairs = count;
  auto s = Spectrum(Prepare(MakeGrid(nx, ny, w, h)), o);
  const std::vector<double> exact = RectangleEigenvalues(w, h, count);
  double worst = 0;
  for (int i = 1; i < count; ++i) {
    const double mesh_units = s->eigenvalues()[i] / s->surface_area();
    worst = std::max(worst, std::abs(mesh_units - exact[i]) / exact[i]);
  }
  return worst;
}

// The golden-ratio side keeps every eigenvalue simple (no a/W = b/H coincidences among the
// first 16), so Lanczos has no exact multiplicity to stumble on.
constexpr double kWidth = 1.0;
constexpr double kHeight = 0.6180339887;

TEST(LaplaceBeltramiTest, FlatRectangleMatchesNeumannEigenvaluesWithinHalfAPercent) {
  // h = 1/80: the cotangent FEM with lumped mass is second order, error ~ lambda h^2.
  const double fine = RectangleError(80, 50, kWidth, kHeight, 16);
  EXPECT_LT(fine, 0.005);
  const double coarse = RectangleError(40, 25, kWidth, kHeight, 16);
  // Halving h divides the error by about 4.
  EXPECT_GT(coarse / fine, 3.0) << "coarse " << coarse << " fine " << fine;
  std::printf(
      "rectangle: max relative error of lambda_2..16 %.3g%% (h = 1/40) -> %.3g%% "
      "(h = 1/80)\n",
      100 * coarse, 100 * fine);
}

TEST(LaplaceBeltramiTest, SphereRecoversRepeatedEigenvaluesAndMatchesSphericalHarmonics) {
  // Unit-area sphere: lambda = 4 pi l (l + 1) with multiplicity 2 l + 1. The icosphere keeps
  // the l = 1 triple and the l = 2 quintuple exact, which Lanczos alone can lose copies of;
  // the inertia count and deflation must deliver all nine.
  auto data = Prepare(MakeIcosphere(4));
  for (int k : {9, 10, 20, 26}) {
    SpectrumOptions o;
    o.num_eigenpairs = k;
    auto s = Spectrum(data, o);
    ASSERT_NE(s, nullptr);
    EXPECT_GE(s->stats().eigenvalues_below, 9) << "k = " << k;
    const Eigen::VectorXd& lambda = s->eigenvalues();
    EXPECT_NEAR(lambda[0], 0, 1e-8);
    for (int i = 1; i < 9; ++i) {
      const int l = i < 4 ? 1 : 2;
      const double exact = 4 * std::numbers::pi * l * (l + 1);
      EXPECT_NEAR(lambda[i] / exact, 1, 0.005) << "k = " << k << ", i = " << i;
    }
  }
}

TEST(LaplaceBeltramiTest, EigenvectorsAreMassOrthonormalAtUnitAreaAndResidualsSmall) {
  auto data = Prepare(MakeEllipsoid(4, 2.0, 1.0, 0.7));
  SpectrumOptions o;
  o.num_eigenpairs = 50;
  auto s = Spectrum(data, o);
  ASSERT_NE(s, nullptr);
  const Eigen::MatrixXd& phi = s->eigenvectors();
  const Eigen::VectorXd mass = data->vertex_areas / s->surface_area();
  const Eigen::MatrixXd gram = phi.transpose() * mass.asDiagonal() * phi;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff(),
            1e-8);
  EXPECT_NEAR(s->surface_area(), data->stats.surface_area, 1e-9);
  // The constant mode is 1 everywhere at unit area (sign fixed positive).
  EXPECT_LT((phi.col(0).array() - 1).abs().maxCoeff(), 1e-6);
  EXPECT_EQ(s->num_eigenpairs(), 50);
  EXPECT_LT(s->stats().max_residual, 1e-8);
  EXPECT_EQ(s->stats().eigenvalues_below, 50);
  for (int i = 1; i < 50; ++i) EXPECT_GE(s->eigenvalues()[i], s->eigenvalues()[i - 1]);
  EXPECT_GE(s->MemoryBytes(), static_cast<size_t>(phi.size() * sizeof(double)));
}

TEST(LaplaceBeltramiTest, UnitAreaEigenvaluesAreScaleInvariantAndBackendsAgree) {
  Mesh m = MakeEllipsoid(3, 2.0, 1.0, 0.7);
  Mesh big = m;
  big.vertices *= 3.0;
  SpectrumOptions o;
  o.num_eigenpairs = 20;
  auto a = Spectrum(Prepare(m), o);
  auto b = Spectrum(Prepare(big), o);
  o.backend = CholeskyBackend::kEigenLdlt;
  auto c = Spectrum(Prepare(m), o);
  ASSERT_TRUE(a && b && c);
  EXPECT_NEAR(b->surface_area() / a->surface_area(), 9.0, 1e-9);
  for (int i = 1; i < 20; ++i) {
    EXPECT_NEAR(b->eigenvalues()[i] / a->eigenvalues()[i], 1, 1e-9) << i;
    EXPECT_NEAR(c->eigenvalues()[i] / a->eigenvalues()[i], 1, 1e-9) << i;
  }
}

TEST(LaplaceBeltramiTest, RejectsBadOptionsNamingTheField) {
  auto data = Prepare(MakeIcosphere(2));
  auto expect = [&](SpectrumOptions o, const char* text) {
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
        LaplaceBeltramiSpectrum::Compute(data, o);
    ASSERT_FALSE(s.ok()) << text;
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(s.status().message(), HasSubstr(text));
  };
  SpectrumOptions o;
  o.num_eigenpairs = 1;
  expect(o, "num_eigenpairs = 1");
  o = {};
  o.shift = 0;
  expect(o, "shift = 0");
  o = {};
  o.lanczos_vectors = 21;  // must exceed k + 1 = 21
  expect(o, "lanczos_vectors = 21");
  o = {};
  o.max_restarts = 0;
  expect(o, "max_restarts = 0");
  o = {};
  o.tolerance = -1;
  expect(o, "tolerance = -1");
  o = {};
  o.max_residual = 0;
  expect(o, "max_residual = 0");
  EXPECT_EQ(LaplaceBeltramiSpectrum::Compute(nullptr, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(LaplaceBeltramiTest, TooFewVerticesAndDisconnectedMeshesAreFailedPrecondition) {
  SpectrumOptions o;
  o.num_eigenpairs = 200;
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
      LaplaceBeltramiSpectrum::Compute(Prepare(MakeIcosphere(2)), o);  // 162 vertices
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.status().message(), HasSubstr("needs at least 202 vertices"));

  Mesh b = MakeIcosphere(2);
  b.vertices.col(0).array() += 5;
  s = LaplaceBeltramiSpectrum::Compute(Prepare(ConcatenateMeshes({MakeIcosphere(2), b})), {});
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.status().message(), HasSubstr("2 components"));
}

TEST(LaplaceBeltramiTest, NonConvergenceAndLargeResidualsAreErrorsNotGarbage) {
  auto data = Prepare(MakeEllipsoid(3, 2.0, 1.0, 0.7));
  SpectrumOptions o;
  o.num_eigenpairs = 40;
  o.lanczos_vectors = 43;  // a tiny basis: needs many restarts
  o.max_restarts = 1;
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
      LaplaceBeltramiSpectrum::Compute(data, o);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(s.status().message(), HasSubstr("did not converge"));

  o = {};
  o.max_residual = 1e-300;
  s = LaplaceBeltramiSpectrum::Compute(data, o);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(s.status().message(), HasSubstr("residual"));
}

TEST(LaplaceBeltramiTest, IsolatedVertexGetsZeroEntriesAndDoesNotBreakTheSolve) {
  Mesh m = MakeEllipsoid(3, 2.0, 1.0, 0.7);
  const int nv = m.num_vertices();
  m.vertices.conservativeResize(nv + 1, 3);
  m.vertices.row(nv) << 10, 10, 10;
  auto s = Spectrum(Prepare(std::move(m)));
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->eigenvectors().rows(), nv + 1);
  EXPECT_EQ(s->eigenvectors().row(nv).cwiseAbs().maxCoeff(), 0);
}

// What cannot stop once started is asked about ahead (StopCondition::CheckAhead): the
// factorisation with its estimated end, each Lanczos application with Spectra's longest
// unchecked stretch so far, which is never zero once two applications have run (there is an
// orthogonalisation between them). A look ahead that does not fire changes nothing.
TEST(LaplaceBeltramiTest, LooksAheadBeforeUninterruptibleWorkAndChangesNothing) {
  auto data = Prepare(MakeIcosphere(4));
  std::vector<StopCondition::Clock::duration> ahead;
  StopCondition watching;
  watching.set_stopped_by_callback([&](StopCondition::Clock::time_point t) {
    ahead.push_back(t - StopCondition::Clock::now());
    return false;
  });
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> watched =
      LaplaceBeltramiSpectrum::Compute(data, SpectrumOptions{}, watching);
  ASSERT_TRUE(watched.ok()) << watched.status();
  const auto plain = Spectrum(data, SpectrumOptions{});
  EXPECT_EQ((*watched)->eigenvalues(), plain->eigenvalues());
  EXPECT_EQ((*watched)->eigenvectors(), plain->eigenvectors());
  // One look before the factorisation and one per application.
  ASSERT_GT(ahead.size(), 2u);
  EXPECT_GT(*std::max_element(ahead.begin() + 1, ahead.end()), StopCondition::Clock::duration(0));
  // Even the first application, before any stretch of this run was measured, looks ahead:
  // by the restarts measured earlier in the process or, before any, an assumed cost per unit
  // of n ncv^2. With 300 Lanczos vectors that is ~70 ms here, far more than the time between
  // the application's clock reading and this callback (ASan under a parallel ctest took
  // 2 ms once); the run is stopped at that first look, so no Lanczos work is done.
  SpectrumOptions wide;
  wide.lanczos_vectors = 300;
  std::vector<StopCondition::Clock::duration> first;
  StopCondition stopping_at_first;
  stopping_at_first.set_stopped_by_callback([&](StopCondition::Clock::time_point t) {
    first.push_back(t - StopCondition::Clock::now());
    return first.size() >= 2;  // [0] the factorisation's look, [1] the first application's
  });
  EXPECT_FALSE(LaplaceBeltramiSpectrum::Compute(data, wide, stopping_at_first).ok());
  ASSERT_EQ(first.size(), 2u);
  EXPECT_GT(first[1], StopCondition::Clock::duration(0));

  // A condition that would stop before any unchecked stretch ends stops the spectrum there.
  StopCondition refusing;
  refusing.set_stopped_by_callback([](StopCondition::Clock::time_point) { return true; });
  const absl::Status refused =
      LaplaceBeltramiSpectrum::Compute(data, SpectrumOptions{}, refusing).status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kDeadlineExceeded) << refused;
}

TEST(LaplaceBeltramiTest, CacheKeyDistinguishesOptions) {
  SpectrumOptions a, b;
  b.num_eigenpairs = 30;
  EXPECT_NE(a.CacheKey(), b.CacheKey());
  EXPECT_EQ(a.CacheKey(), SpectrumOptions{}.CacheKey());
}

}  // namespace
}  // namespace fuzzygeo
