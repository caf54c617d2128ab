// Intersection configuration distance (Sun, Chen, Funkhouser 2010, Definition 4.3):
//
//   ICD(h) = sum_{i,j,k,l} | IC_S(s_i, s_j, s_k, s_l) - IC_h(S)(h(s_i), h(s_j), h(s_k), h(s_l)) |
//
// By default the sum runs over all ordered (i, j, k, l), the definition read literally (and what
// ../shared/BASELINES.md measured): over the P x P matrix of unordered pairs that is a weight
// of 2 for each off-diagonal pair, 4 for a term between two off-diagonal pairs.
#ifndef FUZZYGEO_CORE_IC_ICD_SCORER_H_
#define FUZZYGEO_CORE_IC_ICD_SCORER_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/ic/correspondence_scorer.h"
#include "core/ic/intersection_configuration.h"

namespace fuzzygeo {

enum class IcdSum {
  kOrderedTuples,   // all ordered (i, j, k, l): Definition 4.3 literally
  kUnorderedPairs,  // each unordered pair of unordered pairs {{i, j}, {k, l}} once
};

struct IcdOptions {
  IcdSum sum = IcdSum::kOrderedTuples;
  // Whether terms involving a diagonal pair {i, i} (the blob G_ii) count. The paper's sum
  // includes them.
  bool include_diagonal_pairs = true;
};

// A scorer mapping the m points of `source` into the m' >= m points of `target` (each IC is
// copied, with the option's weights folded in). InvalidArgument when m > m', when a matrix is not
// P x P, or when the two were computed with a different p or weighting (their values would not
// be comparable).
absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> MakeIcdScorer(
    const IntersectionConfiguration& source, const IntersectionConfiguration& target,
    const IcdOptions& options = {});

// ICD of one map (validated, see ValidateMap).
absl::StatusOr<double> IcdScore(const IntersectionConfiguration& source,
                                const IntersectionConfiguration& target,
                                absl::Span<const int> map, const IcdOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IC_ICD_SCORER_H_
