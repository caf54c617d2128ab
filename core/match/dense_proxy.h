// The large-mesh path of the dense map: a coarse proxy of each mesh (quadric decimation), on
// which every per-mesh computation runs (spectrum, distance fields, features, the dense map),
// and the lifting of a proxy map back to full resolution.
//
// Halfedge collapses keep the surviving vertices where they were, so every proxy vertex is a
// vertex of the full mesh (to_full); a full-resolution vertex goes to the proxy vertex nearest
// to it along the full mesh's edges (from_full: a geodesic analogue of the collapses that
// removed it; nearest in R^3 would jump between touching parts). A proxy map T lifts to
//   T_full(x) = to_full_B[T(from_full_A[x])],
// so the lifted map is accurate to about one proxy edge (bench/dense_bench --proxy measures it).
#ifndef FUZZYGEO_CORE_MATCH_DENSE_PROXY_H_
#define FUZZYGEO_CORE_MATCH_DENSE_PROXY_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

struct ProxyOptions {
  // Vertices of the proxy (the decimater stops there); a mesh with no more vertices than this
  // is its own proxy.
  int target_vertices = 8000;
  // A collapse is refused when it turns a face normal by more than this (degrees): keeps the
  // proxy from folding over thin parts.
  double max_normal_deviation = 60;
  // A collapse is refused when it leaves a triangle with aspect ratio (longest edge over its
  // height) above this; 0 = no limit. Slivers hurt the cotangent Laplacian (heat method,
  // spectrum).
  double max_aspect_ratio = 10;
};

struct MeshProxy {
  Mesh mesh;                        // the proxy (its own vertex order)
  std::vector<VertexId> to_full;    // #V_proxy: the full-resolution vertex at the same position
  std::vector<VertexId> from_full;  // #V_full: the nearest proxy vertex along the full edges
  bool identity = false;            // the mesh is its own proxy
};

// InvalidArgument for target_vertices < 4 or bad options; Internal if the decimater leaves a
// mesh without faces.
absl::StatusOr<MeshProxy> MakeMeshProxy(const MeshData& full, const ProxyOptions& options = {});

// Full-resolution source vertex -> full-resolution target vertex from a map between proxies
// (#V_proxy_source entries). InvalidArgument for sizes or ids that do not fit.
absl::StatusOr<std::vector<VertexId>> LiftDenseMap(const MeshProxy& source,
                                                   const MeshProxy& target,
                                                   absl::Span<const VertexId> proxy_map);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_PROXY_H_
