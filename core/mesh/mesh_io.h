// Reading meshes (OFF, OBJ, PLY, STL) and writing them (OFF, PLY). The readers are our own
// (read_off.h, read_obj.h, read_ply.h, read_stl.h, one per format): each parses the bytes
// once, strictly, and builds the Mesh directly; ReadMeshFromBytes dispatches to them.
#ifndef FUZZYGEO_CORE_MESH_MESH_IO_H_
#define FUZZYGEO_CORE_MESH_MESH_IO_H_

#include <cstdint>
#include <limits>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo {

enum class MeshFormat { kOff, kObj, kPly, kStl };

// "off", ".OFF", "ply", ... (case-insensitive, optional leading dot).
absl::StatusOr<MeshFormat> ParseMeshFormat(absl::string_view name);
// The format named by a file's extension.
absl::StatusOr<MeshFormat> MeshFormatFromPath(absl::string_view path);
absl::string_view MeshFormatName(MeshFormat format);  // "off", "obj", "ply", "stl"

// Bounds on what ReadMeshFromBytes builds, checked against what the data declares (or, for
// formats without counts, what it has listed so far) before the reader allocates for it, and
// again on the totals.
struct MeshReadLimits {
  long max_vertices = std::numeric_limits<int32_t>::max();  // after STL's merging
  long max_faces = std::numeric_limits<int32_t>::max();     // triangles after triangulation
};

// Parses a mesh from bytes in a declared format. Coordinates of the text formats (and binary
// PLY doubles) are kept in double precision as written, STL's in its single precision.
// Polygons are fan-triangulated; vertex order is kept exactly (STL, which has no shared
// vertices, gets its vertices merged by position in order of first appearance). Every face the
// file declares ends up in the mesh, including faces on non-manifold edges.
// Errors (InvalidArgument), each naming the defect and where it is (line, or byte / facet for
// binary data): empty data, malformed data, fewer records than the header declares, a face
// index out of range, a face with fewer than 3 vertices, non-finite coordinates, and the
// variants each reader's header lists as unsupported. ResourceExhausted when the mesh has more
// vertices or triangles than `limits` allow (the message names the count and the limit).
// Thread-safe: the readers share no state.
absl::StatusOr<Mesh> ReadMeshFromBytes(absl::string_view bytes, MeshFormat format,
                                       const MeshReadLimits& limits = {});

// Reads a file; the format comes from the extension. NotFound if the file cannot be opened.
absl::StatusOr<Mesh> ReadMeshFromFile(const std::string& path);

// ASCII OFF and PLY with every coordinate printed round-trip exact (%.17g).
std::string EncodeMeshOff(const Mesh& mesh);
std::string EncodeMeshPly(const Mesh& mesh);
absl::Status WriteMeshFile(const Mesh& mesh, const std::string& path);  // by extension

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_IO_H_
