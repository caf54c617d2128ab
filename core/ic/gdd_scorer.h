// Difference of pairwise geodesic distances, the baseline the paper compares ICD with
// (Section 5, after [BBK06]):
//
//   GDD(h) = sum_{i,j} | d_X(s_i, s_j) - d_Y(h(s_i), h(s_j)) |
//
// summed over all ordered (i, j), like ICD (twice the sum over i < j; ranks are the same).
#ifndef FUZZYGEO_CORE_IC_GDD_SCORER_H_
#define FUZZYGEO_CORE_IC_GDD_SCORER_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/correspondence_scorer.h"

namespace fuzzygeo {

enum class GddNormalization {
  kNone,  // raw distances in each mesh's length unit (the paper's definition)
  // Each mesh's distances divided by the geodesic diameter of its own point set: scale-free.
  // Meshes not at a common scale make raw GDD mostly ties (BASELINES.md); this matches the
  // paper's GDD figures.
  kPointSetDiameter,
};

struct GddOptions {
  GddNormalization normalization = GddNormalization::kNone;

  std::string CacheKey() const;  // "none" or "diameter"
};

// A scorer mapping the m points of `source` into the m' >= m points of `target`; only the
// pairwise matrices are used (and copied). InvalidArgument when m > m', when a pairwise matrix is
// not square, or when normalising by a diameter of 0.
absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> MakeGddScorer(
    const PointSetDistances& source, const PointSetDistances& target,
    const GddOptions& options = {});

// GDD of one map (validated, see ValidateMap).
absl::StatusOr<double> GddScore(const PointSetDistances& source, const PointSetDistances& target,
                                absl::Span<const int> map, const GddOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IC_GDD_SCORER_H_
