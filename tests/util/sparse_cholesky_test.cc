#include "core/util/sparse_cholesky.h"

#include <SuiteSparse_config.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <ostream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/operators.h"

namespace fuzzygeo {

// For test names and messages: the backend's name, not its bytes.
void PrintTo(CholeskyBackend backend, std::ostream* os) { *os << CholeskyBackendName(backend); }

namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// M + L on a sphere: symmetric positive definite, with the pattern of the mesh's edges.
Eigen::SparseMatrix<double> SphereMatrix(double t) {
  auto data = PrepareMesh(MakeIcosphere(3));
  EXPECT_TRUE(data.ok());
  const Eigen::SparseMatrix<double> L = CotanLaplacian((*data)->mesh, (*data)->topology);
  Eigen::SparseMatrix<double> M(L.rows(), L.cols());
  M.setIdentity();
  return M + t * L;
}

// A known solution: #rows x k, entries uniform in [-1, 1], from a fixed seed.
Eigen::MatrixXd KnownSolution(int rows, int k, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd x(rows, k);
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < rows; ++i) x(i, j) = u(rng);
  }
  return x;
}

// Solves A X = A X_true and checks X against X_true and the residual against B. A's condition
// number here is about 100 (M + t L on a 642-vertex sphere), so both bounds leave a margin of
// 100x or more over double rounding.
void ExpectSolves(const SparseCholesky& factor, const Eigen::SparseMatrix<double>& A, int k,
                  uint32_t seed) {
  const Eigen::MatrixXd x_true = KnownSolution(static_cast<int>(A.rows()), k, seed);
  const Eigen::MatrixXd b = A * x_true;
  const Eigen::MatrixXd x = factor.Solve(b);
  ASSERT_EQ(x.rows(), A.rows());
  ASSERT_EQ(x.cols(), k);
  EXPECT_LT((x - x_true).norm() / x_true.norm(), 1e-10) << k << " right-hand sides";
  EXPECT_LT((A * x - b).norm() / b.norm(), 1e-12) << k << " right-hand sides";
}

class SparseCholeskySolveTest : public ::testing::TestWithParam<CholeskyBackend> {};

TEST_P(SparseCholeskySolveTest, SolvesMatchAKnownSolution) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(0.5);
  auto factor = SparseCholesky::Factor(a, GetParam());
  ASSERT_TRUE(factor.ok()) << factor.status();
  EXPECT_EQ((*factor)->backend(), GetParam());
  EXPECT_EQ((*factor)->rows(), a.rows());
  // One column, a few, and a batch as the heat method solves them (CHOLMOD's supernodal
  // kernels take a different path for many columns).
  for (int k : {1, 3, 8, 32}) ExpectSolves(**factor, a, k, 100 + k);
}

// The workspace kept between calls is reused, not stale: a second solve into the same output
// (same shape, then another shape) gives the second system's answer.
TEST_P(SparseCholeskySolveTest, RepeatedSolvesIntoOneOutputStayAccurate) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(2.0);
  auto factor = SparseCholesky::Factor(a, GetParam());
  ASSERT_TRUE(factor.ok()) << factor.status();
  Eigen::MatrixXd x;
  for (const auto& [k, seed] : std::vector<std::pair<int, uint32_t>>{{4, 1}, {4, 2}, {2, 3}}) {
    const Eigen::MatrixXd x_true = KnownSolution(static_cast<int>(a.rows()), k, seed);
    (*factor)->Solve(a * x_true, &x);
    ASSERT_EQ(x.cols(), k);
    EXPECT_LT((x - x_true).norm() / x_true.norm(), 1e-10) << "seed " << seed;
  }
}

// Two factors sharing one symbolic analysis each solve their own matrix (A = M + 0.5 L and
// B = M + 2 L differ enough that solving with the other's numbers would be far off).
TEST_P(SparseCholeskySolveTest, FactorsSharingAnAnalysisSolveTheirOwnMatrix) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(0.5), b = SphereMatrix(2.0);
  auto shared = SparseCholesky::FactorSamePattern(a, b, GetParam());
  ASSERT_TRUE(shared.ok()) << shared.status();
  for (int k : {1, 8}) {
    ExpectSolves(*shared->first, a, k, 200 + k);
    ExpectSolves(*shared->second, b, k, 300 + k);
  }
}

// Solve is thread-safe: four threads solving at once against one factor all get their own
// system's answer.
TEST_P(SparseCholeskySolveTest, ConcurrentSolvesShareOneFactor) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(1.0);
  auto factor = SparseCholesky::Factor(a, GetParam());
  ASSERT_TRUE(factor.ok()) << factor.status();
  std::vector<double> worst(4, 0.0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      Eigen::MatrixXd x;
      for (int r = 0; r < 20; ++r) {
        const Eigen::MatrixXd x_true =
            KnownSolution(static_cast<int>(a.rows()), 1 + t, 1000 * t + r);
        (*factor)->Solve(a * x_true, &x);
        worst[t] = std::max(worst[t], (x - x_true).norm() / x_true.norm());
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < 4; ++t) EXPECT_LT(worst[t], 1e-10) << "thread " << t;
}

TEST_P(SparseCholeskySolveTest, ANonPositiveDefiniteMatrixIsRefused) {
  // kCholmod and kCholmodSimplicial factor this matrix as a simplicial LDL', which succeeds
  // with negative pivots (they are found by looking at D); the supernodal kind fails in its
  // first block's dpotrf.
  const Eigen::SparseMatrix<double> negative = -SphereMatrix(0.5);
  auto factor = SparseCholesky::Factor(negative, GetParam());
  EXPECT_EQ(factor.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(factor.status().message()), HasSubstr("not positive definite"));
}

INSTANTIATE_TEST_SUITE_P(Backends, SparseCholeskySolveTest,
                         ::testing::Values(CholeskyBackend::kCholmod,
                                           CholeskyBackend::kCholmodSimplicial,
                                           CholeskyBackend::kCholmodSupernodal,
                                           CholeskyBackend::kEigenLdlt),
                         [](const auto& info) {
                           switch (info.param) {
                             case CholeskyBackend::kCholmod:
                               return "Cholmod";
                             case CholeskyBackend::kCholmodSimplicial:
                               return "CholmodSimplicial";
                             case CholeskyBackend::kCholmodSupernodal:
                               return "CholmodSupernodal";
                             case CholeskyBackend::kEigenLdlt:
                               break;
                           }
                           return "EigenLdlt";
                         });

// Regression (fuzzers, UBSan): a factor copied from a shared analysis sized itself from
// cholmod_common::lnz, which is -1 there; the cache then saw a nonsense size.
TEST(SparseCholeskyTest, FactorsSharingAnAnalysisReportTheirRealSize) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(0.5), b = SphereMatrix(2.0);
  auto alone = SparseCholesky::Factor(a, CholeskyBackend::kCholmod);
  ASSERT_TRUE(alone.ok()) << alone.status();
  auto shared = SparseCholesky::FactorSamePattern(a, b, CholeskyBackend::kCholmod);
  ASSERT_TRUE(shared.ok()) << shared.status();
  const size_t bytes = (*alone)->MemoryBytes();
  // L has at least the lower triangle of A, and (with a fill-reducing ordering on a 642-vertex
  // sphere) far less than a dense triangle.
  EXPECT_GE(bytes, static_cast<size_t>(a.nonZeros() / 2) * sizeof(double));
  EXPECT_LT(bytes, static_cast<size_t>(a.rows()) * a.rows() * sizeof(double) / 2);
  for (const auto* f : {shared->first.get(), shared->second.get()}) {
    EXPECT_GE(f->MemoryBytes(), bytes / 2);
    EXPECT_LE(f->MemoryBytes(), bytes * 2);
  }
}

// CHOLMOD's numeric phase cannot stop once started: it asks its condition ahead, with its
// estimated end, and is not started when the condition would have stopped by then.
TEST(SparseCholeskyTest, TheNumericPhaseIsNotStartedWhenTheStopWouldComeFirst) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(0.5);
  const StopCondition::Clock::time_point before = StopCondition::Clock::now();
  std::vector<StopCondition::Clock::time_point> asked;
  StopCondition refusing;
  refusing.set_stopped_by_callback([&](StopCondition::Clock::time_point t) {
    asked.push_back(t);
    return true;
  });
  auto refused = SparseCholesky::Factor(a, CholeskyBackend::kCholmod, refusing);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kDeadlineExceeded) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()),
              HasSubstr("(stopped in the sparse Cholesky factorisation, before its numeric phase"));
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_GE(asked[0], before) << "the estimated end lies ahead";

  // A condition that would not stop changes nothing: the same solutions to the bit.
  StopCondition accepting;
  accepting.set_stopped_by_callback([](StopCondition::Clock::time_point) { return false; });
  auto checked = SparseCholesky::Factor(a, CholeskyBackend::kCholmod, accepting);
  auto plain = SparseCholesky::Factor(a, CholeskyBackend::kCholmod);
  ASSERT_TRUE(checked.ok()) << checked.status();
  ASSERT_TRUE(plain.ok()) << plain.status();
  const Eigen::MatrixXd b = KnownSolution(static_cast<int>(a.rows()), 3, 7);
  EXPECT_EQ((*checked)->Solve(b), (*plain)->Solve(b));

  // Two factorisations sharing an analysis: the first one's refusal ends the call.
  asked.clear();
  auto shared = SparseCholesky::FactorSamePattern(a, SphereMatrix(2.0), CholeskyBackend::kCholmod,
                                                  refusing);
  EXPECT_EQ(shared.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_EQ(asked.size(), 1u) << "the first refusal ends both";
}

// The flags of the mapping that holds `address`, from /proc/self/smaps ("" if none).
std::string MappingFlags(const void* address) {
  std::ifstream smaps("/proc/self/smaps");
  const auto a = reinterpret_cast<uintptr_t>(address);
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    uintptr_t begin = 0, end = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> begin >> dash >> end && dash == '-') {
      inside = begin <= a && a < end;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line;
    }
  }
  return "";
}

// CHOLMOD allocates through SuiteSparse_config; once a factorisation has run, a large block
// it allocates is advised huge pages ("hg" among its mapping's flags).
TEST(SparseCholeskyTest, CholmodsLargeArraysAreAdvisedHugePages) {
  if (!std::ifstream("/sys/kernel/mm/transparent_hugepage/enabled")) {
    GTEST_SKIP() << "this kernel has no transparent huge pages";
  }
  Eigen::SparseMatrix<double> a(3, 3);
  a.setIdentity();
  ASSERT_TRUE(SparseCholesky::Factor(a, CholeskyBackend::kCholmod).ok());
  constexpr size_t kBytes = size_t{32} << 20;
  char* large = static_cast<char*>(SuiteSparse_config.malloc_func(kBytes));
  ASSERT_NE(large, nullptr);
  const std::string flags = MappingFlags(large + kBytes / 2);
  SuiteSparse_config.free_func(large);
  EXPECT_THAT(flags, HasSubstr(" hg")) << flags;
  // The same block from plain malloc carries no such advice: the flag is CHOLMOD's doing.
  char* plain = static_cast<char*>(std::malloc(kBytes));
  ASSERT_NE(plain, nullptr);
  const std::string plain_flags = MappingFlags(plain + kBytes / 2);
  std::free(plain);
  EXPECT_THAT(plain_flags, Not(HasSubstr(" hg"))) << plain_flags;
}

// 1e-4 I + L on an n x n grid: positive definite, factored supernodally by CHOLMOD.
Eigen::SparseMatrix<double> ShiftedGridLaplacian(int n) {
  auto data = PrepareMesh(MakeGrid(n, n, 1.0, 1.0));
  EXPECT_TRUE(data.ok()) << data.status();
  const Eigen::SparseMatrix<double> L = CotanLaplacian((*data)->mesh, (*data)->topology);
  Eigen::SparseMatrix<double> a(L.rows(), L.cols());
  a.setIdentity();
  return a * 1e-4 + L;
}

// The threads of this process (the Threads: line of /proc/self/status).
int ProcessThreads() {
  int n = 0;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("Threads:", 0) == 0) n = std::atoi(line.c_str() + 8);
  }
  return n;
}

// CHOLMOD's supernodal factorisation has OpenMP loops; libgomp would keep a thread team per
// calling thread, so a server whose calls run on many threads grew a team thread for each.
// Factoring from a new thread (not the first to use CHOLMOD in the process) starts none.
TEST(SparseCholeskyTest, TheSupernodalFactorisationStartsNoThreads) {
  const Eigen::SparseMatrix<double> a = ShiftedGridLaplacian(100);
  int before = 0, after = 0;
  bool ok = false;
  std::thread([&] {
    before = ProcessThreads();
    ok = SparseCholesky::Factor(a, CholeskyBackend::kCholmod).ok();
    after = ProcessThreads();
  }).join();
  ASSERT_TRUE(ok);
  EXPECT_EQ(after, before);
}

// A supernodal factorisation (a 40,000-vertex grid: CHOLMOD's choice at this size) checks
// its stop inside the numeric phase: a stop that fires at its first check there stops it with
// the stage named, and one that never fires leaves the factor as it was, to the bit.
TEST(SparseCholeskyTest, TheSupernodalNumericPhaseStopsAtItsSupernodes) {
  const Eigen::SparseMatrix<double> a = ShiftedGridLaplacian(200);
  // Fires at the first check inside the numeric phase (before it come the checks before and
  // after the analysis and the look ahead's).
  int checks = 0;
  StopCondition stop;
  stop.set_checkpoint([&]() -> absl::Status {
    return ++checks > 3 ? absl::CancelledError("test stop") : absl::OkStatus();
  });
  auto stopped = SparseCholesky::Factor(a, CholeskyBackend::kCholmod, stop);
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kCancelled) << stopped.status();
  EXPECT_THAT(std::string(stopped.status().message()),
              HasSubstr("test stop (stopped in the sparse Cholesky factorisation, in its numeric "
                        "phase (supernode check 1))"));
  EXPECT_EQ(checks, 4);

  int passed = 0;
  StopCondition counting;
  counting.set_checkpoint([&] {
    ++passed;
    return absl::OkStatus();
  });
  auto checked = SparseCholesky::Factor(a, CholeskyBackend::kCholmod, counting);
  auto plain = SparseCholesky::Factor(a, CholeskyBackend::kCholmod);
  ASSERT_TRUE(checked.ok()) << checked.status();
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_GT(passed, 3) << "no check inside the numeric phase";
  const Eigen::MatrixXd b = KnownSolution(static_cast<int>(a.rows()), 2, 11);
  EXPECT_EQ((*checked)->Solve(b), (*plain)->Solve(b));
  // The factorisation after a stop is not disturbed (the stop belongs to its thread's call).
  ExpectSolves(**plain, a, 1, 12);
}

// kCholmod's size rule: simplicial up to kCholmodSimplicialMaxRows rows (a 642-vertex sphere),
// CHOLMOD's own choice above it (supernodal on a 10,000-vertex grid); the forced kinds are
// what they say, and a simplicial factor of the sphere is smaller than a supernodal one.
TEST(SparseCholeskyTest, SmallMatricesAreFactoredSimpliciallyLargeOnesSupernodally) {
  const Eigen::SparseMatrix<double> sphere = SphereMatrix(0.5);
  ASSERT_LE(sphere.rows(), kCholmodSimplicialMaxRows);
  auto by_rule = SparseCholesky::Factor(sphere, CholeskyBackend::kCholmod);
  auto simplicial = SparseCholesky::Factor(sphere, CholeskyBackend::kCholmodSimplicial);
  auto supernodal = SparseCholesky::Factor(sphere, CholeskyBackend::kCholmodSupernodal);
  ASSERT_TRUE(by_rule.ok() && simplicial.ok() && supernodal.ok());
  EXPECT_FALSE((*by_rule)->supernodal());
  EXPECT_FALSE((*simplicial)->supernodal());
  EXPECT_TRUE((*supernodal)->supernodal());
  EXPECT_LT((*simplicial)->MemoryBytes(), (*supernodal)->MemoryBytes());
  auto shared = SparseCholesky::FactorSamePattern(sphere, SphereMatrix(2.0),
                                                  CholeskyBackend::kCholmod);
  ASSERT_TRUE(shared.ok());
  EXPECT_FALSE(shared->first->supernodal());
  EXPECT_FALSE(shared->second->supernodal());

  const Eigen::SparseMatrix<double> grid = ShiftedGridLaplacian(100);
  ASSERT_GT(grid.rows(), kCholmodSimplicialMaxRows);
  auto large = SparseCholesky::Factor(grid, CholeskyBackend::kCholmod);
  ASSERT_TRUE(large.ok());
  EXPECT_TRUE((*large)->supernodal());
  auto forced = SparseCholesky::Factor(grid, CholeskyBackend::kCholmodSimplicial);
  ASSERT_TRUE(forced.ok());
  EXPECT_FALSE((*forced)->supernodal());
  ExpectSolves(**forced, grid, 2, 21);
}

}  // namespace
}  // namespace fuzzygeo
