// Content hash of a mesh: the identity under which the server stores it.
#ifndef FUZZYGEO_CORE_MESH_MESH_HASH_H_
#define FUZZYGEO_CORE_MESH_MESH_HASH_H_

#include <string>

#include "core/mesh/mesh.h"

namespace fuzzygeo {

// Lower-case hex SHA-256 (64 characters) of the canonical encoding of the arrays:
//   "fuzzygeo.mesh.v1\n", uint64 #V, uint64 #F, #V*3 float64 (row-major), #F*3 int32,
// all little-endian, with -0.0 written as +0.0. The file format a mesh came from does not
// matter; vertex and face order do (landmark ids refer to vertex order).
std::string MeshContentHash(const Mesh& mesh);

// Whether `id` has the shape of a content hash (64 lower-case hex digits).
bool IsMeshId(std::string_view id);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_HASH_H_
