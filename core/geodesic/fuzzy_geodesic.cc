#include "core/geodesic/fuzzy_geodesic.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace fuzzygeo {

std::string Sigma::CacheKey() const {
  return absl::StrFormat("%s%.17g", kind == Kind::kAbsolute ? "abs" : "frac", value);
}

double PointSetDistances::Diameter() const {
  return pairwise.size() == 0 ? 0.0 : pairwise.maxCoeff();
}

absl::StatusOr<PointSetDistances> ComputePointSetDistances(const DistanceSolver& solver,
                                                           absl::Span<const VertexId> points,
                                                           const StopCondition& stop) {
  if (points.empty()) return absl::InvalidArgumentError("points: the point set is empty");
  if (absl::Status s = ValidatePointSet(solver.mesh_data(), points, "points"); !s.ok()) return s;
  PointSetDistances out;
  out.points.assign(points.begin(), points.end());
  absl::StatusOr<Eigen::MatrixXd> fields = solver.Distances(points, stop);
  if (!fields.ok()) return fields.status();
  out.fields = *std::move(fields);
  const int m = out.size();
  out.pairwise.resize(m, m);
  for (int i = 0; i < m; ++i) {
    out.pairwise(i, i) = 0.0;
    for (int j = i + 1; j < m; ++j) {
      const double d = 0.5 * (out.fields(points[j], i) + out.fields(points[i], j));
      out.pairwise(i, j) = out.pairwise(j, i) = d;
    }
  }
  return out;
}

absl::StatusOr<double> ResolveSigma(const Sigma& sigma, const PointSetDistances& distances) {
  if (!(sigma.value > 0) || !std::isfinite(sigma.value)) {
    return absl::InvalidArgumentError(
        absl::StrCat(sigma.kind == Sigma::Kind::kAbsolute ? "sigma" : "sigma_fraction", " = ",
                     sigma.value, " must be a positive finite number"));
  }
  if (sigma.kind == Sigma::Kind::kAbsolute) return sigma.value;
  const double diameter = distances.Diameter();
  if (!(diameter > 0)) {
    return absl::InvalidArgumentError(
        "sigma_fraction needs a point set with a positive geodesic diameter (at least two "
        "distinct points); give an absolute sigma instead");
  }
  return sigma.value * diameter;
}

Eigen::VectorXd FuzzyGeodesic(const Eigen::Ref<const Eigen::VectorXd>& d_p,
                              const Eigen::Ref<const Eigen::VectorXd>& d_q, double d_pq,
                              double sigma) {
  // Vertices on another component have infinite distances: the detour is infinite and G = 0.
  return (-((d_p + d_q).array() - d_pq).abs() / sigma).exp().matrix();
}

Eigen::VectorXd FuzzyGeodesic(const PointSetDistances& distances, int i, int j, double sigma) {
  return FuzzyGeodesic(distances.fields.col(i), distances.fields.col(j),
                       distances.pairwise(i, j), sigma);
}

absl::StatusOr<Eigen::VectorXd> FuzzyGeodesicSum(const PointSetDistances& distances, double sigma,
                                                 const StopCondition& stop) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(distances.fields.rows());
  for (int i = 0; i < distances.size(); ++i) {
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn(absl::StrCat("the fuzzy geodesic sum, after the pairs of ", i, " of ",
                                    distances.size(), " points"),
                       s);
    }
    for (int j = i + 1; j < distances.size(); ++j) sum += FuzzyGeodesic(distances, i, j, sigma);
  }
  return sum;
}

Eigen::VectorXd FuzzyGeodesicSum(const PointSetDistances& distances, double sigma) {
  return *FuzzyGeodesicSum(distances, sigma, StopCondition());
}

namespace {
// Largest exponent p d(s_i, s_j) / sigma for which G^p is evaluated as a product.
constexpr double kMaxProductExponent = 300.0;
}  // namespace

FuzzyGeodesicBlock::FuzzyGeodesicBlock(const PointSetDistances& d, double p_over_sigma,
                                       Eigen::Index block)
    : d_(d), p_over_sigma_(p_over_sigma) {
  product_ = p_over_sigma * d.Diameter() <= kMaxProductExponent;
  if (product_) e_.resize(block, d.size());
}

void FuzzyGeodesicBlock::Fill(const Eigen::VectorXd* scale, Eigen::Index r0, Eigen::Index n,
                              Eigen::MatrixXd& out) {
  const int m = d_.size();
  if (product_) {
    for (int i = 0; i < m; ++i) {
      e_.col(i).head(n).array() = (-p_over_sigma_ * d_.fields.col(i).segment(r0, n)).array().exp();
    }
  }
  int c = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = i; j < m; ++j, ++c) {
      auto col = out.col(c).head(n);
      const double dij = d_.pairwise(i, j);
      if (product_) {
        col.array() = e_.col(i).head(n).array() * e_.col(j).head(n).array() *
                      std::exp(p_over_sigma_ * dij);
        if (col.maxCoeff() > 1.0) {
          for (Eigen::Index x = 0; x < n; ++x) {
            if (col[x] > 1.0) col[x] = 1.0 / col[x];
          }
        }
      } else {
        col.array() = (-p_over_sigma_ * ((d_.fields.col(i).segment(r0, n) +
                                          d_.fields.col(j).segment(r0, n)).array() - dij).abs())
                          .exp();
      }
      if (scale != nullptr) col.array() *= scale->segment(r0, n).array();
    }
  }
}

}  // namespace fuzzygeo
