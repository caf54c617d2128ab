// The dense map from full-resolution sparse matches in one call, through coarse proxies
// (dense_proxy.h): what the MatchShapes RPC calls after its sparse stage.
//
// Per mesh, once (cacheable, immutable): PrepareDenseMatchMesh builds the proxy (Voronoi dual of
// ~3000 farthest-point samples; a mesh no larger is its own proxy), its MeshData, a k-eigenpair
// Laplace-Beltrami spectrum and a distance solver on it. Per pair: MatchDense moves the matched
// points to the proxies (from_full), computes their distance fields there, runs ComputeDenseMap
// (dense_map.h) and lifts the map and its confidence back to full resolution.
//
// Why proxies: at 25k vertices the direct route (spectrum, fields and map on the full meshes)
// costs ~1.6 s for the dense stage, the proxy route 0.19 s (proxies, spectra and map
// included), 0.8 s at 100k and 4.3 s at 400k, with the same accuracy on the SHREC'07 benchmark
// (bench/dense_size_bench, bench/dense_bench --proxy=3000; README).
#ifndef FUZZYGEO_CORE_MATCH_DENSE_MATCH_H_
#define FUZZYGEO_CORE_MATCH_DENSE_MATCH_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/geodesic/distance_solver.h"
#include "core/match/dense_map.h"
#include "core/match/dense_proxy.h"
#include "core/match/sparse_correspondence.h"
#include "core/mesh/mesh_data.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo {

struct DenseMatchMeshOptions {
  // The proxy; target_vertices = 3000 is the measured default (bench/dense_bench: the lifted
  // map is as accurate as the full-resolution one on every SHREC'07 category).
  ProxyOptions proxy = [] {
    ProxyOptions p;
    p.target_vertices = 3000;
    return p;
  }();
  // Eigenpairs of the proxy's spectrum: at least DenseMapOptions::k_end (50 by default).
  int eigenpairs = 50;
  // The distance solver on the proxy (heat method by default, as ICD uses).
  DistanceOptions distances;
};

// One mesh's derived data for the dense map. Thread-safe to share (everything const).
// It keeps no reference to the full mesh beyond its vertex count (a cached proxy must not keep
// an evicted full mesh alive uncounted), except a mesh small enough to be its own proxy,
// whose `data` is the full mesh (counted by MemoryBytes too, since it outlives the mesh's own
// cache entry when that is evicted first).
struct DenseMatchMesh {
  int full_num_vertices = 0;
  MeshProxy proxy;                                    // identity when the mesh is small
  std::shared_ptr<const MeshData> data;               // the proxy's (the full mesh's when identity)
  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;  // on data
  std::shared_ptr<const DistanceSolver> solver;       // on data
  double seconds = 0;                                 // to prepare all of it
  size_t MemoryBytes() const;                         // for cache accounting
};

// InvalidArgument for bad options (naming them); the spectrum's and solver's errors otherwise.
// `stop` is checked between the stages and inside them: the proxy's sampling, its
// preparation, spectrum and solver.
absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> PrepareDenseMatchMesh(
    std::shared_ptr<const MeshData> full, const DenseMatchMeshOptions& options = {},
    const StopCondition& stop = {});

// The dense map of source->full onto target->full from sparse matches given as FULL-resolution
// vertex ids (source_points[i] -> target_points[i], `confidence` empty or one per match in
// [0, 1]). Returns a DenseMap whose `target` and `confidence` have one entry per full-resolution
// source vertex (full-resolution target ids); `rejected` indexes the caller's matches;
// `functional_map`, samples and descent steps are the proxy run's; seconds.distances is the
// proxy distance fields, seconds.lift the lifting. k_end (and k_start) are capped at the proxies'
// eigenpairs (fewer than DenseMatchMeshOptions::eigenpairs on a mesh with fewer vertices).
// Errors as ComputeDenseMap's (ids are checked against the full meshes, naming the list and
// index).
absl::StatusOr<DenseMap> MatchDense(const DenseMatchMesh& source, const DenseMatchMesh& target,
                                    absl::Span<const VertexId> source_points,
                                    absl::Span<const VertexId> target_points,
                                    absl::Span<const double> confidence,
                                    const DenseMapOptions& options = {});

// MatchShapes' last stage: the dense map of the sparse correspondence, the search direction
// chosen by the dense maps (SparseMatchOptions::reverse_distortion_ratio). Every match is
// weighted by its confidence.
struct DenseMatch {
  SparseCorrespondence sparse;  // the direction kept (SparseCorrespondence::reversed)
  DenseMap dense;               // its dense map (DenseMap::distortion set when measured)
  // GeodesicDistortion of each direction's dense map on the proxies; -1 when not measured
  // (one direction only, or the score rule).
  double forward_distortion = -1, reverse_distortion = -1;
};

// `directions` (MatchSparseBothWays) with full-resolution vertex ids (LiftToFull). With a
// reverse result and match.reverse_distortion_ratio > 0, both directions' dense maps and their
// distortions; otherwise the direction match.reverse_ratio picks (MatchSparseFeatures' rule)
// and its dense map alone. Errors as MatchDense's.
absl::StatusOr<DenseMatch> MatchDenseBothWays(const DenseMatchMesh& source,
                                              const DenseMatchMesh& target,
                                              SparseDirections directions,
                                              const SparseMatchOptions& match,
                                              const DenseMapOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_MATCH_H_
