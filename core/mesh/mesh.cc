#include "core/mesh/mesh.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {

absl::Status ValidateMesh(const Mesh& mesh) {
  if (mesh.num_vertices() == 0) return absl::InvalidArgumentError("mesh has no vertices");
  if (mesh.num_faces() == 0) return absl::InvalidArgumentError("mesh has no faces");
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) {
      const double x = mesh.vertices(v, c);
      if (!std::isfinite(x)) {
        static constexpr const char* kAxis[] = {"x", "y", "z"};
        return absl::InvalidArgumentError(
            absl::StrCat("vertex ", v, " has a non-finite coordinate (", kAxis[c], " = ", x, ")"));
      }
    }
  }
  const int n = mesh.num_vertices();
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t v = mesh.faces(f, c);
      if (v < 0 || v >= n) {
        return absl::InvalidArgumentError(
            absl::StrCat("face ", f, " refers to vertex ", v, ", which is out of range: the mesh has ",
                         n, " vertices (valid ids 0..", n - 1, ")"));
      }
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateVertexIds(const Mesh& mesh, absl::Span<const VertexId> ids,
                               const char* field) {
  const int n = mesh.num_vertices();
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0 || ids[i] >= n) {
      return absl::InvalidArgumentError(absl::StrCat(field, "[", i, "] = ", ids[i],
                                                     " is out of range: the mesh has ", n,
                                                     " vertices (valid ids 0..", n - 1, ")"));
    }
  }
  return absl::OkStatus();
}

}  // namespace fuzzygeo
