// The Laplace-Beltrami spectrum of a triangle mesh: the k smallest eigenpairs of
//
//   L phi = lambda M phi
//
// with L the cotangent Laplacian (core/mesh/operators.h, positive semi-definite) and M the
// lumped (barycentric) mass matrix, the discretisation the heat kernel signature is built on
// (Sun, Ovsjanikov, Guibas, "A Concise and Provably Informative Multi-Scale Signature Based on
// Heat Diffusion", SGP 2009, Section 4).
//
// Scale. The mesh is normalised to unit total area A before solving (M is replaced by M / A),
// so eigenvalues are dimensionless and HKS time scales mean the same on every mesh: an
// eigenvalue in the mesh's own units is eigenvalues()[i] / A. Eigenvectors are orthonormal in
// the unit-area inner product, phi_i^T (M / A) phi_j = delta_ij, so the constant mode is 1.
//
// Solver. Spectra's Lanczos in shift-invert mode (SymEigsShiftSolver) on the symmetric standard
// problem C psi = lambda psi, C = M^-1/2 L M^-1/2, phi = M^-1/2 psi (M is diagonal). Its
// operator (C - sigma I)^-1 x = M^1/2 (L - sigma M)^-1 M^1/2 x needs one sparse Cholesky
// factorisation of L - sigma M, which is positive definite for the negative shift sigma, and
// two triangular solves per Lanczos step. Every result is checked before it is returned:
// Lanczos convergence, the residual of every pair, and (by default) Sylvester's law of inertia,
// which counts the eigenvalues below the returned ones exactly and so catches the copies of an
// exactly repeated eigenvalue that a Krylov method can miss (they are then recovered by a
// deflated second run). If lambda_k itself is repeated, the k pairs cut its eigenspace: the
// basis chosen inside it is arbitrary (HKS at large t does not notice: exp(-lambda_k t) ~ 0).
//
// Domain. The vertices with positive area must be connected through edges of non-zero
// cotangent weight (otherwise lambda = 0 is repeated, once per part: split the mesh first).
// Vertices without area (isolated, or touching only degenerate faces) have no equation of their
// own: their eigenvector entries are the mean of their neighbours' with area (0 if none).
#ifndef FUZZYGEO_CORE_SPECTRAL_LAPLACE_BELTRAMI_H_
#define FUZZYGEO_CORE_SPECTRAL_LAPLACE_BELTRAMI_H_

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mesh/mesh_data.h"
#include "core/util/sparse_cholesky.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

struct SpectrumOptions {
  // k, the eigenpairs returned, the constant mode (lambda_1 = 0) included; at least 2. 20 is
  // what HKS at the default feature time needs: there exp(-lambda_20 t) is 5e-5 on a sphere
  // (lambda_20 / lambda_2 = 10) and far less on elongated shapes, and the SHREC'07 detections
  // are the same as with k = 30 (bench/features_bench, bench/features_shrec07). SOG09's small
  // time scales need more.
  int num_eigenpairs = 20;
  // Factorisation of L - shift * M (one per spectrum; the Lanczos steps are its solves).
  CholeskyBackend backend = CholeskyBackend::kCholmod;
  // sigma, in unit-area eigenvalue units; must be negative so that L - sigma M is positive
  // definite. Shift-invert converges on the eigenvalues nearest sigma, i.e. the smallest. Its
  // exact value hardly matters as long as |sigma| << lambda_2 (>= ~5 at unit area for the
  // shapes seen here): convergence depends on the ratios (lambda_i - sigma) / (lambda_k -
  // sigma). Very small |sigma| makes L - sigma M nearly singular (condition ~ lambda_max /
  // |sigma|), so -0.01 is a compromise.
  double shift = -0.01;
  // Lanczos basis size (Spectra's ncv); 0 = min(#V, max(2 k + 2, k + 21)). Larger bases need
  // fewer restarts but cost more per step (full reorthogonalisation): measured within 10%
  // over 1.3-2.5 (k + 1) at k = 20-100, so Spectra's recommended 2 (k + 1) is kept.
  int lanczos_vectors = 0;
  // Implicit restarts allowed (Spectra's maxit) before giving up with an error.
  int max_restarts = 1000;
  // Spectra's convergence tolerance: a Ritz value theta of the inverted operator is accepted
  // when its error estimate is below tolerance * |theta|.
  double tolerance = 1e-10;
  // Largest accepted relative residual of a returned pair, in the unit-area standard form:
  // ||M^-1/2 (L phi - lambda M phi)|| / max(lambda, 1), with ||M^1/2 phi|| = 1.
  double max_residual = 1e-6;
  // Counts the eigenvalues below mu = (lambda_k + lambda_k+1) / 2 with one LDL^T
  // factorisation of L - mu M (Sylvester's law of inertia). If Lanczos returned fewer (it
  // loses copies of exactly repeated eigenvalues), it runs again on the complement of the
  // pairs found (deflation) and merges, up to 6 runs in all; then it is an error. When
  // lambda_k = lambda_k+1 the count is taken at the highest clear gap below instead. Costs one
  // extra (indefinite, Eigen simplicial) factorisation; bench/features_bench measures it.
  bool verify_count = true;

  // A short stable key for caches, e.g. "lb:k=20:s=-0.01:cholmod:tol=1e-10:ncv=0:verify=1".
  std::string CacheKey() const;
};

// What the solver did, for logs and benchmarks.
struct SpectrumStats {
  int lanczos_vectors = 0;             // ncv used
  int restarts = 0;                    // Spectra's iterations
  int operator_applications = 0;       // Lanczos steps = pairs of triangular solves
  double max_residual = 0;             // largest relative residual (see SpectrumOptions)
  double max_orthogonality_error = 0;  // max |Phi^T (M / A) Phi - I|
  int passes = 0;                      // Lanczos runs: 1, plus one per deflation (see verify_count)
  int eigenvalues_below = -1;          // the final inertia count (-1 when not verified)
  double factor_seconds = 0;
  double lanczos_seconds = 0;
  double verify_seconds = 0;
};

// Immutable once computed; every accessor is const and thread-safe, so one spectrum per mesh
// is shared (std::shared_ptr<const ...>) by concurrent queries.
class LaplaceBeltramiSpectrum {
 public:
  // InvalidArgument for bad options (naming the field and value) or a mesh without area;
  // FailedPrecondition when the mesh is disconnected or has fewer than k + 2 vertices with
  // area; Internal when Lanczos does not converge, a residual exceeds max_residual or the
  // inertia count disagrees (the message says which, with the numbers). `stop` is checked
  // between the stages (assembly, the factorisation's analysis and numeric phase, every
  // Lanczos operator application, residuals) and inside the inertia check's LDL^T (every few
  // million multiply-adds); CHOLMOD's numeric factorisation and a Lanczos restart inside
  // Spectra cannot be interrupted.
  static absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> Compute(
      std::shared_ptr<const MeshData> data, const SpectrumOptions& options = {},
      const StopCondition& stop = {});

  // k eigenvalues at unit area, ascending; eigenvalues()[0] is 0 up to round-off.
  const Eigen::VectorXd& eigenvalues() const { return eigenvalues_; }
  // #V x k, column i the eigenfunction of eigenvalues()[i], orthonormal in the unit-area mass
  // inner product; the sign is fixed so that the entry of largest magnitude is positive.
  const Eigen::MatrixXd& eigenvectors() const { return eigenvectors_; }
  int num_eigenpairs() const { return static_cast<int>(eigenvalues_.size()); }
  // A, the surface area the mesh was normalised by (mesh length unit squared).
  double surface_area() const { return surface_area_; }
  const SpectrumOptions& options() const { return options_; }
  const SpectrumStats& stats() const { return stats_; }
  const MeshData& mesh_data() const { return *data_; }
  const std::shared_ptr<const MeshData>& mesh_data_ptr() const { return data_; }
  // Bytes held beyond the shared MeshData, for cache budgets (#V * k * 8 dominates).
  size_t MemoryBytes() const;

 private:
  LaplaceBeltramiSpectrum() = default;

  std::shared_ptr<const MeshData> data_;
  SpectrumOptions options_;
  SpectrumStats stats_;
  double surface_area_ = 0;
  Eigen::VectorXd eigenvalues_;
  Eigen::MatrixXd eigenvectors_;
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_SPECTRAL_LAPLACE_BELTRAMI_H_
