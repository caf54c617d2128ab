// The dense map: a sparse correspondence (m matched vertex pairs, typically 5-20) extended to a
// map from every source vertex to a target vertex, with a per-vertex confidence, from what the
// server caches per mesh: the distance fields from the matched points and the Laplace-Beltrami
// eigenbasis.
//
// Two ingredients, combined:
//
//   geodesic coordinates  g(x) = (d(x, p_1), ..., d(x, p_m)) / sqrt(area): the distances to the
//       matched points, in unit-area lengths. A map that preserves geodesic distances preserves
//       them, so the image of x is the target vertex whose coordinates are nearest. They fix the
//       global placement (which arm, which side) but are blunt between far-apart points and
//       cannot tell mirror positions apart when the matched points lie on a plane of symmetry.
//   functional map + ZoomOut  C (k x k) takes functions on the target to functions on the source
//       in the two eigenbases (Ovsjanikov et al., "Functional maps", SIGGRAPH 2012); ZoomOut
//       (Melzi et al., SIGGRAPH Asia 2019) alternates the pointwise map T(x) = nearest row of
//       Phi_B C^T to Phi_A(x) with C = Phi_A^+ Pi_T Phi_B while k grows, which makes the map
//       smooth and close to an isometry at ever finer scales.
//
// In the combined pointwise step every vertex carries both, [Phi_A(x) | w g_A(x)] against
// [Phi_B(y) C^T | w g_B(y)], so the geodesic coordinates keep ZoomOut away from a symmetric
// flip and ZoomOut sharpens what the distances leave blunt. With orientation_weight > 0 the
// geodesic coordinates are joined by the orientation columns s_ij(x) (dense_orientation.h),
// which tell the two sides of the plane the matched points lie near apart (a hand's palm from
// its back), where distances and eigenfunctions alike see mirror images. The iterations run on
// farthest-point samples of both meshes (dense_sampling.h); the final map of every vertex is a
// greedy descent on the target's edges from the image of the vertex's sample
// (dense_nearest.h), so the cost at full resolution is linear in #V.
//
// Shapes: Phi_X is #V_X x k, orthonormal in the unit-area mass inner product
// (LaplaceBeltramiSpectrum::eigenvectors()); the same k is used on both meshes.
#ifndef FUZZYGEO_CORE_MATCH_DENSE_MAP_H_
#define FUZZYGEO_CORE_MATCH_DENSE_MAP_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

// How the first pointwise map of the samples is found.
enum class DenseInit {
  kGeodesic,       // nearest geodesic coordinates
  kFunctionalMap,  // a k_start x k_start functional map from the matched points' distance
                   // functions (descriptor preservation + Laplacian commutativity, OSBSG12)
};

absl::StatusOr<DenseInit> ParseDenseInit(absl::string_view name);  // "geodesic", "fmap"
absl::string_view DenseInitName(DenseInit init);

struct DenseMapOptions {
  DenseInit init = DenseInit::kGeodesic;
  // ZoomOut: k from k_start to k_end in steps of k_step (k_end = 0: no ZoomOut, the map is the
  // nearest geodesic coordinates alone). k_end must not exceed either basis's columns. 50:
  // leave one category out on MatchShapes' own matches over {30, 40, 50} x orientation_weight
  // {0, 2, 4, 6} (README, "The surface's orientation in the dense map"); it was 30.
  // k_start_max <= k_start (0, say): ZoomOut starts at k_start. Otherwise the start is chosen
  // per pair in [k_start, min(k_start_max, k_end)]: the k whose cut lambda_k / lambda_{k-1}
  // (the first k eigenpairs kept, the constant one included) is the largest, as the geometric
  // mean over both meshes, so that the first map is not cut through a cluster of nearly equal
  // eigenvalues (an octopus's eight arms give eight low ones). Needs both meshes' eigenvalues
  // (DenseMapMesh::eigenvalues); without them, k_start. 5 and 10 (was k_start 6 alone; 10
  // before that): leave one category out over k_start {5, 6, 7} x k_start_max {0, 10, 12, 15,
  // 20}, in sample and every fold (armadillo's chose k_start 6, a tie; README, "ZoomOut's
  // start at the spectral gap").
  int k_start = 5;
  int k_start_max = 10;
  int k_end = 50;
  int k_step = 5;
  // w, the weight of the geodesic coordinates (unit-area lengths) against the eigenbasis rows
  // in ZoomOut's pointwise step; 0 = plain ZoomOut. 1: leave-one-category-out on MatchShapes'
  // own sparse matches over {1, 1.5, 2} with the feature scale of SparseFeatureOptions (every
  // fold; README, "The feature scale"); it was 1.5 (over {0.3, 0.5, 1, 1.5, 2, 3, 10} with
  // the earlier features), and 3 before, chosen on a stand-in for the sparse stage.
  double geodesic_weight = 1.0;
  // The weight of the orientation columns s_ij (dense_orientation.h; all m(m-1)/2 pairs,
  // scaled by 1 / sqrt(m(m-1)/2)) beside the geodesic coordinates, which w multiplies with
  // them; 0 = distances only, which cannot tell a hand's palm from its back. 6: the grid with
  // k_end above, chosen in sample and by four of the six folds (the hand and fourleg folds
  // chose 4).
  double orientation_weight = 6;
  // Whether the pair keeps or reverses the turn of the matched points (DenseMap::orientation):
  // from their triples, O of sparse_orientation.h at the triples' Fermat points, when |O| is at
  // least this (and m >= 3), otherwise from the first pointwise map (the sum over the samples
  // of their orientation columns' products). In [0, 1]; 1 = practically always the first map.
  // 0.5: every fold's choice over {1, 0.5, 0.3, 0.2, 0} (README).
  double triple_orientation_threshold = 0.5;
  // Farthest-point samples per mesh for the iterations (the matched points among them).
  int samples = 500;
  // kFunctionalMap only: the weight of Laplacian commutativity, ||C Lambda_B - Lambda_A C||^2
  // with unit-area eigenvalues divided by lambda_k_start, against the descriptor residual.
  double commutativity_weight = 1e-2;
  // The image of every (kept) matched source point is its matched target point.
  bool pin_matches = true;
  // Outlier rejection: a match whose geodesic distances to the other matches disagree between
  // the meshes by more than this (median over the others of |d_A(s_i, s_j) - d_B(t_i, t_j)|,
  // unit-area lengths) is dropped, worst first, re-measuring after each drop, while more than
  // min_matches remain. 0 = keep every match. An isometry has 0; the SHREC'07 poses of one
  // category differ by a few hundredths.
  double max_distortion = 0;
  int min_matches = 3;
  // MatchDense only: the map's geodesic distortion (dense_distortion.h) over this many
  // farthest-point samples of the source proxy, in DenseMap::distortion; 0 = not measured.
  int distortion_samples = 0;
  StopCondition stop;  // checked between iterations and every 4096 vertices
};

// One mesh as the dense map sees it; pointers to data the caller owns (the server's cache).
struct DenseMapMesh {
  const MeshData* data = nullptr;
  const Eigen::MatrixXd* basis = nullptr;        // #V x k (k >= options.k_end); may be null
                                                 // when k_end = 0
  const Eigen::MatrixXd* point_distances = nullptr;  // #V x m: column i = d(., point i), mesh unit
  // k, unit area; for kFunctionalMap and DenseMapOptions::k_start_max
  const Eigen::VectorXd* eigenvalues = nullptr;
};

struct DenseMapTimings {
  double sampling = 0;         // farthest-point samples of both meshes
  double initial = 0;          // the first pointwise map of the samples
  double zoomout = 0;          // the iterations on the samples
  double full_resolution = 0;  // every source vertex, and the confidence
  double distances = 0;        // MatchDense only: the proxies' fields from the matched points
  double lift = 0;             // MatchDense only: the map lifted to full resolution
};

struct DenseMap {
  std::vector<VertexId> target;  // #V_source: the image of every source vertex
  // #V_source in (0, 1]: exp(-r^2 / (2 r_0^2)) with r the distance from the vertex's embedding
  // to its image's (a residual) and r_0 the median residual of the samples.
  Eigen::VectorXd confidence;
  Eigen::MatrixXd functional_map;  // the final k_end x k_end C (empty without ZoomOut)
  std::vector<int> rejected;       // indices of the matches outlier rejection dropped
  // +1 when the map keeps the turn of the matched points, -1 when it reverses it (mirror
  // images); 0 without orientation columns (DenseMapOptions::orientation_weight).
  int orientation = 0;
  int k_start = 0;  // where ZoomOut started (DenseMapOptions::k_start_max); 0 without ZoomOut
  int source_samples = 0, target_samples = 0;
  double mean_descent_steps = 0;   // greedy moves per vertex at full resolution
  // MatchDense with distortion_samples > 0: GeodesicDistortion on the proxies (unit-area
  // lengths); -1 when not measured.
  double distortion = -1;
  DenseMapTimings seconds;
};

// source_points[i] on the source matches target_points[i] on the target; `confidence` (empty,
// or one weight in [0, 1] per match) scales match i's geodesic coordinate.
// InvalidArgument for: fewer than one match, lists of different lengths, out-of-range vertex
// ids, a point_distances matrix of the wrong shape, a basis with fewer than k_end columns or the
// wrong number of rows, bad options (each naming the field and value).
// DeadlineExceeded / Cancelled when options.stop fires.
absl::StatusOr<DenseMap> ComputeDenseMap(const DenseMapMesh& source, const DenseMapMesh& target,
                                         absl::Span<const VertexId> source_points,
                                         absl::Span<const VertexId> target_points,
                                         absl::Span<const double> confidence,
                                         const DenseMapOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_MAP_H_
