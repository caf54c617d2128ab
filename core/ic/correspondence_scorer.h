// How well a sparse correspondence h: S_X -> S_Y fits, as one interface over the paper's two
// error measures (Section 5): the intersection configuration distance (ICD, Definition 4.3;
// icd_scorer.h) and the difference of pairwise geodesic distances (GDD, the [BBK06] baseline;
// gdd_scorer.h). Every search in core/search works with either.
//
// A map is a std::vector<int> of source_size() entries: map[i] is the position in the target
// point list that source point i maps to. Maps are injective; source_size() <= target_size()
// (equal sizes: the permutations of Section 5.1; fewer sources: the subset search of 5.2).
//
// Both scores are sums of non-negative terms, each depending on the images of at most four
// source points. That is what the searches rely on: the cost of a partial map (the terms whose
// points are all assigned) never decreases as points are added, so it is a lower bound.
#ifndef FUZZYGEO_CORE_IC_CORRESPONDENCE_SCORER_H_
#define FUZZYGEO_CORE_IC_CORRESPONDENCE_SCORER_H_

#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace fuzzygeo {

// Incremental evaluation of a partial map whose source points are assigned in a fixed order
// (order[0], order[1], ...). Stateful and not thread-safe: one per search.
class PartialMapEvaluator {
 public:
  virtual ~PartialMapEvaluator() = default;

  // Source points assigned so far: order[0 .. level()).
  int level() const { return static_cast<int>(targets_.size()); }
  // targets()[k] is the target of order[k].
  absl::Span<const int> targets() const { return targets_; }

  // The cost of the terms that assigning order[q] -> t would add, counting only terms whose other
  // points are all assigned already (q >= level(), t not used). For q == level() this is the
  // exact increment of Push(t); for q > level() it is a lower bound on order[q]'s contribution,
  // used by the lookahead bounds. O(level^3) for ICD, O(level) for GDD.
  virtual double ExtensionCost(int q, int t) const = 0;

  // How much the last Push raised ExtensionCost(q, t): the terms containing both order[q] and
  // the point assigned last, all other points assigned (q >= level() >= 1). Lets a search keep
  // every ExtensionCost up to date in O(level^2) (ICD) / O(1) (GDD) per entry and level.
  virtual double ExtensionCostIncrease(int q, int t) const = 0;

  // The terms containing both order[q] and order[r] (q != r, both >= level()), all other points
  // assigned, when order[q] -> t and order[r] -> u (t != u, both unused): what the pair adds on
  // top of ExtensionCost(q, t) + ExtensionCost(r, u). Symmetric in (q, t) <-> (r, u). Used by
  // the Gilmore-Lawler bound. O(level^2) for ICD, O(1) for GDD.
  virtual double PairCost(int q, int t, int r, int u) const = 0;

  // How much the last Push raised PairCost(q, t, r, u): the terms containing order[q], order[r]
  // and the point assigned last, all others assigned. O(level) for ICD, 0 for GDD.
  virtual double PairCostIncrease(int q, int t, int r, int u) const = 0;
  // PairCostIncrease(q, t, r, us[i]) into out[i] for every us[i] != t (out[i] is unspecified
  // where us[i] == t): the same, with the work that depends only on (q, t, r) done once.
  virtual void PairCostIncreases(int q, int t, int r, absl::Span<const int> us,
                                 double* out) const {
    for (size_t i = 0; i < us.size(); ++i) {
      if (us[i] != t) out[i] = PairCostIncrease(q, t, r, us[i]);
    }
  }

  // Assigns order[level()] -> t / undoes the last Push.
  void Push(int t) {
    targets_.push_back(t);
    OnPush(t);
  }
  void Pop() {
    OnPop();
    targets_.pop_back();
  }

 protected:
  virtual void OnPush(int t) = 0;
  virtual void OnPop() = 0;

 private:
  std::vector<int> targets_;
};

// Immutable once built: Score and NewEvaluator may be called from any number of threads (each
// evaluator then belongs to one).
class CorrespondenceScorer {
 public:
  virtual ~CorrespondenceScorer() = default;

  virtual absl::string_view name() const = 0;  // "icd" or "gdd"
  virtual int source_size() const = 0;         // m
  virtual int target_size() const = 0;         // m' >= m

  // The score of a complete map, summed from scratch in one fixed order: the value searches
  // report, identical whatever order the search built the map in. The map must be valid
  // (ValidateMap); it is not checked here.
  virtual double Score(absl::Span<const int> map) const = 0;

  // An evaluator assigning source points in `order`, a permutation of 0 .. m-1 (unchecked).
  virtual std::unique_ptr<PartialMapEvaluator> NewEvaluator(
      absl::Span<const int> order) const = 0;
};

// InvalidArgument unless `map` has source_size entries, each in [0, target_size), pairwise
// distinct. `field` names the map in the message, e.g. "rank_of[2][5] = 9 is out of range".
absl::Status ValidateMap(absl::Span<const int> map, int source_size, int target_size,
                         absl::string_view field);

// scorer.Score(map) after ValidateMap(map, ..., "map").
absl::StatusOr<double> ScoreValidatedMap(const CorrespondenceScorer& scorer,
                                         absl::Span<const int> map);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IC_CORRESPONDENCE_SCORER_H_
