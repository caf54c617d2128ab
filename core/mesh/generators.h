// Meshes generated in code, with known geometry, for tests, benchmarks and demos.
#ifndef FUZZYGEO_CORE_MESH_GENERATORS_H_
#define FUZZYGEO_CORE_MESH_GENERATORS_H_

#include <vector>

#include <Eigen/Core>

#include "core/mesh/mesh.h"

namespace fuzzygeo {

// Icosahedron subdivided `subdivisions` times, vertices projected onto the sphere of `radius`
// centred at the origin: 10 * 4^s + 2 vertices (s = 5: 10242, s = 6: 40962).
Mesh MakeIcosphere(int subdivisions, double radius = 1.0);

// Torus around the z axis: tube centre radius `major`, tube radius `minor`, a regular
// nu x nv grid (nu around the axis, nv around the tube), genus 1.
Mesh MakeTorus(double major, double minor, int nu, int nv);

// Flat [0, width] x [0, height] rectangle in the z = 0 plane, nx x ny quads each split into two
// triangles along alternating diagonals; (nx + 1) * (ny + 1) vertices, row-major in x.
Mesh MakeGrid(int nx, int ny, double width, double height);

// Axis-aligned ellipsoid with semi-axes (a, b, c): a scaled icosphere.
Mesh MakeEllipsoid(int subdivisions, double a, double b, double c);

// An articulated "star": a unit sphere with one smooth protrusion ("arm") per direction,
// arm i reaching radius 1 + lengths[i] along directions[i] (normalised internally) and
// `arm_half_angle` radians wide at its base. Built by moving the vertices of an icosphere
// radially, so it is one closed genus-0 surface. `tips` holds, per arm, the vertex farthest
// along its direction: the arm's extremity. Directions that are icosahedron vertices
// (IcosahedronDirections()) fall exactly on a vertex.
struct StarShape {
  Mesh mesh;
  std::vector<VertexId> tips;
};
StarShape MakeStar(const std::vector<Eigen::Vector3d>& directions,
                   const std::vector<double>& lengths, double arm_half_angle = 0.5,
                   int subdivisions = 4);

// The 12 unit vertex directions of the icosahedron MakeIcosphere starts from, in the order of
// its first 12 vertices.
std::vector<Eigen::Vector3d> IcosahedronDirections();

// Merges several meshes into one with several connected components (vertex ids offset in
// order).
Mesh ConcatenateMeshes(const std::vector<Mesh>& meshes);

// `mesh` rotated by `angle` radians about `axis`, translated, and re-indexed by a shuffle
// seeded with `seed`: vertex v becomes vertex (*perm)[v] (a copy whose correspondence to the
// original is known exactly).
Mesh RigidlyMovedAndReindexed(const Mesh& mesh, unsigned seed, double angle,
                              const Eigen::Vector3d& axis, const Eigen::Vector3d& translation,
                              std::vector<VertexId>* perm);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_GENERATORS_H_
