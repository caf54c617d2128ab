#include "core/ic/gdd_scorer.h"

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {

std::string GddOptions::CacheKey() const {
  return normalization == GddNormalization::kPointSetDiameter ? "diameter" : "none";
}

namespace {

class GddScorer;

// The partial map in order space: position x is source point order[x].
class GddEvaluator final : public PartialMapEvaluator {
 public:
  GddEvaluator(const GddScorer& scorer, absl::Span<const int> order);

  double ExtensionCost(int q, int t) const override;
  double ExtensionCostIncrease(int q, int t) const override;
  double PairCost(int q, int t, int r, int u) const override;
  double PairCostIncrease(int, int, int, int) const override { return 0.0; }

 protected:
  void OnPush(int) override {}
  void OnPop() override {}

 private:
  const GddScorer& scorer_;
  Eigen::MatrixXd dx_;  // m x m source distances in order space
};

class GddScorer final : public CorrespondenceScorer {
 public:
  GddScorer(Eigen::MatrixXd dx, Eigen::MatrixXd dy) : dx_(std::move(dx)), dy_(std::move(dy)) {}

  absl::string_view name() const override { return "gdd"; }
  int source_size() const override { return static_cast<int>(dx_.rows()); }
  int target_size() const override { return static_cast<int>(dy_.rows()); }

  double Score(absl::Span<const int> map) const override {
    double sum = 0.0;
    for (int j = 0; j < dx_.cols(); ++j) {
      for (int i = 0; i < dx_.rows(); ++i) sum += std::abs(dx_(i, j) - dy_(map[i], map[j]));
    }
    return sum;
  }

  std::unique_ptr<PartialMapEvaluator> NewEvaluator(absl::Span<const int> order) const override {
    return std::make_unique<GddEvaluator>(*this, order);
  }

  const Eigen::MatrixXd& dx() const { return dx_; }
  const Eigen::MatrixXd& dy() const { return dy_; }

 private:
  Eigen::MatrixXd dx_, dy_;
};

GddEvaluator::GddEvaluator(const GddScorer& scorer, absl::Span<const int> order)
    : scorer_(scorer) {
  const int m = scorer.source_size();
  dx_.resize(m, m);
  for (int y = 0; y < m; ++y) {
    for (int x = 0; x < m; ++x) dx_(x, y) = scorer.dx()(order[x], order[y]);
  }
}

double GddEvaluator::ExtensionCost(int q, int t) const {
  const Eigen::MatrixXd& dy = scorer_.dy();
  absl::Span<const int> tgt = targets();
  double cost = 0.0;
  for (int x = 0; x < level(); ++x) cost += std::abs(dx_(x, q) - dy(tgt[x], t));
  return 2.0 * cost;  // (i, j) and (j, i); the diagonal terms are 0
}

double GddEvaluator::ExtensionCostIncrease(int q, int t) const {
  const int p = level() - 1;
  return 2.0 * std::abs(dx_(p, q) - scorer_.dy()(targets()[p], t));
}

double GddEvaluator::PairCost(int q, int t, int r, int u) const {
  return 2.0 * std::abs(dx_(q, r) - scorer_.dy()(t, u));
}

absl::StatusOr<Eigen::MatrixXd> Prepare(const PointSetDistances& d, const GddOptions& options,
                                        const char* name) {
  if (d.pairwise.rows() != d.pairwise.cols() || d.pairwise.rows() < 1) {
    return absl::InvalidArgumentError(absl::StrCat(name, ".pairwise is ", d.pairwise.rows(),
                                                   " x ", d.pairwise.cols(),
                                                   ": expected a non-empty square matrix"));
  }
  if (options.normalization == GddNormalization::kNone) return d.pairwise;
  const double diameter = d.pairwise.maxCoeff();
  if (!(diameter > 0) || !std::isfinite(diameter)) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the point set's geodesic diameter is ", diameter,
        ", cannot normalise by it (GddNormalization::kPointSetDiameter)"));
  }
  return Eigen::MatrixXd(d.pairwise / diameter);
}

}  // namespace

absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> MakeGddScorer(
    const PointSetDistances& source, const PointSetDistances& target,
    const GddOptions& options) {
  absl::StatusOr<Eigen::MatrixXd> dx = Prepare(source, options, "source");
  if (!dx.ok()) return dx.status();
  absl::StatusOr<Eigen::MatrixXd> dy = Prepare(target, options, "target");
  if (!dy.ok()) return dy.status();
  if (dx->rows() > dy->rows()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the source has ", dx->rows(), " points and the target ", dy->rows(),
                     ": an injective map needs at least as many target points"));
  }
  return std::unique_ptr<CorrespondenceScorer>(new GddScorer(*std::move(dx), *std::move(dy)));
}

absl::StatusOr<double> GddScore(const PointSetDistances& source, const PointSetDistances& target,
                                absl::Span<const int> map, const GddOptions& options) {
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      MakeGddScorer(source, target, options);
  if (!scorer.ok()) return scorer.status();
  return ScoreValidatedMap(**scorer, map);
}

}  // namespace fuzzygeo
