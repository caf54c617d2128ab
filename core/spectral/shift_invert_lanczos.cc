// The only translation unit that includes Spectra: header-only, and ~10 s to compile on its
// own, so it is kept apart from the checks in laplace_beltrami.cc (which then rebuild quickly
// and compile in parallel with it).
#include "core/spectral/shift_invert_lanczos.h"

#include <Spectra/SymEigsShiftSolver.h>

#include <exception>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

// Thrown by the operator when the stop condition fires: Spectra has no other way out of
// compute(). Caught in ShiftInvertLanczos, so it never crosses the library boundary.
struct LanczosStopped {
  absl::Status status;
  int applications;
};

// Spectra operator for the shift-invert mode of C = D^-1 L D^-1 (D = M^1/2):
// y = (C - sigma I)^-1 x = D (L - sigma M)^-1 D x, with the factor of L - sigma M made once.
// With `deflate` (n x p, orthonormal columns) it acts on the complement of those columns,
// y = P op(P x) with P = I - Q Q^T, so that Lanczos sees the eigenvectors not yet found.
class ShiftInvertOperator {
 public:
  using Scalar = double;

  ShiftInvertOperator(const SparseCholesky& factor, const Eigen::VectorXd& sqrt_mass, double shift,
                      const Eigen::MatrixXd* deflate, const StopCondition& stop)
      : factor_(factor),
        sqrt_mass_(sqrt_mass),
        deflate_(deflate),
        stop_(stop),
        shift_(shift),
        b_(sqrt_mass.size(), 1) {}

  Eigen::Index rows() const { return sqrt_mass_.size(); }
  Eigen::Index cols() const { return sqrt_mass_.size(); }
  // Spectra passes the shift it was constructed with; the factor already holds it.
  void set_shift(double sigma) { shift_matches_ = sigma == shift_; }
  bool shift_matches() const { return shift_matches_; }

  void perform_op(const double* x_in, double* y_out) const {
    if (stop_.active()) {
      if (absl::Status s = stop_.Check(); !s.ok()) throw LanczosStopped{s, applications_};
    }
    ++applications_;
    const Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    if (deflate_ == nullptr) {
      b_.col(0) = sqrt_mass_.cwiseProduct(x);
    } else {
      b_.col(0) = sqrt_mass_.cwiseProduct(x - *deflate_ * (deflate_->transpose() * x));
    }
    factor_.Solve(b_, &solution_);
    y = sqrt_mass_.cwiseProduct(solution_.col(0));
    if (deflate_ != nullptr) y -= *deflate_ * (deflate_->transpose() * y);
  }

 private:
  const SparseCholesky& factor_;
  const Eigen::VectorXd& sqrt_mass_;
  const Eigen::MatrixXd* deflate_;
  const StopCondition& stop_;
  mutable int applications_ = 0;
  double shift_;
  bool shift_matches_ = false;
  mutable Eigen::MatrixXd b_, solution_;
};

}  // namespace

// One Spectra run for the nev eigenvalues nearest the shift (of the complement of `deflate`).
absl::StatusOr<LanczosEigenpairs> ShiftInvertLanczos(const SparseCholesky& factor,
                                                     const Eigen::VectorXd& sqrt_mass,
                                                     const SpectrumOptions& options, int nev,
                                                     int ncv, const Eigen::MatrixXd* deflate,
                                                     SpectrumStats* stats,
                                                     const StopCondition& stop) {
  LanczosEigenpairs out;
  try {
    ShiftInvertOperator op(factor, sqrt_mass, options.shift, deflate, stop);
    Spectra::SymEigsShiftSolver<ShiftInvertOperator> eigs(op, nev, ncv, options.shift);
    if (!op.shift_matches()) return absl::InternalError("Spectra changed the shift");
    // Spectra's own fixed-seed start vector (what init() uses), so results are reproducible;
    // projected onto the complement when deflating.
    Spectra::SimpleRandom<double> rng(0);
    Eigen::VectorXd v0 = rng.random_vec(sqrt_mass.size());
    if (deflate != nullptr) v0 -= *deflate * (deflate->transpose() * v0);
    eigs.init(v0.data());
    eigs.compute(Spectra::SortRule::LargestMagn, options.max_restarts, options.tolerance,
                 Spectra::SortRule::SmallestAlge);
    stats->restarts += static_cast<int>(eigs.num_iterations());
    stats->operator_applications += static_cast<int>(eigs.num_operations());
    if (eigs.info() != Spectra::CompInfo::Successful) {
      return absl::InternalError(absl::StrCat(
          "the Lanczos eigensolver did not converge: ", eigs.eigenvalues().size(), " of ", nev,
          " eigenpairs after ", eigs.num_iterations(),
          " restarts (max_restarts = ", options.max_restarts, ", tolerance = ", options.tolerance,
          ", lanczos_vectors = ", ncv, "); raise max_restarts or lanczos_vectors"));
    }
    out.values = eigs.eigenvalues();
    out.psi = eigs.eigenvectors();
  } catch (const LanczosStopped& stopped) {
    stats->operator_applications += stopped.applications;
    return StoppedIn(absl::StrCat("the Lanczos eigensolver, after ", stopped.applications,
                                  " operator applications"),
                     stopped.status);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("the Lanczos eigensolver failed: ", e.what()));
  }
  if (out.values.size() != nev || !out.values.allFinite() || !out.psi.allFinite()) {
    return absl::InternalError("the Lanczos eigensolver returned non-finite eigenpairs");
  }
  return out;
}

}  // namespace fuzzygeo
