// How far a dense map is from an isometry, measured without ground truth: the mean, over pairs
// of farthest-point samples x, y of the source, of
//
//   | d_A(x, y) / sqrt(area A)  -  d_B(T(x), T(y)) / sqrt(area B) |,
//
// the geodesic distortion of T in unit-area lengths. A near-isometric deformation (the SHREC'07
// poses of one category) keeps it at a few hundredths; a map that sends a limb to the wrong
// limb, or two limbs onto one, stretches the distances between them and raises it. A symmetry
// of the target (a flip) is itself an isometry, so the distortion cannot tell a map from its
// mirror image: it judges whether a map is consistent, not which of the symmetric solutions it
// is. MatchShapes uses it to choose between the two search directions (MatchDenseBothWays in
// dense_match.h, SparseMatchOptions::reverse_distortion_ratio).
#ifndef FUZZYGEO_CORE_MATCH_DENSE_DISTORTION_H_
#define FUZZYGEO_CORE_MATCH_DENSE_DISTORTION_H_

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/geodesic/distance_solver.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

// The source's half, which depends on the source alone (MatchShapes measures both directions'
// maps from one): `samples` farthest-point samples (edge-graph sampling from vertex 0, so the
// same mesh gets the same samples) and their distance fields. InvalidArgument for samples < 2;
// the solver's errors and `stop`'s otherwise.
struct DistortionSamples {
  const DistanceSolver* source = nullptr;
  std::vector<VertexId> vertices;
  Eigen::MatrixXd distances;  // #V x samples, mesh unit
};
absl::StatusOr<DistortionSamples> SampleForDistortion(const DistanceSolver& source, int samples,
                                                      const StopCondition& stop = {});

// `map` has one target vertex per vertex of the source; the images' distance fields on the
// target are computed here. Pairs at an infinite distance on either mesh (another connected
// component) are left out; 0 when no pair is left. InvalidArgument for a map of the wrong size
// or with an out-of-range target vertex; the solver's errors and `stop`'s otherwise.
absl::StatusOr<double> GeodesicDistortion(const DistortionSamples& source,
                                          const DistanceSolver& target,
                                          absl::Span<const VertexId> map,
                                          const StopCondition& stop = {});

// Both halves at once.
absl::StatusOr<double> GeodesicDistortion(const DistanceSolver& source,
                                          const DistanceSolver& target,
                                          absl::Span<const VertexId> map, int samples,
                                          const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_DISTORTION_H_
