#include "core/mesh/mesh_reader_util.h"

#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace fuzzygeo::mesh_reader_internal {
namespace {

// The separators of LineTokens (a line has no '\n').
bool IsLineSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

}  // namespace

absl::Status Bad(long line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("line ", line, ": ", what));
}

std::string Quote(absl::string_view token) {
  if (token.size() > 32) token = token.substr(0, 32);
  std::string out = "'";
  for (char c : token) out += absl::ascii_isprint(static_cast<unsigned char>(c)) ? c : '?';
  return out + "'";
}

bool IsInteger(absl::string_view t) {
  size_t i = !t.empty() && (t[0] == '+' || t[0] == '-') ? 1 : 0;
  if (i == t.size()) return false;
  for (; i < t.size(); ++i) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(t[i]))) return false;
  }
  return true;
}

bool IsDecimal(absl::string_view t) {
  const size_t n = t.size();
  size_t i = 0, digits = 0;
  auto digit = [&](size_t k) {
    return k < n && absl::ascii_isdigit(static_cast<unsigned char>(t[k]));
  };
  if (i < n && (t[i] == '+' || t[i] == '-')) ++i;
  for (; digit(i); ++i) ++digits;
  if (i < n && t[i] == '.') {
    for (++i; digit(i); ++i) ++digits;
  }
  if (digits == 0) return false;
  if (i < n && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < n && (t[i] == '+' || t[i] == '-')) ++i;
    if (!digit(i)) return false;
    while (digit(i)) ++i;
  }
  return i == n;
}

bool ParseInteger(absl::string_view t, long* value) {
  const bool negative = !t.empty() && t[0] == '-';
  size_t i = !t.empty() && (t[0] == '+' || t[0] == '-') ? 1 : 0;
  if (i == t.size()) return false;
  // Accumulated negatively, so that the most negative long fits.
  long v = 0;
  constexpr long kMin = std::numeric_limits<long>::min();
  for (; i < t.size(); ++i) {
    const int d = static_cast<unsigned char>(t[i]) - '0';
    if (d < 0 || d > 9) return false;
    if (v < (kMin + d) / 10) return false;  // v * 10 - d would pass kMin
    v = v * 10 - d;
  }
  if (!negative) {
    if (v == kMin) return false;
    v = -v;
  }
  *value = v;
  return true;
}

bool IsInt32(absl::string_view t) {
  int32_t v;
  return IsInteger(t) && absl::SimpleAtoi(t, &v);
}

bool LineTokens::Next() {
  while (pos_ < text_.size()) {
    const char* begin = text_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', text_.size() - pos_);
    const size_t end = nl == nullptr ? text_.size() : static_cast<const char*>(nl) - text_.data();
    line_ = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    absl::string_view content = line_;
    if (strip_comments_) {
      const size_t hash = content.find('#');
      if (hash != absl::string_view::npos) content = content.substr(0, hash);
    }
    tokens_.clear();
    size_t i = 0;
    while (i < content.size()) {
      while (i < content.size() && IsLineSpace(content[i])) ++i;
      const size_t start = i;
      while (i < content.size() && !IsLineSpace(content[i])) ++i;
      if (i > start) tokens_.push_back(content.substr(start, i - start));
    }
    if (!tokens_.empty()) return true;
  }
  return false;
}

bool Tokens::Next(absl::string_view* token) {
  while (pos_ < text_.size() && absl::ascii_isspace(static_cast<unsigned char>(text_[pos_]))) {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
  if (pos_ >= text_.size()) return false;
  const size_t start = pos_;
  while (pos_ < text_.size() && !absl::ascii_isspace(static_cast<unsigned char>(text_[pos_]))) {
    ++pos_;
  }
  *token = text_.substr(start, pos_ - start);
  return true;
}

absl::Status ParseCoordinate(absl::string_view token, int axis, long line, long vertex,
                             double* value) {
  // The common case first: a plain decimal (SimpleAtod is what every reader here, and the scan
  // before them, parsed coordinates with, so values are bit for bit the same).
  const bool decimal = IsDecimal(token);
  const bool number = absl::SimpleAtod(token, value);
  if (number && !std::isfinite(*value)) {
    return Bad(line, absl::StrCat("vertex ", vertex, " has a non-finite coordinate (", kAxis[axis],
                                  " = ", token, ")"));
  }
  if (!number) {
    return Bad(line, absl::StrCat("vertex ", vertex, ": ", kAxis[axis], " coordinate ",
                                  Quote(token), " is not a number"));
  }
  if (!decimal) {
    return Bad(line, absl::StrCat("vertex ", vertex, ": ", kAxis[axis], " coordinate ",
                                  Quote(token), " is not a plain decimal number"));
  }
  if (std::fabs(*value) > std::numeric_limits<float>::max()) {
    return Bad(line, absl::StrCat("vertex ", vertex, ": ", kAxis[axis], " = ", token,
                                  " is beyond single precision (at most 3.4e38 in magnitude, "
                                  "the range of mesh coordinates read here)"));
  }
  return absl::OkStatus();
}

absl::Status CheckCoordinateValue(double value, int axis, absl::string_view where, long vertex) {
  if (!std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat(where, "vertex ", vertex,
                                                   " has a non-finite coordinate (", kAxis[axis],
                                                   " = ", value, ")"));
  }
  if (std::fabs(value) > std::numeric_limits<float>::max()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, "vertex ", vertex, ": ", kAxis[axis], " = ", value,
                     " is beyond single precision (at most 3.4e38 in magnitude, the range of "
                     "mesh coordinates read here)"));
  }
  return absl::OkStatus();
}

absl::Status CheckVertexLimit(long vertices, const MeshReadLimits& limits, absl::string_view fmt,
                              bool at_least) {
  if (vertices <= limits.max_vertices) return absl::OkStatus();
  return absl::ResourceExhaustedError(
      absl::StrCat("the ", fmt, " data declares ", at_least ? "at least " : "", vertices,
                   " vertices, more than the limit of ", limits.max_vertices));
}

absl::Status CheckFaceLimit(long polygons, const MeshReadLimits& limits, absl::string_view fmt) {
  if (polygons <= limits.max_faces) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat("the ", fmt, " data has at least ", polygons,
                                                   " triangle faces, more than the limit of ",
                                                   limits.max_faces));
}

absl::Status CheckCount(long count, size_t min_bytes, size_t data_bytes, absl::string_view what) {
  if (count < 0) return absl::InvalidArgumentError(absl::StrCat("negative ", what, " count"));
  if (static_cast<double>(count) * min_bytes > static_cast<double>(data_bytes)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the header declares ", count, " ", what, " but the data has only ",
                     data_bytes, " bytes: it is truncated or the header is wrong"));
  }
  return absl::OkStatus();
}

absl::StatusOr<Mesh> ReadPolygons(absl::string_view bytes, absl::string_view fmt,
                                  const MeshReadLimits& limits,
                                  absl::FunctionRef<absl::Status(PolygonSoup*)> parse) {
  if (absl::StripAsciiWhitespace(bytes).empty()) {
    return absl::InvalidArgumentError(absl::StrCat("empty ", fmt, " data: nothing to parse"));
  }
  PolygonSoup soup;
  if (absl::Status s = parse(&soup); !s.ok()) {
    if (absl::IsResourceExhausted(s)) return s;  // a limit, named by the reader
    return absl::InvalidArgumentError(absl::StrCat(fmt, " data: ", s.message()));
  }
  const long nv = soup.num_vertices();
  if (nv > limits.max_vertices) {
    return absl::ResourceExhaustedError(
        absl::StrCat("the ", fmt, " data ", soup.merged_vertices ? "has " : "declares ", nv,
                     soup.merged_vertices ? " distinct" : "", " vertices, more than the limit of ",
                     limits.max_vertices));
  }
  // Fan triangulation makes n - 2 triangles of an n-gon.
  const long triangles = static_cast<long>(soup.corners.size()) - 2 * soup.num_polygons();
  if (triangles > limits.max_faces) {
    return absl::ResourceExhaustedError(absl::StrCat("the ", fmt, " data has ", triangles,
                                                     " triangle faces, more than the limit of ",
                                                     limits.max_faces));
  }
  if (!soup.deferred.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(fmt, " data: ", soup.deferred.message()));
  }
  if (triangles > std::numeric_limits<int32_t>::max()) {
    return absl::InvalidArgumentError("too many faces for 32-bit face indices");
  }
  Mesh mesh;
  mesh.vertices = Eigen::Map<const VertexMatrix>(soup.xyz.data(), nv, 3);
  soup.xyz = {};
  mesh.faces.resize(triangles, 3);
  int32_t* out = mesh.faces.data();  // row-major: a row is one triangle
  const int32_t* c = soup.corners.data();
  for (const int32_t n : soup.sizes) {
    for (int j = 1; j + 1 < n; ++j) {
      *out++ = c[0];
      *out++ = c[j];
      *out++ = c[j + 1];
    }
    c += n;
  }
  if (mesh.num_vertices() == 0) {
    return absl::InvalidArgumentError(absl::StrCat("the ", fmt, " data has no vertices"));
  }
  if (mesh.num_faces() == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the ", fmt, " data has ", nv, " vertices but no faces (a point cloud is not a mesh)"));
  }
  if (absl::Status s = ValidateMesh(mesh); !s.ok()) return s;
  return mesh;
}

}  // namespace fuzzygeo::mesh_reader_internal
