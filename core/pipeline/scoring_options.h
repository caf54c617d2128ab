// The configuration of a correspondence score, from the metric up (Sun, Chen, Funkhouser 2010,
// Sections 3-5): the distances (Eq. 1's d), the fuzzy geodesics' sigma and the IC's norm
// (Definitions 3.1, 4.2), the scorer — ICD (Definition 4.3) or the GDD baseline — and, beyond
// the paper, the HKS term of ICD + lambda * HKS.
//
// Its field defaults are THE defaults: the server fills every unset request field from a
// default-constructed ScoringOptions (server/proto_options.h) and the CLI prints its help
// from it, so a default is spelled only here and in the options structs it holds.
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
  DistanceOptions distance;  // the metric of both meshes
  IcOptions ic;              // ICD only: sigma, p, weighting, normalization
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
