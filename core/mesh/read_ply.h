// Reads PLY meshes (ascii, binary_little_endian, binary_big_endian): the "vertex" element's
// x, y, z and the "face" element's vertex_indices (or vertex_index) list; every other element
// and property is checked and skipped. The header is read line by line ("comment" and
// "obj_info" lines skipped, CRLF line ends allowed).
#ifndef FUZZYGEO_CORE_MESH_READ_PLY_H_
#define FUZZYGEO_CORE_MESH_READ_PLY_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

// The mesh of PLY data: ASCII coordinates as the decimals written, parsed in double precision;
// binary ones as stored (float or double, converted exactly); polygons fan-triangulated in
// file order; vertex order kept. Errors and limits as ReadMeshFromBytes documents.
//
// Refused besides malformed data, so that no PLY file OpenMesh's reader (which read every
// upload before this reader) refused is accepted now; each refusal names the header line:
//   - a list length type other than uchar, uint8, uint16 or int;
//   - list properties, other than the faces' vertex indices, in the elements read up to the
//     faces (elements after "face" may hold anything);
//   - a "face" element before "vertex", or more than one "face" element, or a face property
//     before the vertex indices; a second "vertex" element with records (or, in ASCII, with
//     coordinates), or two x (y, z) properties in ASCII;
//   - binary: integer coordinates, normals or texture coordinates (x y z nx ny nz u v s t),
//     double colours (red green blue alpha, diffuse_*), non-integer vertex indices, a property
//     named after a PLY type of another size ("uchar float");
//   - ASCII: a colour that is not of type float holding a non-integer (or beyond int32), a
//     normal, texture coordinate or float colour beyond single precision, a vertex index
//     written with a fraction ("2.0").
// Thread-safe (no shared state).
absl::StatusOr<Mesh> ReadPly(absl::string_view bytes, const MeshReadLimits& limits = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_READ_PLY_H_
