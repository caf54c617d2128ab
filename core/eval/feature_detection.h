// Real-data check of the feature detector (issue 4): on the SHREC'07 categories with known
// extremities, how many ground-truth extremities have a detected feature point within a
// geodesic radius of 5% of the extremities' geodesic diameter. Shared by the
// features_shrec07 bench (which prints the tables) and tests/features/features_shrec07_test.
#ifndef FUZZYGEO_CORE_EVAL_FEATURE_DETECTION_H_
#define FUZZYGEO_CORE_EVAL_FEATURE_DETECTION_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/eval/manifest.h"
#include "core/features/feature_points.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo {

// The benchmark manifests (<shrec07>/manifests/<name>.json) whose `points` are extremities:
// Octopus arm tips (125 excluded as in the paper), Human toes, middle fingers and top of head
// (all 20 meshes, and the paper's 18), Ant leg tips and tail.
inline constexpr const char* kExtremityManifests[] = {"octopus-tips", "human-extremities",
                                                      "human-extremities-paper", "ant-extremities"};

// Loads one of them from shrec07_dir/manifests (core/eval/manifest.h validates it).
absl::StatusOr<Manifest> LoadExtremityManifest(const std::string& shrec07_dir,
                                               const std::string& name);

struct DetectionResult {
  int id = 0;
  int num_vertices = 0;
  int num_extremities = 0;
  std::shared_ptr<const MeshData> data;
  std::vector<VertexId> extremities;  // ground-truth vertices, in the order of manifest.points
  int hits = 0;                       // extremities with a feature point within the radius
  double diameter = 0;                // geodesic diameter of the extremities (mesh units)
  std::vector<double> nearest;        // per extremity: distance to the nearest feature / diameter
  double lambda2 = 0;                 // unit-area
  double spectrum_seconds = 0;        // LaplaceBeltramiSpectrum::Compute
  double detect_seconds = 0;          // DetectFeaturePoints
  FeaturePoints features;
};

// Loads mesh `id` of `manifest` from shrec07_dir, computes the spectrum and the m most
// persistent maxima (m = manifest.m(); options.count is overridden) and scores them with
// heat-method geodesic distances: a hit is an extremity with a feature within
// radius_fraction * diameter.
absl::StatusOr<DetectionResult> EvaluateDetection(const std::string& shrec07_dir,
                                                  const Manifest& manifest, int id,
                                                  const SpectrumOptions& spectrum_options,
                                                  FeatureOptions options,
                                                  double radius_fraction = 0.05);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_FEATURE_DETECTION_H_
