// A strict, allocation-bounded structural check of mesh bytes, run before OpenMesh reads them.
//
// OpenMesh's readers trust their input: a garbage header makes them reserve gigabytes or
// spin for seconds, a "nan" coordinate desynchronises the OFF token stream, and a short face
// list is accepted without a word. The scan walks the data once, checks every record against
// the header, and reports the first defect with its line (text) or byte offset (binary):
//   "line 6: vertex 1 has a non-finite coordinate (y = nan)"
// It also returns what the file declares, so the reader's output can be compared with it and a
// face the reader dropped is an error instead of a silent loss.
#ifndef FUZZYGEO_CORE_MESH_MESH_SCAN_H_
#define FUZZYGEO_CORE_MESH_MESH_SCAN_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

struct DeclaredMesh {
  long vertices = 0;  // vertex records (STL: corners, 3 per facet, before merging)
  long faces = 0;     // polygon records
  bool binary = false;
};

// InvalidArgument naming the defect and where it is.
absl::StatusOr<DeclaredMesh> ScanMeshBytes(absl::string_view bytes, MeshFormat format);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_SCAN_H_
