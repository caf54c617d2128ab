// An EvalBackend that computes in this process through core's pipeline (DerivedData +
// MakeScorer + core/search, and core/match for the automatic mode), for benches, tests and
// tuning: the same figures the service produces for `fuzzygeo eval`, without a server.
// Defaults follow the service's: top_k = the number of correct maps, exact search, beam pruning
// from min(5, m); MatchShapes as the RPC runs it (server/match_handlers.cc: core's default
// SparseShapeOptions, SparseMatchOptions, DenseMatchMeshOptions and DenseMapOptions, unless
// SetMatchOptions says otherwise, for tuning). Each mesh
// file is read and prepared once, and each mesh's matching data computed once, whatever the
// number of evaluations.
#ifndef FUZZYGEO_CORE_EVAL_IN_PROCESS_BACKEND_H_
#define FUZZYGEO_CORE_EVAL_IN_PROCESS_BACKEND_H_

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "core/eval/manifest_eval.h"
#include "core/geodesic/distance_solver.h"
#include "core/match/dense_map.h"
#include "core/match/dense_match.h"
#include "core/match/sparse_correspondence.h"
#include "core/match/sparse_proxy.h"
#include "core/pipeline/derived_data.h"
#include "core/pipeline/scoring_options.h"

namespace fuzzygeo {

class InProcessEvalBackend final : public EvalBackend {
 public:
  // `scorers` maps each name used in EvalOptions::scorers to its configuration. `data`
  // memoises the per-mesh stages and must outlive the backend.
  InProcessEvalBackend(DerivedData* data, std::map<std::string, ScoringOptions> scorers)
      : data_(data), scorers_(std::move(scorers)) {}

  absl::StatusOr<std::string> AddMesh(const std::string& path) override;
  absl::StatusOr<std::vector<CorrectMapRank>> RankCorrectMaps(
      absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> a_points,
      const EvalMesh& b, absl::Span<const VertexId> b_points,
      const std::vector<std::vector<int>>& correct) override;
  absl::StatusOr<std::optional<ScoredMap>> BestBeamMap(absl::string_view scorer,
                                                       const EvalMesh& a,
                                                       absl::Span<const VertexId> a_points,
                                                       const EvalMesh& b,
                                                       absl::Span<const VertexId> b_points,
                                                       const EvalBeamSettings& beam) override;
  absl::StatusOr<PairCorrespondence> MatchShapes(const EvalMesh& a, const EvalMesh& b) override;
  absl::StatusOr<Eigen::MatrixXd> LandmarkDistanceFields(const EvalMesh& mesh) override;
  absl::StatusOr<double> SurfaceArea(const EvalMesh& mesh) override;

  // The ground truth's metric (LandmarkDistanceFields); DistanceOptions{} (heat) unless set, as
  // the RPC backend's. Tests on generated meshes may ask for another (not while running).
  void SetTruthDistance(const DistanceOptions& options) { truth_distance_ = options; }

  // The automatic mode's options (MatchShapes), core's defaults unless set: `match` may change
  // between evaluations; `shape` (the features) only before the first MatchShapes.
  void SetMatchOptions(const SparseShapeOptions& shape, const SparseMatchOptions& match) {
    shape_options_ = shape;
    match_options_ = match;
  }

  // When the automatic mode's sparse stage runs on a proxy (core/match/sparse_proxy.h; its
  // defaults unless set); only before the first MatchShapes.
  void SetProxyOptions(const SparseProxyOptions& proxy) { proxy_options_ = proxy; }

  // The dense map's per-mesh data (its proxy, eigenpairs; DenseMatchMeshOptions{} unless set);
  // only before the first MatchShapes.
  void SetDenseMeshOptions(const DenseMatchMeshOptions& options) { dense_mesh_options_ = options; }

  // The dense map's options in the automatic mode (DenseMapOptions{} unless set; between
  // evaluations).
  void SetDenseOptions(const DenseMapOptions& dense) { dense_options_ = dense; }

  // The alternatives MatchShapes listed (SparseCorrespondence::alternatives), summed over the
  // calls since the last TakeAlternatives(); for measuring the alternatives' margins.
  int64_t TakeAlternatives() { return alternatives_.exchange(0); }

  // Adds or replaces a scorer's configuration (not while an evaluation runs).
  void SetScorer(const std::string& name, const ScoringOptions& options) {
    scorers_[name] = options;
  }

  // The prepared mesh of a handle returned by AddMesh.
  absl::StatusOr<std::shared_ptr<const MeshData>> Mesh(const std::string& handle) const;

 private:
  struct MatchMesh;  // one mesh's sparse features and dense-map proxy
  absl::StatusOr<const ScoringOptions*> Scoring(absl::string_view scorer) const;
  absl::StatusOr<std::shared_ptr<const MatchMesh>> PreparedForMatching(const std::string& handle);

  DerivedData* data_;
  std::map<std::string, ScoringOptions> scorers_;
  DistanceOptions truth_distance_;
  SparseShapeOptions shape_options_;
  SparseMatchOptions match_options_;
  DenseMapOptions dense_options_;
  SparseProxyOptions proxy_options_;
  DenseMatchMeshOptions dense_mesh_options_;
  std::atomic<int64_t> alternatives_{0};
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const MeshData>> meshes_;  // by handle (mesh id)
  std::map<std::string, std::string> handles_;  // by path: each file is read once
  struct MatchMeshSlot;  // computed once per handle, other threads wait
  std::map<std::string, std::shared_ptr<MatchMeshSlot>> match_meshes_;  // by handle
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_IN_PROCESS_BACKEND_H_
