#include "core/ic/icd_scorer.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

// The weight of the term between unordered pairs a and b of one point set, from what the map
// preserves (a pair is diagonal iff its image is; a == b iff h(a) == h(b)), so folding it into
// both matrices gives w |A - B| = |wA - wB|.
double TermWeight(bool a_diagonal, bool b_diagonal, bool same, const IcdOptions& options) {
  if (!options.include_diagonal_pairs && (a_diagonal || b_diagonal)) return 0.0;
  if (options.sum == IcdSum::kOrderedTuples) {
    return (a_diagonal ? 1.0 : 2.0) * (b_diagonal ? 1.0 : 2.0);
  }
  return same ? 1.0 : 0.5;  // the full P x P sum counts {a, b} twice unless a == b
}

Eigen::MatrixXd WeightedMatrix(const IntersectionConfiguration& ic, const IcdOptions& options) {
  const int m = ic.m;
  std::vector<bool> diagonal(ic.num_pairs());
  for (int i = 0; i < m; ++i) {
    for (int j = i; j < m; ++j) diagonal[IntersectionConfiguration::PairIndex(i, j, m)] = i == j;
  }
  Eigen::MatrixXd w = ic.matrix;
  for (int b = 0; b < ic.num_pairs(); ++b) {
    for (int a = 0; a < ic.num_pairs(); ++a) {
      w(a, b) *= TermWeight(diagonal[a], diagonal[b], a == b, options);
    }
  }
  return w;
}

class IcdScorer;

// The partial map lives in "order space": source point order[x] is called x, and the unordered
// pair {x, y}, x <= y, has index y (y + 1) / 2 + x. The pairs among the first L assigned points
// are then exactly indices [0, L (L + 1) / 2), so the inner loops read contiguous rows of the
// (reindexed) source matrix and gather from the target matrix.
class IcdEvaluator final : public PartialMapEvaluator {
 public:
  IcdEvaluator(const IcdScorer& scorer, absl::Span<const int> order);

  double ExtensionCost(int q, int t) const override;
  double ExtensionCostIncrease(int q, int t) const override;
  double PairCost(int q, int t, int r, int u) const override;
  double PairCostIncrease(int q, int t, int r, int u) const override;
  void PairCostIncreases(int q, int t, int r, absl::Span<const int> us,
                         double* out) const override;

 protected:
  void OnPush(int t) override;
  void OnPop() override {
    const int l = level() - 1;
    target_pairs_.resize(l * (l + 1) / 2);
  }

 private:
  const IcdScorer& scorer_;
  int num_pairs_;
  std::vector<double> a_;           // P x P, row-major, order-space pair indices
  std::vector<int> target_pairs_;   // target pair index of each assigned order-space pair
  mutable std::vector<int> new_a_;  // scratch: L + 1 source pairs of a candidate point
  mutable std::vector<int> new_b_;  // scratch: their target pairs
  mutable std::vector<int> new_a2_, new_b2_;  // scratch: the same for a second point
  mutable std::vector<double> scratch_a_, scratch_b_;

  // Order-space index of the unordered pair {x, y}.
  static int OrderPair(int x, int y) {
    return std::max(x, y) * (std::max(x, y) + 1) / 2 + std::min(x, y);
  }
  // Fills (pairs, targets)[0 .. level] with the pairs {x, q}, x assigned, then {q, q}.
  void NewPairs(int q, int t, std::vector<int>& pairs, std::vector<int>& target_pairs) const;
};

class IcdScorer final : public CorrespondenceScorer {
 public:
  IcdScorer(const IntersectionConfiguration& source, const IntersectionConfiguration& target,
            const IcdOptions& options)
      : m_(source.m),
        mt_(target.m),
        a_(WeightedMatrix(source, options)),
        b_(WeightedMatrix(target, options)),
        target_pair_(mt_ * mt_) {
    for (int i = 0; i < mt_; ++i) {
      for (int j = 0; j < mt_; ++j) {
        target_pair_[i * mt_ + j] = IntersectionConfiguration::PairIndex(i, j, mt_);
      }
    }
  }

  absl::string_view name() const override { return "icd"; }
  int source_size() const override { return m_; }
  int target_size() const override { return mt_; }

  double Score(absl::Span<const int> map) const override {
    const int num_pairs = m_ * (m_ + 1) / 2;
    std::vector<int> image(num_pairs);
    for (int i = 0; i < m_; ++i) {
      for (int j = i; j < m_; ++j) {
        image[IntersectionConfiguration::PairIndex(i, j, m_)] = TargetPair(map[i], map[j]);
      }
    }
    double sum = 0.0;
    for (int b = 0; b < num_pairs; ++b) {
      const double* col_a = a_.data() + static_cast<size_t>(b) * a_.rows();
      const double* col_b = b_.data() + static_cast<size_t>(image[b]) * b_.rows();
      for (int a = 0; a < num_pairs; ++a) sum += std::abs(col_a[a] - col_b[image[a]]);
    }
    return sum;
  }

  std::unique_ptr<PartialMapEvaluator> NewEvaluator(absl::Span<const int> order) const override {
    return std::make_unique<IcdEvaluator>(*this, order);
  }

  int TargetPair(int s, int t) const { return target_pair_[s * mt_ + t]; }
  const int* TargetPairRow(int s) const { return target_pair_.data() + s * mt_; }
  const Eigen::MatrixXd& source_matrix() const { return a_; }
  // Column ta of the symmetric target matrix, which is also its row.
  const double* TargetRow(int ta) const {
    return b_.data() + static_cast<size_t>(ta) * b_.rows();
  }

 private:
  int m_, mt_;
  Eigen::MatrixXd a_, b_;  // weighted IC matrices, IntersectionConfiguration::PairIndex order
  std::vector<int> target_pair_;  // mt x mt
};

IcdEvaluator::IcdEvaluator(const IcdScorer& scorer, absl::Span<const int> order)
    : scorer_(scorer), num_pairs_(scorer.source_size() * (scorer.source_size() + 1) / 2) {
  const int m = scorer.source_size();
  std::vector<int> original(num_pairs_);  // order-space pair -> IntersectionConfiguration pair
  for (int y = 0; y < m; ++y) {
    for (int x = 0; x <= y; ++x) {
      original[y * (y + 1) / 2 + x] = IntersectionConfiguration::PairIndex(order[x], order[y], m);
    }
  }
  const Eigen::MatrixXd& a = scorer.source_matrix();
  a_.resize(static_cast<size_t>(num_pairs_) * num_pairs_);
  for (int r = 0; r < num_pairs_; ++r) {
    for (int c = 0; c < num_pairs_; ++c) {
      a_[static_cast<size_t>(r) * num_pairs_ + c] = a(original[r], original[c]);
    }
  }
  target_pairs_.reserve(num_pairs_);
  new_a_.resize(m + 1);
  new_b_.resize(m + 1);
  new_a2_.resize(m + 1);
  new_b2_.resize(m + 1);
}

double IcdEvaluator::ExtensionCost(int q, int t) const {
  const int l = level();
  const int num_old = l * (l + 1) / 2;
  NewPairs(q, t, new_a_, new_b_);
  const int* old_b = target_pairs_.data();
  double cost = 0.0;
  for (int k = 0; k <= l; ++k) {
    const double* ra = a_.data() + static_cast<size_t>(new_a_[k]) * num_pairs_;
    const double* rb = scorer_.TargetRow(new_b_[k]);
    // Terms (new pair, assigned pair) appear twice in the full sum: (a, b) and (b, a).
    double with_old = 0.0;
    for (int b = 0; b < num_old; ++b) with_old += std::abs(ra[b] - rb[old_b[b]]);
    double with_new = 0.0;
    for (int k2 = 0; k2 <= l; ++k2) with_new += std::abs(ra[new_a_[k2]] - rb[new_b_[k2]]);
    cost += 2.0 * with_old + with_new;
  }
  return cost;
}

double IcdEvaluator::ExtensionCostIncrease(int q, int t) const {
  const int l = level();  // order[0 .. l) assigned, p = l - 1 the last one
  const int p = l - 1;
  const int num_assigned = l * (l + 1) / 2;  // pairs among the assigned points
  const int base_p = p * (p + 1) / 2;        // pairs {y, p}, y <= p: [base_p, base_p + p]
  NewPairs(q, t, new_a_, new_b_);
  const int* old_b = target_pairs_.data();
  auto row_a = [&](int k) { return a_.data() + static_cast<size_t>(new_a_[k]) * num_pairs_; };
  // Terms (a, b) with q in a and b among the assigned pairs, counted twice (a, b), (b, a), that
  // contain p: a = {q, p} with any b, or a = {q, x}, x != p, with b = {y, p}.
  double with_assigned = 0.0;
  {
    const double* ra = row_a(p);
    const double* rb = scorer_.TargetRow(new_b_[p]);
    for (int b = 0; b < num_assigned; ++b) with_assigned += std::abs(ra[b] - rb[old_b[b]]);
  }
  for (int k = 0; k <= l; ++k) {
    if (k == p) continue;
    const double* ra = row_a(k);
    const double* rb = scorer_.TargetRow(new_b_[k]);
    for (int b = base_p; b <= base_p + p; ++b) with_assigned += std::abs(ra[b] - rb[old_b[b]]);
  }
  // Terms between two pairs of q, {q, x} and {q, y}, with x = p or y = p.
  const double* ra = row_a(p);
  const double* rb = scorer_.TargetRow(new_b_[p]);
  double among_new = 0.0;
  for (int k = 0; k <= l; ++k) {
    if (k != p) among_new += std::abs(ra[new_a_[k]] - rb[new_b_[k]]);
  }
  return 2.0 * with_assigned + 2.0 * among_new + std::abs(ra[new_a_[p]] - rb[new_b_[p]]);
}

void IcdEvaluator::NewPairs(int q, int t, std::vector<int>& pairs,
                            std::vector<int>& target_pairs) const {
  const int l = level();
  const int base = q * (q + 1) / 2;
  absl::Span<const int> tgt = targets();
  for (int x = 0; x < l; ++x) {
    pairs[x] = base + x;
    target_pairs[x] = scorer_.TargetPair(t, tgt[x]);
  }
  pairs[l] = base + q;
  target_pairs[l] = scorer_.TargetPair(t, t);
}

double IcdEvaluator::PairCost(int q, int t, int r, int u) const {
  // Ordered terms (a, b) whose points cover q and r: a or b is {q, r} (with any pair of
  // assigned points, q or r), or one is a pair of q and the other a pair of r.
  const int l = level();
  const int num_old = l * (l + 1) / 2;
  NewPairs(q, t, new_a_, new_b_);
  NewPairs(r, u, new_a2_, new_b2_);
  const int qr = OrderPair(q, r);
  const int tqr = scorer_.TargetPair(t, u);
  const double* ra = a_.data() + static_cast<size_t>(qr) * num_pairs_;
  const double* rb = scorer_.TargetRow(tqr);
  double with_qr = 0.0;
  for (int b = 0; b < num_old; ++b) with_qr += std::abs(ra[b] - rb[target_pairs_[b]]);
  for (int k = 0; k <= l; ++k) {
    with_qr += std::abs(ra[new_a_[k]] - rb[new_b_[k]]) + std::abs(ra[new_a2_[k]] - rb[new_b2_[k]]);
  }
  double cross = 0.0;
  for (int k = 0; k <= l; ++k) {
    const double* rq = a_.data() + static_cast<size_t>(new_a_[k]) * num_pairs_;
    const double* rbq = scorer_.TargetRow(new_b_[k]);
    for (int k2 = 0; k2 <= l; ++k2) cross += std::abs(rq[new_a2_[k2]] - rbq[new_b2_[k2]]);
  }
  return std::abs(ra[qr] - rb[tqr]) + 2.0 * with_qr + 2.0 * cross;
}

double IcdEvaluator::PairCostIncrease(int q, int t, int r, int u) const {
  double out = 0.0;
  PairCostIncreases(q, t, r, absl::MakeConstSpan(&u, 1), &out);
  return out;
}

void IcdEvaluator::PairCostIncreases(int q, int t, int r, absl::Span<const int> us,
                                     double* out) const {
  // The ordered terms whose points cover p (assigned last), q and r: one pair is {p, q}, {p, r}
  // or {q, r} and the other contains the remaining point, each unordered pair of pairs twice.
  // Everything that does not depend on u is hoisted out of the loop: the source-side values of
  // the three groups and the target pairs of q's pairs.
  const int l = level();
  const int p = l - 1;
  const int tp = targets()[p];
  absl::Span<const int> tgt = targets();
  NewPairs(q, t, new_a_, new_b_);
  const int base_r = r * (r + 1) / 2, base_p = p * (p + 1) / 2;
  const int qr = OrderPair(q, r);
  const double* a_pq = a_.data() + static_cast<size_t>(new_a_[p]) * num_pairs_;
  const double* a_pr = a_.data() + static_cast<size_t>(base_r + p) * num_pairs_;
  const double* a_qr = a_.data() + static_cast<size_t>(qr) * num_pairs_;
  const double* b_pq = scorer_.TargetRow(new_b_[p]);
  std::vector<double>& pq_r = scratch_a_;  // A({p,q}, {x,r}) for x < l, then {r,r}
  std::vector<double>& pr_q = scratch_b_;  // A({p,r}, {x,q}) for x < l, then {q,q}
  pq_r.resize(l + 1);
  pr_q.resize(l + 1);
  for (int x = 0; x < l; ++x) pq_r[x] = a_pq[base_r + x];
  pq_r[l] = a_pq[base_r + r];
  for (int k = 0; k <= l; ++k) pr_q[k] = a_pr[new_a_[k]];
  const double pq_qr = a_pq[qr], pr_qr = a_pr[qr];
  const int* old_b = target_pairs_.data() + base_p;  // targets of {x, p}, x <= p
  const double* qr_p = a_qr + base_p;
  for (size_t i = 0; i < us.size(); ++i) {
    const int u = us[i];
    if (u == t) continue;
    const int* tp_u = scorer_.TargetPairRow(u);
    const int tqr = scorer_.TargetPair(t, u);
    // {p, q} with {x, r}, {r, r}, {q, r}.
    double sum = std::abs(pq_r[l] - b_pq[tp_u[u]]) + std::abs(pq_qr - b_pq[tqr]);
    for (int x = 0; x < l; ++x) sum += std::abs(pq_r[x] - b_pq[tp_u[tgt[x]]]);
    // {p, r} with {x, q} (x != p), {q, q}, {q, r}.
    const double* b_pr = scorer_.TargetRow(tp_u[tp]);
    sum += std::abs(pr_qr - b_pr[tqr]);
    for (int k = 0; k <= l; ++k) {
      if (k != p) sum += std::abs(pr_q[k] - b_pr[new_b_[k]]);
    }
    // {q, r} with {x, p}, {p, p}.
    const double* b_qr = scorer_.TargetRow(tqr);
    for (int x = 0; x <= p; ++x) sum += std::abs(qr_p[x] - b_qr[old_b[x]]);
    out[i] = 2.0 * sum;
  }
}

void IcdEvaluator::OnPush(int t) {
  const int l = level() - 1;  // order position of the point just assigned
  absl::Span<const int> tgt = targets();
  for (int x = 0; x < l; ++x) target_pairs_.push_back(scorer_.TargetPair(t, tgt[x]));
  target_pairs_.push_back(scorer_.TargetPair(t, t));
}

absl::Status ValidateIc(const IntersectionConfiguration& ic, const char* name) {
  if (ic.m < 1) return absl::InvalidArgumentError(absl::StrCat(name, ": empty point set"));
  if (ic.matrix.rows() != ic.num_pairs() || ic.matrix.cols() != ic.num_pairs()) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ".matrix is ", ic.matrix.rows(), " x ", ic.matrix.cols(),
                     " but m = ", ic.m, " needs ", ic.num_pairs(), " x ", ic.num_pairs()));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> MakeIcdScorer(
    const IntersectionConfiguration& source, const IntersectionConfiguration& target,
    const IcdOptions& options) {
  if (absl::Status s = ValidateIc(source, "source"); !s.ok()) return s;
  if (absl::Status s = ValidateIc(target, "target"); !s.ok()) return s;
  if (source.m > target.m) {
    return absl::InvalidArgumentError(
        absl::StrCat("the source has ", source.m, " points and the target ", target.m,
                     ": an injective map needs at least as many target points"));
  }
  if (source.p != target.p || source.weighting != target.weighting ||
      source.normalization != target.normalization) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the two intersection configurations were computed with different options (p = ",
        source.p, " vs ", target.p, ", weighting ", static_cast<int>(source.weighting), " vs ",
        static_cast<int>(target.weighting), ", normalization ",
        static_cast<int>(source.normalization), " vs ", static_cast<int>(target.normalization),
        "): their entries are not comparable"));
  }
  return std::unique_ptr<CorrespondenceScorer>(new IcdScorer(source, target, options));
}

absl::StatusOr<double> IcdScore(const IntersectionConfiguration& source,
                                const IntersectionConfiguration& target,
                                absl::Span<const int> map, const IcdOptions& options) {
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      MakeIcdScorer(source, target, options);
  if (!scorer.ok()) return scorer.status();
  return ScoreValidatedMap(**scorer, map);
}

}  // namespace fuzzygeo
