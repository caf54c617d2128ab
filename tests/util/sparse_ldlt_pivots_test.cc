#include "core/util/sparse_ldlt_pivots.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/operators.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using SparseMatrix = Eigen::SparseMatrix<double>;

// L - mu M on an icosphere (lumped mass), stored as its lower triangle like the spectrum's.
SparseMatrix ShiftedSphereLaplacian(int subdivisions, double mu) {
  auto data = PrepareMesh(MakeIcosphere(subdivisions));
  EXPECT_TRUE(data.ok());
  SparseMatrix A = CotanLaplacian((*data)->mesh, (*data)->topology);
  for (int i = 0; i < A.rows(); ++i) A.coeffRef(i, i) -= mu * (*data)->vertex_areas[i];
  return SparseMatrix(A.triangularView<Eigen::Lower>());
}

// A random sparse symmetric indefinite matrix: a ring with random chords, diagonal of both
// signs, strong enough that no pivot comes near zero in the natural order.
SparseMatrix RandomIndefinite(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, (i % 3 == 0 ? -8.0 : 8.0) + u(rng));
    const int j = (i + 1) % n;
    t.emplace_back(std::max(i, j), std::min(i, j), u(rng));
    const int k = pick(rng);
    if (k != i) t.emplace_back(std::max(i, k), std::min(i, k), u(rng));
  }
  SparseMatrix A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

std::vector<int> ShuffledOrdering(int n, uint32_t seed) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  return order;
}

// The reference: Eigen's SimplicialLDLT, handed the upper triangle of P A P^T as it is (the
// up-looking algorithm visits each column's entries in storage order, so the same input is
// what makes the comparison exact).
Eigen::VectorXd EigenPivots(const SparseMatrix& A, const std::vector<int>& ordering) {
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> P(A.rows());
  for (int k = 0; k < static_cast<int>(ordering.size()); ++k) P.indices()[ordering[k]] = k;
  SparseMatrix upper(A.rows(), A.cols());
  upper.selfadjointView<Eigen::Upper>() = A.selfadjointView<Eigen::Lower>().twistedBy(P);
  upper.makeCompressed();
  Eigen::SimplicialLDLT<SparseMatrix, Eigen::Upper, Eigen::NaturalOrdering<int>> ldlt(upper);
  EXPECT_EQ(ldlt.info(), Eigen::Success);
  return ldlt.vectorD();
}

TEST(SparseLdltPivotsTest, AreEigensSimplicialLdltPivotsToTheBit) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const SparseMatrix A = RandomIndefinite(300, seed);
    const std::vector<int> ordering = ShuffledOrdering(300, seed + 10);
    absl::StatusOr<Eigen::VectorXd> d = SparseLdltPivots(A, ordering);
    ASSERT_TRUE(d.ok()) << d.status();
    const Eigen::VectorXd reference = EigenPivots(A, ordering);
    ASSERT_EQ(d->size(), reference.size());
    EXPECT_EQ(*d, reference) << "seed " << seed << ", largest difference "
                                 << (*d - reference).cwiseAbs().maxCoeff();
  }
}

// Sylvester's law of inertia against a dense eigensolver, in three orderings (AMD, the
// identity, a shuffle): the count of negative pivots never depends on the ordering.
TEST(SparseLdltPivotsTest, CountsTheNegativeEigenvalues) {
  const SparseMatrix A = RandomIndefinite(200, 7);
  const Eigen::MatrixXd dense = SparseMatrix(A.selfadjointView<Eigen::Lower>()).toDense();
  const Eigen::VectorXd eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense).eigenvalues();
  const int negative = static_cast<int>((eigenvalues.array() < 0).count());
  ASSERT_GT(negative, 20);
  ASSERT_LT(negative, 180);
  std::vector<int> identity(200);
  std::iota(identity.begin(), identity.end(), 0);
  for (const std::vector<int>& ordering :
       {std::vector<int>{}, identity, ShuffledOrdering(200, 3)}) {
    absl::StatusOr<int> count = CountNegativeEigenvalues(A, ordering);
    ASSERT_TRUE(count.ok()) << count.status();
    EXPECT_EQ(*count, negative) << ordering.size() << "-entry ordering";
  }
}

// The unit sphere's Laplace-Beltrami eigenvalues are l(l+1) with multiplicity 2l+1, so
// (l+1)^2 of them lie below a shift between l(l+1) and (l+1)(l+2). The icosphere's stiffness
// is the sphere's (area about 4 pi, so the lumped-mass shift is the same mu).
TEST(SparseLdltPivotsTest, CountsTheSpheresEigenvaluesBelowAShift) {
  const std::vector<std::pair<double, int>> shifts = {{1.0, 1}, {4.0, 4}, {9.0, 9}, {15.0, 16}};
  for (const auto& [mu, below] : shifts) {
    absl::StatusOr<int> count = CountNegativeEigenvalues(ShiftedSphereLaplacian(4, mu), {});
    ASSERT_TRUE(count.ok()) << count.status();
    EXPECT_EQ(*count, below) << "mu = " << mu;
  }
}

TEST(SparseLdltPivotsTest, StopsBetweenRowsWithTheStageNamed) {
  // 10242 vertices: a few million multiply-adds, so the numeric pass checks more than once.
  const SparseMatrix A = ShiftedSphereLaplacian(5, 4.0);
  int checks = 0;
  StopCondition counting;
  counting.set_checkpoint([&] {
    ++checks;
    return absl::OkStatus();
  });
  absl::StatusOr<int> unstopped = CountNegativeEigenvalues(A, {}, counting);
  ASSERT_TRUE(unstopped.ok()) << unstopped.status();
  EXPECT_EQ(*unstopped, 4);
  ASSERT_GE(checks, 3) << "the ordering check and at least two in the passes";
  // Fail the last check: the work before it ran, the status is the stop's.
  int seen = 0;
  const int last = checks;
  StopCondition stop;
  stop.set_checkpoint([&]() -> absl::Status {
    return ++seen == last ? absl::DeadlineExceededError("the deadline") : absl::OkStatus();
  });
  absl::StatusOr<int> stopped = CountNegativeEigenvalues(A, {}, stop);
  ASSERT_FALSE(stopped.ok());
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_THAT(stopped.status().message(), HasSubstr("LDL^T"));
}

TEST(SparseLdltPivotsTest, RefusesABadOrderingAndReportsAZeroPivot) {
  const SparseMatrix A = RandomIndefinite(10, 1);
  absl::StatusOr<int> short_ordering = CountNegativeEigenvalues(A, std::vector<int>{0, 1, 2});
  EXPECT_EQ(short_ordering.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(short_ordering.status().message(), HasSubstr("3 entries for a matrix of 10 rows"));
  std::vector<int> repeated = {0, 1, 2, 3, 4, 5, 6, 7, 8, 8};
  absl::StatusOr<int> not_permutation = CountNegativeEigenvalues(A, repeated);
  EXPECT_EQ(not_permutation.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(not_permutation.status().message(), HasSubstr("entry 9 is 8"));
  // [[0, 1], [1, 0]] has eigenvalues -1 and 1, but its first pivot is zero without pivoting.
  SparseMatrix zero(2, 2);
  zero.insert(1, 0) = 1.0;
  absl::StatusOr<int> pivot = CountNegativeEigenvalues(zero, std::vector<int>{0, 1});
  EXPECT_EQ(pivot.status().code(), absl::StatusCode::kInternal);
  EXPECT_THAT(pivot.status().message(), HasSubstr("zero pivot at row 0"));
}

}  // namespace
}  // namespace fuzzygeo
