#include "core/match/dense_map.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "core/match/dense_nearest.h"
#include "core/match/dense_orientation.h"
#include "core/match/sparse_orientation.h"
#include "core/match/dense_sampling.h"

namespace fuzzygeo {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

absl::Status CheckMesh(const DenseMapMesh& mesh, const char* name, int m, int k_end) {
  if (mesh.data == nullptr) return absl::InvalidArgumentError(absl::StrCat(name, ": no mesh"));
  const int n = mesh.data->num_vertices();
  if (mesh.point_distances == nullptr || mesh.point_distances->rows() != n ||
      mesh.point_distances->cols() != m) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ".point_distances must be #V x m = ", n, " x ", m, " (got ",
        mesh.point_distances == nullptr ? std::string("none")
                                        : absl::StrCat(mesh.point_distances->rows(), " x ",
                                                       mesh.point_distances->cols()),
        ")"));
  }
  if (!mesh.point_distances->allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ".point_distances has non-finite entries (a matched point on another component?)"));
  }
  if (k_end > 0) {
    if (mesh.basis == nullptr || mesh.basis->rows() != n || mesh.basis->cols() < k_end) {
      return absl::InvalidArgumentError(absl::StrCat(
          name, ".basis must be #V x k with #V = ", n, " and k >= k_end = ", k_end, " (got ",
          mesh.basis == nullptr ? std::string("none")
                                : absl::StrCat(mesh.basis->rows(), " x ", mesh.basis->cols()),
          ")"));
    }
  }
  return absl::OkStatus();
}

// Rows `rows` of `m`, columns [0, k).
Embedding Rows(const Eigen::MatrixXd& m, const std::vector<VertexId>& rows, int k) {
  Embedding out(static_cast<int>(rows.size()), k);
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<int>(i)) = m.row(rows[i]).head(k);
  return out;
}

// [spectral | w * geodesic] side by side.
Embedding Concat(const Embedding& spectral, const Embedding& geodesic, double w) {
  Embedding out(spectral.rows(), spectral.cols() + geodesic.cols());
  out.leftCols(spectral.cols()) = spectral;
  out.rightCols(geodesic.cols()) = w * geodesic;
  return out;
}

// The first functional map (k x k) from descriptor functions, row by row:
// min_C ||C b - a||^2 + mu sum_ij (lambda_B,j - lambda_A,i)^2 C_ij^2 (OSBSG12, Eqs. 2-3).
Eigen::MatrixXd DescriptorFunctionalMap(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                        const Eigen::VectorXd& lambda_a,
                                        const Eigen::VectorXd& lambda_b, double mu) {
  const int k = static_cast<int>(a.rows());
  Eigen::MatrixXd c(k, k);
  const Eigen::MatrixXd bbt = b * b.transpose();
  const double scale = std::max(1e-12, std::max(lambda_a[k - 1], lambda_b[k - 1]));
  for (int i = 0; i < k; ++i) {
    Eigen::MatrixXd lhs = bbt;
    for (int j = 0; j < k; ++j) {
      const double d = (lambda_b[j] - lambda_a[i]) / scale;
      lhs(j, j) += mu * d * d + 1e-9;
    }
    c.row(i) = lhs.ldlt().solve(b * a.row(i).transpose()).transpose();
  }
  return c;
}

absl::StatusOr<DenseMap> MapKeptMatches(const DenseMapMesh& source, const DenseMapMesh& target,
                                        const Eigen::MatrixXd& source_distances,
                                        const Eigen::MatrixXd& target_distances,
                                        absl::Span<const VertexId> source_points,
                                        absl::Span<const VertexId> target_points,
                                        absl::Span<const double> confidence,
                                        const DenseMapOptions& options, DenseMap out);

// Matches to drop (indices into the m matches): repeatedly the one whose distances to the
// others disagree most between the meshes, while that exceeds max_distortion (unit-area
// lengths) and more than min_matches remain.
std::vector<int> RejectOutliers(const Eigen::MatrixXd& da, const Eigen::MatrixXd& db,
                                absl::Span<const VertexId> sp, absl::Span<const VertexId> tp,
                                double scale_a, double scale_b, double max_distortion,
                                int min_matches) {
  const int m = static_cast<int>(sp.size());
  Eigen::MatrixXd diff(m, m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      const double a = 0.5 * (da(sp[j], i) + da(sp[i], j)) * scale_a;
      const double b = 0.5 * (db(tp[j], i) + db(tp[i], j)) * scale_b;
      diff(i, j) = std::abs(a - b);
    }
  }
  std::vector<int> rejected;
  std::vector<uint8_t> alive(m, 1);
  int remaining = m;
  while (max_distortion > 0 && remaining > min_matches) {
    int worst = -1;
    double worst_value = 0;
    for (int i = 0; i < m; ++i) {
      if (!alive[i]) continue;
      std::vector<double> d;
      for (int j = 0; j < m; ++j) {
        if (j != i && alive[j]) d.push_back(diff(i, j));
      }
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      const double median = d[d.size() / 2];
      if (median > worst_value) {
        worst_value = median;
        worst = i;
      }
    }
    if (worst < 0 || worst_value <= max_distortion) break;
    alive[worst] = 0;
    rejected.push_back(worst);
    --remaining;
  }
  return rejected;
}

}  // namespace

absl::StatusOr<DenseInit> ParseDenseInit(absl::string_view name) {
  if (name == "geodesic") return DenseInit::kGeodesic;
  if (name == "fmap") return DenseInit::kFunctionalMap;
  return absl::InvalidArgumentError(
      absl::StrCat("dense init '", name, "' is not one of: geodesic, fmap"));
}

absl::string_view DenseInitName(DenseInit init) {
  return init == DenseInit::kGeodesic ? "geodesic" : "fmap";
}

absl::StatusOr<DenseMap> ComputeDenseMap(const DenseMapMesh& source, const DenseMapMesh& target,
                                         absl::Span<const VertexId> source_points,
                                         absl::Span<const VertexId> target_points,
                                         absl::Span<const double> confidence,
                                         const DenseMapOptions& options) {
  const int m = static_cast<int>(source_points.size());
  if (m < 1) return absl::InvalidArgumentError("the dense map needs at least one matched pair");
  if (target_points.size() != source_points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("source_points has ", m,
                                                   " entries, target_points ",
                                                   target_points.size()));
  }
  if (!confidence.empty() && confidence.size() != source_points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("confidence has ", confidence.size(),
                                                   " entries for ", m, " matches"));
  }
  for (size_t i = 0; i < confidence.size(); ++i) {
    if (!(confidence[i] >= 0 && confidence[i] <= 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("confidence[", i, "] = ", confidence[i], " is not in [0, 1]"));
    }
  }
  const bool zoomout = options.k_end > 0;
  if (zoomout && (options.k_start < 1 || options.k_start > options.k_end)) {
    return absl::InvalidArgumentError(absl::StrCat("k_start = ", options.k_start,
                                                   " must be in 1..k_end = ", options.k_end));
  }
  if (options.k_start_max < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("k_start_max = ", options.k_start_max, " must be >= 0"));
  }
  if (zoomout && options.k_step < 1) {
    return absl::InvalidArgumentError(absl::StrCat("k_step = ", options.k_step, " must be >= 1"));
  }
  if (options.k_end < 0) {
    return absl::InvalidArgumentError(absl::StrCat("k_end = ", options.k_end, " must be >= 0"));
  }
  if (!(options.geodesic_weight >= 0) || !std::isfinite(options.geodesic_weight)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "geodesic_weight = ", options.geodesic_weight, " must be finite and >= 0"));
  }
  if (options.samples < 1) {
    return absl::InvalidArgumentError(absl::StrCat("samples = ", options.samples,
                                                   " must be >= 1"));
  }
  if (absl::Status s = CheckMesh(source, "source", m, options.k_end); !s.ok()) return s;
  if (absl::Status s = CheckMesh(target, "target", m, options.k_end); !s.ok()) return s;
  if (absl::Status s = ValidateVertexIds(source.data->mesh, source_points, "source_points");
      !s.ok()) {
    return s;
  }
  if (absl::Status s = ValidateVertexIds(target.data->mesh, target_points, "target_points");
      !s.ok()) {
    return s;
  }
  const bool fmap_init = zoomout && options.init == DenseInit::kFunctionalMap;
  if (fmap_init) {
    for (const DenseMapMesh* mesh : {&source, &target}) {
      if (mesh->eigenvalues == nullptr || mesh->eigenvalues->size() < options.k_start) {
        return absl::InvalidArgumentError(absl::StrCat(
            "init = fmap needs at least k_start = ", options.k_start, " eigenvalues per mesh"));
      }
    }
  }

  if (!(options.max_distortion >= 0) || !std::isfinite(options.max_distortion)) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_distortion = ", options.max_distortion, " must be finite and >= 0"));
  }
  if (options.distortion_samples != 0 && options.distortion_samples < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "distortion_samples = ", options.distortion_samples, " must be 0 (off) or at least 2"));
  }
  if (!(options.orientation_weight >= 0) || !std::isfinite(options.orientation_weight)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "orientation_weight = ", options.orientation_weight, " must be finite and >= 0"));
  }
  if (!(options.triple_orientation_threshold >= 0 && options.triple_orientation_threshold <= 1)) {
    return absl::InvalidArgumentError(absl::StrCat("triple_orientation_threshold = ",
                                                   options.triple_orientation_threshold,
                                                   " must be in [0, 1]"));
  }
  if (options.min_matches < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_matches = ", options.min_matches, " must be >= 1"));
  }

  DenseMap out;
  const MeshData& a = *source.data;
  const MeshData& b = *target.data;
  out.rejected =
      RejectOutliers(*source.point_distances, *target.point_distances, source_points, target_points,
                     1.0 / std::sqrt(a.stats.surface_area), 1.0 / std::sqrt(b.stats.surface_area),
                     options.max_distortion, options.min_matches);
  // The kept matches and their distance columns.
  std::vector<VertexId> kept_source, kept_target;
  std::vector<double> kept_confidence;
  std::vector<int> kept_columns;
  {
    std::vector<uint8_t> drop(m, 0);
    for (int i : out.rejected) drop[i] = 1;
    for (int i = 0; i < m; ++i) {
      if (drop[i]) continue;
      kept_source.push_back(source_points[i]);
      kept_target.push_back(target_points[i]);
      kept_confidence.push_back(confidence.empty() ? 1.0 : confidence[i]);
      kept_columns.push_back(i);
    }
  }
  const Eigen::MatrixXd kept_da = source.point_distances->operator()(Eigen::all, kept_columns);
  const Eigen::MatrixXd kept_db = target.point_distances->operator()(Eigen::all, kept_columns);
  return MapKeptMatches(source, target, kept_da, kept_db, kept_source, kept_target, kept_confidence,
                        options, std::move(out));
}

namespace {

// ZoomOut's first basis size (DenseMapOptions::k_start_max).
int ZoomOutStart(const DenseMapMesh& source, const DenseMapMesh& target,
                 const DenseMapOptions& options) {
  const Eigen::VectorXd* ea = source.eigenvalues;
  const Eigen::VectorXd* eb = target.eigenvalues;
  if (options.k_start_max <= options.k_start || ea == nullptr || eb == nullptr) {
    return options.k_start;
  }
  const int last = static_cast<int>(std::min<Eigen::Index>(
      std::min(options.k_start_max, options.k_end), std::min(ea->size(), eb->size()) - 1));
  int best = options.k_start;
  double best_gap = 0;
  for (int k = std::max(options.k_start, 2); k <= last; ++k) {
    const double gap = std::sqrt(((*ea)[k] / (*ea)[k - 1]) * ((*eb)[k] / (*eb)[k - 1]));
    if (std::isfinite(gap) && gap > best_gap) {
      best_gap = gap;
      best = k;
    }
  }
  return best;
}

absl::StatusOr<DenseMap> MapKeptMatches(const DenseMapMesh& source, const DenseMapMesh& target,
                                        const Eigen::MatrixXd& source_distances,
                                        const Eigen::MatrixXd& target_distances,
                                        absl::Span<const VertexId> source_points,
                                        absl::Span<const VertexId> target_points,
                                        absl::Span<const double> confidence,
                                        const DenseMapOptions& options, DenseMap out) {
  const int m = static_cast<int>(source_points.size());
  const MeshData& a = *source.data;
  const MeshData& b = *target.data;
  const int na = a.num_vertices();
  const bool zoomout = options.k_end > 0;
  const bool fmap_init = zoomout && options.init == DenseInit::kFunctionalMap;
  const int k_start = zoomout ? ZoomOutStart(source, target, options) : 0;
  out.k_start = k_start;

  // Geodesic coordinates in unit-area lengths, match i scaled by sqrt(confidence_i).
  Eigen::RowVectorXd weight = Eigen::RowVectorXd::Ones(m);
  for (size_t i = 0; i < confidence.size(); ++i) weight[i] = std::sqrt(confidence[i]);
  Embedding ga =
      (source_distances * (1.0 / std::sqrt(a.stats.surface_area))).array().rowwise() *
      weight.array();
  Embedding gb =
      (target_distances * (1.0 / std::sqrt(b.stats.surface_area))).array().rowwise() *
      weight.array();

  auto start = Clock::now();
  absl::StatusOr<VertexSamples> sa =
      FarthestPointSamples(a, std::min(options.samples, na), source_points);
  if (!sa.ok()) return sa.status();
  absl::StatusOr<VertexSamples> sb =
      FarthestPointSamples(b, std::min(options.samples, b.num_vertices()), target_points);
  if (!sb.ok()) return sb.status();
  out.source_samples = static_cast<int>(sa->vertices.size());
  out.target_samples = static_cast<int>(sb->vertices.size());
  out.seconds.sampling = Since(start);
  if (absl::Status s = options.stop.Check(); !s.ok()) return s;

  // Pinned pairs as sample indices (a seed is the sample of its own cell).
  std::vector<std::pair<int32_t, int32_t>> pins;
  if (options.pin_matches) {
    for (int i = 0; i < m; ++i) pins.push_back({sa->cell[source_points[i]], sb->cell[target_points[i]]});
  }
  auto pin = [&](std::vector<int32_t>* t) {
    for (const auto& [p, q] : pins) (*t)[p] = q;
  };

  start = Clock::now();
  Embedding ga_s = Rows(ga, sa->vertices, m);
  Embedding gb_s = Rows(gb, sb->vertices, m);
  std::vector<int32_t> t;  // sample of A -> sample of B
  Eigen::MatrixXd c;
  if (fmap_init) {
    const int k = k_start;
    // Descriptors: the geodesic coordinates and a bump exp(-g^2 / (2 0.1^2)) around each match,
    // projected on the first k modes with the full-resolution mass (unit area).
    auto coefficients = [&](const MeshData& d, const Eigen::MatrixXd& basis, const Embedding& g) {
      Eigen::MatrixXd f(g.rows(), 2 * m);
      f.leftCols(m) = g;
      f.rightCols(m) = (-g.array().square() / (2 * 0.01)).exp().matrix();
      const Eigen::VectorXd mass = d.vertex_areas / d.stats.surface_area;
      return Eigen::MatrixXd(basis.leftCols(k).transpose() * mass.asDiagonal() * f);
    };
    c = DescriptorFunctionalMap(coefficients(a, *source.basis, ga),
                                coefficients(b, *target.basis, gb), source.eigenvalues->head(k),
                                target.eigenvalues->head(k), options.commutativity_weight);
    const Embedding pa = Rows(*source.basis, sa->vertices, k);
    const Embedding pb = Rows(*target.basis, sb->vertices, k) * c.transpose();
    t = NearestRows(pa, pb);
  } else {
    t = NearestRows(ga_s, gb_s);
  }
  pin(&t);
  // The orientation columns (dense_orientation.h) join the geodesic coordinates, the target's
  // turned round when the pair reverses them (a mirror-image pair, or a mesh wound inside out):
  // the map then keeps, or reverses, the turn of the matched points everywhere. Whether the
  // pair does is read off the matched points' triples (O at their Fermat points,
  // sparse_orientation.h) when they say it clearly (DenseMapOptions::
  // triple_orientation_threshold; on SHREC'07's hands they are the more reliable), else off
  // the first map's samples (the sum of their columns' products).
  if (options.orientation_weight > 0 && m >= 2) {
    const double scale = options.orientation_weight / std::sqrt(m * (m - 1) / 2.0);
    const Eigen::MatrixXd oa = PairOrientationFields(a, source_distances) * scale;
    Eigen::MatrixXd ob = PairOrientationFields(b, target_distances) * scale;
    double agreement = 0;
    bool by_triples = false;
    if (m >= 3 && options.triple_orientation_threshold < 1) {
      const TripleOrientations ta(a, source_distances, m), tb(b, target_distances, m);
      std::vector<int> identity(m);
      std::iota(identity.begin(), identity.end(), 0);
      agreement = OrientationAgreement(ta, identity, tb, identity);
      by_triples = std::abs(agreement) >= options.triple_orientation_threshold;
    }
    if (!by_triples) {
      agreement = 0;
      for (size_t i = 0; i < t.size(); ++i) {
        agreement += oa.row(sa->vertices[i]).dot(ob.row(sb->vertices[t[i]]));
      }
    }
    out.orientation = agreement < 0 ? -1 : 1;
    if (agreement < 0) ob = -ob;
    auto join = [](const Embedding& g, const Eigen::MatrixXd& o) {
      Embedding j(g.rows(), g.cols() + o.cols());
      j << g, o;
      return j;
    };
    ga = join(ga, oa);
    gb = join(gb, ob);
    ga_s = Rows(ga, sa->vertices, static_cast<int>(ga.cols()));
    gb_s = Rows(gb, sb->vertices, static_cast<int>(gb.cols()));
    if (!fmap_init) {
      t = NearestRows(ga_s, gb_s);
      pin(&t);
    }
  }
  out.seconds.initial = Since(start);
  if (absl::Status s = options.stop.Check(); !s.ok()) return s;

  start = Clock::now();
  const double w = options.geodesic_weight;
  if (zoomout) {
    const Eigen::VectorXd wa = sa->cell_area / sa->cell_area.sum();
    int k = fmap_init ? std::min(k_start + options.k_step, options.k_end) : k_start;
    for (;;) {
      // C = Phi_A^+ Pi_T Phi_B on the samples (cell areas as the mass).
      const Embedding pa = Rows(*source.basis, sa->vertices, k);
      std::vector<VertexId> image(t.size());
      for (size_t i = 0; i < t.size(); ++i) image[i] = sb->vertices[t[i]];
      const Embedding pbt = Rows(*target.basis, image, k);
      c = pa.transpose() * wa.asDiagonal() * pbt;
      const Embedding pb = Rows(*target.basis, sb->vertices, k) * c.transpose();
      t = w > 0 ? NearestRows(Concat(pa, ga_s, w), Concat(pb, gb_s, w)) : NearestRows(pa, pb);
      pin(&t);
      if (absl::Status s = options.stop.Check(); !s.ok()) return s;
      if (k == options.k_end) break;
      k = std::min(k + options.k_step, options.k_end);
    }
    out.functional_map = c;
  }
  out.seconds.zoomout = Since(start);

  // Every source vertex: greedy descent on the target from its sample's image.
  start = Clock::now();
  Embedding ea, eb;
  if (zoomout) {
    const int k = options.k_end;
    Embedding pa = source.basis->leftCols(k);
    Embedding pb = target.basis->leftCols(k) * c.transpose();
    ea = w > 0 ? Concat(pa, ga, w) : std::move(pa);
    eb = w > 0 ? Concat(pb, gb, w) : std::move(pb);
  } else {
    ea = ga;
    eb = gb;
  }
  out.target.assign(na, -1);
  std::vector<double> residual(na, 0.0);
  long steps_total = 0;
  // By increasing distance from the samples: a vertex starts from its parent's image (mapped
  // before it, one edge away), a sample from its sample image. Continuity keeps the descent to
  // a step or two.
  std::vector<int32_t> order(na);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t u, int32_t v) {
    return sa->distance[u] < sa->distance[v] || (sa->distance[u] == sa->distance[v] && u < v);
  });
  for (int i = 0; i < na; ++i) {
    if ((i & 4095) == 0) {
      if (absl::Status s = options.stop.Check(); !s.ok()) return s;
    }
    const int32_t x = order[i];
    const int32_t cell = sa->cell[x];
    const int32_t parent = sa->parent[x];
    const int32_t begin = parent >= 0 ? out.target[parent] : cell >= 0 ? sb->vertices[t[cell]] : 0;
    int steps = 0;
    out.target[x] = DescendToNearest(ea.row(x).data(), eb, b.topology, begin, &residual[x], &steps);
    steps_total += steps;
  }
  // Propagation (as in PatchMatch): the distance coordinates have ridges (cut loci), where a
  // descent can stop at a local minimum away from the true image; a vertex then takes the
  // better image found by descending from its neighbours' images. Measured: on a vertex-
  // permuted copy with 500 samples, one vertex in 2562 was left on such a minimum without it.
  for (int pass = 0; pass < 2; ++pass) {
    int improved = 0;
    for (int i = 0; i < na; ++i) {
      if ((i & 4095) == 0) {
        if (absl::Status s = options.stop.Check(); !s.ok()) return s;
      }
      const int32_t x = order[i];
      for (int k = a.topology.offsets[x]; k < a.topology.offsets[x + 1]; ++k) {
        const int32_t begin = out.target[a.topology.neighbors[k]];
        if (begin == out.target[x]) continue;
        double r = 0;
        int steps = 0;
        const int32_t v = DescendToNearest(ea.row(x).data(), eb, b.topology, begin, &r, &steps);
        steps_total += steps;
        if (r < residual[x]) {
          out.target[x] = v;
          residual[x] = r;
          ++improved;
        }
      }
    }
    if (improved == 0) break;
  }
  for (int i = 0; i < m && options.pin_matches; ++i) {
    out.target[source_points[i]] = target_points[i];
    residual[source_points[i]] = (ea.row(source_points[i]) - eb.row(target_points[i])).squaredNorm();
  }
  out.mean_descent_steps = static_cast<double>(steps_total) / std::max(1, na);
  // Confidence from the residual, relative to the median residual of the samples.
  std::vector<double> sample_residual;
  for (VertexId v : sa->vertices) sample_residual.push_back(residual[v]);
  std::nth_element(sample_residual.begin(), sample_residual.begin() + sample_residual.size() / 2,
                   sample_residual.end());
  // r_0 is floored at 1e-6 of the embedding's mean squared norm: on an exact copy the median
  // residual is 0 and a residual of round-off size must not read as no confidence at all.
  const double scale = ea.rowwise().squaredNorm().mean();
  const double r0 = std::max({1e-300, 1e-6 * scale, sample_residual[sample_residual.size() / 2]});
  out.confidence.resize(na);
  for (int x = 0; x < na; ++x) {
    // In (0, 1]: clamped above 0 where exp underflows.
    out.confidence[x] =
        std::max(std::exp(-residual[x] / (2 * r0)), std::numeric_limits<double>::min());
  }
  out.seconds.full_resolution = Since(start);
  return out;
}

}  // namespace

}  // namespace fuzzygeo
