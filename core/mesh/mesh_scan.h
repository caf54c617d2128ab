// A strict, allocation-bounded structural check of mesh bytes, run before OpenMesh reads them.
//
// OpenMesh's readers trust their input: a garbage header makes them reserve gigabytes or
// spin for seconds, a "nan" coordinate desynchronises the OFF token stream, and a short face
// list is accepted without a word. The scan walks the data once, checks every record against
// the header, and reports the first defect with its line (text) or byte offset (binary):
//   "line 6: vertex 1 has a non-finite coordinate (y = nan)"
// It also returns what the file declares, so the reader's output can be compared with it and a
// face the reader dropped is an error instead of a silent loss.
//
// Numbers must be plain decimals ("-1.5e3"; integers where the format stores integers):
// OpenMesh's readers parse with iostreams and would stop inside a token such as "0x10" or
// "3.0" for an int property and silently read the rest of the file out of step. Coordinates
// must fit in single precision, which is what the readers store.
#ifndef FUZZYGEO_CORE_MESH_MESH_SCAN_H_
#define FUZZYGEO_CORE_MESH_MESH_SCAN_H_

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

struct DeclaredMesh {
  long vertices = 0;  // vertex records (STL: corners, 3 per facet, before merging)
  long faces = 0;     // polygon records
  long corners = 0;   // vertex references over all faces (STL: 3 per facet)
  bool binary = false;
  // Digests (MeshDigest) of every face's vertex count and 0-based vertex ids in file order
  // (OBJ's relative indices resolved), and of every vertex's coordinates as the single
  // precision floats the readers store, to compare with what the reader returned. STL's
  // vertices are its corners merged by position, in order of first appearance, like the reader.
  bool has_digests = false;
  uint64_t face_digest = 0;
  uint64_t point_digest = 0;
  // With the digests (not STL, a single-precision format): every vertex's coordinates as
  // written, parsed in double precision
  // (x0 y0 z0 x1 ...). The readers keep single precision only; once the point digest shows
  // that the reader returned these vertices in this order, the mesh takes these values.
  std::vector<double> coordinates;
  // What OpenMesh should read instead of the data, or empty to read the data as it is:
  //   OFF  the data rewritten as plain "OFF", counts on their own line, three coordinates per
  //        vertex line and "n i1 .. in" per face line, verbatim tokens. OpenMesh takes the
  //        counts from the line after the keyword, knows no comments, and reads face lines
  //        as a token stream, so counts on the keyword line, comments and per-face colours
  //        (all valid OFF) made it misread the faces.
  //   OBJ  the data with "mtllib" lines commented out: OpenMesh opens the material file they
  //        name, relative to the server's folder (a file such as /dev/zero hangs the read).
  //   STL  ASCII: the facets rewritten canonically ("facet normal 0 0 0", "outer loop", three
  //        "vertex X Y Z" lines with verbatim tokens, "endloop", "endfacet"). OpenMesh takes
  //        the three lines after any "outer..." line as corners, whatever they hold.
  std::string reader_input;
};

// The running digests behind DeclaredMesh (FNV-1a over 64-bit words).
class MeshDigest {
 public:
  void Face(long size) { Mix(static_cast<uint64_t>(size) | (uint64_t{1} << 63)); }
  void Vertex(long id) { Mix(static_cast<uint64_t>(id)); }
  void Point(float x, float y, float z) {
    uint32_t b[3];
    std::memcpy(b, &x, 4);
    std::memcpy(b + 1, &y, 4);
    std::memcpy(b + 2, &z, 4);
    Mix(b[0] | (uint64_t{b[1]} << 32));
    Mix(b[2]);
  }
  uint64_t value() const { return h_; }

 private:
  void Mix(uint64_t w) {
    for (int i = 0; i < 8; ++i, w >>= 8) h_ = (h_ ^ (w & 0xff)) * 0x100000001b3ULL;
  }
  uint64_t h_ = 0xcbf29ce484222325ULL;
};

// InvalidArgument naming the defect and where it is. With `faces`, also appends every face
// as its vertex count followed by its 0-based ids (to locate a disagreement with the reader;
// not for STL). ResourceExhausted as soon as the vertices or polygons declared or seen so far
// exceed `limits` (the scan's own memory grows with them).
absl::StatusOr<DeclaredMesh> ScanMeshBytes(absl::string_view bytes, MeshFormat format,
                                           std::vector<long>* faces = nullptr,
                                           const MeshReadLimits& limits = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_SCAN_H_
