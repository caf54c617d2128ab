// The pivots D of a sparse symmetric LDL^T factorisation without pivoting, computed row by
// row (the up-looking algorithm of T. Davis, "Algorithm 849: a concise sparse Cholesky
// factorization package", ACM TOMS 2005, which Eigen's SimplicialLDLT also follows), with a
// stop check every few million multiply-adds so an abandoned request does not wait for a
// whole factorisation (about 0.7 s at 100k vertices).
//
// By Sylvester's law of inertia the number of negative pivots is the number of negative
// eigenvalues of A, whatever the symmetric ordering: the Laplace-Beltrami spectrum uses it
// to check that Lanczos found every eigenvalue below a shift.
#ifndef FUZZYGEO_CORE_UTIL_SPARSE_LDLT_PIVOTS_H_
#define FUZZYGEO_CORE_UTIL_SPARSE_LDLT_PIVOTS_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

// D of P A P^T = L D L^T, with A symmetric and given by its lower triangle (the upper one is
// ignored) and P the ordering: row ordering[k] of A becomes row k. An empty `ordering`
// means Eigen's AMD. No positive definiteness is needed; a zero or non-finite pivot is an
// InternalError naming its row. The pivots are those of Eigen's SimplicialLDLT given the
// same upper triangle of P A P^T, to the bit.
absl::StatusOr<Eigen::VectorXd> SparseLdltPivots(const Eigen::SparseMatrix<double>& A,
                                                 absl::Span<const int> ordering,
                                                 const StopCondition& stop = {});

// How many of those pivots are negative: the number of negative eigenvalues of A.
absl::StatusOr<int> CountNegativeEigenvalues(const Eigen::SparseMatrix<double>& A,
                                             absl::Span<const int> ordering,
                                             const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_SPARSE_LDLT_PIVOTS_H_
