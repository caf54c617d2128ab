// `fuzzygeo eval`: the evaluation library (core/eval/manifest_eval.h) with the service as its
// backend — every ranking, beam search, match (MatchShapes, --auto) and distance field is an
// RPC.
#include "client/eval.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/client.h"
#include "client/mesh_id_cache.h"
#include "core/eval/manifest.h"
#include "core/eval/manifest_eval.h"
#include "core/eval/report_viewer.h"
#include "core/geodesic/distance_solver.h"
#include "core/ic/intersection_configuration.h"
#include "core/pipeline/scoring_options.h"

namespace fuzzygeo::client {
namespace {

using Clock = std::chrono::steady_clock;

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "fuzzygeo eval: %s: %s\n", absl::StatusCodeToString(s.code()).c_str(),
               std::string(s.message()).c_str());
  return s.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

std::string DefaultDataRoot() {
  const char* env = std::getenv("FUZZYGEO_DATA");
  return (env != nullptr && *env != '\0') ? env : "../shared/data";
}

// Progress on stderr, only when it is a terminal.
void PrintProgress(const std::string& label, int done, int total) {
  if (!::isatty(STDERR_FILENO)) return;
  std::fprintf(stderr, "\r%s: %d/%d%s", label.c_str(), done, total,
               done == total ? "\n" : "");
  std::fflush(stderr);
}

// The service as the evaluation's backend; each scorer name maps to the request's scoring.
class RpcEvalBackend final : public EvalBackend {
 public:
  RpcEvalBackend(FuzzyGeoClient* client, std::map<std::string, v1::ScoringOptions> scorers)
      : client_(client), scorers_(std::move(scorers)) {}

  absl::StatusOr<std::string> AddMesh(const std::string& path) override {
    return client_->ResolveMesh(path);
  }

  absl::StatusOr<std::vector<CorrectMapRank>> RankCorrectMaps(
      absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> a_points,
      const EvalMesh& b, absl::Span<const VertexId> b_points,
      const std::vector<std::vector<int>>& correct) override {
    v1::RankPermutationsRequest request;
    SetPoints(a, a_points, request.mutable_source());
    SetPoints(b, b_points, request.mutable_target());
    *request.mutable_scoring() = scorers_.at(std::string(scorer));
    request.set_top_k(static_cast<int>(correct.size()));
    request.set_search(v1::SEARCH_METHOD_EXACT);
    for (const auto& c : correct) {
      request.add_rank_of()->mutable_target_positions()->Add(c.begin(), c.end());
    }
    absl::StatusOr<v1::RankPermutationsResponse> r = client_->RankPermutations(request);
    if (!r.ok()) return r.status();
    std::vector<CorrectMapRank> ranks;
    for (const auto& pr : r->ranks()) ranks.push_back({pr.score(), pr.better(), pr.tied()});
    return ranks;
  }

  absl::StatusOr<std::optional<ScoredMap>> BestBeamMap(absl::string_view scorer,
                                                       const EvalMesh& a,
                                                       absl::Span<const VertexId> a_points,
                                                       const EvalMesh& b,
                                                       absl::Span<const VertexId> b_points,
                                                       const EvalBeamSettings& beam) override {
    v1::BeamSearchRequest request;
    SetPoints(a, a_points, request.mutable_source());
    SetPoints(b, b_points, request.mutable_target());
    *request.mutable_scoring() = scorers_.at(std::string(scorer));
    request.set_top_k(1);
    request.set_prune_from_level(beam.prune_from_level);
    request.set_beam_width(beam.beam_width);
    absl::StatusOr<v1::BeamSearchResponse> r = client_->BeamSearch(request);
    if (!r.ok()) return r.status();
    if (r->results_size() == 0) return std::optional<ScoredMap>();
    ScoredMap best;
    const auto& positions = r->results(0).map().target_positions();
    best.map.assign(positions.begin(), positions.end());
    best.score = r->results(0).score();
    return std::optional<ScoredMap>(std::move(best));
  }

  // MatchShapes with the dense map, every other option the server's default.
  absl::StatusOr<PairCorrespondence> MatchShapes(const EvalMesh& a, const EvalMesh& b) override {
    v1::MatchShapesRequest request;
    request.set_source_mesh_id(a.handle);
    request.set_target_mesh_id(b.handle);
    request.set_dense(true);
    absl::StatusOr<ShapeMatch> match = client_->MatchShapes(request);
    if (!match.ok()) return match.status();
    PairCorrespondence out;
    out.dense.assign(match->dense_map.begin(), match->dense_map.end());
    for (const v1::VertexMatch& m : match->response.best().matches()) {
      out.sparse_source.push_back(m.source_vertex_id());
      out.sparse_target.push_back(m.target_vertex_id());
      out.sparse_confidence.push_back(m.confidence());
    }
    return out;
  }

  // Distance fields from the landmarks with the default DistanceOptions (the heat method).
  absl::StatusOr<Eigen::MatrixXd> LandmarkDistanceFields(const EvalMesh& mesh) override {
    v1::GetDistanceFieldsRequest request;
    request.set_mesh_id(mesh.handle);
    request.mutable_source_vertex_ids()->Add(mesh.landmarks.begin(), mesh.landmarks.end());
    return client_->GetDistanceFields(request);
  }

  absl::StatusOr<double> SurfaceArea(const EvalMesh& mesh) override {
    absl::StatusOr<v1::GetMeshResponse> info = client_->GetMesh(mesh.handle);
    if (!info.ok()) return info.status();
    return info->mesh().stats().surface_area();
  }

 private:
  static void SetPoints(const EvalMesh& m, absl::Span<const VertexId> points, v1::PointSet* out) {
    out->set_mesh_id(m.handle);
    out->mutable_vertex_ids()->Add(points.begin(), points.end());
  }

  FuzzyGeoClient* client_;
  std::map<std::string, v1::ScoringOptions> scorers_;
};

// One line naming every setting in effect, unset flags shown with core's defaults.
std::string SettingsLine(const ScoringArgs& s) {
  const ScoringOptions defaults;  // what the server fills in for an unset field
  const DistanceOptions& distance = defaults.distance;
  const IcOptions& ic = defaults.ic;
  const std::string method = EffectiveMethodName(s.distance, distance);
  std::string spectral;
  if (method == "diffusion" || method == "biharmonic") {
    spectral = absl::StrCat(
        " (", s.distance.spectral_eigenpairs == 0 ? distance.spectral_eigenpairs
                                                  : s.distance.spectral_eigenpairs,
        " eigenpairs",
        method == "diffusion"
            ? absl::StrCat(", t = ",
                           s.distance.diffusion_time_factor == 0 ? distance.diffusion_time_factor
                                                                 : s.distance.diffusion_time_factor,
                           " / lambda_2")
            : "",
        ")");
  }
  return absl::StrCat(
      "distance ", method, ", sigma ",
      s.sigma.sigma != 0
          ? absl::StrCat(s.sigma.sigma, " absolute")
          : absl::StrCat(s.sigma.sigma_fraction != 0 ? s.sigma.sigma_fraction : ic.sigma.value,
                         " of the point-set diameter"),
      spectral, s.hks_weight > 0 ? absl::StrCat(", ICD + ", s.hks_weight, " * HKS") : "",
      ", IC p = ", s.p.empty() ? absl::StrCat(ic.p) : s.p, ", weighting ",
      s.weighting.empty() ? std::string(IcWeightingName(ic.weighting)) : s.weighting,
      ", normalization ",
      s.normalize.empty() ? std::string(IcNormalizationName(ic.normalization)) : s.normalize,
      ", GDD ", s.gdd_normalize ? "normalised by each mesh's point-set diameter" : "raw");
}

}  // namespace

int Eval(const GlobalArgs& g, const EvalArgs& a) {
  const std::string data = a.data.empty() ? DefaultDataRoot() : a.data;
  const std::string shrec = data + "/shrec07";
  EvalOptions options;
  options.scorers = absl::StrSplit(a.scorers, ',', absl::SkipEmpty());
  std::map<std::string, v1::ScoringOptions> scorings;
  for (const std::string& s : options.scorers) {
    if (s != "icd" && s != "gdd") {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("--scorer: '", s, "' is not a scorer (icd, gdd)")));
    }
    ScoringArgs sa = a.scoring;
    sa.scorer = s;
    if (s == "gdd") sa.hks_weight = 0;  // the HKS term is for ICD only
    absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(sa);
    if (!scoring.ok()) return Fail(scoring.status());
    scorings[s] = *std::move(scoring);
  }
  if (!a.report_dir.empty()) {
    // Parents too: the README's `--report out/tuned` works in a fresh checkout.
    std::error_code error;
    std::filesystem::create_directories(a.report_dir, error);
    if (error) {
      return Fail(absl::InvalidArgumentError(absl::StrCat(
          "--report: cannot create folder '", a.report_dir, "': ", error.message())));
    }
  }
  options.jobs = a.jobs;
  options.max_pairs = a.max_pairs;
  options.beam.prune_from_level = a.prune_from;
  options.beam.beam_width = a.beam_width;
  options.automatic = a.automatic;
  options.progress = PrintProgress;
  FuzzyGeoClient client(g.server, [&] {
    ClientOptions o;
    o.timeout = std::chrono::milliseconds(static_cast<int64_t>(g.timeout_seconds * 1000));
    o.mesh_id_cache_path = MeshIdCache::DefaultPath();
    return o;
  }());
  RpcEvalBackend backend(&client, std::move(scorings));
  const auto start_all = Clock::now();
  std::vector<ManifestResult> results;
  for (const std::string& spec : a.manifests) {
    const std::string path = (spec.find('/') != std::string::npos || absl::EndsWith(spec, ".json"))
                                 ? spec
                                 : absl::StrCat(shrec, "/manifests/", spec, ".json");
    absl::StatusOr<Manifest> manifest = LoadManifest(path);
    if (!manifest.ok()) return Fail(manifest.status());
    absl::StatusOr<ManifestResult> r = EvaluateManifest(*manifest, shrec, backend, options);
    if (!r.ok()) return Fail(r.status());
    results.push_back(*std::move(r));
  }
  const double total = std::chrono::duration<double>(Clock::now() - start_all).count();

  const std::string settings =
      a.automatic ? "automatic: MatchShapes with the server's defaults (sparse correspondence + "
                    "dense map); ground truth: heat-method geodesics from the landmarks"
                  : SettingsLine(a.scoring);
  if (!a.report_dir.empty()) {
    if (absl::Status s = WriteManifestReport(a.report_dir, results, total, settings); !s.ok()) {
      return Fail(s);
    }
    if (absl::Status s = WriteReportViewer(a.report_dir, results, shrec); !s.ok()) return Fail(s);
  }
  if (g.json) {
    std::printf("%s\n", ManifestResultsJson(results, settings, total).c_str());
    return 0;
  }
  std::printf("%s", ManifestResultsTable(results, settings, total).c_str());
  if (!a.report_dir.empty()) std::printf("report written to %s/summary.md and %s/index.html\n",
                                           a.report_dir.c_str(), a.report_dir.c_str());
  return 0;
}

}  // namespace fuzzygeo::client
