#include "core/ic/intersection_configuration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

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

std::string IcOptions::CacheKey() const {
  return absl::StrFormat("p=%.17g:w=%s:n=%s:s=%s:b=%d", p, IcWeightingName(weighting),
                         IcNormalizationName(normalization), sigma.CacheKey(), block_vertices);
}

absl::string_view IcWeightingName(IcWeighting weighting) {
  return weighting == IcWeighting::kVertexSum ? "vertex" : "area";
}

absl::StatusOr<IcWeighting> ParseIcWeighting(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "area") return IcWeighting::kAreaNormalized;
  if (n == "vertex") return IcWeighting::kVertexSum;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown IC weighting '", name, "': expected area or vertex"));
}

absl::string_view IcNormalizationName(IcNormalization normalization) {
  return normalization == IcNormalization::kCosine ? "cosine" : "none";
}

absl::StatusOr<IcNormalization> ParseIcNormalization(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "none") return IcNormalization::kNone;
  if (n == "cosine") return IcNormalization::kCosine;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown IC normalization '", name, "': expected none or cosine"));
}

Eigen::VectorXd FuzzyGeodesicIntersection(const Eigen::Ref<const Eigen::VectorXd>& g_pq,
                                          const Eigen::Ref<const Eigen::VectorXd>& g_uv) {
  return g_pq.cwiseProduct(g_uv);
}

absl::StatusOr<IntersectionConfiguration> ComputeIntersectionConfiguration(
    const MeshData& data, const PointSetDistances& distances, const IcOptions& options,
    const StopCondition& stop) {
  auto stopped = [&](Eigen::Index r0, Eigen::Index nv) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s
                  : StoppedIn(absl::StrCat("the intersection configuration, after ", r0, " of ",
                                           nv, " vertices"),
                              s);
  };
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
      if (absl::Status s = stopped(r0, nv); !s.ok()) return s;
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
    if (absl::Status s = stopped(r0, nv); !s.ok()) return s;
    fill.Fill(scale, r0, n, g);
    ic.matrix.selfadjointView<Eigen::Lower>().rankUpdate(g.topRows(n).transpose());
  }
  ic.matrix.triangularView<Eigen::StrictlyUpper>() = ic.matrix.transpose();
  if (options.p != 1.0) ic.matrix = ic.matrix.array().pow(1.0 / options.p).matrix();
  return Normalized(std::move(ic), options.normalization);
}

}  // namespace fuzzygeo
