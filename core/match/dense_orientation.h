// Which side of the surface a point is on, relative to the matched points (issue 13, the dense
// map). Distances alone cannot tell the palm of a hand from its back, nor a body's front from
// its back, when the matched points (fingertips, extremities) lie near a plane: a point and its
// mirror image through that plane are at the same distances from all of them. The surface's
// orientation can (Ren, Poulenard, Liu, Ovsjanikov, "Continuous and orientation-preserving
// correspondences via functional maps", SIGGRAPH Asia 2018, use the same operator on
// descriptors): for two matched points p_i, p_j and a vertex x, with g_i, g_j the unit tangent
// directions at x towards them (-grad d_i, -grad d_j) and n the outward normal,
//     s_ij(x) = n . (g_i x g_j)                                                  in [-1, 1],
// the sine of the angle from g_i to g_j, counter-clockwise seen from outside. An isometry that
// keeps the orientation keeps every s_ij; a reflection changes the sign of all of them; on the
// palm and on the back of a hand the fingertips turn the other way round, so s changes sign.
#ifndef FUZZYGEO_CORE_MATCH_DENSE_ORIENTATION_H_
#define FUZZYGEO_CORE_MATCH_DENSE_ORIENTATION_H_

#include <Eigen/Core>

#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

// #V x m(m-1)/2: column (i, j), i < j in lexicographic order, holds s_ij at every vertex, from
// the distance fields' columns (#V x m). The gradients are the fields' per-face gradients
// weighted by face area and summed over each vertex's faces, projected on the vertex's tangent
// plane (the normal likewise summed); 0 where a direction is undefined: where the faces'
// gradients cancel to a mean length under 1/4 (the point itself, its cut locus) or the faces
// are degenerate.
Eigen::MatrixXd PairOrientationFields(const MeshData& data, const Eigen::MatrixXd& fields);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_ORIENTATION_H_
