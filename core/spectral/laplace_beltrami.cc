#include "core/spectral/laplace_beltrami.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/spectral/shift_invert_lanczos.h"
#include "core/mesh/operators.h"
#include "core/util/sparse_ldlt_pivots.h"

namespace fuzzygeo {
namespace {

// Two eigenvalues closer than this (relative) count as copies of one.
constexpr double kClearGap = 1e-6;
// Lanczos runs (the first plus deflated ones) before missing copies are an error.
constexpr int kMaxLanczosPasses = 6;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

absl::Status ValidateOptions(const SpectrumOptions& o) {
  if (o.num_eigenpairs < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "num_eigenpairs = ", o.num_eigenpairs,
        " must be at least 2 (the constant mode and lambda_2, which sets the HKS time scale)"));
  }
  if (!(o.shift < 0) || !std::isfinite(o.shift)) {
    return absl::InvalidArgumentError(
        absl::StrCat("shift = ", o.shift,
                     " must be a negative finite number (L - shift M must be positive "
                     "definite)"));
  }
  if (o.lanczos_vectors < 0) {
    return absl::InvalidArgumentError(absl::StrCat("lanczos_vectors = ", o.lanczos_vectors,
                                                   " must be 0 (automatic) or positive"));
  }
  if (o.lanczos_vectors > 0 && o.lanczos_vectors <= o.num_eigenpairs + 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "lanczos_vectors = ", o.lanczos_vectors, " must exceed num_eigenpairs + 1 = ",
        o.num_eigenpairs + 1, " (one pair beyond k is computed to check the spectral gap)"));
  }
  if (o.max_restarts < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_restarts = ", o.max_restarts, " must be at least 1"));
  }
  if (!(o.tolerance > 0) || !std::isfinite(o.tolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat("tolerance = ", o.tolerance, " must be a positive finite number"));
  }
  if (!(o.max_residual > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_residual = ", o.max_residual, " must be positive"));
  }
  return absl::OkStatus();
}

// The union of two sets of pairs, ascending, truncated to `keep`.
LanczosEigenpairs Merge(const LanczosEigenpairs& a, const LanczosEigenpairs& b, int keep) {
  std::vector<std::pair<double, int>> order;
  for (int i = 0; i < a.values.size(); ++i) order.emplace_back(a.values[i], i);
  for (int i = 0; i < b.values.size(); ++i) order.emplace_back(b.values[i], -1 - i);
  std::sort(order.begin(), order.end());
  keep = std::min<int>(keep, static_cast<int>(order.size()));
  LanczosEigenpairs out;
  out.values.resize(keep);
  out.psi.resize(a.psi.rows(), keep);
  for (int j = 0; j < keep; ++j) {
    const int i = order[j].second;
    out.values[j] = order[j].first;
    out.psi.col(j) = i >= 0 ? a.psi.col(i) : b.psi.col(-1 - i);
  }
  return out;
}

// Connected components of the graph of nonzero off-diagonal entries of the symmetric L. An
// edge whose cotangent weight is exactly zero does not couple its vertices, so this (not the
// mesh's face connectivity) is what decides whether lambda = 0 is simple.
int CountCouplingComponents(const SparseMatrix& L, int* first_a, int* first_b) {
  const int n = static_cast<int>(L.rows());
  std::vector<int> label(n, -1);
  std::vector<int> stack;
  int count = 0;
  for (int s = 0; s < n; ++s) {
    if (label[s] >= 0) continue;
    if (count == 1) *first_b = s;
    if (count == 0) *first_a = s;
    label[s] = count;
    stack.push_back(s);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (SparseMatrix::InnerIterator it(L, v); it; ++it) {
        const int u = static_cast<int>(it.row());
        if (u != v && it.value() != 0 && label[u] < 0) {
          label[u] = count;
          stack.push_back(u);
        }
      }
    }
    ++count;
  }
  return count;
}

}  // namespace

std::string SpectrumOptions::CacheKey() const {
  return absl::StrFormat("lb:k=%d:s=%g:%s:tol=%g:ncv=%d:verify=%d", num_eigenpairs, shift,
                         CholeskyBackendName(backend), tolerance, lanczos_vectors,
                         verify_count ? 1 : 0);
}

size_t LaplaceBeltramiSpectrum::MemoryBytes() const {
  return sizeof(*this) +
         static_cast<size_t>(eigenvectors_.size() + eigenvalues_.size()) * sizeof(double);
}

absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> LaplaceBeltramiSpectrum::Compute(
    std::shared_ptr<const MeshData> data, const SpectrumOptions& options,
    const StopCondition& stop) {
  if (data == nullptr) return absl::InvalidArgumentError("no mesh");
  if (absl::Status s = ValidateOptions(options); !s.ok()) return s;
  const int nv = data->num_vertices();
  const int k = options.num_eigenpairs;
  const double area = data->vertex_areas.sum();
  if (!(area > 0) || !std::isfinite(area)) {
    return absl::InvalidArgumentError(
        "the Laplace-Beltrami spectrum needs a mesh with positive area (all faces are "
        "degenerate)");
  }

  // Vertices with area carry the eigenproblem; `active` maps them to 0..n-1.
  std::vector<int> active(nv, -1);
  std::vector<int> active_vertex;
  for (int v = 0; v < nv; ++v) {
    if (data->vertex_areas[v] > 0) {
      active[v] = static_cast<int>(active_vertex.size());
      active_vertex.push_back(v);
    }
  }
  const int n = static_cast<int>(active_vertex.size());
  if (n < k + 2) {
    return absl::FailedPreconditionError(absl::StrCat("num_eigenpairs = ", k, " needs at least ",
                                                      k + 2, " vertices with area; the mesh has ",
                                                      n));
  }

  const auto t_factor = std::chrono::steady_clock::now();
  // The set-up below is a few passes over the mesh (about 0.1 s at 100k vertices); a check
  // between each keeps an abandoned request from holding its slot through all of them.
  auto stopped_in_setup = [&](const char* after) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s
                  : StoppedIn(absl::StrCat("the Laplace-Beltrami spectrum's set-up, after ", after), s);
  };
  SparseMatrix L_full = CotanLaplacian(data->mesh, data->topology);
  if (absl::Status s = stopped_in_setup("the cotangent Laplacian"); !s.ok()) return s;
  SparseMatrix L(n, n);
  if (n == nv) {
    L = std::move(L_full);  // every vertex has area: nothing to drop
  } else {
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(L_full.nonZeros());
    for (int c = 0; c < L_full.outerSize(); ++c) {
      for (SparseMatrix::InnerIterator it(L_full, c); it; ++it) {
        const int i = active[it.row()], j = active[it.col()];
        if (i >= 0 && j >= 0) triplets.emplace_back(i, j, it.value());
      }
    }
    L.setFromTriplets(triplets.begin(), triplets.end());
    if (absl::Status s = stopped_in_setup("dropping the vertices without area"); !s.ok()) return s;
  }
  {
    int a = 0, b = 0;
    const int components = CountCouplingComponents(L, &a, &b);
    if (components != 1) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the Laplace-Beltrami spectrum needs a connected mesh: its vertices with area form ",
          components, " components (e.g. vertices ", active_vertex[a], " and ", active_vertex[b],
          " are not connected), so lambda = 0 would be repeated; compute "
          "each component separately"));
    }
    if (absl::Status s = stopped_in_setup("its connectivity check"); !s.ok()) return s;
  }

  // Unit-area mass: the eigenvalues become those of the mesh scaled to area 1.
  Eigen::VectorXd mass(n), sqrt_mass(n);
  for (int i = 0; i < n; ++i) {
    mass[i] = data->vertex_areas[active_vertex[i]] / area;
    sqrt_mass[i] = std::sqrt(mass[i]);
  }
  auto shifted = [&](double mu) {
    SparseMatrix A = L;
    for (int i = 0; i < n; ++i) A.coeffRef(i, i) -= mu * mass[i];
    return A;
  };
  if (absl::Status s = stop.Check(); !s.ok()) {
    return StoppedIn("the Laplace-Beltrami spectrum, before its factorisation", s);
  }
  absl::StatusOr<std::unique_ptr<const SparseCholesky>> factor =
      SparseCholesky::Factor(shifted(options.shift), options.backend, stop);
  if (!factor.ok()) {
    if (IsStopStatus(factor.status())) return factor.status();
    return absl::Status(factor.status().code(),
                        absl::StrCat("factorising L - shift M (shift = ", options.shift,
                                     "): ", factor.status().message()));
  }

  std::shared_ptr<LaplaceBeltramiSpectrum> spectrum(new LaplaceBeltramiSpectrum());
  spectrum->data_ = data;
  spectrum->options_ = options;
  spectrum->surface_area_ = area;
  SpectrumStats& stats = spectrum->stats_;
  stats.factor_seconds = SecondsSince(t_factor);

  // One pair beyond k is computed: its eigenvalue bounds the gap the inertia check uses.
  const int nev = k + 1;
  const int ncv = options.lanczos_vectors > 0 ? std::min(options.lanczos_vectors, n)
                                              : std::min(n, std::max(2 * nev, nev + 20));
  stats.lanczos_vectors = ncv;
  auto t_lanczos = std::chrono::steady_clock::now();
  absl::StatusOr<LanczosEigenpairs> found =
      ShiftInvertLanczos(**factor, sqrt_mass, options, nev, ncv, nullptr, &stats, stop);
  if (!found.ok()) return found.status();
  LanczosEigenpairs pairs = *std::move(found);
  stats.passes = 1;
  stats.lanczos_seconds += SecondsSince(t_lanczos);

  // Sylvester: the number of negative pivots of L - mu M equals the number of eigenvalues
  // below mu. An up-looking LDL^T (SparseLdltPivots) needs no positive definiteness (it does not
  // pivot, so a zero pivot is possible in principle; that is reported, not hidden). mu sits in the
  // highest clear gap at or below lambda_k: when lambda_k is itself repeated (the k-th pair
  // cuts a cluster) the copies above the gap cannot be told apart anyway. When copies were
  // missed, Lanczos runs again on the complement of the pairs found so far (deflation), which
  // exposes the next copy of every repeated eigenvalue, and the two sets are merged.
  while (options.verify_count) {
    int gap = k;
    while (gap > 0 && !(pairs.values[gap] - pairs.values[gap - 1] >
                        kClearGap * std::max(std::abs(pairs.values[gap]), 1.0))) {
      --gap;
    }
    if (gap == 0) break;
    const auto t_verify = std::chrono::steady_clock::now();
    const double mu = 0.5 * (pairs.values[gap - 1] + pairs.values[gap]);
    // In CHOLMOD's fill-reducing ordering (the factor of L - shift M has this pattern too),
    // which skips an ordering of its own: about half a second at 100k vertices.
    const absl::StatusOr<int> below =
        CountNegativeEigenvalues(shifted(mu), (**factor).FillReducingOrdering(), stop);
    if (!below.ok()) {
      if (IsStopStatus(below.status())) return below.status();
      return absl::InternalError(absl::StrFormat(
          "the eigenvalue count check could not factor L - mu M at mu = %.6g: %s", mu,
          below.status().message()));
    }
    stats.eigenvalues_below = *below;
    stats.verify_seconds += SecondsSince(t_verify);
    if (stats.eigenvalues_below == gap) break;
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn("the Laplace-Beltrami spectrum, before a deflated Lanczos pass", s);
    }
    if (stats.eigenvalues_below < gap || stats.passes >= kMaxLanczosPasses || ncv + nev > n) {
      return absl::InternalError(absl::StrFormat(
          "the eigensolver missed eigenvalues: %d eigenvalues lie below mu = %.6g but it "
          "returned %d after %d passes (exactly repeated eigenvalues lose copies in Lanczos; "
          "raise lanczos_vectors, or perturb the mesh)",
          stats.eigenvalues_below, mu, gap, stats.passes));
    }
    t_lanczos = std::chrono::steady_clock::now();
    absl::StatusOr<LanczosEigenpairs> more =
        ShiftInvertLanczos(**factor, sqrt_mass, options, nev, ncv, &pairs.psi, &stats, stop);
    if (!more.ok()) return more.status();
    pairs = Merge(pairs, *more, nev);
    ++stats.passes;
    stats.lanczos_seconds += SecondsSince(t_lanczos);
  }

  if (absl::Status s = stop.Check(); !s.ok()) {
    return StoppedIn("the Laplace-Beltrami spectrum, before its residual check", s);
  }
  // Residuals in the standard form: r = D^-1 (L phi - lambda M phi), phi = D^-1 psi.
  const Eigen::VectorXd& values = pairs.values;
  const Eigen::MatrixXd& psi = pairs.psi;
  {
    const Eigen::MatrixXd phi = sqrt_mass.cwiseInverse().asDiagonal() * psi;
    const Eigen::MatrixXd L_phi = L * phi;
    int worst = 0;
    for (int i = 0; i < nev; ++i) {
      const Eigen::VectorXd r = sqrt_mass.cwiseInverse().cwiseProduct(
          L_phi.col(i) - values[i] * mass.cwiseProduct(phi.col(i)));
      const double rel = r.norm() / std::max(std::abs(values[i]), 1.0);
      if (rel > stats.max_residual) {
        stats.max_residual = rel;
        worst = i;
      }
    }
    stats.max_orthogonality_error =
        (psi.transpose() * psi - Eigen::MatrixXd::Identity(nev, nev)).cwiseAbs().maxCoeff();
    if (!(stats.max_residual <= options.max_residual)) {
      return absl::InternalError(absl::StrFormat(
          "eigenpair %d (lambda = %.6g) has relative residual %.3g > max_residual = %.3g; "
          "the eigensolver result is not trustworthy (tighten tolerance or check the mesh)",
          worst + 1, values[worst], stats.max_residual, options.max_residual));
    }
    if (!(stats.max_orthogonality_error <= 1e-6)) {
      return absl::InternalError(
          absl::StrFormat("the eigenvectors are not orthonormal (max |Psi^T Psi - I| = %.3g)",
                          stats.max_orthogonality_error));
    }
  }

  // Back to all #V vertices: phi = D^-1 psi on vertices with area, neighbour means elsewhere.
  spectrum->eigenvalues_ = values.head(k);
  Eigen::MatrixXd& phi = spectrum->eigenvectors_;
  phi.setZero(nv, k);
  for (int i = 0; i < n; ++i) {
    phi.row(active_vertex[i]) = psi.row(i).head(k) / sqrt_mass[i];
  }
  const MeshTopology& t = data->topology;
  for (int v = 0; v < nv; ++v) {
    if (active[v] >= 0) continue;
    int count = 0;
    for (int32_t e = t.offsets[v]; e < t.offsets[v + 1]; ++e) {
      if (active[t.neighbors[e]] >= 0) {
        phi.row(v) += phi.row(t.neighbors[e]);
        ++count;
      }
    }
    if (count > 0) phi.row(v) /= count;
  }
  for (int i = 0; i < k; ++i) {
    Eigen::Index arg;
    phi.col(i).cwiseAbs().maxCoeff(&arg);
    if (phi(arg, i) < 0) phi.col(i) *= -1;
  }
  return std::shared_ptr<const LaplaceBeltramiSpectrum>(std::move(spectrum));
}

}  // namespace fuzzygeo
