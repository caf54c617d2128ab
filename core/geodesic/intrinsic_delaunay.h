// The intrinsic Delaunay triangulation of a mesh (Bobenko and Springborn 2007; Fisher et al.
// 2007): the same vertices and the same surface metric, triangulated by geodesic edges chosen
// by edge flips so that every interior edge is Delaunay (its two opposite angles sum to at
// most pi). Its cotangent Laplacian has no negative edge weights, so (M + t L) is an M-matrix
// and the heat flow obeys the maximum principle: u > 0 wherever heat can reach, which the
// extrinsic cotan Laplacian does not guarantee on obtuse triangles (heat_method.h).
//
// Only the edge lengths are tracked (no embedding): each face is returned with its three
// lengths, from which it can be laid out in the plane. Edges on the boundary, non-manifold
// edges, edges between faces of opposite orientation and degenerate faces
// (MeshTopology::face_degenerate, left out) are never flipped.
#ifndef FUZZYGEO_CORE_GEODESIC_INTRINSIC_DELAUNAY_H_
#define FUZZYGEO_CORE_GEODESIC_INTRINSIC_DELAUNAY_H_

#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh/mesh.h"
#include "core/mesh/mesh_topology.h"

namespace fuzzygeo {

struct IntrinsicTriangulation {
  // Non-degenerate faces of the mesh after the flips, consistently with the input orientation.
  std::vector<std::array<int32_t, 3>> faces;
  // lengths[f][c]: the intrinsic length of the edge from corner c to corner c + 1 of face f.
  std::vector<std::array<double, 3>> lengths;
  int flips = 0;
  // Interior edges of the input whose cotangent weight is negative (not Delaunay).
  int non_delaunay_edges = 0;
};

// The mesh's non-degenerate faces, flipped to intrinsic Delaunay. Terminates (every flip
// lowers the Dirichlet energy of some function); a cap of 50 flips per edge guards against
// floating-point ties.
IntrinsicTriangulation IntrinsicDelaunay(const Mesh& mesh, const MeshTopology& topology);

// Cotangent of the angle opposite the edge of length a in the triangle (a, b, c); 0 when the
// lengths do not form a triangle of positive area.
double OppositeCotangent(double a, double b, double c);

// The corners of a triangle with edge lengths l01, l12, l20 laid out in the plane z = 0:
// p0 at the origin, p1 on the positive x axis, p2 above it.
std::array<Eigen::Vector3d, 3> LayoutTriangle(double l01, double l12, double l20);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_INTRINSIC_DELAUNAY_H_
