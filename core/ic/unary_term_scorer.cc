#include "core/ic/unary_term_scorer.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

class UnaryTermScorer;

// Forwards to the pairwise evaluator; adds w U(order[q], t) to ExtensionCost only.
class UnaryTermEvaluator final : public PartialMapEvaluator {
 public:
  UnaryTermEvaluator(std::unique_ptr<PartialMapEvaluator> pairwise, const double* unary_rows,
                     std::vector<int> order, int mt)
      : pairwise_(std::move(pairwise)), unary_(unary_rows), order_(std::move(order)), mt_(mt) {}

  double ExtensionCost(int q, int t) const override {
    return pairwise_->ExtensionCost(q, t) + unary_[static_cast<size_t>(order_[q]) * mt_ + t];
  }
  double ExtensionCostIncrease(int q, int t) const override {
    return pairwise_->ExtensionCostIncrease(q, t);
  }
  double PairCost(int q, int t, int r, int u) const override {
    return pairwise_->PairCost(q, t, r, u);
  }
  double PairCostIncrease(int q, int t, int r, int u) const override {
    return pairwise_->PairCostIncrease(q, t, r, u);
  }
  void PairCostIncreases(int q, int t, int r, absl::Span<const int> us,
                         double* out) const override {
    pairwise_->PairCostIncreases(q, t, r, us, out);
  }

 protected:
  void OnPush(int t) override { pairwise_->Push(t); }
  void OnPop() override { pairwise_->Pop(); }

 private:
  std::unique_ptr<PartialMapEvaluator> pairwise_;
  const double* unary_;  // m x m', row-major, weight folded in; owned by the scorer
  std::vector<int> order_;
  int mt_;
};

class UnaryTermScorer final : public CorrespondenceScorer {
 public:
  UnaryTermScorer(std::unique_ptr<CorrespondenceScorer> pairwise, const Eigen::MatrixXd& unary,
                  double weight, const std::string& unary_name)
      : pairwise_(std::move(pairwise)),
        name_(absl::StrCat(pairwise_->name(), "+", unary_name)),
        mt_(pairwise_->target_size()),
        unary_(static_cast<size_t>(unary.size())) {
    for (int i = 0; i < unary.rows(); ++i) {
      for (int t = 0; t < unary.cols(); ++t) {
        unary_[static_cast<size_t>(i) * mt_ + t] = weight * unary(i, t);
      }
    }
  }

  absl::string_view name() const override { return name_; }
  int source_size() const override { return pairwise_->source_size(); }
  int target_size() const override { return mt_; }

  double Score(absl::Span<const int> map) const override {
    double sum = pairwise_->Score(map);
    for (size_t i = 0; i < map.size(); ++i) sum += unary_[i * mt_ + map[i]];
    return sum;
  }

  std::unique_ptr<PartialMapEvaluator> NewEvaluator(absl::Span<const int> order) const override {
    return std::make_unique<UnaryTermEvaluator>(pairwise_->NewEvaluator(order), unary_.data(),
                                                std::vector<int>(order.begin(), order.end()),
                                                mt_);
  }

 private:
  std::unique_ptr<CorrespondenceScorer> pairwise_;
  std::string name_;
  int mt_;
  std::vector<double> unary_;  // m x m', row-major, times the weight
};

}  // namespace

absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> AddUnaryTerm(
    std::unique_ptr<CorrespondenceScorer> pairwise, Eigen::MatrixXd unary, double weight,
    const std::string& unary_name) {
  if (pairwise == nullptr) return absl::InvalidArgumentError("no pairwise scorer");
  if (unary.rows() != pairwise->source_size() || unary.cols() != pairwise->target_size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the unary term is ", unary.rows(), " x ", unary.cols(), " but the scorer maps ",
        pairwise->source_size(), " points into ", pairwise->target_size()));
  }
  if (!(weight >= 0) || !std::isfinite(weight)) {
    return absl::InvalidArgumentError(
        absl::StrCat("weight = ", weight, " must be a finite number >= 0"));
  }
  for (int i = 0; i < unary.rows(); ++i) {
    for (int t = 0; t < unary.cols(); ++t) {
      if (!(unary(i, t) >= 0) || !std::isfinite(unary(i, t))) {
        return absl::InvalidArgumentError(absl::StrCat(
            "unary(", i, ", ", t, ") = ", unary(i, t),
            " must be finite and >= 0 (the searches' bounds assume non-negative terms)"));
      }
    }
  }
  return std::unique_ptr<CorrespondenceScorer>(
      new UnaryTermScorer(std::move(pairwise), unary, weight, unary_name));
}

double UnaryWeightPerIcdTerm(double lambda, int m) {
  return lambda * static_cast<double>(m) * m * m;
}

}  // namespace fuzzygeo
