// Builds the configured correspondence scorer of a pair of point sets — the paper's pipeline
// from two meshes and their points to a score (Sections 4-5) — from the stages of a
// DerivedData: ICD (Definition 4.3) on the two intersection configurations, optionally plus
// lambda * HKS (beyond the paper), or the GDD baseline on the two point sets' distances.
// The server, the benches and the tests all build scorers here.
#ifndef FUZZYGEO_CORE_PIPELINE_SCORER_FACTORY_H_
#define FUZZYGEO_CORE_PIPELINE_SCORER_FACTORY_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/ic/correspondence_scorer.h"
#include "core/mesh/mesh_data.h"
#include "core/pipeline/derived_data.h"
#include "core/pipeline/scoring_options.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

// A point set on a mesh: S_X or S_Y of Section 5.
struct MeshPoints {
  std::shared_ptr<const MeshData> mesh;
  std::vector<VertexId> points;
};

// A scorer mapping source.points (m) into target.points (m' >= m). Errors from one side are
// prefixed "source." / "target."; InvalidArgument for options the scorer cannot use (an HKS
// weight with GDD, a negative or non-finite weight).
absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> MakeScorer(
    DerivedData& data, const MeshPoints& source, const MeshPoints& target,
    const ScoringOptions& options, const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_PIPELINE_SCORER_FACTORY_H_
