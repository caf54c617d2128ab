// Fuzzy geodesics (Sun, Chen, Funkhouser 2010, Definition 3.1, Eq. 1):
//
//   G_pq(x) = exp(-|d(x, p) + d(x, q) - d(p, q)| / sigma)
//
// equal to 1 on every shortest path between p and q, decaying with the detour through x.
#ifndef FUZZYGEO_CORE_GEODESIC_FUZZY_GEODESIC_H_
#define FUZZYGEO_CORE_GEODESIC_FUZZY_GEODESIC_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/geodesic/distance_solver.h"
#include "core/util/stop_condition.h"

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
// FailedPrecondition when the points lie on different connected components. `stop` is the
// solver's (DistanceSolver::Distances).
absl::StatusOr<PointSetDistances> ComputePointSetDistances(const DistanceSolver& solver,
                                                           absl::Span<const VertexId> points,
                                                           const StopCondition& stop = {});

// sigma, the fuzziness of Eq. 1, either absolute (in the mesh's length unit) or a fraction of
// the point set's geodesic diameter (the paper: 10%).
struct Sigma {
  enum class Kind { kAbsolute, kFractionOfDiameter };
  Kind kind = Kind::kFractionOfDiameter;
  double value = 0.1;

  static Sigma Absolute(double s) { return {Kind::kAbsolute, s}; }
  static Sigma FractionOfDiameter(double f) { return {Kind::kFractionOfDiameter, f}; }

  // A short stable key for caches: "abs0.5", "frac0.10000000000000001" (%.17g).
  std::string CacheKey() const;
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

// Figure 1: sum of G_{s_i s_j} over all unordered pairs i < j, #V. m (m - 1) / 2 fields: 2 s
// at m = 64 and 100k vertices, so `stop` is checked before each point's pairs.
absl::StatusOr<Eigen::VectorXd> FuzzyGeodesicSum(const PointSetDistances& distances, double sigma,
                                                 const StopCondition& stop);
Eigen::VectorXd FuzzyGeodesicSum(const PointSetDistances& distances, double sigma);

// Eq. 1 for every unordered pair of S at once, on a block of vertices, raised to a power p
// (the p-norm of Definition 4.2 integrates G_ij(x)^p G_kl(x)^p, and G^p is G at sigma / p):
//
//   out(x - r0, PairIndex(i, j)) = scale(x) * G_ij(x)^p   for x in [r0, r0 + n), i <= j,
//
// columns in the order of IntersectionConfiguration::PairIndex: (0,0), (0,1), .., (1,1), ..
// (P = m (m + 1) / 2 columns). The intersection configuration (core/ic) is the weighted Gram
// matrix of these columns, summed block by block.
//
// G_ij^p = exp(-p |d_i + d_j - d_ij| / sigma). When d_i(x) + d_j(x) >= d_ij (the triangle
// inequality: exact for Dijkstra, nearly so for the heat method) that is the product
// E_i(x) E_j(x) exp(p d_ij / sigma) with E_i = exp(-p d_i / sigma): m exponentials per vertex
// instead of m (m + 1) / 2. Where the inequality fails the product P exceeds 1 and the true
// value is 1 / P. When exp(p d_ij / sigma) could overflow, every entry gets its own
// exponential instead. Stateful (holds the E_i of one block): one per thread.
class FuzzyGeodesicBlock {
 public:
  // p_over_sigma = p / sigma (1 / mesh length unit); block = the most rows a Fill writes.
  FuzzyGeodesicBlock(const PointSetDistances& distances, double p_over_sigma,
                     Eigen::Index block);

  // Fills the first n rows of `out` (at least n x P); `scale` (#V, optional) multiplies row x.
  void Fill(const Eigen::VectorXd* scale, Eigen::Index r0, Eigen::Index n,
            Eigen::MatrixXd& out);

 private:
  const PointSetDistances& d_;
  double p_over_sigma_;
  bool product_;
  Eigen::MatrixXd e_;  // block x m: E_i
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_FUZZY_GEODESIC_H_
