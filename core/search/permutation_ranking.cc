#include "core/search/permutation_ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "core/search/assignment.h"
#include "core/search/beam_search.h"
#include "core/search/leaf_collector.h"

namespace fuzzygeo {
namespace {

using search_internal::AssignmentSolver;
using search_internal::kPruneSlack;
using search_internal::LeafCollector;
using search_internal::Widen;

constexpr int kMaxTopK = 100000;
constexpr int kMaxExactPoints = 64;
// Pair costs take (m - L) (m - L - 1) / 2 * (m' - L)^2 doubles at level L: 4 MB at the root for
// m = m' = 32, 27 MB over all levels. Above this budget the search uses kAssignment.
constexpr double kMaxPairBoundBytes = 256e6;
// Below this many unassigned points the pair costs are not worth their upkeep.
constexpr int kMinPairBoundRows = 3;

double PairBoundBytes(int m, int mt) {
  double bytes = 0.0;
  for (int level = 0; level < m; ++level) {
    const double k = m - level, f = mt - level;
    bytes += 8.0 * k * (k - 1) / 2 * f * f;
  }
  return bytes;
}

// m' (m' - 1) ... (m' - m + 1), saturating at `cap` + 1.
int64_t CountInjectiveMaps(int m, int mt, int64_t cap) {
  int64_t n = 1;
  for (int i = 0; i < m; ++i) {
    n *= mt - i;
    if (n > cap) return cap + 1;
  }
  return n;
}

int64_t Factorial(int n) { return CountInjectiveMaps(n, n, INT64_MAX / 64); }

absl::Status ValidateOptions(const CorrespondenceScorer& scorer, const RankOptions& options) {
  const int m = scorer.source_size(), mt = scorer.target_size();
  if (options.top_k < 0 || options.top_k > kMaxTopK) {
    return absl::InvalidArgumentError(
        absl::StrCat("top_k = ", options.top_k, " must be in 0..", kMaxTopK));
  }
  if (!(options.tie_tolerance >= 0 && options.tie_tolerance < 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "tie_tolerance = ", options.tie_tolerance, " must be a relative tolerance in [0, 1)"));
  }
  if (options.initial_beam_width < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "initial_beam_width = ", options.initial_beam_width, " must be >= 0 (0 = none)"));
  }
  for (size_t i = 0; i < options.rank_of.size(); ++i) {
    if (absl::Status s = ValidateMap(options.rank_of[i], m, mt, absl::StrCat("rank_of[", i, "]"));
        !s.ok()) {
      return s;
    }
  }
  if (options.method == RankMethod::kExhaustive) {
    const int64_t limit = Factorial(kMaxExhaustivePoints);
    if (CountInjectiveMaps(m, mt, limit) > limit) {
      return absl::InvalidArgumentError(absl::StrCat(
          "method = exhaustive enumerates every map: ", m, " points into ", mt,
          " is more than the limit of ", kMaxExhaustivePoints, "! = ", limit,
          " maps (m <= ", kMaxExhaustivePoints, " for permutations); use method = exact"));
    }
  } else if (m > kMaxExactPoints) {
    return absl::InvalidArgumentError(absl::StrCat("method = exact supports up to ",
                                                   kMaxExactPoints, " points, got m = ", m));
  }
  return absl::OkStatus();
}

// Depth-first search over maps built in a fixed source order, exhaustive or branch and bound.
class Search {
 public:
  Search(const CorrespondenceScorer& scorer, const RankOptions& options, LeafCollector& leaves,
         std::vector<int> order)
      : options_(options),
        leaves_(leaves),
        m_(scorer.source_size()),
        mt_(scorer.target_size()),
        order_(std::move(order)),
        eval_(scorer.NewEvaluator(order_)),
        used_(mt_, 0),
        map_(m_),
        scratch_(m_),
        pair_bound_(options.bound == ExactBound::kGilmoreLawler &&
                    PairBoundBytes(m_, mt_) <= kMaxPairBoundBytes) {}

  absl::Status Run() {
    if (options_.method == RankMethod::kExhaustive) {
      Exhaustive(0.0);
    } else {
      Exact(0.0);
    }
    return status_;
  }
  int64_t nodes() const { return nodes_; }

 private:
  struct Level {
    std::vector<int> free;              // unused targets, increasing
    std::vector<double> cost;           // (m - L) x |free|: c(order[L + r], free[j])
    std::vector<double> bound;          // per child
    std::vector<int> children;          // child indices sorted by bound
    std::vector<double> min1, min2;     // per row r >= 1: smallest / second smallest
    std::vector<int> arg1;              // per row r >= 1: column of min1
    std::vector<double> adjust, cmin;   // per column
    int chosen = -1;                    // the column of the child being searched
    std::vector<int> parent_column;     // per column: the same target's column in the parent
    bool has_pairs = false;             // pair_cost is valid
    std::vector<double> pair_cost;      // c2 per pair of rows r1 < r2: f x f blocks
    std::vector<double> gl;             // (m - L) x |free|: the Gilmore-Lawler costs
    std::vector<double> increase;       // scratch, |free|
  };

  // Counts a node; false once the stop condition fired.
  bool Visit() {
    ++nodes_;
    if ((nodes_ & 1023) == 1 && options_.stop.active()) status_ = options_.stop.Check();
    return status_.ok();
  }

  void Leaf(double score) {
    absl::Span<const int> targets = eval_->targets();
    for (int x = 0; x < m_; ++x) map_[order_[x]] = targets[x];
    leaves_.OnLeaf(score, map_);
  }

  void Descend(int t, double score, void (Search::*next)(double)) {
    used_[t] = 1;
    eval_->Push(t);
    (this->*next)(score);
    eval_->Pop();
    used_[t] = 0;
  }

  void Exhaustive(double g) {
    const int level = eval_->level();
    if (level == m_) return Leaf(g);
    for (int t = 0; t < mt_ && status_.ok(); ++t) {
      if (used_[t]) continue;
      const double c = eval_->ExtensionCost(level, t);
      if (!Visit()) return;
      Descend(t, g + c, &Search::Exhaustive);
    }
  }

  void Exact(double g);
  void UpdateCosts(int level, Level& s);
  void InitPairCosts(int level, Level& s);
  void AddPairCostIncreases(int level, Level& s);
  void GilmoreLawlerCosts(int k, int f, Level& s);
  void ChildBoundsFromMinima(Level& s, int k, int f);

  const RankOptions& options_;
  LeafCollector& leaves_;
  const int m_, mt_;
  const std::vector<int> order_;
  std::unique_ptr<PartialMapEvaluator> eval_;
  std::vector<char> used_;
  std::vector<int> map_;
  std::vector<Level> scratch_;
  AssignmentSolver assignment_;
  const bool pair_bound_;  // the Gilmore-Lawler bound is asked for and fits the memory budget
  int64_t nodes_ = 0;
  absl::Status status_;
};

// Adds to s.bound[j] the lookahead of the rows r >= 1 (the points after the next one) when the
// next point takes column j: the row minima over the other columns, and when every free target
// must be used (k == f) the column minima over the other columns, whichever is larger.
void Search::ChildBoundsFromMinima(Level& s, int k, int f) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.min1.assign(k, kInf);
  s.min2.assign(k, kInf);
  s.arg1.assign(k, -1);
  s.adjust.assign(f, 0.0);
  s.cmin.assign(f, kInf);
  double row_sum = 0.0;
  for (int r = 1; r < k; ++r) {
    const double* row = s.cost.data() + static_cast<size_t>(r) * f;
    for (int j = 0; j < f; ++j) {
      const double c = row[j];
      if (c < s.min1[r]) {
        s.min2[r] = s.min1[r];
        s.min1[r] = c;
        s.arg1[r] = j;
      } else if (c < s.min2[r]) {
        s.min2[r] = c;
      }
      s.cmin[j] = std::min(s.cmin[j], c);
    }
    row_sum += s.min1[r];
    s.adjust[s.arg1[r]] += s.min2[r] - s.min1[r];
  }
  double col_sum = 0.0;
  if (k == f) {
    for (int j = 0; j < f; ++j) col_sum += s.cmin[j];
  }
  for (int j = 0; j < f; ++j) {
    double rest = row_sum + s.adjust[j];
    if (k == f) rest = std::max(rest, col_sum - s.cmin[j]);
    s.bound[j] += rest;
  }
}

void Search::UpdateCosts(int level, Level& s) {
  const int k = m_ - level;
  if (level == 0) {
    s.free.resize(mt_);
    std::iota(s.free.begin(), s.free.end(), 0);
    s.cost.resize(static_cast<size_t>(k) * mt_);
    for (int r = 0; r < k; ++r) {
      for (int j = 0; j < mt_; ++j) s.cost[r * mt_ + j] = eval_->ExtensionCost(r, j);
    }
    return;
  }
  // The parent's rows 1.. become rows 0..; its chosen column goes; the point it assigned adds
  // its terms with each (row, column).
  const Level& parent = scratch_[level - 1];
  const int pf = static_cast<int>(parent.free.size());
  s.free.clear();
  s.parent_column.clear();
  for (int jj = 0; jj < pf; ++jj) {
    if (jj == parent.chosen) continue;
    s.free.push_back(parent.free[jj]);
    s.parent_column.push_back(jj);
  }
  const int f = pf - 1;
  s.cost.resize(static_cast<size_t>(k) * f);
  for (int r = 0; r < k; ++r) {
    const double* from = parent.cost.data() + static_cast<size_t>(r + 1) * pf;
    double* to = s.cost.data() + static_cast<size_t>(r) * f;
    for (int j = 0; j < f; ++j) {
      to[j] = from[s.parent_column[j]] + eval_->ExtensionCostIncrease(level + r, s.free[j]);
    }
  }
}

// c2 for every pair of rows r1 < r2 as an f x f block (columns j1 != j2; the diagonal unused).
// Below the root, in two steps: the parent's blocks (rows and columns remapped), a valid lower
// bound since the point assigned last only adds terms; then those terms (AddPairCostIncreases).
void Search::InitPairCosts(int level, Level& s) {
  const int k = m_ - level, f = static_cast<int>(s.free.size());
  const size_t block = static_cast<size_t>(f) * f;
  s.pair_cost.resize(block * k * (k - 1) / 2);
  size_t b = 0;
  if (level == 0) {
    for (int r1 = 0; r1 < k; ++r1) {
      for (int r2 = r1 + 1; r2 < k; ++r2, ++b) {
        double* to = s.pair_cost.data() + b * block;
        for (int j1 = 0; j1 < f; ++j1) {
          for (int j2 = 0; j2 < f; ++j2) {
            to[j1 * f + j2] = j1 == j2 ? 0.0 : eval_->PairCost(r1, s.free[j1], r2, s.free[j2]);
          }
        }
      }
    }
    return;
  }
  const Level& parent = scratch_[level - 1];
  const int pf = static_cast<int>(parent.free.size()), pk = k + 1;
  for (int r1 = 0; r1 < k; ++r1) {
    for (int r2 = r1 + 1; r2 < k; ++r2, ++b) {
      // The parent's rows r1 + 1 < r2 + 1: block index in its triangle of pk rows.
      const int p1 = r1 + 1, p2 = r2 + 1;
      const size_t pb = static_cast<size_t>(p1) * (2 * pk - p1 - 1) / 2 + (p2 - p1 - 1);
      const double* from = parent.pair_cost.data() + pb * pf * pf;
      double* to = s.pair_cost.data() + b * block;
      for (int j1 = 0; j1 < f; ++j1) {
        const double* from_row = from + static_cast<size_t>(s.parent_column[j1]) * pf;
        for (int j2 = 0; j2 < f; ++j2) to[j1 * f + j2] = from_row[s.parent_column[j2]];
      }
    }
  }
}

void Search::AddPairCostIncreases(int level, Level& s) {
  const int k = m_ - level, f = static_cast<int>(s.free.size());
  const size_t block = static_cast<size_t>(f) * f;
  s.increase.resize(f);
  size_t b = 0;
  for (int r1 = 0; r1 < k; ++r1) {
    for (int r2 = r1 + 1; r2 < k; ++r2, ++b) {
      double* to = s.pair_cost.data() + b * block;
      for (int j1 = 0; j1 < f; ++j1) {
        eval_->PairCostIncreases(level + r1, s.free[j1], level + r2, s.free, s.increase.data());
        double* to_row = to + static_cast<size_t>(j1) * f;
        for (int j2 = 0; j2 < f; ++j2) {
          if (j2 != j1) to_row[j2] += s.increase[j2];
        }
      }
    }
  }
}

// s.gl = c(r, j) + 1/2 sum_{r2 != r} min_{j2 != j} c2(r, j, r2, j2).
void Search::GilmoreLawlerCosts(int k, int f, Level& s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.gl.assign(s.cost.begin(), s.cost.end());
  const size_t block = static_cast<size_t>(f) * f;
  size_t b = 0;
  s.cmin.resize(f);
  for (int r1 = 0; r1 < k; ++r1) {
    for (int r2 = r1 + 1; r2 < k; ++r2, ++b) {
      const double* c2 = s.pair_cost.data() + b * block;
      std::fill(s.cmin.begin(), s.cmin.end(), kInf);
      for (int j1 = 0; j1 < f; ++j1) {
        double row_min = kInf;
        for (int j2 = 0; j2 < f; ++j2) {
          if (j1 == j2) continue;
          const double c = c2[j1 * f + j2];
          row_min = std::min(row_min, c);
          s.cmin[j2] = std::min(s.cmin[j2], c);
        }
        s.gl[r1 * f + j1] += 0.5 * row_min;
      }
      for (int j2 = 0; j2 < f; ++j2) s.gl[r2 * f + j2] += 0.5 * s.cmin[j2];
    }
  }
}

void Search::Exact(double g) {
  const int level = eval_->level();
  if (level == m_) return Leaf(g);
  Level& s = scratch_[level];
  const int k = m_ - level;
  UpdateCosts(level, s);
  const int f = static_cast<int>(s.free.size());
  // Pair costs pay off while many points are unassigned; the parent must have had them.
  s.has_pairs = pair_bound_ && k >= kMinPairBoundRows &&
                (level == 0 || scratch_[level - 1].has_pairs);
  if (s.has_pairs) {
    // Cheaper bounds first, so that nodes they prune never pay for the pair cost increases:
    // the assignment under c, then the Gilmore-Lawler bound with the parent's pair costs.
    const double threshold = Widen(leaves_.threshold(), kPruneSlack);
    if (g + assignment_.Solve(s.cost.data(), k, f, f) > threshold) return;
    InitPairCosts(level, s);
    if (level > 0) {
      GilmoreLawlerCosts(k, f, s);
      if (g + assignment_.Solve(s.gl.data(), k, f, f) > threshold) return;
      AddPairCostIncreases(level, s);
    }
  }
  s.bound.resize(f);
  for (int j = 0; j < f; ++j) s.bound[j] = g + s.cost[j];
  if (options_.bound != ExactBound::kPrefix && k > 1) ChildBoundsFromMinima(s, k, f);
  if ((options_.bound == ExactBound::kAssignment ||
       options_.bound == ExactBound::kGilmoreLawler) && k > 1) {
    const double* lap = s.cost.data();
    if (s.has_pairs) {
      GilmoreLawlerCosts(k, f, s);
      lap = s.gl.data();
    }
    const double optimum = assignment_.Solve(lap, k, f, f);
    if (g + optimum > Widen(leaves_.threshold(), kPruneSlack)) return;
    // Duals: with the next point on column j, the other rows cost at least
    // (sum u - u[0]) + (sum v - v[j]).
    const std::vector<double>& u = assignment_.u();
    const std::vector<double>& v = assignment_.v();
    const double rest_u = std::accumulate(u.begin() + 1, u.end(), 0.0);
    const double sum_v = std::accumulate(v.begin(), v.end(), 0.0);
    for (int j = 0; j < f; ++j) {
      s.bound[j] = std::max(s.bound[j], g + lap[j] + rest_u + (sum_v - v[j]));
    }
  }
  s.children.resize(f);
  std::iota(s.children.begin(), s.children.end(), 0);
  std::sort(s.children.begin(), s.children.end(), [&s](int a, int b) {
    return s.bound[a] != s.bound[b] ? s.bound[a] < s.bound[b] : a < b;
  });
  for (int j : s.children) {
    // The threshold only falls as maps are found; children are sorted by bound.
    if (s.bound[j] > Widen(leaves_.threshold(), kPruneSlack)) break;
    if (!Visit()) return;
    s.chosen = j;
    Descend(s.free[j], g + s.cost[j], &Search::Exact);
    if (!status_.ok()) return;
  }
}

absl::Status Stopped(const absl::Status& status, absl::string_view what, int64_t nodes) {
  return absl::Status(status.code(), absl::StrCat(what, " stopped after ", nodes,
                                                  " nodes: ", status.message()));
}

}  // namespace

absl::StatusOr<RankMethod> ParseRankMethod(absl::string_view name) {
  if (name == "exhaustive") return RankMethod::kExhaustive;
  if (name == "exact") return RankMethod::kExact;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown ranking method \"", name, "\" (expected exhaustive or exact)"));
}

absl::string_view RankMethodName(RankMethod method) {
  return method == RankMethod::kExhaustive ? "exhaustive" : "exact";
}

absl::StatusOr<RankResult> RankPermutations(const CorrespondenceScorer& scorer,
                                            const RankOptions& options) {
  if (absl::Status s = ValidateOptions(scorer, options); !s.ok()) return s;
  const int m = scorer.source_size();
  LeafCollector leaves(scorer, options.top_k, options.rank_of, options.tie_tolerance);
  RankResult result;
  if (options.method == RankMethod::kExact && options.top_k > 0 &&
      options.initial_beam_width > 0) {
    BeamOptions beam;
    beam.prune_from_level = 1;
    beam.beam_width = options.initial_beam_width;
    beam.top_k = options.top_k;
    beam.stop = options.stop;
    beam.label = "exact search (its initial bound)";
    absl::StatusOr<BeamResult> initial = BeamSearch(scorer, beam);
    if (!initial.ok()) return initial.status();
    result.initial_bound_nodes = initial->nodes;
    if (static_cast<int>(initial->top.size()) == options.top_k) {
      leaves.set_upper_bound(initial->top.back().score);
    }
  }
  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);
  Search search(scorer, options, leaves, std::move(order));
  const absl::Status status = search.Run();
  result.nodes = result.initial_bound_nodes + search.nodes();
  if (!status.ok()) {
    return Stopped(status, absl::StrCat(RankMethodName(options.method), " search"),
                   result.nodes);
  }
  result.top = leaves.TakeTop();
  result.ranks = leaves.ranks();
  return result;
}

}  // namespace fuzzygeo
