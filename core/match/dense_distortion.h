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

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/geodesic/distance_solver.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

// `map` has one target vertex per vertex of source.mesh_data(). `samples` farthest-point samples
// of the source (edge-graph sampling from vertex 0, so the same mesh gets the same samples),
// their distances on the source and their images' on the target, 2 x `samples` distance fields.
// Pairs at an infinite distance on either mesh (another connected component) are left out;
// 0 when no pair is left. InvalidArgument for samples < 2, a map of the wrong size or with an
// out-of-range target vertex; the solvers' errors and `stop`'s otherwise.
absl::StatusOr<double> GeodesicDistortion(const DistanceSolver& source,
                                          const DistanceSolver& target,
                                          absl::Span<const VertexId> map, int samples,
                                          const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_DISTORTION_H_
