// Every long kernel checks its stop condition (core/util/stop_condition.h): with a condition
// that never fires, results are bit-identical to an unchecked run; with one that fires at the
// k-th check, for every k, the kernel returns at once with that status and names the stage.
#include <atomic>
#include <functional>
#include <memory>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/features/feature_points.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/intersection_configuration.h"
#include "core/match/dense_match.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/pipeline/derived_data.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

// A stop condition that counts its checks and fires (Cancelled) at check number fire_at
// (0-based), or never when fire_at < 0.
class CountingStop {
 public:
  explicit CountingStop(int64_t fire_at = -1) : fire_at_(fire_at) {
    stop_.set_cancel_callback(
        [this] {
          const int64_t k = checks_.fetch_add(1);
          return fire_at_ >= 0 && k >= fire_at_;
        },
        "test stop");
  }
  const StopCondition& stop() const { return stop_; }
  int64_t checks() const { return checks_.load(); }

 private:
  int64_t fire_at_;
  std::atomic<int64_t> checks_{0};
  StopCondition stop_;
};

// Runs `work` once under a stop that never fires to count its checks (at least
// `min_checks`), then under one that fires at each check in turn (all of them, or a spread of
// 12): each run must return Cancelled naming a stage ("stopped in ...").
void ExpectStopsAtEveryCheck(const std::function<absl::Status(const StopCondition&)>& work,
                             int64_t min_checks) {
  CountingStop counting;
  ASSERT_TRUE(work(counting.stop()).ok());
  const int64_t n = counting.checks();
  EXPECT_GE(n, min_checks);
  std::vector<int64_t> at;
  for (int64_t k = 0; k < n; ++k) {
    if (n <= 12 || k % (n / 12) == 0 || k == n - 1) at.push_back(k);
  }
  for (int64_t k : at) {
    CountingStop firing(k);
    const absl::Status s = work(firing.stop());
    EXPECT_EQ(s.code(), absl::StatusCode::kCancelled) << "fired at check " << k << " of " << n;
    EXPECT_THAT(std::string(s.message()), HasSubstr("test stop")) << k;
    EXPECT_THAT(std::string(s.message()), HasSubstr("(stopped in ")) << k;
    // The kernel returned at the check that fired: none after it.
    EXPECT_EQ(firing.checks(), k + 1) << "checks after the stop fired, at " << k;
  }
}

class CancellationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mesh_ = new std::shared_ptr<const MeshData>(*PrepareMesh(MakeIcosphere(5)));  // 20480 faces
  }
  static void TearDownTestSuite() { delete mesh_; }
  static const std::shared_ptr<const MeshData>& mesh() { return *mesh_; }
  static std::vector<VertexId> Sources(int n) {
    std::vector<VertexId> s;
    for (int i = 0; i < n; ++i) s.push_back(i * 97 % mesh()->num_vertices());
    return s;
  }

 private:
  static std::shared_ptr<const MeshData>* mesh_;
};
std::shared_ptr<const MeshData>* CancellationTest::mesh_ = nullptr;

TEST_F(CancellationTest, PrepareMesh) {
  const Mesh m = MakeTorus(1.0, 0.3, 40, 20);
  const auto plain = *PrepareMesh(m);
  CountingStop counting;
  const auto checked = *PrepareMesh(m, counting.stop());
  EXPECT_EQ(checked->id, plain->id);
  EXPECT_TRUE(checked->vertex_areas == plain->vertex_areas);
  ExpectStopsAtEveryCheck([&](const StopCondition& s) { return PrepareMesh(m, s).status(); }, 3);
}

TEST_F(CancellationTest, HeatMethodPrecomputationAndBatches) {
  DistanceOptions o;  // heat, batches of 32
  const auto plain = *CreateDistanceSolver(mesh(), o);
  CountingStop counting;
  const auto checked = *CreateDistanceSolver(mesh(), o, nullptr, counting.stop());
  ExpectStopsAtEveryCheck(
      [&](const StopCondition& s) { return CreateDistanceSolver(mesh(), o, nullptr, s).status(); },
      3);
  const std::vector<VertexId> sources = Sources(70);  // three batches
  const Eigen::MatrixXd expected = *plain->Distances(sources);
  CountingStop never;
  const Eigen::MatrixXd got = *checked->Distances(sources, never.stop());
  EXPECT_TRUE(got == expected) << "a check changed the distances";
  // Per batch: before it, after each solve, and in the gradient pass over 20480 faces.
  EXPECT_GE(never.checks(), 3 * 4);
  ExpectStopsAtEveryCheck(
      [&](const StopCondition& s) { return plain->Distances(sources, s).status(); }, 12);
}

TEST_F(CancellationTest, DijkstraChecksPerSource) {
  DistanceOptions o;
  o.method = DistanceMethod::kDijkstra;
  const auto solver = *CreateDistanceSolver(mesh(), o);
  const std::vector<VertexId> sources = Sources(5);
  CountingStop never;
  EXPECT_TRUE(*solver->Distances(sources, never.stop()) == *solver->Distances(sources));
  EXPECT_EQ(never.checks(), 5);
  ExpectStopsAtEveryCheck([&](const StopCondition& s) { return solver->Distances(sources, s).status(); },
                          5);
}

TEST_F(CancellationTest, SpectrumChecksEveryLanczosStep) {
  SpectrumOptions o;
  o.num_eigenpairs = 12;
  const auto plain = *LaplaceBeltramiSpectrum::Compute(mesh(), o);
  CountingStop never;
  const auto checked = *LaplaceBeltramiSpectrum::Compute(mesh(), o, never.stop());
  EXPECT_TRUE(checked->eigenvalues() == plain->eigenvalues());
  EXPECT_TRUE(checked->eigenvectors() == plain->eigenvectors());
  // Every operator application is a check, besides the stages around them.
  EXPECT_GT(never.checks(), plain->stats().operator_applications);
  ExpectStopsAtEveryCheck(
      [&](const StopCondition& s) { return LaplaceBeltramiSpectrum::Compute(mesh(), o, s).status(); },
      plain->stats().operator_applications);
  // The checks come in order: the set-up, the factorisation's (its supernodes too), then
  // Spectra's; the first that stops inside Lanczos follows one inside the factorisation.
  bool factorisation = false, lanczos = false;
  for (int64_t k = 0; k < never.checks() && !lanczos; ++k) {
    CountingStop firing(k);
    const std::string m(
        LaplaceBeltramiSpectrum::Compute(mesh(), o, firing.stop()).status().message());
    factorisation |= m.find("in its numeric phase (supernode check") != std::string::npos;
    lanczos = m.find("Lanczos") != std::string::npos;
    if (lanczos) {
      EXPECT_TRUE(factorisation) << "no stop inside the numeric factorisation";
    }
  }
  EXPECT_TRUE(lanczos);
}

// MatchShapes' dense stage, per mesh: the proxy (farthest-point samples of the 10242-vertex
// sphere, every 64 samples), its preparation, spectrum and distance solver.
TEST_F(CancellationTest, DenseMapPreparation) {
  const auto plain = *PrepareDenseMatchMesh(mesh());
  ASSERT_FALSE(plain->proxy.identity);
  CountingStop never;
  const auto checked = *PrepareDenseMatchMesh(mesh(), {}, never.stop());
  EXPECT_TRUE(checked->proxy.to_full == plain->proxy.to_full);
  EXPECT_TRUE(checked->spectrum->eigenvectors() == plain->spectrum->eigenvectors());
  EXPECT_GE(never.checks(), 3000 / 64);
  ExpectStopsAtEveryCheck(
      [&](const StopCondition& s) { return PrepareDenseMatchMesh(mesh(), {}, s).status(); },
      3000 / 64);
}

TEST_F(CancellationTest, IntersectionConfigurationChecksPerBlock) {
  const auto solver = *CreateDistanceSolver(mesh(), DistanceOptions());
  const auto d = *ComputePointSetDistances(*solver, Sources(6));
  for (double p : {1.0, 4.0, std::numeric_limits<double>::infinity()}) {
    IcOptions o;
    o.p = p;
    o.block_vertices = 1000;  // 11 blocks
    const IntersectionConfiguration plain = *ComputeIntersectionConfiguration(*mesh(), d, o);
    CountingStop never;
    const IntersectionConfiguration checked =
        *ComputeIntersectionConfiguration(*mesh(), d, o, never.stop());
    EXPECT_TRUE(checked.matrix == plain.matrix) << p;
    EXPECT_EQ(never.checks(), 11) << p;
    ExpectStopsAtEveryCheck(
        [&](const StopCondition& s) {
          return ComputeIntersectionConfiguration(*mesh(), d, o, s).status();
        },
        11);
  }
}

TEST_F(CancellationTest, FuzzyGeodesicSumAndFeaturePoints) {
  const auto solver = *CreateDistanceSolver(mesh(), DistanceOptions());
  const auto d = *ComputePointSetDistances(*solver, Sources(8));
  CountingStop never;
  EXPECT_TRUE(*FuzzyGeodesicSum(d, 0.3, never.stop()) == FuzzyGeodesicSum(d, 0.3));
  ExpectStopsAtEveryCheck(
      [&](const StopCondition& s) { return FuzzyGeodesicSum(d, 0.3, s).status(); }, 8);

  const auto spectrum = *LaplaceBeltramiSpectrum::Compute(mesh());
  FeatureOptions fo;
  fo.count = 4;
  fo.min_separation = 0.05;  // one distance solve per chosen point
  const FeaturePoints plain = *DetectFeaturePoints(*spectrum, fo, solver.get());
  CountingStop counting;
  const FeaturePoints checked =
      *DetectFeaturePoints(*spectrum, fo, solver.get(), counting.stop());
  EXPECT_EQ(checked.vertices, plain.vertices);
  ExpectStopsAtEveryCheck(
      [&](const StopCondition& s) {
        return DetectFeaturePoints(*spectrum, fo, solver.get(), s).status();
      },
      2 + static_cast<int64_t>(plain.vertices.size()));
}

// The pipeline hands the caller's stop condition to the kernels (InMemoryDerivedData runs
// computations under it).
TEST_F(CancellationTest, DerivedDataPassesTheStopToTheKernels) {
  InMemoryDerivedData data;
  CountingStop never;
  ASSERT_TRUE(data.Ic(mesh(), DistanceOptions(), IcOptions(), Sources(5), never.stop()).ok());
  // Memo checks alone would be one per stage (solver, distances, IC); the kernels add theirs.
  EXPECT_GT(never.checks(), 10);
  InMemoryDerivedData fresh;
  CountingStop firing(2);  // inside the heat method's precomputation
  const absl::Status s =
      fresh.Ic(mesh(), DistanceOptions(), IcOptions(), Sources(5), firing.stop()).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(fresh.computations(), 0) << "a stopped stage must not be memoised";
}

}  // namespace
}  // namespace fuzzygeo
