// Reads Wavefront OBJ meshes: "v x y z [w | r g b]" vertices and "f" polygons whose corners
// are "i", "i/t", "i//n" or "i/t/n" with 1-based or negative (relative) vertex indices; '#'
// starts a comment anywhere. Texture coordinates, normals, groups and materials are skipped
// (a material library is never opened: it names a file relative to the reader's folder).
#ifndef FUZZYGEO_CORE_MESH_READ_OBJ_H_
#define FUZZYGEO_CORE_MESH_READ_OBJ_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

// The mesh of OBJ text: coordinates as the decimals written, parsed in double precision;
// polygons fan-triangulated in file order; vertex order kept. Besides the defects
// ReadMeshFromBytes lists, refused (as every OBJ reader fuzzygeo used before refused them):
// a face that lists one vertex twice, a "vt" line without two numbers, a comment after a
// face's corners that starts with what reads as another corner, a "v" or "f" line that starts
// with a form feed or vertical tab. Thread-safe (no shared state).
absl::StatusOr<Mesh> ReadObj(absl::string_view bytes, const MeshReadLimits& limits = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_READ_OBJ_H_
