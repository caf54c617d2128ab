// Fuzzy geodesics (Sun, Chen, Funkhouser 2010, Definition 3.1, Eq. 1):
//
//   G_pq(x) = exp(-|d(x, p) + d(x, q) - d(p, q)| / sigma)
//
// equal to 1 on every shortest path between p and q, decaying with the detour through x.
#ifndef FUZZYGEO_CORE_GEODESIC_FUZZY_GEODESIC_H_
#define FUZZYGEO_CORE_GEODESIC_FUZZY_GEODESIC_H_

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/geodesic/distance_solver.h"

namespace fuzzygeo {

// The distance data of a point set S = {s_1..s_m}: everything fuzzy geodesics and the
// intersection configuration need.
struct PointSetDistances {
  std::vector<VertexId> points;  // m vertex ids
  Eigen::MatrixXd fields;        // #V x m: column i = d(., s_i)
  // m x m, symmetric, zero diagonal: d(s_i, s_j) = (fields(s_j, i) + fields(s_i, j)) / 2
  // (the two agree exactly for Dijkstra; the heat method is symmetric only approximately).
  Eigen::MatrixXd pairwise;

  int size() const { return static_cast<int>(points.size()); }
  // The paper's "geodesic diameter" of the point set: the largest pairwise distance.
  double Diameter() const;
};

// Distances from every point of S. InvalidArgument for an empty set or an out-of-range id,
// FailedPrecondition when the points lie on different connected components.
absl::StatusOr<PointSetDistances> ComputePointSetDistances(const DistanceSolver& solver,
                                                           absl::Span<const VertexId> points);

// sigma, the fuzziness of Eq. 1, either absolute (in the mesh's length unit) or a fraction of
// the point set's geodesic diameter (the paper: 10%).
struct Sigma {
  enum class Kind { kAbsolute, kFractionOfDiameter };
  Kind kind = Kind::kFractionOfDiameter;
  double value = 0.1;

  static Sigma Absolute(double s) { return {Kind::kAbsolute, s}; }
  static Sigma FractionOfDiameter(double f) { return {Kind::kFractionOfDiameter, f}; }
};

// The absolute sigma for a point set. InvalidArgument unless value > 0 and finite, or when a
// fraction is asked of a point set whose diameter is 0 (fewer than two distinct points).
absl::StatusOr<double> ResolveSigma(const Sigma& sigma, const PointSetDistances& distances);

// G_{s_i s_j}(x) for every vertex x, #V. i == j is allowed (a blob exp(-2 d(x, s_i) / sigma)).
Eigen::VectorXd FuzzyGeodesic(const PointSetDistances& distances, int i, int j, double sigma);

// The same from two raw distance fields and d(p, q).
Eigen::VectorXd FuzzyGeodesic(const Eigen::Ref<const Eigen::VectorXd>& d_p,
                              const Eigen::Ref<const Eigen::VectorXd>& d_q, double d_pq,
                              double sigma);

// Figure 1: sum of G_{s_i s_j} over all unordered pairs i < j, #V.
Eigen::VectorXd FuzzyGeodesicSum(const PointSetDistances& distances, double sigma);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_FUZZY_GEODESIC_H_
