// Reads OFF (Object File Format) meshes: the keyword line ([ST][C][N]OFF, optionally followed
// by the counts), "#vertices #faces #edges", then one vertex per line (x y z first; colours,
// normals and texture coordinates after them are ignored) and one polygon per line
// ("n i1 .. in", an optional per-face colour after the indices). '#' starts a comment anywhere.
// Binary OFF and the 4D / nD variants are refused.
#ifndef FUZZYGEO_CORE_MESH_READ_OFF_H_
#define FUZZYGEO_CORE_MESH_READ_OFF_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

// The mesh of OFF text: coordinates as the decimals written, parsed in double precision
// (correctly rounded); polygons fan-triangulated in file order; vertex order kept. Errors and
// limits as ReadMeshFromBytes documents. Thread-safe (no shared state).
absl::StatusOr<Mesh> ReadOff(absl::string_view bytes, const MeshReadLimits& limits = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_READ_OFF_H_
