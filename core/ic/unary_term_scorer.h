// A correspondence score with a per-assignment (unary) term added to a pairwise one:
//
//   score(h) = pairwise(h) + w * sum_i U(i, h(i))
//
// Beyond the paper: Section 5.2 suggests that "combining intersection configuration with some
// local point signature like HKS can resolve" the ambiguities ICD alone leaves (left/right-like
// swaps of similar neighbouring points, the Hand's thumb and little finger). With U the
// multi-scale HKS descriptor distance (core/features/hks_descriptor.h) this is
// ICD + lambda * HKS.
//
// Every search keeps working unchanged: a unary term involves one source point only, so it is
// part of that point's ExtensionCost from the root on (whatever else is assigned), never of an
// ExtensionCostIncrease, PairCost or PairCostIncrease. The exact search's bounds (prefix,
// minima, assignment, Gilmore-Lawler) split the terms by which unassigned points they contain;
// the unary terms of an unassigned point are in its own row c(u, t), disjoint from the rest, so
// every bound stays a valid lower bound (U >= 0 is required).
#ifndef FUZZYGEO_CORE_IC_UNARY_TERM_SCORER_H_
#define FUZZYGEO_CORE_IC_UNARY_TERM_SCORER_H_

#include <memory>
#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/ic/correspondence_scorer.h"

namespace fuzzygeo {

// `unary` is m x m' (source_size x target_size of `pairwise`), finite and >= 0; weight >= 0
// and finite. name() becomes "<pairwise name>+<unary_name>". InvalidArgument otherwise
// (naming the entry).
absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> AddUnaryTerm(
    std::unique_ptr<CorrespondenceScorer> pairwise, Eigen::MatrixXd unary, double weight,
    const std::string& unary_name = "unary");

// The weight w that makes lambda a weight per term of ICD: ICD sums m^4 ordered tuples
// (Definition 4.3) and the unary term m entries, so w = lambda * m^3 gives
// score = m^4 (mean ICD term + lambda * mean unary term), and the same lambda means the same
// trade-off at every m (chosen once on the SHREC'07 manifests; README).
double UnaryWeightPerIcdTerm(double lambda, int m);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IC_UNARY_TERM_SCORER_H_
