#include "core/mesh/raw_mesh.h"

#include <bit>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {

static_assert(std::endian::native == std::endian::little, "raw meshes are little-endian");

absl::StatusOr<Mesh> DecodeRawMesh(absl::string_view bytes, int64_t num_vertices,
                                   int64_t num_faces, const MeshReadLimits& limits) {
  if (num_vertices < 1 || num_faces < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a raw mesh needs num_vertices >= 1 and num_faces >= 1 (got ", num_vertices, " and ",
        num_faces, ")"));
  }
  if (num_vertices > limits.max_vertices) {
    return absl::ResourceExhaustedError(absl::StrCat("the mesh has ", num_vertices,
                                                     " vertices, more than the limit of ",
                                                     limits.max_vertices));
  }
  if (num_faces > limits.max_faces) {
    return absl::ResourceExhaustedError(absl::StrCat("the mesh has ", num_faces,
                                                     " triangle faces, more than the limit of ",
                                                     limits.max_faces));
  }
  const int64_t expected = 24 * num_vertices + 12 * num_faces;
  if (static_cast<int64_t>(bytes.size()) != expected) {
    return absl::InvalidArgumentError(absl::StrCat(
        "a raw mesh of ", num_vertices, " vertices and ", num_faces, " faces is ", expected,
        " bytes (24 per vertex, 12 per face), but ", bytes.size(), " arrived"));
  }
  Mesh mesh;
  mesh.vertices.resize(num_vertices, 3);
  mesh.faces.resize(num_faces, 3);
  std::memcpy(mesh.vertices.data(), bytes.data(), 24 * num_vertices);
  std::memcpy(mesh.faces.data(), bytes.data() + 24 * num_vertices, 12 * num_faces);
  if (absl::Status s = ValidateMesh(mesh); !s.ok()) return s;
  return mesh;
}

std::string EncodeRawMesh(const Mesh& mesh) {
  std::string out(24 * mesh.vertices.rows() + 12 * mesh.faces.rows(), '\0');
  std::memcpy(out.data(), mesh.vertices.data(), 24 * mesh.vertices.rows());
  std::memcpy(out.data() + 24 * mesh.vertices.rows(), mesh.faces.data(), 12 * mesh.faces.rows());
  return out;
}

}  // namespace fuzzygeo
