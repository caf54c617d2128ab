// The per-mesh half of the automatic sparse correspondence (issue 13): the candidate feature
// points of one mesh and everything about them that matching needs, computed once per mesh and
// shared by every pair the mesh takes part in (either side).
//
//   spectrum -> HKS(., t) at one time (Sun, Chen, Funkhouser 2010, "Point feature
//   detection") -> its maxima by decreasing persistence (core/features/persistence.h) -> the
//   n most persistent are the candidates; per candidate its multi-scale HKS descriptor
//   (core/features/hks_descriptor.h) and its distance field (core/geodesic/distance_solver.h).
//
// How many of the candidates a correspondence uses is decided per pair from the persistence
// diagram (ChooseFeatureCount, below), so the candidates are simply "enough": the matcher takes
// a prefix of them on the source and a longer prefix on the target.
//
// Relative persistence. HKS values differ between meshes (they depend on the shape's proportions
// even at unit area), so persistence is reported divided by the field's range max - min over
// the surface: a dimensionless number in [0, 1], 1 for the global maximum (whose persistence is
// infinite in the filtration).
#ifndef FUZZYGEO_CORE_MATCH_SPARSE_FEATURES_H_
#define FUZZYGEO_CORE_MATCH_SPARSE_FEATURES_H_

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/features/hks_descriptor.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/match/sparse_verification.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

struct SparseFeatureOptions {
  // HKS time of the feature field, t = hks_time_factor / lambda_2 at unit area (the convention of
  // heat_kernel_signature.h). 0.25, a finer scale than core's feature default of 1, whose
  // maxima are only the largest extremities: chosen for the dense figure by leave-one-category-
  // out cross-validation over {1, 0.5, 0.35, 0.25, 0.2, 0.15} x persistence {0.01, 0.02}
  // (README, "The feature scale": hands 0.761 -> 0.818, armadillo 0.686 -> 0.732).
  double hks_time_factor = 0.25;
  // n, the candidates kept (most persistent maxima first); fewer when the field has fewer
  // maxima. Bounds what a correspondence may use on either side (m <= m' <= n), and costs one
  // distance field per candidate (#V doubles each).
  int max_candidates = 24;
  // Smallest geodesic distance between two candidates, in units of sqrt(surface area): a
  // maximum closer than that to a more persistent candidate is skipped (FeatureOptions::
  // min_separation), so that one extremity (a hand and its fingers) gives one candidate.
  // 0 = no constraint. 0.2 is cross-validated (see SparseMatchOptions).
  double min_separation = 0.2;
  // The per-candidate descriptor of the HKS unary term (ICD + lambda HKS).
  HksDescriptorOptions descriptor;
  // Faces sampled for the verification of maps (sparse_verification.h); 0 = none.
  int verify_samples = 600;
  // Levels of the distance-distribution descriptor (below), in (0, 1), ascending.
  std::vector<double> distance_quantiles = {0.1, 0.25, 0.5, 0.75, 0.9};

  // A short stable key for caches, e.g. "sf:t=1:n=24:sep=0.2:hks=6,0.25,4:vs=600".
  std::string CacheKey() const;
};

// Plain data (copyable, no pointers into the mesh): what the matcher reads of one mesh.
struct SparseFeatures {
  std::vector<VertexId> vertices;   // n candidates by decreasing persistence
  std::vector<double> persistence;  // n relative persistences in [0, 1] (see above), decreasing
  std::vector<double> hks;          // n values HKS(vertices[i], hks_time)
  int num_maxima = 0;               // local maxima of the field in all (n <= num_maxima)
  double hks_time = 0;              // the unit-area time used
  Eigen::MatrixXd descriptors;      // n x T HKS descriptors (hks_descriptor.h)
  PointSetDistances distances;      // from the n candidates: fields #V x n, pairwise n x n
  FieldSample samples;              // the n fields on verify_samples faces
  // n x Q: the distance-distribution descriptor of each candidate, the area-weighted quantiles
  // of d(x, candidate) over the surface, over sqrt(area). Intrinsic and global: it tells an
  // extremity near the body's mass (a thumb, near the wrist) from one far out (a little finger).
  Eigen::MatrixXd distance_quantiles;
  double surface_area = 0;  // of the mesh, length unit squared

  int size() const { return static_cast<int>(vertices.size()); }
  size_t MemoryBytes() const;
};

// The candidates of the mesh of `spectrum`, with distances from `solver` (which must belong to
// the same mesh). InvalidArgument for bad options (naming the field and value) or a solver of
// another mesh; FailedPrecondition when the field has no maximum; DeadlineExceeded / Cancelled
// when `stop` fires (checked between the steps and between distance batches).
absl::StatusOr<SparseFeatures> ComputeSparseFeatures(const LaplaceBeltramiSpectrum& spectrum,
                                                     const DistanceSolver& solver,
                                                     const SparseFeatureOptions& options = {},
                                                     const StopCondition& stop = {});

// The area-weighted quantiles (levels ascending in (0, 1)) of each column of `fields` (#V x n)
// over the vertices with area, times `scale`: n x levels.size().
Eigen::MatrixXd DistanceQuantiles(const Eigen::MatrixXd& fields, const Eigen::VectorXd& areas,
                                  absl::Span<const double> levels, double scale);

// The first `count` candidates of `features` as a point set: their distance fields and pairwise
// distances (columns / blocks of features.distances, nothing recomputed). count <= size().
PointSetDistances CandidateSubset(const SparseFeatures& features, int count);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_SPARSE_FEATURES_H_
