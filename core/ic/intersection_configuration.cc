#include "core/ic/intersection_configuration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

absl::Status ValidateInputs(const MeshData& data, const PointSetDistances& d,
                            const IcOptions& options) {
  if (!(options.p >= 1.0)) {  // also rejects NaN
    return absl::InvalidArgumentError(absl::StrCat(
        "p = ", options.p, " is not a norm exponent: Definition 4.2 needs p >= 1 or +infinity"));
  }
  if (options.block_vertices < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("block_vertices = ", options.block_vertices, " must be at least 1"));
  }
  const int m = d.size();
  if (m == 0) return absl::InvalidArgumentError("distances: the point set is empty");
  if (d.fields.rows() != data.num_vertices() || d.fields.cols() != m) {
    return absl::InvalidArgumentError(absl::StrCat(
        "distances.fields is ", d.fields.rows(), " x ", d.fields.cols(), " but the mesh has ",
        data.num_vertices(), " vertices and the point set ", m,
        " points: the distances were computed on another mesh"));
  }
  if (d.pairwise.rows() != m || d.pairwise.cols() != m) {
    return absl::InvalidArgumentError(absl::StrCat("distances.pairwise is ", d.pairwise.rows(),
                                                   " x ", d.pairwise.cols(), ", expected ", m,
                                                   " x ", m));
  }
  if (data.vertex_areas.size() != data.num_vertices()) {
    return absl::InvalidArgumentError("mesh data has no vertex areas (use PrepareMesh)");
  }
  return absl::OkStatus();
}

// Largest exponent p d(s_i, s_j) / sigma for which G^p is evaluated as a product (below).
constexpr double kMaxProductExponent = 300.0;

// Column c of `out` (rows [0, n)) = scale(x) * G_ij(x)^p for the block of vertices starting at
// row r0, for every pair c = (i, j), i <= j.
//
// G_ij^p = exp(-p |d_i + d_j - d_ij| / sigma). When d_i(x) + d_j(x) >= d_ij (the triangle
// inequality: exact for Dijkstra, nearly so for the heat method) that is the product
// E_i(x) E_j(x) exp(p d_ij / sigma) with E_i = exp(-p d_i / sigma): m exponentials per vertex
// instead of m (m + 1) / 2. Where the inequality fails the product P exceeds 1 and the true
// value is 1 / P. `product` is false when exp(p d_ij / sigma) could overflow; then every entry
// gets its own exponential.
class FuzzyGeodesicBlock {
 public:
  FuzzyGeodesicBlock(const PointSetDistances& d, double p_over_sigma, Eigen::Index block)
      : d_(d), p_over_sigma_(p_over_sigma) {
    product_ = p_over_sigma * d.Diameter() <= kMaxProductExponent;
    if (product_) e_.resize(block, d.size());
  }

  void Fill(const Eigen::VectorXd* scale, Eigen::Index r0, Eigen::Index n,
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

 private:
  const PointSetDistances& d_;
  double p_over_sigma_;
  bool product_;
  Eigen::MatrixXd e_;  // block x m: E_i
};

IntersectionConfiguration Normalized(IntersectionConfiguration ic, IcNormalization normalization) {
  ic.normalization = normalization;
  if (normalization == IcNormalization::kCosine) {
    // IC(a, b) / sqrt(IC(a, a) IC(b, b)); a vanishing diagonal entry (a fuzzy geodesic with no
    // mass, impossible for sigma > 0 on a mesh with area) leaves its row as it is.
    Eigen::VectorXd inv = ic.matrix.diagonal().cwiseSqrt();
    for (Eigen::Index a = 0; a < inv.size(); ++a) inv[a] = inv[a] > 0 ? 1.0 / inv[a] : 1.0;
    ic.matrix = inv.asDiagonal() * ic.matrix * inv.asDiagonal();
  }
  return ic;
}

}  // namespace

absl::StatusOr<IntersectionConfiguration> ComputeIntersectionConfiguration(
    const MeshData& data, const PointSetDistances& distances, const IcOptions& options) {
  if (absl::Status s = ValidateInputs(data, distances, options); !s.ok()) return s;
  absl::StatusOr<double> sigma = ResolveSigma(options.sigma, distances);
  if (!sigma.ok()) return sigma.status();

  IntersectionConfiguration ic;
  ic.m = distances.size();
  ic.sigma = *sigma;
  ic.p = options.p;
  ic.weighting = options.weighting;
  const int num_pairs = ic.num_pairs();
  const Eigen::Index nv = data.num_vertices();
  const Eigen::Index block = std::min<Eigen::Index>(options.block_vertices, nv);
  Eigen::MatrixXd g(block, num_pairs);
  ic.matrix = Eigen::MatrixXd::Zero(num_pairs, num_pairs);

  if (std::isinf(options.p)) {
    // ||G_a G_b||_inf = max_x G_a(x) G_b(x): a direct loop over blocks of vertices.
    FuzzyGeodesicBlock fill(distances, 1.0 / ic.sigma, block);
    for (Eigen::Index r0 = 0; r0 < nv; r0 += block) {
      const Eigen::Index n = std::min(block, nv - r0);
      fill.Fill(nullptr, r0, n, g);
      for (int a = 0; a < num_pairs; ++a) {
        for (int b = a; b < num_pairs; ++b) {
          const double mx = g.col(a).head(n).cwiseProduct(g.col(b).head(n)).maxCoeff();
          ic.matrix(a, b) = std::max(ic.matrix(a, b), mx);
        }
      }
    }
    ic.matrix.triangularView<Eigen::StrictlyLower>() = ic.matrix.transpose();
    return Normalized(std::move(ic), options.normalization);
  }

  // Finite p: IC^p = sum over blocks of H^T H, H = sqrt(w) G^p. The symmetric rank-k update
  // computes only the lower triangle (half the flops of a GEMM of the same shape).
  Eigen::VectorXd sqrt_w;
  if (options.weighting == IcWeighting::kAreaNormalized) {
    const double total = data.vertex_areas.sum();
    if (!(total > 0)) {
      return absl::InvalidArgumentError("the mesh has zero total area: no area weights");
    }
    sqrt_w = (data.vertex_areas / total).cwiseSqrt();
  }
  const Eigen::VectorXd* scale =
      options.weighting == IcWeighting::kAreaNormalized ? &sqrt_w : nullptr;
  FuzzyGeodesicBlock fill(distances, options.p / ic.sigma, block);
  for (Eigen::Index r0 = 0; r0 < nv; r0 += block) {
    const Eigen::Index n = std::min(block, nv - r0);
    fill.Fill(scale, r0, n, g);
    ic.matrix.selfadjointView<Eigen::Lower>().rankUpdate(g.topRows(n).transpose());
  }
  ic.matrix.triangularView<Eigen::StrictlyUpper>() = ic.matrix.transpose();
  if (options.p != 1.0) ic.matrix = ic.matrix.array().pow(1.0 / options.p).matrix();
  return Normalized(std::move(ic), options.normalization);
}

}  // namespace fuzzygeo
