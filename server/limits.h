// The limits that keep one request from taking the server down, each set by a fuzzygeo-server
// flag, and the two ways a request is refused for them. A request over a limit is
// RESOURCE_EXHAUSTED naming the value, the limit and the flag; a value that is wrong whatever
// the limits (a negative count, m' < m) is INVALID_ARGUMENT. The time a request may take is the
// transport's (service.h).
#ifndef FUZZYGEO_SERVER_LIMITS_H_
#define FUZZYGEO_SERVER_LIMITS_H_

#include <cstdint>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace fuzzygeo::server {

struct HandlerLimits {
  int64_t max_mesh_bytes = int64_t{512} << 20;  // --max-mesh-bytes: largest upload, file bytes
  int max_mesh_vertices = 5'000'000;            // --max-mesh-vertices
  // --max-mesh-faces: triangles after fan triangulation (a mesh with few vertices can still
  // declare many faces).
  int max_mesh_faces = 10'000'000;
  int max_distance_sources = 4096;  // --max-distance-sources: per GetDistanceFields call
  // --max-ic-points: points of an intersection configuration (m^2 (m+1)^2 / 4 entries), of a
  // fuzzy-geodesic sum, and of either side of an ICD ranking or beam search.
  int max_ic_points = 64;
  int max_exhaustive_points = 11;  // --max-exhaustive-points: m! permutations (11! = 4e7)
  int max_exact_points = 16;       // --max-exact-points: branch and bound, exponential worst case
  int max_beam_target_points = 256;            // --max-beam-target-points: m'
  int64_t max_beam_width = 2'000'000;          // --max-beam-width: nodes kept per level
  // --max-beam-level-nodes: nodes generated on one level (about 8 + 4 * level bytes each),
  // which bounds the unpruned levels before prune_from_level.
  int64_t max_beam_level_nodes = 10'000'000;
  int max_top_k = 10'000;        // --max-top-k: maps returned by a ranking or beam search
  int max_feature_count = 1000;  // --max-feature-count
  int max_eigenpairs = 500;      // --max-eigenpairs: Laplace-Beltrami eigenpairs per spectrum
  int max_name_bytes = 1024;     // header.name of an upload
  // The largest response message (the server sets it to --max-message-bytes): responses that
  // would be larger (a big mesh's geometry or per-vertex fields) are refused before they are
  // computed.
  int64_t max_response_bytes = int64_t{64} << 20;
};

// RESOURCE_EXHAUSTED: "<what> = <value> exceeds the server's limit of <limit> (<flag>)<hint>".
absl::Status OverLimit(absl::string_view what, int64_t value, int64_t limit,
                       absl::string_view flag, absl::string_view hint = "");

// RESOURCE_EXHAUSTED when a response of about `bytes` would exceed limits.max_response_bytes.
absl::Status CheckResponseBytes(const HandlerLimits& limits, int64_t bytes,
                                absl::string_view what);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_LIMITS_H_
