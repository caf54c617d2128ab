// The large-mesh path of the dense map: a coarse proxy of each mesh, on which every per-mesh
// computation runs (spectrum, distance fields, features, the dense map), and the lifting of a
// proxy map back to full resolution. Two constructions:
//
//   Voronoi dual (the default)  farthest-point samples along the edges (dense_sampling.h) are
//       the proxy's vertices; a full-resolution triangle whose three vertices lie in three
//       different cells becomes the proxy triangle of those cells' samples (the dual of the
//       geodesic Voronoi diagram, near-Delaunay and isotropic; duplicates dropped). Linear-ish
//       in #V: O(#V log #V) for the samples, one pass over the faces.
//   quadric decimation  OpenMesh's decimater (quadric error, with normal-flip and aspect-ratio
//       limits): closer to the shape at a given size, but 5-10x slower (2.2 s for 25k -> 3k).
//
// Either way every proxy vertex is a vertex of the full mesh (to_full), and a full-resolution
// vertex goes to the proxy vertex nearest to it along the full mesh's edges (from_full;
// nearest in R^3 would jump between touching parts). A proxy map T lifts to
//   T_full(x) = to_full_B[T(from_full_A[x])],
// accurate to about one proxy edge (bench/dense_bench --proxy measures it).
#ifndef FUZZYGEO_CORE_MATCH_DENSE_PROXY_H_
#define FUZZYGEO_CORE_MATCH_DENSE_PROXY_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

enum class ProxyMethod { kVoronoiDual, kQuadricDecimation };

struct ProxyOptions {
  ProxyMethod method = ProxyMethod::kVoronoiDual;
  // Vertices of the proxy (samples, or where the decimater stops; the dual may drop a few
  // samples that no triangle uses); a mesh with no more vertices than this is its own proxy.
  int target_vertices = 8000;
  // Decimation only. A collapse is refused when it turns a face normal by more than this
  // (degrees): keeps the proxy from folding over thin parts.
  double max_normal_deviation = 60;
  // Decimation only. A collapse is refused when it leaves a triangle with aspect ratio (OpenMesh's
  // ModAspectRatio: longest edge over height) above this; 0 = no limit. The heat method needs it:
  // on quadric-decimated SHREC'07 meshes without the limit (or with 10) it returns d = 0 on up
  // to 40% of the vertices (the cotangent Laplacian loses the maximum principle); with 3 there
  // are none and the distances stay within 0.3-1.2% of the full mesh's (bench/dense_bench).
  double max_aspect_ratio = 3;
};

struct MeshProxy {
  Mesh mesh;                        // the proxy (its own vertex order)
  std::vector<VertexId> to_full;    // #V_proxy: the full-resolution vertex at the same position
  std::vector<VertexId> from_full;  // #V_full: the nearest proxy vertex along the full edges
  bool identity = false;            // the mesh is its own proxy
};

// InvalidArgument for target_vertices < 4 or bad options; Internal if the decimater leaves a
// mesh without faces.
// `stop` is checked during the Voronoi dual's sampling (not inside OpenMesh's decimation).
absl::StatusOr<MeshProxy> MakeMeshProxy(const MeshData& full, const ProxyOptions& options = {},
                                        const StopCondition& stop = {});

// Full-resolution source vertex -> full-resolution target vertex from a map between proxies
// (#V_proxy_source entries). InvalidArgument for sizes or ids that do not fit.
absl::StatusOr<std::vector<VertexId>> LiftDenseMap(const MeshProxy& source,
                                                   const MeshProxy& target,
                                                   absl::Span<const VertexId> proxy_map);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_PROXY_H_
