// Internal to LaplaceBeltramiSpectrum: one run of Spectra's shift-invert Lanczos
// (SymEigsShiftSolver) on C = M^-1/2 L M^-1/2, behind a plain function so that Spectra is
// compiled in exactly one translation unit (shift_invert_lanczos.cc).
#ifndef FUZZYGEO_CORE_SPECTRAL_SHIFT_INVERT_LANCZOS_H_
#define FUZZYGEO_CORE_SPECTRAL_SHIFT_INVERT_LANCZOS_H_

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/util/sparse_cholesky.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

struct LanczosEigenpairs {
  Eigen::VectorXd values;  // ascending
  Eigen::MatrixXd psi;     // n x nev, orthonormal (standard form)
};

// The nev eigenpairs of C nearest options.shift, given the factor of L - shift M and
// sqrt_mass = diag(M)^1/2 (n). With `deflate` (n x p, orthonormal) Lanczos runs on the
// complement of its columns. Uses options.max_restarts and options.tolerance; adds the restarts
// and operator applications to *stats. Internal if Spectra does not converge or throws.
// `stop` is checked before every operator application (one pair of triangular solves, ~60 ms
// at 100k vertices); when it fires Spectra is left by an exception that never escapes this
// function, and its status is returned.
absl::StatusOr<LanczosEigenpairs> ShiftInvertLanczos(const SparseCholesky& factor,
                                                     const Eigen::VectorXd& sqrt_mass,
                                                     const SpectrumOptions& options, int nev,
                                                     int ncv, const Eigen::MatrixXd* deflate,
                                                     SpectrumStats* stats,
                                                     const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_SPECTRAL_SHIFT_INVERT_LANCZOS_H_
