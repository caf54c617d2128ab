// A mesh as its raw arrays (the wire's MESH_FORMAT_RAW): float64 positions, shape (#V, 3),
// then int32 faces, shape (#F, 3), little-endian, C order, back to back. What a NumPy user
// holds; its id equals that of any file with the same arrays.
#ifndef FUZZYGEO_CORE_MESH_RAW_MESH_H_
#define FUZZYGEO_CORE_MESH_RAW_MESH_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

// InvalidArgument when the byte count is not 24 #V + 12 #F, a count is negative or zero, a
// coordinate is not finite or a face index is out of range (naming which);
// ResourceExhausted above `limits`.
absl::StatusOr<Mesh> DecodeRawMesh(absl::string_view bytes, int64_t num_vertices,
                                   int64_t num_faces, const MeshReadLimits& limits = {});

std::string EncodeRawMesh(const Mesh& mesh);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_RAW_MESH_H_
