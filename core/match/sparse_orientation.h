// Which way round a sparse map turns the surface (beyond the paper; issue 13).
//
// The intersection configurations and the distance-profile residual see only distances, so a
// map and its mirror image score alike: the two sides of a body, and also maps that mirror
// part of it (a four-legged animal's front legs exchanged but not its hind legs; a hand's
// fingers in reverse order, which for a hand is no symmetry at all). An oriented surface (the
// faces' winding gives the outward normal) tells them apart.
//
// Orientation of a triple. For three of the points, p_i, p_j, p_k, take the vertex x where
// d_i + d_j + d_k is least (the triple's geodesic Fermat point: there the three shortest paths
// leave at about 120 degrees to each other, so their order around x is well defined), the
// directions g = -grad d towards the three points at x (the fields' gradients averaged over
// x's faces, projected on x's tangent plane), and
//     o(i, j, k) = n . (g_i x g_j + g_j x g_k + g_k x g_i) / (3 sqrt(3) / 2)      in [-1, 1],
// n the outward normal at x: +1 when i, j, k lie counter-clockwise around x seen from outside,
// -1 clockwise, near 0 when two directions nearly coincide (an unreliable triple). It changes
// sign under an odd permutation of the triple and under a reflection of the surface, and is
// unchanged by an isometry that keeps the orientation (a change of pose).
//
// Agreement of a map h of m points:
//     O(h) = sum_{i<j<k} o_A(i, j, k) o_B(h(i), h(j), h(k)) / sum_{i<j<k} |o_A(i, j, k)| |o_B(..)|,
// in [-1, 1]: +1 keeps every triple's orientation, -1 reverses every one (a mirror image of a
// map that keeps them), values between for maps that mirror part of the shape. A mesh wound
// inside out turns every O around, and so does a pair of mirror-image shapes (a left and a
// right hand: SHREC'07's hands are of both kinds, all wound outwards), so the matcher uses |O|
// (SparseMatchOptions::orientation_weight).
//
// Measured on the ground-truth points of SHREC'07 (every pair of a category, O of the true
// map): the hands' fingertips give |O| >= 0.55 on every pair without mesh 192 (0.11-0.33 with
// it), but the fourlegs' manifest points 0.15-0.95 and the humans' extremities -1.00-1.00: under articulation the
// shortest paths from a Fermat point switch sides of a limb, and the triple turns over.
#ifndef FUZZYGEO_CORE_MATCH_SPARSE_ORIENTATION_H_
#define FUZZYGEO_CORE_MATCH_SPARSE_ORIENTATION_H_

#include <vector>

#include <Eigen/Core>

#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

// o(i, j, k) for every ordered triple of n points.
class TripleOrientations {
 public:
  TripleOrientations() = default;
  // The first n columns of `fields` (#V x >= n, distances from the points on `data`).
  // Triples whose Fermat point is one of the three, or where a field is not finite, get 0.
  TripleOrientations(const MeshData& data, const Eigen::MatrixXd& fields, int n);

  int size() const { return n_; }
  double operator()(int i, int j, int k) const { return o_[(i * n_ + j) * n_ + k]; }

 private:
  int n_ = 0;
  std::vector<double> o_;  // n^3, antisymmetric
};

// O(h) for the map source point source_columns[i] of `a` -> point map[i] of `b`; 0 when no
// triple is reliable on both (fewer than 3 points).
double OrientationAgreement(const TripleOrientations& a, absl::Span<const int> source_columns,
                            const TripleOrientations& b, absl::Span<const int> map);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_SPARSE_ORIENTATION_H_
