// The sparse stage of MatchShapes on a coarse proxy of a very large mesh. Its cost is the
// full-resolution Laplace-Beltrami spectrum and distance solver (about 26 s and 6 s per mesh at
// 400k vertices on this 2-core machine, against 1 s and 0.2 s at SHREC'07's 25k), while the
// feature points it finds are a few extremities whose positions a mesh of SHREC'07's size
// already fixes. So a mesh above min_vertices is matched on the Voronoi dual of proxy_vertices
// farthest-point samples (dense_proxy.h; every proxy vertex is a full-resolution vertex), and
// the correspondence is lifted back: every vertex id in it becomes the full vertex at the same
// position. Meshes up to min_vertices are matched as they are, so SHREC'07's figures and the
// defaults cross-validated on them are unchanged. Accuracy on 100k- and 400k-vertex pairs
// against their own 25k original: bench/match_speed_bench and the README.
#ifndef FUZZYGEO_CORE_MATCH_SPARSE_PROXY_H_
#define FUZZYGEO_CORE_MATCH_SPARSE_PROXY_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/match/sparse_correspondence.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

struct SparseProxyOptions {
  // Meshes with more vertices are matched on a proxy (0: never): above SHREC'07's largest
  // (25,494) by a wide margin, and 2.4x proxy_vertices, so a Voronoi cell averages 2.4 or
  // more full vertices. Measured on an Armadillo pair subdivided to 100k and 400k: the
  // proxies' matches lie within 0.006 / 0.007 sqrt(area) of the 25k original's (0.004 for
  // the 100k pair matched in full).
  int min_vertices = 60000;
  int proxy_vertices = 25000;  // SHREC'07's size, where the sparse defaults were tuned
  std::string CacheKey() const;  // of the proxy, which depends on proxy_vertices only
  // Whether a mesh of this many vertices is matched on a proxy.
  bool UsesProxy(int num_vertices) const {
    return min_vertices > 0 && num_vertices > min_vertices;
  }
};

// A mesh as the sparse stage sees it: `data` is the full mesh itself (to_full empty), or its
// proxy, whose id is the full mesh's id + "|" + options.CacheKey() (not a content hash: the
// keys of what is derived from it start with the full mesh's id). A proxy holds no reference
// to the full mesh, so a cached proxy does not keep it alive.
struct SparseProxyMesh {
  std::shared_ptr<const MeshData> data;
  std::vector<VertexId> to_full;  // #V of data: the full vertex at the same position
  bool identity() const { return to_full.empty(); }
  size_t MemoryBytes() const;  // a proxy's own; 0 beyond the struct for the mesh itself
};

// InvalidArgument for proxy_vertices < 4 or min_vertices < 0; the proxy's and its
// preparation's errors otherwise (stop checked in the sampling and the preparation).
absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> MakeSparseProxy(
    std::shared_ptr<const MeshData> full, const SparseProxyOptions& options = {},
    const StopCondition& stop = {});

// Every vertex id of `c` (its points, the matches of the best map and of the alternatives)
// from the proxies' vertices to the full meshes'.
void LiftToFull(const SparseProxyMesh& source, const SparseProxyMesh& target,
                SparseCorrespondence* c);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_SPARSE_PROXY_H_
