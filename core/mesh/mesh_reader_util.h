// What the per-format mesh readers (read_off.h, read_obj.h, read_ply.h, read_stl.h) share:
// tokenising, strict number parsing whose errors name the line and the value, the checks of
// MeshReadLimits, and the polygon list every reader fills and turns into a Mesh. Internal to
// core/mesh: callers read meshes through mesh_io.h or one of the read_*.h headers.
//
// A reader parses the bytes once. Every defect is an InvalidArgument naming what is wrong and
// where ("line 6: vertex 1 has a non-finite coordinate (y = nan)", "byte 84: ..."); counts
// are checked against MeshReadLimits as soon as they are declared or seen, so no allocation
// grows past the limits or past what the data can hold.
#ifndef FUZZYGEO_CORE_MESH_MESH_READER_UTIL_H_
#define FUZZYGEO_CORE_MESH_MESH_READER_UTIL_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::mesh_reader_internal {

inline constexpr const char* kAxis[] = {"x", "y", "z"};

// InvalidArgument "line N: what".
absl::Status Bad(long line, absl::string_view what);

// A token for an error message: at most 32 characters, non-printable ones as '?', in quotes.
std::string Quote(absl::string_view token);

// [+-]digits.
bool IsInteger(absl::string_view token);
// [+-](digits[.digits] | .digits)[(e|E)[+-]digits]: a plain decimal number. Hexadecimal,
// "inf" and "nan" are not (absl::SimpleAtod would take them).
bool IsDecimal(absl::string_view token);
// IsInteger and within int32 (what an iostream reads into an int completely).
bool IsInt32(absl::string_view token);
// IsInteger and within long: the value (what IsInteger + absl::SimpleAtoi give, faster: face
// lines are most of a mesh file's tokens).
bool ParseInteger(absl::string_view token, long* value);

// Text split into lines (1-based numbers) and each line into tokens separated by " \t\r\f\v";
// with `strip_comments`, everything from a '#' to the end of its line is dropped first.
class LineTokens {
 public:
  LineTokens(absl::string_view text, bool strip_comments)
      : text_(text), strip_comments_(strip_comments) {}
  // Moves to the next line with at least one token; false at the end of the text.
  bool Next();
  absl::Span<const absl::string_view> tokens() const { return tokens_; }
  absl::string_view line() const { return line_; }  // the whole line, comment included
  long number() const { return number_; }

 private:
  absl::string_view text_;
  bool strip_comments_;
  size_t pos_ = 0;
  long number_ = 0;
  absl::string_view line_;
  std::vector<absl::string_view> tokens_;
};

// Whitespace-separated tokens (absl::ascii_isspace) with the line each one is on.
class Tokens {
 public:
  explicit Tokens(absl::string_view text) : text_(text) {}
  bool Next(absl::string_view* token);
  long line() const { return line_; }  // 1-based, of the last token returned

 private:
  absl::string_view text_;
  size_t pos_ = 0;
  long line_ = 1;
};

// Checks one coordinate token of vertex `vertex` (on line `line`) and parses it in double
// precision, correctly rounded. It must be a plain decimal (IsDecimal), finite, and at most
// FLT_MAX in magnitude (the range of STL and of every mesh read before these readers, kept so
// that no mesh accepted or refused before changes its fate).
absl::Status ParseCoordinate(absl::string_view token, int axis, long line, long vertex,
                             double* value);
// The same message for a coordinate already parsed (binary data) that is not finite or
// beyond FLT_MAX; `where` is "line N: " or "byte N: ". OK when the value is acceptable.
absl::Status CheckCoordinateValue(double value, int axis, absl::string_view where, long vertex);

// ResourceExhausted when the vertices declared (or seen so far, `at_least`, for formats
// without a header count) exceed limits.max_vertices. `fmt` is "OFF", "OBJ", ...
absl::Status CheckVertexLimit(long vertices, const MeshReadLimits& limits, absl::string_view fmt,
                              bool at_least = false);
// ResourceExhausted when the polygons declared or seen exceed limits.max_faces (each polygon
// makes at least one triangle).
absl::Status CheckFaceLimit(long polygons, const MeshReadLimits& limits, absl::string_view fmt);

// A count from a header must be possible at all given the data size (each record takes at
// least `min_bytes`): this is what keeps a corrupt header from reserving gigabytes.
absl::Status CheckCount(long count, size_t min_bytes, size_t data_bytes, absl::string_view what);

// What a reader found, in file order: vertices and polygons (before triangulation).
struct PolygonSoup {
  std::vector<double> xyz;       // #V * 3, x0 y0 z0 x1 ...
  std::vector<int32_t> sizes;    // per polygon, its vertex count (>= 3)
  std::vector<int32_t> corners;  // the polygons' 0-based vertex ids, concatenated
  // STL's vertices are its corners merged by position (messages say "distinct").
  bool merged_vertices = false;
  // A defect reported only once the whole data has parsed and passed the limits, in the
  // order the readers before these ones found it (they parsed, checked the limits, then
  // read again): restrictions of the format subset we read. The first one found is kept.
  absl::Status deferred;

  long num_vertices() const { return static_cast<long>(xyz.size() / 3); }
  long num_polygons() const { return static_cast<long>(sizes.size()); }
  void AddVertex(double x, double y, double z) {
    xyz.push_back(x);
    xyz.push_back(y);
    xyz.push_back(z);
  }
  void Defer(absl::Status s) {
    if (deferred.ok()) deferred = std::move(s);
  }
};

// The shared frame of every reader: refuses empty data ("empty OFF data"), runs `parse`,
// prefixes its InvalidArgument messages with "OFF data: " (ResourceExhausted, a limit, is
// passed on as it is), checks the totals against `limits`, reports the deferred defect, and
// fan-triangulates the polygons into a validated Mesh (no vertices or no faces is an error).
absl::StatusOr<Mesh> ReadPolygons(absl::string_view bytes, absl::string_view fmt,
                                  const MeshReadLimits& limits,
                                  absl::FunctionRef<absl::Status(PolygonSoup*)> parse);

}  // namespace fuzzygeo::mesh_reader_internal

#endif  // FUZZYGEO_CORE_MESH_MESH_READER_UTIL_H_
