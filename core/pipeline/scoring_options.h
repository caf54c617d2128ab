// The configuration of a correspondence score, from the metric up (Sun, Chen, Funkhouser 2010,
// Sections 3-5): the distances (Eq. 1's d), the fuzzy geodesics' sigma and the IC's norm
// (Definitions 3.1, 4.2), the scorer — ICD (Definition 4.3) or the GDD baseline — and, beyond
// the paper, the HKS term of ICD + lambda * HKS.
//
// Its field defaults are THE defaults: the server fills every unset request field from a
// default-constructed ScoringOptions (server/proto_options.h) and the CLI prints its help
// from it, so a default is spelled only here and in the options structs it holds.
//
// The scoring defaults are not the paper's (Dijkstra, sigma 10%, p = 1, no normalisation: the
// CLI's `--preset paper`) nor IcOptions' own (the paper's Definition 4.2, used by the IC and
// fuzzy-geodesic verbs): they were chosen by leave-one-category-out cross-validation over
// distance {heat, dijkstra} x sigma {2, 5, 10%} x p {1, 2, 4} x normalisation {none, cosine} on
// the SHREC'07 permutation manifests (octopus, human, ant, hand), maximising the mean over
// categories of the fraction of pairs whose first k permutations are the k correct ones
// (bench/defaults_tuner; README "Results"). The folds disagree (without the octopus p = 1
// wins, without the human sigma = 2%), so this is the setting best on all four: heat, 5%,
// p = 4, cosine; its held-out estimate is 75.4% against 89.0% in-sample.
#ifndef FUZZYGEO_CORE_PIPELINE_SCORING_OPTIONS_H_
#define FUZZYGEO_CORE_PIPELINE_SCORING_OPTIONS_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/features/hks_descriptor.h"
#include "core/geodesic/distance_solver.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/intersection_configuration.h"

namespace fuzzygeo {

enum class ScorerKind {
  kIcd,  // intersection configuration distance (Definition 4.3; core/ic/icd_scorer.h)
  kGdd,  // difference of pairwise geodesic distances, the paper's baseline (gdd_scorer.h)
};

absl::StatusOr<ScorerKind> ParseScorerKind(absl::string_view name);  // "icd", "gdd"
absl::string_view ScorerKindName(ScorerKind kind);

struct ScoringOptions {
  ScorerKind scorer = ScorerKind::kIcd;
  DistanceOptions distance = {.method = DistanceMethod::kHeat};  // the metric of both meshes
  // ICD only: sigma, p, weighting, normalization (cross-validated, see above).
  IcOptions ic = {.p = 4.0,
                  .weighting = IcWeighting::kAreaNormalized,
                  .sigma = Sigma::FractionOfDiameter(0.05),
                  .normalization = IcNormalization::kCosine};
  GddOptions gdd;            // GDD only
  // ICD only, beyond the paper: score = ICD + lambda * m^3 * sum_i d_HKS(s_i, h(s_i))
  // (core/ic/unary_term_scorer.h, core/features/hks_descriptor.h); lambda is per ICD term,
  // >= 0 and finite; 0 = plain ICD.
  double hks_weight = 0;
  HksDescriptorOptions hks;  // with hks_weight > 0

  // A short stable key naming everything that changes a score (only the chosen scorer's
  // options enter it).
  std::string CacheKey() const;
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_PIPELINE_SCORING_OPTIONS_H_
