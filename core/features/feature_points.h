// Sparse feature points for correspondence (Sun, Chen, Funkhouser 2010, "Point feature
// detection"): the m most persistent maxima of the heat kernel signature at one large time
// scale, optionally at least a given geodesic distance apart.
//
//   spectrum -> HKS(., t) (heat_kernel_signature.h) -> persistent maxima (persistence.h)
//            -> greedy selection in order of decreasing persistence
//
// Minimum separation. Two maxima can sit close together on one extremity (a flat-topped
// hand, a forked tip); with min_separation > 0 a maximum is skipped when it lies closer than
// that to one already chosen, and the next most persistent one is taken. Off by default, as in
// the paper. It costs one single-source distance solve per chosen point.
#ifndef FUZZYGEO_CORE_FEATURES_FEATURE_POINTS_H_
#define FUZZYGEO_CORE_FEATURES_FEATURE_POINTS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/features/heat_kernel_signature.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"
#include "core/io/vertex_painting.h"

namespace fuzzygeo {

struct FeatureOptions {
  // m, the feature points returned (fewer when the field has fewer maxima); 0 = every maximum.
  int count = 8;
  // HKS time at unit area; 0 = time_factor / lambda_2 (heat_kernel_signature.h).
  double time = 0;
  double time_factor = kDefaultHksTimeFactor;
  // Smallest geodesic distance between two chosen points, in units of sqrt(surface area)
  // (the unit-area length, so it means the same on every mesh); 0 = no constraint.
  double min_separation = 0;
  // Distances for min_separation when DetectFeaturePoints is given no solver.
  DistanceOptions distance = {.method = DistanceMethod::kDijkstra};

  // A short stable key for caches, e.g. "m=8:t=0:tf=1:sep=0:dijkstra".
  std::string CacheKey() const;
};

struct FeaturePoints {
  std::vector<VertexId> vertices;   // m feature vertices, by decreasing persistence
  std::vector<double> hks;          // HKS(vertices[i], time)
  std::vector<double> persistence;  // +infinity for the global maximum
  double time = 0;                  // the unit-area HKS time used
  double truncation_weight = 0;     // exp(-lambda_k time), see heat_kernel_signature.h
  int num_maxima = 0;               // local maxima of the field before selection
  Eigen::VectorXd hks_field;        // #V, HKS(., time)
};

// The m most persistent HKS maxima. `distances` (optional, used only with min_separation > 0)
// must be a solver for the spectrum's mesh; without one a solver is built from
// options.distance. InvalidArgument for bad options, naming the field and value.
// Vertices that are in no face have no HKS of their own and are never chosen. `stop` is
// checked after the HKS field, after the persistence pass and by every separation solve.
absl::StatusOr<FeaturePoints> DetectFeaturePoints(const LaplaceBeltramiSpectrum& spectrum,
                                                  const FeatureOptions& options = {},
                                                  const DistanceSolver* distances = nullptr,
                                                  const StopCondition& stop = {});

// Binary PLY of the mesh coloured by the HKS field (viridis, EncodeFieldPly) with a red disk of
// marker_radius * sqrt(surface area) on every feature point, for f3d or MeshLab.
std::string EncodeFeaturePointsPly(const MeshData& data, const FeaturePoints& features,
                                   double marker_radius = 0.015);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_FEATURES_FEATURE_POINTS_H_
