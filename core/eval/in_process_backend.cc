#include "core/eval/in_process_backend.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "core/match/dense_match.h"
#include "core/match/sparse_correspondence.h"
#include "core/match/sparse_proxy.h"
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

struct InProcessEvalBackend::MatchMesh {
  std::shared_ptr<const SparseProxyMesh> proxy;  // the mesh, or its proxy above 60k vertices
  SparseShape shape;  // on proxy->data: mesh, spectrum, solver, features
  std::shared_ptr<const DenseMatchMesh> dense;
};

struct InProcessEvalBackend::MatchMeshSlot {
  std::mutex mu;  // held while computing
  bool done = false;
  absl::StatusOr<std::shared_ptr<const MatchMesh>> value;
};

absl::StatusOr<std::shared_ptr<const InProcessEvalBackend::MatchMesh>>
InProcessEvalBackend::PreparedForMatching(const std::string& handle) {
  std::shared_ptr<MatchMeshSlot> slot;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::shared_ptr<MatchMeshSlot>& s = match_meshes_[handle];
    if (s == nullptr) s = std::make_shared<MatchMeshSlot>();
    slot = s;
  }
  std::lock_guard<std::mutex> lock(slot->mu);
  if (slot->done) return slot->value;
  slot->value = [&]() -> absl::StatusOr<std::shared_ptr<const MatchMesh>> {
    absl::StatusOr<std::shared_ptr<const MeshData>> mesh = Mesh(handle);
    if (!mesh.ok()) return mesh.status();
    auto m = std::make_shared<MatchMesh>();
    absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> proxy =
        MakeSparseProxy(*mesh, proxy_options_);
    if (!proxy.ok()) return proxy.status();
    m->proxy = *std::move(proxy);
    m->shape.mesh = m->proxy->data;
    if (absl::Status s =
            PrepareSparseShape(shape_options_, StopCondition(), &m->shape, nullptr, data_);
        !s.ok()) {
      return s;
    }
    absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> dense =
        PrepareDenseMatchMesh(*mesh, dense_mesh_options_);
    if (!dense.ok()) return dense.status();
    m->dense = *std::move(dense);
    return std::shared_ptr<const MatchMesh>(std::move(m));
  }();
  slot->done = true;
  return slot->value;
}

absl::StatusOr<PairCorrespondence> InProcessEvalBackend::MatchShapes(const EvalMesh& a,
                                                                    const EvalMesh& b) {
  absl::StatusOr<std::shared_ptr<const MatchMesh>> ma = PreparedForMatching(a.handle);
  if (!ma.ok()) return absl::Status(ma.status().code(), absl::StrCat("source: ", ma.status().message()));
  absl::StatusOr<std::shared_ptr<const MatchMesh>> mb = PreparedForMatching(b.handle);
  if (!mb.ok()) return absl::Status(mb.status().code(), absl::StrCat("target: ", mb.status().message()));
  const SparseShape& sa = (*ma)->shape;
  const SparseShape& sb = (*mb)->shape;
  absl::StatusOr<SparseDirections> both =
      MatchSparseBothWays(*sa.mesh, *sa.features, *sb.mesh, *sb.features, match_options_);
  if (!both.ok()) return both.status();
  LiftToFull(*(*ma)->proxy, *(*mb)->proxy, &both->forward);
  if (both->reverse.has_value()) LiftToFull(*(*ma)->proxy, *(*mb)->proxy, &*both->reverse);
  absl::StatusOr<DenseMatch> match = MatchDenseBothWays(
      *(*ma)->dense, *(*mb)->dense, *std::move(both), match_options_, dense_options_);
  if (!match.ok()) return match.status();
  alternatives_ += static_cast<int64_t>(match->sparse.alternatives.size());
  PairCorrespondence out;
  for (const SparseMatch& m : match->sparse.best.matches) {
    out.sparse_source.push_back(m.source);
    out.sparse_target.push_back(m.target);
    out.sparse_confidence.push_back(m.confidence);
  }
  out.dense = std::move(match->dense.target);
  return out;
}

absl::StatusOr<Eigen::MatrixXd> InProcessEvalBackend::LandmarkDistanceFields(const EvalMesh& mesh) {
  absl::StatusOr<std::shared_ptr<const MeshData>> m = Mesh(mesh.handle);
  if (!m.ok()) return m.status();
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
      data_->Solver(*m, truth_distance_, {});
  if (!solver.ok()) return solver.status();
  return (*solver)->Distances(mesh.landmarks);
}

absl::StatusOr<double> InProcessEvalBackend::SurfaceArea(const EvalMesh& mesh) {
  absl::StatusOr<std::shared_ptr<const MeshData>> m = Mesh(mesh.handle);
  if (!m.ok()) return m.status();
  return (*m)->stats.surface_area;
}

}  // namespace fuzzygeo
