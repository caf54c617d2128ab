// RequestHandler: the correspondence searches (RankPermutations, BeamSearch) and the scorer
// they share.
#include <algorithm>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/pipeline/scorer_factory.h"
#include "core/search/beam_search.h"
#include "core/search/permutation_ranking.h"
#include "server/proto_options.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {
namespace {

void AddResults(const std::vector<ScoredMap>& top,
                google::protobuf::RepeatedPtrField<v1::ScoredPointMap>* out) {
  for (const ScoredMap& sm : top) {
    v1::ScoredPointMap* r = out->Add();
    r->mutable_map()->mutable_target_positions()->Add(sm.map.begin(), sm.map.end());
    r->set_score(sm.score);
  }
}

}  // namespace

absl::StatusOr<int> RequestHandler::TopK(int top_k) const {
  const int fallback = std::min(RankOptions().top_k, limits_.max_top_k);
  if (top_k < 0) {
    return absl::InvalidArgumentError(absl::StrCat("top_k = ", top_k, " must be >= 1 (0 means ",
                                                   RankOptions().top_k,
                                                   ", or --max-top-k if smaller)"));
  }
  if (top_k > limits_.max_top_k) return OverLimit("top_k", top_k, limits_.max_top_k, "--max-top-k");
  return top_k == 0 ? fallback : top_k;
}

absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> RequestHandler::Scorer(
    const v1::PointSet& source, const v1::PointSet& target, const v1::ScoringOptions& scoring,
    const StopCondition& stop) {
  absl::StatusOr<ScoringOptions> options = FromProto(scoring, limits_.max_eigenpairs);
  if (!options.ok()) return options.status();
  for (const auto& [name, ids] : {std::pair{"source.vertex_ids", &source.vertex_ids()},
                                  std::pair{"target.vertex_ids", &target.vertex_ids()}}) {
    if (absl::Status s = CheckDistinctVertexIds(*ids, name); !s.ok()) return s;
  }
  if (options->scorer == ScorerKind::kIcd) {
    // ICD compares the two tensors: m'^2 (m'+1)^2 / 4 entries on the target side (8.7 GB for
    // m' = 256), so both sides are bounded like GetIntersectionConfiguration.
    for (const auto& [side, n] : {std::pair<const char*, int>{"source", source.vertex_ids_size()},
                                  {"target", target.vertex_ids_size()}}) {
      if (n > limits_.max_ic_points) {
        return OverLimit(absl::StrCat(side, ".vertex_ids with scorer = ICD: m"), n,
                         limits_.max_ic_points, "--max-ic-points",
                         "; the intersection configuration has m^2 (m+1)^2 / 4 entries (use "
                         "scorer = GDD for larger sets)");
      }
    }
  }
  MeshPoints a, b;
  // A mesh's errors name the side's field ("source.mesh_id = ..."); a stop is the request's.
  auto side = [](const char* name, const absl::Status& s) {
    if (IsStopStatus(s)) return s;
    return absl::Status(s.code(), absl::StartsWith(s.message(), "mesh_id")
                                      ? absl::StrCat(name, ".", s.message())
                                      : absl::StrCat(name, ".mesh_id: ", s.message()));
  };
  absl::StatusOr<std::shared_ptr<const MeshData>> ma = LoadMesh(source.mesh_id(), stop);
  if (!ma.ok()) return side("source", ma.status());
  absl::StatusOr<std::shared_ptr<const MeshData>> mb = LoadMesh(target.mesh_id(), stop);
  if (!mb.ok()) return side("target", mb.status());
  a.mesh = *std::move(ma);
  a.points.assign(source.vertex_ids().begin(), source.vertex_ids().end());
  b.mesh = *std::move(mb);
  b.points.assign(target.vertex_ids().begin(), target.vertex_ids().end());
  // Named by their request fields here; core checks again under its own names.
  if (absl::Status s = ValidatePointSet(*a.mesh, a.points, "source.vertex_ids"); !s.ok()) return s;
  if (absl::Status s = ValidatePointSet(*b.mesh, b.points, "target.vertex_ids"); !s.ok()) return s;
  return MakeScorer(pipeline_, a, b, *options, stop);
}

absl::StatusOr<v1::RankPermutationsResponse> RequestHandler::RankPermutations(
    const v1::RankPermutationsRequest& request, const StopCondition& stop) {
  const int m = request.source().vertex_ids_size();
  if (m < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("source.vertex_ids: ranking needs at least 2 points (got ", m, ")"));
  }
  if (request.target().vertex_ids_size() != m) {
    return absl::InvalidArgumentError(absl::StrCat(
        "target.vertex_ids has ", request.target().vertex_ids_size(),
        " points but source.vertex_ids has ", m,
        ": permutations need two point sets of the same size (use BeamSearch for m < m')"));
  }
  RankOptions options;
  if (request.search() == v1::SEARCH_METHOD_EXHAUSTIVE) options.method = RankMethod::kExhaustive;
  if (request.search() == v1::SEARCH_METHOD_EXACT) options.method = RankMethod::kExact;
  if (options.method == RankMethod::kExhaustive && m > limits_.max_exhaustive_points) {
    return OverLimit("search = EXHAUSTIVE enumerates all m! permutations: m", m,
                     limits_.max_exhaustive_points, "--max-exhaustive-points",
                     "; use search = EXACT (branch and bound)");
  }
  if (options.method == RankMethod::kExact && m > limits_.max_exact_points) {
    return OverLimit("search = EXACT: m", m, limits_.max_exact_points, "--max-exact-points");
  }
  absl::StatusOr<int> top_k = TopK(request.top_k());
  if (!top_k.ok()) return top_k.status();
  options.top_k = *top_k;
  for (const v1::PointMap& map : request.rank_of()) {
    options.rank_of.emplace_back(map.target_positions().begin(), map.target_positions().end());
  }
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      Scorer(request.source(), request.target(), request.scoring(), stop);
  if (!scorer.ok()) return scorer.status();
  // A search over cached tensors: the cheap lane, until it outruns it.
  CheapLane lane(&pipeline_.gate(), stop, Work{"search", 1});
  options.stop = lane.stop();
  absl::StatusOr<RankResult> result = fuzzygeo::RankPermutations(**scorer, options);
  if (!result.ok()) return result.status();
  lane.MarkCompleted();
  v1::RankPermutationsResponse response;
  AddResults(result->top, response.mutable_results());
  for (const MapRank& r : result->ranks) {
    v1::PermutationRank* out = response.add_ranks();
    out->set_better(r.better);
    out->set_tied(r.tied);
    out->set_rank(r.rank());
    out->set_score(r.score);
  }
  response.set_nodes(result->nodes);
  return response;
}

absl::StatusOr<v1::BeamSearchResponse> RequestHandler::BeamSearch(
    const v1::BeamSearchRequest& request, const StopCondition& stop) {
  const int m = request.source().vertex_ids_size(), mt = request.target().vertex_ids_size();
  if (m < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("source.vertex_ids: beam search needs at least 2 points (got ", m, ")"));
  }
  if (mt < m) {
    return absl::InvalidArgumentError(absl::StrCat(
        "target.vertex_ids has ", mt, " points, fewer than source.vertex_ids (", m,
        "): maps are injective, so m' >= m"));
  }
  if (mt > limits_.max_beam_target_points) {
    return OverLimit("target.vertex_ids: m'", mt, limits_.max_beam_target_points,
                     "--max-beam-target-points");
  }
  if (request.beam_width() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "beam_width = ", request.beam_width(), " must be >= 0 (0 means the paper's rule)"));
  }
  if (request.beam_width() > limits_.max_beam_width) {
    return OverLimit("beam_width", request.beam_width(), limits_.max_beam_width,
                     "--max-beam-width");
  }
  BeamOptions options;
  if (request.prune_from_level() < 0 || request.prune_from_level() > m) {
    return absl::InvalidArgumentError(absl::StrCat("prune_from_level = ",
                                                   request.prune_from_level(),
                                                   " must be between 1 and m = ", m, " (0 means ",
                                                   options.prune_from_level, ")"));
  }
  options.prune_from_level = request.prune_from_level() == 0
                                 ? std::min(options.prune_from_level, m)
                                 : request.prune_from_level();
  options.beam_width = request.beam_width();
  options.max_nodes_per_level = limits_.max_beam_level_nodes;
  absl::StatusOr<int> top_k = TopK(request.top_k());
  if (!top_k.ok()) return top_k.status();
  options.top_k = *top_k;
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      Scorer(request.source(), request.target(), request.scoring(), stop);
  if (!scorer.ok()) return scorer.status();
  CheapLane lane(&pipeline_.gate(), stop, Work{"search", 1});
  options.stop = lane.stop();
  absl::StatusOr<fuzzygeo::BeamResult> result = fuzzygeo::BeamSearch(**scorer, options);
  if (result.ok()) lane.MarkCompleted();
  if (absl::IsResourceExhausted(result.status())) {
    return absl::ResourceExhaustedError(
        absl::StrCat(result.status().message(), " (--max-beam-level-nodes)"));
  }
  if (!result.ok()) return result.status();
  v1::BeamSearchResponse response;
  AddResults(result->top, response.mutable_results());
  response.set_nodes(result->nodes);
  return response;
}

}  // namespace fuzzygeo::server
