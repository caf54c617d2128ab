#include "core/util/sparse_ldlt_pivots.h"

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/OrderingMethods>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

// About 10 ms of either pass between two checks on this machine (10-13 ms measured at 100k).
constexpr int64_t kWorkPerCheck = int64_t{1} << 22;

}  // namespace

absl::StatusOr<Eigen::VectorXd> SparseLdltPivots(const Eigen::SparseMatrix<double>& A,
                                                 absl::Span<const int> ordering,
                                                 const StopCondition& stop) {
  const int n = static_cast<int>(A.rows());
  if (A.cols() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("LDL^T needs a square matrix; it is ", A.rows(), " x ", A.cols()));
  }
  // P as Eigen applies it: index i goes to P.indices()[i].
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> P(n);
  if (ordering.empty()) {
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> inverse;
    Eigen::AMDOrdering<int>()(A.selfadjointView<Eigen::Lower>(), inverse);
    P = inverse.inverse();
  } else {
    if (static_cast<int>(ordering.size()) != n) {
      return absl::InvalidArgumentError(absl::StrCat("the ordering has ", ordering.size(),
                                                     " entries for a matrix of ", n, " rows"));
    }
    std::vector<char> seen(n, 0);
    for (int k = 0; k < n; ++k) {
      const int i = ordering[k];
      if (i < 0 || i >= n || seen[i]) {
        return absl::InvalidArgumentError(
            absl::StrCat("the ordering is not a permutation: entry ", k, " is ", i));
      }
      seen[i] = 1;
      P.indices()[i] = k;
    }
  }
  // The upper triangle of P A P^T by columns: column k holds row k's entries left of the
  // diagonal, which is what the up-looking algorithm reads.
  Eigen::SparseMatrix<double> U(n, n);
  U.selfadjointView<Eigen::Upper>() = A.selfadjointView<Eigen::Lower>().twistedBy(P);
  U.makeCompressed();
  const int* Up = U.outerIndexPtr();
  const int* Ui = U.innerIndexPtr();
  const double* Ux = U.valuePtr();
  if (absl::Status s = stop.Check(); !s.ok()) return StoppedIn("LDL^T, after the ordering", s);

  // Symbolic pass: the elimination tree and each column's count in L.
  std::vector<int> parent(n), flag(n), lnz(n);
  int64_t work = 0;
  for (int k = 0; k < n; ++k) {
    parent[k] = -1;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = Up[k]; p < Up[k + 1]; ++p) {
      int i = Ui[p];
      if (i >= k) continue;
      for (; flag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        ++lnz[i];
        flag[i] = k;
        ++work;
      }
    }
    if (work > kWorkPerCheck) {
      work = 0;
      if (absl::Status s = stop.Check(); !s.ok()) {
        return StoppedIn("LDL^T, in its symbolic pass", s);
      }
    }
  }
  std::vector<int64_t> lp(n + 1);
  lp[0] = 0;
  for (int k = 0; k < n; ++k) lp[k + 1] = lp[k] + lnz[k];
  // Left uninitialised (every entry is written before it is read): zeroing them would touch
  // all their pages at once, about 0.15 s for the 60 MB at 100k vertices, with no check.
  std::unique_ptr<int[]> li(new int[static_cast<size_t>(lp[n])]);
  std::unique_ptr<double[]> lx(new double[static_cast<size_t>(lp[n])]);

  // Numeric pass: row k of L from a sparse triangular solve along the tree, then D(k).
  Eigen::VectorXd d(n);
  std::vector<double> y(n, 0.0);
  std::vector<int> pattern(n);
  for (int k = 0; k < n; ++k) {
    y[k] = 0;
    int top = n;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = Up[k]; p < Up[k + 1]; ++p) {
      int i = Ui[p];
      y[i] += Ux[p];
      int len = 0;
      for (; flag[i] != k; i = parent[i]) {
        pattern[len++] = i;
        flag[i] = k;
      }
      while (len > 0) pattern[--top] = pattern[--len];
    }
    d[k] = y[k];
    y[k] = 0;
    for (; top < n; ++top) {
      const int i = pattern[top];
      const double yi = y[i];
      y[i] = 0;
      const int64_t end = lp[i] + lnz[i];
      int64_t p = lp[i];
      for (; p < end; ++p) y[li[p]] -= lx[p] * yi;
      const double l_ki = yi / d[i];
      d[k] -= l_ki * yi;
      li[p] = k;
      lx[p] = l_ki;
      ++lnz[i];
      work += end - lp[i] + 1;
    }
    if (d[k] == 0 || !std::isfinite(d[k])) {
      return absl::InternalError(absl::StrCat("LDL^T met a ", d[k] == 0 ? "zero" : "non-finite",
                                              " pivot at row ", k, " of the ordered matrix"));
    }
    if (work > kWorkPerCheck) {
      work = 0;
      if (absl::Status s = stop.Check(); !s.ok()) return StoppedIn("LDL^T", s);
    }
  }
  return d;
}

absl::StatusOr<int> CountNegativeEigenvalues(const Eigen::SparseMatrix<double>& A,
                                             absl::Span<const int> ordering,
                                             const StopCondition& stop) {
  absl::StatusOr<Eigen::VectorXd> d = SparseLdltPivots(A, ordering, stop);
  if (!d.ok()) return d.status();
  return static_cast<int>((d->array() < 0).count());
}

}  // namespace fuzzygeo
