// Ground-truth landmarks of the SHREC'07 / BIM correspondence benchmark (data/shrec07/gt/<id>.vts):
// one landmark per line, "vertex_id x y z", vertex_id a 0-based index into the mesh's vertex
// list. Line k of every mesh of a category is the same semantic point.
#ifndef FUZZYGEO_CORE_EVAL_LANDMARKS_H_
#define FUZZYGEO_CORE_EVAL_LANDMARKS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo {

// The vertex ids, one per non-blank line, in file order. NotFound if the file cannot be read;
// InvalidArgument naming the file and line for a line that is not "id x y z" with a
// non-negative integer id and three finite numbers.
absl::StatusOr<std::vector<VertexId>> ReadLandmarkVertexIds(const std::string& path);

// The same from the file's contents; `name` is used in messages.
absl::StatusOr<std::vector<VertexId>> ParseLandmarkVertexIds(absl::string_view text,
                                                             absl::string_view name);

// landmarks[rows[i]] for each i (the benchmark manifests' "points"). InvalidArgument naming the
// row when one is out of range.
absl::StatusOr<std::vector<VertexId>> SelectLandmarks(absl::Span<const VertexId> landmarks,
                                                      absl::Span<const int> rows);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_LANDMARKS_H_
