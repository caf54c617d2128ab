#include "core/eval/in_process_backend.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "core/features/feature_points.h"
#include "core/mesh/mesh_io.h"
#include "core/pipeline/scorer_factory.h"
#include "core/search/beam_search.h"
#include "core/search/permutation_ranking.h"

namespace fuzzygeo {

absl::StatusOr<std::string> InProcessEvalBackend::AddMesh(const std::string& path) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = handles_.find(path);
    if (it != handles_.end()) return it->second;
  }
  absl::StatusOr<fuzzygeo::Mesh> mesh = ReadMeshFromFile(path);
  if (!mesh.ok()) return mesh.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(*std::move(mesh));
  if (!data.ok()) return data.status();
  std::lock_guard<std::mutex> lock(mu_);
  meshes_.emplace((*data)->id, *data);
  handles_[path] = (*data)->id;
  return (*data)->id;
}

absl::StatusOr<std::shared_ptr<const MeshData>> InProcessEvalBackend::Mesh(
    const std::string& handle) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = meshes_.find(handle);
  if (it == meshes_.end()) return absl::NotFoundError(absl::StrCat("no mesh ", handle));
  return it->second;
}

absl::StatusOr<const ScoringOptions*> InProcessEvalBackend::Scoring(
    absl::string_view scorer) const {
  auto it = scorers_.find(std::string(scorer));
  if (it == scorers_.end()) {
    return absl::InvalidArgumentError(absl::StrCat("no scorer named '", scorer, "'"));
  }
  return &it->second;
}

absl::StatusOr<std::vector<CorrectMapRank>> InProcessEvalBackend::RankCorrectMaps(
    absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> a_points,
    const EvalMesh& b, absl::Span<const VertexId> b_points,
    const std::vector<std::vector<int>>& correct) {
  absl::StatusOr<const ScoringOptions*> scoring = Scoring(scorer);
  if (!scoring.ok()) return scoring.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> ma = Mesh(a.handle), mb = Mesh(b.handle);
  if (!ma.ok()) return ma.status();
  if (!mb.ok()) return mb.status();
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> s = MakeScorer(
      *data_, {*ma, {a_points.begin(), a_points.end()}}, {*mb, {b_points.begin(), b_points.end()}},
      **scoring);
  if (!s.ok()) return s.status();
  RankOptions o;
  o.top_k = static_cast<int>(correct.size());
  o.rank_of = correct;
  absl::StatusOr<RankResult> r = RankPermutations(**s, o);
  if (!r.ok()) return r.status();
  std::vector<CorrectMapRank> ranks;
  for (const MapRank& mr : r->ranks) ranks.push_back({mr.score, mr.better, mr.tied});
  return ranks;
}

absl::StatusOr<std::optional<ScoredMap>> InProcessEvalBackend::BestBeamMap(
    absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> a_points,
    const EvalMesh& b, absl::Span<const VertexId> b_points, const EvalBeamSettings& beam) {
  absl::StatusOr<const ScoringOptions*> scoring = Scoring(scorer);
  if (!scoring.ok()) return scoring.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> ma = Mesh(a.handle), mb = Mesh(b.handle);
  if (!ma.ok()) return ma.status();
  if (!mb.ok()) return mb.status();
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> s = MakeScorer(
      *data_, {*ma, {a_points.begin(), a_points.end()}}, {*mb, {b_points.begin(), b_points.end()}},
      **scoring);
  if (!s.ok()) return s.status();
  BeamOptions o;
  const int m = static_cast<int>(a_points.size());
  o.prune_from_level =
      beam.prune_from_level > 0 ? beam.prune_from_level : std::min(o.prune_from_level, m);
  o.beam_width = beam.beam_width;
  o.top_k = 1;
  absl::StatusOr<BeamResult> r = BeamSearch(**s, o);
  if (!r.ok()) return r.status();
  if (r->top.empty()) return std::optional<ScoredMap>();
  return std::optional<ScoredMap>(r->top.front());
}

absl::StatusOr<std::vector<VertexId>> InProcessEvalBackend::FeaturePoints(const EvalMesh& mesh,
                                                                          int count) {
  absl::StatusOr<std::shared_ptr<const MeshData>> m = Mesh(mesh.handle);
  if (!m.ok()) return m.status();
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum =
      data_->Spectrum(*m, SpectrumOptions(), {});
  if (!spectrum.ok()) return spectrum.status();
  FeatureOptions fo;
  fo.count = count;
  absl::StatusOr<fuzzygeo::FeaturePoints> f = DetectFeaturePoints(**spectrum, fo);
  if (!f.ok()) return f.status();
  return f->vertices;
}

absl::StatusOr<Eigen::MatrixXd> InProcessEvalBackend::DistancesToLandmarks(
    absl::string_view scorer, const EvalMesh& mesh, absl::Span<const VertexId> sources) {
  absl::StatusOr<const ScoringOptions*> scoring = Scoring(scorer);
  if (!scoring.ok()) return scoring.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> m = Mesh(mesh.handle);
  if (!m.ok()) return m.status();
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
      data_->Solver(*m, (*scoring)->distance, {});
  if (!solver.ok()) return solver.status();
  absl::StatusOr<Eigen::MatrixXd> fields = (*solver)->Distances(sources);
  if (!fields.ok()) return fields.status();
  Eigen::MatrixXd out(static_cast<Eigen::Index>(sources.size()),
                      static_cast<Eigen::Index>(mesh.landmarks.size()));
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    for (Eigen::Index k = 0; k < out.cols(); ++k) out(i, k) = (*fields)(mesh.landmarks[k], i);
  }
  return out;
}

absl::StatusOr<double> InProcessEvalBackend::SurfaceArea(const EvalMesh& mesh) {
  absl::StatusOr<std::shared_ptr<const MeshData>> m = Mesh(mesh.handle);
  if (!m.ok()) return m.status();
  return (*m)->stats.surface_area;
}

}  // namespace fuzzygeo
