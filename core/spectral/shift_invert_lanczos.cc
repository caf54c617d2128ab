// The only translation unit that includes Spectra: header-only, and ~10 s to compile on its
// own, so it is kept apart from the checks in laplace_beltrami.cc (which then rebuild quickly
// and compile in parallel with it).
#include "core/spectral/shift_invert_lanczos.h"

#include <Spectra/SymEigsShiftSolver.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>

#include "absl/strings/str_cat.h"
#include "core/util/thread_cpu_time.h"

namespace fuzzygeo {
namespace {

// Spectra's longest unchecked stretch (a restart's basis rotation, n x ncv times ncv x k)
// per n ncv^2, measured over this process's runs, so that a run's first restart is foreseen
// too (runs with n ncv^2 >= 5e7 are timed: ~30 ms here, where a restart at 100k vertices,
// ncv = 42, takes 0.07-0.12 s of CPU, 0.37-0.62 ns per unit, the first run of a process the
// slowest; pressure_bench --stretches-only 1). Until one is measured it is
// kAssumedRestartSecondsPerUnit, below what this machine measures, so that the first run's
// look ahead errs short (stops no run that would have ended in time) yet foresees part of
// its first restart, which was otherwise unnoticed for up to ~110 ms.
constexpr double kTimedRestartUnits = 5e7;
constexpr double kAssumedRestartSecondsPerUnit = 0.3e-9;
std::atomic<double> g_restart_seconds_per_unit{kAssumedRestartSecondsPerUnit};

// This thread's CPU time, as a duration of the stop condition's clock.
StopCondition::Clock::duration ThreadCpuTime() {
  return std::chrono::duration_cast<StopCondition::Clock::duration>(
      std::chrono::duration<double>(ThreadCpuSeconds()));
}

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
                      const Eigen::MatrixXd* deflate, int ncv, const StopCondition& stop)
      : factor_(factor),
        sqrt_mass_(sqrt_mass),
        deflate_(deflate),
        stop_(stop),
        shift_(shift),
        restart_units_(static_cast<double>(sqrt_mass.size()) * ncv * ncv),
        b_(sqrt_mass.size(), 1) {
    longest_unchecked_ = std::chrono::duration_cast<StopCondition::Clock::duration>(
        std::chrono::duration<double>(
            restart_units_ * g_restart_seconds_per_unit.load(std::memory_order_relaxed)));
  }
  // Records this run's longest unchecked stretch for the next runs' estimate.
  void RecordRestarts() const {
    if (!stop_.active() || restart_units_ < kTimedRestartUnits || applications_ < 2 ||
        measured_unchecked_ <= StopCondition::Clock::duration::zero()) {
      return;  // not measured (nothing is timed without a stop to serve)
    }
    const double measured =
        std::chrono::duration<double>(measured_unchecked_).count() / restart_units_;
    const double old = g_restart_seconds_per_unit.load(std::memory_order_relaxed);
    g_restart_seconds_per_unit.store(
        old == kAssumedRestartSecondsPerUnit ? measured : 0.75 * old + 0.25 * measured,
        std::memory_order_relaxed);
  }

  Eigen::Index rows() const { return sqrt_mass_.size(); }
  Eigen::Index cols() const { return sqrt_mass_.size(); }
  // Spectra passes the shift it was constructed with; the factor already holds it.
  void set_shift(double sigma) { shift_matches_ = sigma == shift_; }
  bool shift_matches() const { return shift_matches_; }

  // Checks the stop first. Between two applications Spectra works unchecked, mostly briefly
  // (one orthogonalisation), but a restart rotates the whole basis, V Q (~0.19 s at 100k
  // vertices). So the check looks ahead by the longest such stretch seen so far in this run,
  // or estimated from earlier runs (StopCondition::CheckAhead): a deadline that would pass
  // inside it stops the run now, not after it. At worst that is one restart earlier than
  // needed, and only with less than a restart's time left, less than what still follows the
  // last application anyway (the Ritz vectors, a product of the same kind, and the eigenvalue
  // count check).
  void perform_op(const double* x_in, double* y_out) const {
    if (stop_.active()) {
      const StopCondition::Clock::time_point now = StopCondition::Clock::now();
      const StopCondition::Clock::duration cpu = ThreadCpuTime();
      if (applications_ > 0) {
        measured_unchecked_ = std::max(measured_unchecked_, cpu - returned_cpu_);
        longest_unchecked_ = std::max(longest_unchecked_, measured_unchecked_);
      }
      if (absl::Status s = stop_.CheckAhead(now + longest_unchecked_); !s.ok()) {
        throw LanczosStopped{s, applications_};
      }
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
    if (stop_.active()) returned_cpu_ = ThreadCpuTime();
  }

 private:
  const SparseCholesky& factor_;
  const Eigen::VectorXd& sqrt_mass_;
  const Eigen::MatrixXd* deflate_;
  const StopCondition& stop_;
  mutable int applications_ = 0;
  // The thread's CPU time when the last application returned; Spectra's longest stretch
  // between two in this run, in CPU time (time spent waiting for a core, e.g. at a low
  // priority, is not Spectra's work); and the look-ahead, that or the estimate from earlier
  // runs.
  mutable StopCondition::Clock::duration returned_cpu_{};
  mutable StopCondition::Clock::duration measured_unchecked_{};
  mutable StopCondition::Clock::duration longest_unchecked_{};
  double shift_;
  bool shift_matches_ = false;
  double restart_units_;  // n ncv^2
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
    ShiftInvertOperator op(factor, sqrt_mass, options.shift, deflate, ncv, stop);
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
    op.RecordRestarts();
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
