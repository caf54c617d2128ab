// Checking a sparse map against the whole surface (beyond the paper; issue 13a).
//
// The intersection configuration sees the surface only near the fuzzy geodesics between the
// matched points, so a configuration that is nearly symmetric (the five fingertips of a hand,
// whose reversal swaps thumb and little finger; a four-legged animal's legs, head and tail)
// leaves near-ties that the rest of the surface breaks. This check uses the distance fields the
// matcher has anyway, on a fixed sample of faces of each mesh.
//
// Distance profiles. The profile of a point x with respect to S = (s_1 .. s_m) is
//     P_S(x) = (d(x, s_1), .., d(x, s_m)) / sqrt(area),
// the coordinates a geodesic embedding matches by nearest neighbour. A map h: S -> B fits the
// surfaces when every sample of A has a sample of B with nearly the same profile with respect to
// h(S), and vice versa:
//     R(h) = 1/2 [ sum_x w_x min_y |P_S(x) - P_h(S)(y)| + sum_y w_y min_x |...| ] / sqrt(m),
// w the samples' area fractions: an RMS distance per point in units of sqrt(area), 0 for an
// isometry. It is blind to how arms are arranged around a body (octopus: every pair of arm tips
// is about as far apart) and sensitive to non-isometry (arm lengths), so it is a tie-breaker,
// not a score.
//
// (An orientation check was tried and dropped: with the pairing by profile it cannot tell the
// front of a thin part from its back, whose reflection is a near-isometry.)
#ifndef FUZZYGEO_CORE_MATCH_SPARSE_VERIFICATION_H_
#define FUZZYGEO_CORE_MATCH_SPARSE_VERIFICATION_H_

#include <Eigen/Core>
#include <vector>

#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

// A fixed sample of a mesh's faces and the distance fields of n points on them.
struct FieldSample {
  Eigen::VectorXd weights;   // N area fractions (sum 1)
  Eigen::MatrixXd profiles;  // N x n: field j at face i's centroid (mean of its corners) / sqrt(A)

  int size() const { return static_cast<int>(weights.size()); }
  int num_fields() const { return static_cast<int>(profiles.cols()); }
};

// About `count` faces spread over the face list (every k-th face with area: deterministic, and
// for the arbitrary face orders of real models close to a uniform sample), with the fields
// (#V x n, distances) sampled at their centroids. Faces where a field is not finite are left
// out. `offset`: another sample of the same density (the faces half-way between, or when every
// face is taken, each face's first edge midpoint), which a mesh matched onto itself (or onto a
// copy with the same faces) is checked against, so that the identity's samples do not
// coincide exactly (R = 0) while its mirror image's cannot.
FieldSample SampleFields(const MeshData& data, const Eigen::MatrixXd& fields, int count,
                         bool offset = false);

// R(h) for the map h: column source_columns[i] of `a` (source point i) -> column map[i] of `b`.
double ProfileResidual(const FieldSample& a, absl::Span<const int> source_columns,
                       const FieldSample& b, absl::Span<const int> map);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_SPARSE_VERIFICATION_H_
