#include "core/eval/feature_detection.h"

#include <chrono>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/eval/landmarks.h"
#include "core/geodesic/distance_solver.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {
namespace {

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

absl::StatusOr<Manifest> LoadExtremityManifest(const std::string& shrec07_dir,
                                               const std::string& name) {
  return LoadManifest(absl::StrCat(shrec07_dir, "/manifests/", name, ".json"));
}

absl::StatusOr<DetectionResult> EvaluateDetection(const std::string& shrec07_dir,
                                                  const Manifest& manifest, int id,
                                                  const SpectrumOptions& spectrum_options,
                                                  FeatureOptions options, double radius_fraction) {
  absl::StatusOr<Mesh> mesh = ReadMeshFromFile(manifest.MeshPath(shrec07_dir, id));
  if (!mesh.ok()) return mesh.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(*std::move(mesh));
  if (!data.ok()) return data.status();
  absl::StatusOr<std::vector<VertexId>> landmarks =
      ReadLandmarkVertexIds(manifest.LandmarksPath(shrec07_dir, id));
  if (!landmarks.ok()) return landmarks.status();
  absl::StatusOr<std::vector<VertexId>> tips = SelectLandmarks(*landmarks, manifest.points);
  if (!tips.ok()) return tips.status();

  DetectionResult r;
  r.id = id;
  r.num_vertices = (*data)->num_vertices();
  r.num_extremities = static_cast<int>(tips->size());
  r.data = *data;
  r.extremities = *tips;
  auto start = std::chrono::steady_clock::now();
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum =
      LaplaceBeltramiSpectrum::Compute(*data, spectrum_options);
  if (!spectrum.ok()) return spectrum.status();
  r.spectrum_seconds = Since(start);
  r.lambda2 = (*spectrum)->eigenvalues()[1];
  options.count = r.num_extremities;
  start = std::chrono::steady_clock::now();
  absl::StatusOr<FeaturePoints> features = DetectFeaturePoints(**spectrum, options);
  if (!features.ok()) return features.status();
  r.detect_seconds = Since(start);
  r.features = *std::move(features);

  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = CreateDistanceSolver(*data);
  if (!solver.ok()) return solver.status();
  absl::StatusOr<Eigen::MatrixXd> d = (*solver)->Distances(*tips);
  if (!d.ok()) return d.status();
  for (int i = 0; i < r.num_extremities; ++i) {
    for (int j = 0; j < r.num_extremities; ++j)
      r.diameter = std::max(r.diameter, (*d)((*tips)[j], i));
  }
  for (int i = 0; i < r.num_extremities; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (VertexId f : r.features.vertices) best = std::min(best, (*d)(f, i));
    r.nearest.push_back(best / r.diameter);
    if (best <= radius_fraction * r.diameter) ++r.hits;
  }
  return r;
}

}  // namespace fuzzygeo
