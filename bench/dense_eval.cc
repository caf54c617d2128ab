#include "bench/dense_eval.h"

#include <chrono>
#include <functional>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "bench/bench_util.h"
#include "core/eval/landmarks.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/features/feature_points.h"
#include "core/io/field_io.h"
#include "core/pipeline/scorer_factory.h"
#include "core/search/beam_search.h"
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
  absl::StatusOr<std::shared_ptr<const MeshData>> full = PrepareMesh(*std::move(raw));
  if (!full.ok()) return full.status();
  mesh->full = *full;
  absl::StatusOr<std::vector<VertexId>> landmarks =
      ReadLandmarkVertexIds(manifest.LandmarksPath(config.shrec07_dir, id));
  if (!landmarks.ok()) return landmarks.status();
  mesh->truth.landmarks = *landmarks;
  mesh->truth.surface_area = mesh->full->stats.surface_area;
  const std::string full_key = absl::StrCat(id, "-", mesh->full->id.substr(0, 12));
  bool computed = false;

  // Ground truth on the full mesh.
  auto start = std::chrono::steady_clock::now();
  auto landmark_fields = [&](const std::shared_ptr<const MeshData>& data, const std::string& key,
                             const std::vector<VertexId>& points, DistanceMethod method) {
    return Cached(
        config, absl::StrCat(key, "-landmarks-", DistanceMethodName(method), ".npy"),
        [&]() -> absl::StatusOr<Eigen::MatrixXd> {
          DistanceOptions dopt;
          dopt.method = method;
          absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
              CreateDistanceSolver(data, dopt);
          if (!solver.ok()) return solver.status();
          return (*solver)->Distances(points);
        },
        &computed);
  };
  absl::StatusOr<Eigen::MatrixXd> truth =
      landmark_fields(mesh->full, full_key, mesh->truth.landmarks, config.truth_method);
  if (!truth.ok()) return truth.status();
  mesh->truth.landmark_distances = *std::move(truth);
  if (computed) mesh->landmark_seconds += Since(start);

  // The mesh the dense map runs on.
  start = std::chrono::steady_clock::now();
  ProxyOptions popt;
  popt.target_vertices = config.proxy_vertices > 0 ? config.proxy_vertices
                                                   : mesh->full->num_vertices();
  absl::StatusOr<MeshProxy> proxy = MakeMeshProxy(*mesh->full, popt);
  if (!proxy.ok()) return proxy.status();
  mesh->proxy = *std::move(proxy);
  if (mesh->proxy.identity) {
    mesh->data = mesh->full;
  } else {
    absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(mesh->proxy.mesh);
    if (!data.ok()) return data.status();
    mesh->data = *data;
    mesh->proxy_seconds = Since(start);
  }
  for (VertexId v : mesh->truth.landmarks) mesh->landmarks.push_back(mesh->proxy.from_full[v]);
  const std::string key = mesh->proxy.identity
                              ? full_key
                              : absl::StrCat(id, "-", mesh->data->id.substr(0, 12), "-proxy");

  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
  auto compute_spectrum = [&]() -> absl::Status {
    if (spectrum != nullptr) return absl::OkStatus();
    SpectrumOptions o;
    o.num_eigenpairs = config.eigenpairs;
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
        LaplaceBeltramiSpectrum::Compute(mesh->data, o);
    if (!s.ok()) return s.status();
    spectrum = *s;
    return absl::OkStatus();
  };
  start = std::chrono::steady_clock::now();
  absl::StatusOr<Eigen::MatrixXd> basis = Cached(
      config, absl::StrCat(key, "-lb", config.eigenpairs, ".npy"),
      [&]() -> absl::StatusOr<Eigen::MatrixXd> {
        if (absl::Status s = compute_spectrum(); !s.ok()) return s;
        return spectrum->eigenvectors();
      },
      &computed);
  if (!basis.ok()) return basis.status();
  mesh->basis = *std::move(basis);
  absl::StatusOr<Eigen::MatrixXd> values = Cached(
      config, absl::StrCat(key, "-lb", config.eigenpairs, "-values.npy"),
      [&]() -> absl::StatusOr<Eigen::MatrixXd> {
        if (absl::Status s = compute_spectrum(); !s.ok()) return s;
        return Eigen::MatrixXd(spectrum->eigenvalues());
      },
      &computed);
  if (!values.ok()) return values.status();
  mesh->eigenvalues = values->col(0);
  if (spectrum != nullptr) mesh->spectrum_seconds = Since(start);

  start = std::chrono::steady_clock::now();
  absl::StatusOr<Eigen::MatrixXd> heat =
      landmark_fields(mesh->data, key, mesh->landmarks, DistanceMethod::kHeat);
  if (!heat.ok()) return heat.status();
  mesh->landmark_heat = *std::move(heat);
  if (computed) mesh->landmark_seconds += Since(start);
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
    source->push_back(a.landmarks[r]);
    target->push_back(b.landmarks[r]);
  }
}

absl::Status StandinSparse(const DenseEvalConfig& config, DerivedData& derived,
                           const Manifest& manifest, const DenseEvalMesh& a,
                           const DenseEvalMesh& b, std::vector<VertexId>* source,
                           std::vector<VertexId>* target) {
  source->clear();
  target->clear();
  const std::string path =
      config.cache_dir.empty()
          ? ""
          : absl::StrCat(config.cache_dir, "/standin-", manifest.name, "-", a.id, "-",
                         a.data->id.substr(0, 8), "-", b.id, "-", b.data->id.substr(0, 8), ".txt");
  if (!path.empty() && FileExists(path)) {
    absl::StatusOr<std::string> text = ReadFileBytes(path);
    if (!text.ok()) return text.status();
    for (absl::string_view line : absl::StrSplit(*text, '\n', absl::SkipEmpty())) {
      std::vector<absl::string_view> f = absl::StrSplit(line, ' ');
      int s = 0, t = 0;
      if (f.size() == 2 && absl::SimpleAtoi(f[0], &s) && absl::SimpleAtoi(f[1], &t)) {
        source->push_back(s);
        target->push_back(t);
      }
    }
    if (source->empty()) return absl::FailedPreconditionError(absl::StrCat("cached: ", *text));
    return absl::OkStatus();
  }
  const int m = manifest.m();
  const int mt = manifest.task == ManifestTask::kBeam ? static_cast<int>(manifest.target_points.size())
                                                      : m + 2;
  auto features = [&](const DenseEvalMesh& mesh, int count) -> absl::StatusOr<std::vector<VertexId>> {
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum =
        derived.Spectrum(mesh.data, SpectrumOptions{}, {});
    if (!spectrum.ok()) return spectrum.status();
    FeatureOptions fo;
    fo.count = count;
    absl::StatusOr<FeaturePoints> f = DetectFeaturePoints(**spectrum, fo);
    if (!f.ok()) return f.status();
    return f->vertices;
  };
  absl::StatusOr<std::vector<VertexId>> fa = features(a, m);
  if (!fa.ok()) return fa.status();
  absl::StatusOr<std::vector<VertexId>> fb = features(b, mt);
  if (!fb.ok()) return fb.status();
  absl::Status result = absl::OkStatus();
  if (fa->size() < 2 || fb->size() < fa->size()) {
    result = absl::FailedPreconditionError(absl::StrCat(
        "too few HKS maxima: ", fa->size(), " on ", a.id, " (asked ", m, "), ", fb->size(),
        " on ", b.id, " (asked ", mt, ")"));
  } else {
    ScoringOptions scoring;
    scoring.ic.p = 4;
    scoring.ic.sigma = Sigma::FractionOfDiameter(0.05);
    scoring.ic.normalization = IcNormalization::kCosine;
    scoring.hks_weight = 0.1;
    absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
        MakeScorer(derived, MeshPoints{a.data, *fa}, MeshPoints{b.data, *fb}, scoring);
    if (!scorer.ok()) return scorer.status();
    BeamOptions bo;
    bo.prune_from_level = std::min<int>(5, static_cast<int>(fa->size()));
    bo.top_k = 1;
    absl::StatusOr<BeamResult> beam = BeamSearch(**scorer, bo);
    if (!beam.ok()) return beam.status();
    for (size_t i = 0; i < fa->size(); ++i) {
      source->push_back((*fa)[i]);
      target->push_back((*fb)[beam->top.front().map[i]]);
    }
  }
  if (!path.empty()) {
    std::string text;
    for (size_t i = 0; i < source->size(); ++i) absl::StrAppend(&text, (*source)[i], " ", (*target)[i], "\n");
    if (!result.ok()) text = std::string(result.message());
    if (absl::Status s = WriteFileAtomically(path, text); !s.ok()) return s;
  }
  return result;
}

}  // namespace fuzzygeo::bench
