// Content hash of a mesh: the identity under which the server stores it.
#ifndef FUZZYGEO_CORE_MESH_MESH_HASH_H_
#define FUZZYGEO_CORE_MESH_MESH_HASH_H_

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"

#include "core/mesh/mesh.h"

namespace fuzzygeo {

// Lower-case hex SHA-256 (64 characters) of the canonical encoding of the arrays:
//   "fuzzygeo.mesh.v1\n", uint64 #V, uint64 #F, #V*3 float64 (row-major), #F*3 int32,
// all little-endian, with -0.0 written as +0.0. The file format a mesh came from does not
// matter; vertex and face order do (landmark ids refer to vertex order).
std::string MeshContentHash(const Mesh& mesh);

// The canonical encoding itself (the hash input), used by the server's store as the object
// payload so that a stored object verifies against its id.
std::string EncodeCanonicalMesh(const Mesh& mesh);
// Parses EncodeCanonicalMesh output. DataLoss when the bytes are not a complete encoding.
absl::StatusOr<Mesh> DecodeCanonicalMesh(absl::string_view bytes);

// Lower-case hex SHA-256 of arbitrary bytes.
std::string Sha256Hex(absl::string_view bytes);

// Whether `id` has the shape of a content hash (64 lower-case hex digits).
bool IsMeshId(absl::string_view id);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_HASH_H_
