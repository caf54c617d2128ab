#include "bench/dense_eval.h"

#include <chrono>
#include <functional>

#include "absl/strings/str_cat.h"
#include "bench/bench_util.h"
#include "core/eval/landmarks.h"
#include "core/features/laplace_beltrami.h"
#include "core/io/field_io.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo::bench {
namespace {

double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Reads a cached matrix, or computes and stores it. The key includes the mesh's content hash,
// so an edited mesh never reads stale data.
absl::StatusOr<Eigen::MatrixXd> Cached(const DenseEvalConfig& config, const std::string& name,
                                       const std::function<absl::StatusOr<Eigen::MatrixXd>()>& make,
                                       bool* computed) {
  *computed = false;
  const std::string path = config.cache_dir.empty() ? "" : config.cache_dir + "/" + name;
  if (!path.empty() && FileExists(path)) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(path);
    if (bytes.ok()) {
      absl::StatusOr<Eigen::MatrixXd> m = DecodeFieldsNpy(*bytes);
      if (m.ok()) return m;
    }
  }
  absl::StatusOr<Eigen::MatrixXd> m = make();
  if (!m.ok()) return m.status();
  *computed = true;
  if (!path.empty()) {
    if (absl::Status s = WriteFileAtomically(path, EncodeFieldsNpy(*m)); !s.ok()) return s;
  }
  return m;
}

}  // namespace

absl::StatusOr<std::unique_ptr<DenseEvalMesh>> LoadDenseEvalMesh(const DenseEvalConfig& config,
                                                                  const Manifest& manifest,
                                                                  int id) {
  auto mesh = std::make_unique<DenseEvalMesh>();
  mesh->id = id;
  absl::StatusOr<Mesh> raw = ReadMeshFromFile(manifest.MeshPath(config.shrec07_dir, id));
  if (!raw.ok()) return raw.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(*std::move(raw));
  if (!data.ok()) return data.status();
  mesh->data = *data;
  absl::StatusOr<std::vector<VertexId>> landmarks =
      ReadLandmarkVertexIds(manifest.LandmarksPath(config.shrec07_dir, id));
  if (!landmarks.ok()) return landmarks.status();
  mesh->truth.landmarks = *landmarks;
  mesh->truth.surface_area = mesh->data->stats.surface_area;
  const std::string key = absl::StrCat(id, "-", mesh->data->id.substr(0, 12));

  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
  auto start = std::chrono::steady_clock::now();
  bool computed = false;
  absl::StatusOr<Eigen::MatrixXd> basis = Cached(
      config, absl::StrCat(key, "-lb", config.eigenpairs, ".npy"),
      [&]() -> absl::StatusOr<Eigen::MatrixXd> {
        SpectrumOptions o;
        o.num_eigenpairs = config.eigenpairs;
        absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
            LaplaceBeltramiSpectrum::Compute(mesh->data, o);
        if (!s.ok()) return s.status();
        spectrum = *s;
        return spectrum->eigenvectors();
      },
      &computed);
  if (!basis.ok()) return basis.status();
  mesh->basis = *std::move(basis);
  absl::StatusOr<Eigen::MatrixXd> values = Cached(
      config, absl::StrCat(key, "-lb", config.eigenpairs, "-values.npy"),
      [&]() -> absl::StatusOr<Eigen::MatrixXd> {
        if (spectrum == nullptr) {
          SpectrumOptions o;
          o.num_eigenpairs = config.eigenpairs;
          absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
              LaplaceBeltramiSpectrum::Compute(mesh->data, o);
          if (!s.ok()) return s.status();
          spectrum = *s;
        }
        return Eigen::MatrixXd(spectrum->eigenvalues());
      },
      &computed);
  if (!values.ok()) return values.status();
  mesh->eigenvalues = values->col(0);
  if (computed || spectrum != nullptr) mesh->spectrum_seconds = Since(start);

  start = std::chrono::steady_clock::now();
  auto landmark_fields = [&](DistanceMethod method) {
    return Cached(
        config, absl::StrCat(key, "-landmarks-", DistanceMethodName(method), ".npy"),
        [&]() -> absl::StatusOr<Eigen::MatrixXd> {
          DistanceOptions dopt;
          dopt.method = method;
          absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
              CreateDistanceSolver(mesh->data, dopt);
          if (!solver.ok()) return solver.status();
          if (method == DistanceMethod::kHeat) mesh->heat = *solver;
          return (*solver)->Distances(mesh->truth.landmarks);
        },
        &computed);
  };
  absl::StatusOr<Eigen::MatrixXd> heat = landmark_fields(DistanceMethod::kHeat);
  if (!heat.ok()) return heat.status();
  mesh->landmark_heat = *std::move(heat);
  if (config.truth_method == DistanceMethod::kHeat) {
    mesh->truth.landmark_distances = mesh->landmark_heat;
  } else {
    absl::StatusOr<Eigen::MatrixXd> fields = landmark_fields(config.truth_method);
    if (!fields.ok()) return fields.status();
    mesh->truth.landmark_distances = *std::move(fields);
  }
  if (computed) mesh->landmark_seconds = Since(start);
  return mesh;
}

absl::StatusOr<Eigen::MatrixXd> PointDistances(DenseEvalMesh& mesh,
                                               const std::vector<VertexId>& points) {
  if (mesh.heat == nullptr) {
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
        CreateDistanceSolver(mesh.data, DistanceOptions{});
    if (!solver.ok()) return solver.status();
    mesh.heat = *solver;
  }
  return mesh.heat->Distances(points);
}

void GroundTruthSparse(const Manifest& manifest, const DenseEvalMesh& a, const DenseEvalMesh& b,
                       std::vector<VertexId>* source, std::vector<VertexId>* target) {
  source->clear();
  target->clear();
  for (int r : manifest.points) {
    source->push_back(a.truth.landmarks[r]);
    target->push_back(b.truth.landmarks[r]);
  }
}

}  // namespace fuzzygeo::bench
