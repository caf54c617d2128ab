// Sparse symmetric positive-definite factorisation, factored once and then solved many times
// from many threads. Backends, so their cost can be compared on the same matrices:
//   kCholmod     SuiteSparse CHOLMOD: simplicial up to kCholmodSimplicialMaxRows rows; above
//                that, CHOLMOD's own rule (supernodal, BLAS-3 on multi-column right-hand
//                sides, on every mesh-sized matrix measured);
//   kCholmodSimplicial, kCholmodSupernodal   CHOLMOD with that kind forced (benchmarks, tests);
//   kEigenLdlt   Eigen's SimplicialLDLT (header-only, no external library).
// Why small matrices go simplicial: a supernodal factor pads its supernodes into dense blocks,
// and its BLAS-3 only pays on larger matrices. bench/geodesic_bench --kinds measures both on
// the heat solver's factors: up to a few thousand vertices the simplicial ones are 10-25%
// smaller and faster to compute, with solves as fast; from ~8k vertices their solves cost
// 1.3-1.6x (README, "Small meshes factored simplicially").
#ifndef FUZZYGEO_CORE_UTIL_SPARSE_CHOLESKY_H_
#define FUZZYGEO_CORE_UTIL_SPARSE_CHOLESKY_H_

#include <memory>
#include <utility>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

enum class CholeskyBackend { kCholmod, kCholmodSimplicial, kCholmodSupernodal, kEigenLdlt };

// kCholmod's size rule (rows of the matrix); see above.
inline constexpr int kCholmodSimplicialMaxRows = 5000;

// cholmod|cholmod-simplicial|cholmod-supernodal|ldlt
absl::StatusOr<CholeskyBackend> ParseCholeskyBackend(absl::string_view name);

absl::string_view CholeskyBackendName(CholeskyBackend backend);

class SparseCholesky {
 public:
  virtual ~SparseCholesky() = default;

  // Factors the symmetric matrix A (both triangles stored). FailedPrecondition when A is not
  // numerically positive definite. `stop` is checked between the symbolic analysis and the
  // numeric factorisation (CHOLMOD). CHOLMOD's numeric phase is first estimated from its flop
  // count and this process's measured rate, and not started when `stop` would stop before it
  // ends (StopCondition::CheckAhead); a supernodal one (CHOLMOD's choice for large matrices)
  // then checks `stop` at its supernodes, every few million flops. The analysis, Eigen's
  // factorisation and CHOLMOD's simplicial one cannot be interrupted.
  static absl::StatusOr<std::unique_ptr<const SparseCholesky>> Factor(
      const Eigen::SparseMatrix<double>& A, CholeskyBackend backend,
      const StopCondition& stop = {});

  // Factors A and B, which must have the same sparsity pattern (e.g. M + tL and L + eps M),
  // sharing one symbolic analysis (fill-reducing ordering) between them. `stop` is checked
  // after the analysis and between the two factorisations.
  static absl::StatusOr<std::pair<std::unique_ptr<const SparseCholesky>,
                                  std::unique_ptr<const SparseCholesky>>>
  FactorSamePattern(const Eigen::SparseMatrix<double>& A, const Eigen::SparseMatrix<double>& B,
                    CholeskyBackend backend, const StopCondition& stop = {});

  // X = A^{-1} B for a #rows x k dense B. Thread-safe: concurrent calls share the factor and
  // use per-thread workspace, which is kept between calls so that repeated solves of the same
  // shape allocate (and page-fault) nothing. *X is resized only when its shape differs.
  virtual void Solve(const Eigen::MatrixXd& B, Eigen::MatrixXd* X) const = 0;
  Eigen::MatrixXd Solve(const Eigen::MatrixXd& B) const {
    Eigen::MatrixXd X;
    Solve(B, &X);
    return X;
  }

  virtual CholeskyBackend backend() const = 0;
  // Whether the factor is CHOLMOD's supernodal kind (what kCholmod chose).
  virtual bool supernodal() const { return false; }
  // Bytes held by the factor (nonzeros of L plus index arrays), for cache accounting.
  virtual size_t MemoryBytes() const = 0;
  // The fill-reducing ordering the factor was computed with: pivot k is row ordering[k] of A
  // (#rows entries), for another factorisation of the same pattern to reuse; empty when the
  // backend does not expose it.
  virtual absl::Span<const int> FillReducingOrdering() const { return {}; }
  int rows() const { return rows_; }

 protected:
  explicit SparseCholesky(int rows) : rows_(rows) {}

 private:
  int rows_;
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_SPARSE_CHOLESKY_H_
