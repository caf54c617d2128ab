// Beam search for a subset correspondence (Sun, Chen, Funkhouser 2010, Section 5.2): the m points
// of S_X into the m' >= m points of S_Y, injectively. Level i of the tree holds maps of the first
// i source points; each node at level i has one child per unused target for source point i + 1,
// scored incrementally. Levels below prune_from_level keep every node; from it on only the
// beam_width best are kept (by partial score, ties by the partial map), the leaves are all scored.
//
// The paper's width: "we only keep the first 1/m' of the total nodes on that level so that the
// number of nodes on the afterward levels remains fixed". beam_width = 0 reproduces that: the
// first pruned level keeps ceil(N / m') of its N nodes, and every later level keeps the same
// number. (With injective maps a node has m' - i children, not m', so 1/m' of each later level
// would shrink the beam; the fixed count is what the paper says it wanted.)
#ifndef FUZZYGEO_CORE_SEARCH_BEAM_SEARCH_H_
#define FUZZYGEO_CORE_SEARCH_BEAM_SEARCH_H_

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/ic/correspondence_scorer.h"
#include "core/search/scored_map.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

// Keeps every node: beam search then enumerates all injective maps.
inline constexpr int64_t kUnboundedBeam = std::numeric_limits<int64_t>::max();

struct BeamOptions {
  int prune_from_level = 5;  // >= 1; the paper: 5 (levels 1..4 are complete)
  int64_t beam_width = 0;    // nodes kept per pruned level; 0 = the paper's rule (see above)
  // With beam_width 0: the paper's rule, but at least this many nodes (0 = the rule alone).
  int64_t min_beam_width = 0;
  int top_k = 16;            // best leaves to return, 1 .. 100000
  StopCondition stop;        // checked every 4096 nodes
  // How a stop's message names the search ("<label> stopped after N nodes: <reason>"); the
  // exact ranking's initial bound is a beam search that reports as the ranking.
  std::string label = "beam search";
  // ResourceExhausted instead of allocating more than this many nodes on one level (about
  // 8 + 4 * level bytes each).
  int64_t max_nodes_per_level = 50'000'000;
};

struct BeamResult {
  std::vector<ScoredMap> top;  // best leaves, canonical scores, best first
  int64_t nodes = 0;           // nodes generated (all levels, leaves included)
  int64_t beam_width = 0;      // the width used (the paper's rule resolved), kUnboundedBeam if none
};

// InvalidArgument for bad options; ResourceExhausted past max_nodes_per_level; DeadlineExceeded
// or Cancelled when options.stop fires.
absl::StatusOr<BeamResult> BeamSearch(const CorrespondenceScorer& scorer,
                                      const BeamOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_SEARCH_BEAM_SEARCH_H_
