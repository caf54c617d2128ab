// A correspondence viewer as one self-contained HTML page: both meshes side by side in the
// browser (three.js, orbit controls), a dense vertex-to-vertex map shown as transferred colours
// and the sparse matches as numbered markers in the same colour on both meshes.
//
// The page needs no network: three.js and its OrbitControls are read at run time from Debian's
// `libjs-three` package and inlined (they are not part of this repository), and the meshes, maps
// and matches are embedded as base64 little-endian arrays. A page holds one or more views (pairs
// of meshes); with several, a list selects the view and the URL fragment `#view=K` (0-based)
// opens view K, so a report's index can link to each pair.
#ifndef FUZZYGEO_CORE_IO_CORRESPONDENCE_PAGE_H_
#define FUZZYGEO_CORE_IO_CORRESPONDENCE_PAGE_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo {

// One sparse match: source vertex -> target vertex, drawn as a marker on each mesh with
// `label` beside it, in `color` (RGB).
struct PageMatch {
  VertexId source = 0;
  VertexId target = 0;
  std::string label;                // e.g. "3"; empty: the 1-based position in the list
  std::array<uint8_t, 3> color{};   // usually PaletteColor(position)
};

// The sparse matches in order, labelled 1..n and coloured PaletteColor(0..n-1), as the PLY
// pictures colour them.
std::vector<PageMatch> NumberedMatches(absl::Span<const VertexId> source,
                                       absl::Span<const VertexId> target);

// A mesh shown on the page, with a name for headings (a file name or mesh id).
struct PageMesh {
  std::string name;
  const Mesh* mesh = nullptr;  // not owned; must outlive the EncodeCorrespondencePage call
};

// One pair of meshes (indices into the page's meshes) with its correspondence.
struct PageView {
  std::string name;     // e.g. "121 -> 122"; shown in the heading and the view list
  std::string caption;  // one line of facts (score, error, ...); may be empty
  int source = 0;
  int target = 1;
  std::vector<PageMatch> matches;
  // Empty, or #V_source target vertex ids (-1: unmapped). With a map, the target is coloured by
  // its position (x, y, z scaled to its bounding box as R, G, B) and every source vertex v by
  // the target's colour at dense_map[v]: where the map is right, both meshes show the same
  // colours at corresponding places. Without one, both meshes are light grey.
  std::vector<VertexId> dense_map;
};

struct CorrespondencePageOptions {
  std::string title = "fuzzygeo correspondence";
  // Where Debian's libjs-three puts three.js (r111): three.min.js and
  // examples/js/controls/OrbitControls.js are read from here.
  std::string three_js_dir = "/usr/share/javascript/three";
};

// The page's HTML. InvalidArgument for a view whose mesh indices, match vertices or dense map
// (size, ids) do not fit its meshes, naming the view and the entry; FailedPrecondition when
// three.js cannot be read (naming the file and the package that provides it).
absl::StatusOr<std::string> EncodeCorrespondencePage(absl::Span<const PageMesh> meshes,
                                                     absl::Span<const PageView> views,
                                                     const CorrespondencePageOptions& options = {});

// One pair: meshes A (source) and B (target), `dense_map` empty or #V_A, the sparse matches.
// With the default title, the page's title is "fuzzygeo: A -> B".
absl::StatusOr<std::string> EncodeCorrespondencePage(
    const Mesh& a, const std::string& a_name, const Mesh& b, const std::string& b_name,
    absl::Span<const VertexId> dense_map, absl::Span<const PageMatch> matches,
    const std::string& caption = "", const CorrespondencePageOptions& options = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IO_CORRESPONDENCE_PAGE_H_
