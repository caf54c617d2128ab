// Ranking the permutations between a point set S and its image h(S) (Sun, Chen, Funkhouser 2010,
// Section 5.1): the K best maps by a CorrespondenceScorer (ICD or GDD), and the rank of given
// maps (e.g. the ground truth) in the full sorted order of all m! permutations.
//
//   exhaustive  depth first over all maps with incremental scores; the reference.
//   exact       branch and bound returning exactly what exhaustive returns (same maps, same
//               scores, same order) while visiting a small fraction of the tree:
//                 - the cost of a prefix is a lower bound (every term is non-negative);
//                 - lookahead: each unassigned point u adds at least its terms against the
//                   assigned points, c(u, t) for the target t it gets, and each pair of them
//                   its terms against each other and the assigned points, c2(u, t, v, w); those
//                   sets of terms are disjoint, so the cheapest assignment of the unassigned
//                   points to the free targets under c(u, t) + 1/2 sum_v min_w c2(u, t, v, w)
//                   (the Gilmore-Lawler bound of the quadratic assignment problem) bounds the
//                   rest. Both are kept up to date incrementally down the tree;
//                 - an initial upper bound on the K-th score from a narrow beam search.
//
// With fewer source than target points (m < m') both rank the injective maps instead (the
// exact counterpart of beam_search.h).
//
// Scores are reported canonically (CorrespondenceScorer::Score recomputed from scratch), ties in
// the order broken by the map (lexicographic). Pruning keeps every map whose bound is within a
// relative 1e-9 of the current K-th score, so rounding never drops a map that ties the K-th.
#ifndef FUZZYGEO_CORE_SEARCH_PERMUTATION_RANKING_H_
#define FUZZYGEO_CORE_SEARCH_PERMUTATION_RANKING_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/ic/correspondence_scorer.h"
#include "core/search/scored_map.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

enum class RankMethod { kExhaustive, kExact };

absl::StatusOr<RankMethod> ParseRankMethod(absl::string_view name);  // "exhaustive", "exact"
absl::string_view RankMethodName(RankMethod method);

// The lookahead of the exact search (what is added to a prefix's cost to bound its completions).
// c(u, t): the terms an unassigned point u adds against the assigned points if u -> t;
// c2(u, t, v, w): the terms a pair of unassigned points adds on top (u -> t, v -> w).
enum class ExactBound {
  kPrefix,      // the prefix's own cost only
  kMinima,      // sum over unassigned points of min_t c(u, t) (and over free targets, if m = m')
  kAssignment,  // the optimal linear assignment under c (Hungarian); at least kMinima
  // Gilmore-Lawler: the assignment under c(u, t) + 1/2 sum_v min_w c2(u, t, v, w), which also
  // bounds the terms with two unassigned points. Needs about m^5 / 10 doubles (m = m'; 27 MB at
  // m = 32); kAssignment is used instead above 256 MB.
  kGilmoreLawler,
};

// Exhaustive search is refused above this many points: 11! = 39,916,800 permutations.
inline constexpr int kMaxExhaustivePoints = 11;

struct RankOptions {
  int top_k = 16;  // best maps to return, 0 .. 100000 (0: only ranks)
  RankMethod method = RankMethod::kExact;
  // Maps whose rank to report (each validated like ValidateMap).
  std::vector<std::vector<int>> rank_of;
  // Scores within this relative distance of a ranked map's score count as ties with it.
  double tie_tolerance = 1e-9;
  StopCondition stop;  // checked every 1024 nodes

  // Exact search only.
  ExactBound bound = ExactBound::kGilmoreLawler;
  int initial_beam_width = 32;  // beam for the initial upper bound; 0 = none
};

struct MapRank {
  double score = 0.0;  // the map's canonical score
  int64_t better = 0;  // maps scoring below score * (1 - tie_tolerance)
  int64_t tied = 0;    // other maps within tie_tolerance of score
  int64_t rank() const { return better + 1; }  // 1-based, ties in its favour
  // 1-based, ties against it (BASELINES.md: a correct map tied with wrong ones counts after
  // them).
  int64_t pessimistic_rank() const { return better + tied + 1; }
};

struct RankResult {
  std::vector<ScoredMap> top;  // min(top_k, #maps) maps, best first
  std::vector<MapRank> ranks;  // one per RankOptions::rank_of
  int64_t nodes = 0;           // search-tree nodes visited (partial and complete maps)
  int64_t initial_bound_nodes = 0;  // of which in the initial beam search (exact only)
};

// InvalidArgument for bad options (naming the field and value), for exhaustive search above
// kMaxExhaustivePoints points (or more than 11! injective maps) and for m > 64; DeadlineExceeded
// or Cancelled (with the nodes visited so far in the message) when options.stop fires.
absl::StatusOr<RankResult> RankPermutations(const CorrespondenceScorer& scorer,
                                            const RankOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_SEARCH_PERMUTATION_RANKING_H_
