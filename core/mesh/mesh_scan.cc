#include "core/mesh/mesh_scan.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace fuzzygeo {
namespace {

constexpr const char* kAxis[] = {"x", "y", "z"};

absl::Status Bad(long line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("line ", line, ": ", what));
}

std::string Quote(absl::string_view token) {
  if (token.size() > 32) token = token.substr(0, 32);
  std::string out = "'";
  for (char c : token) out += absl::ascii_isprint(static_cast<unsigned char>(c)) ? c : '?';
  return out + "'";
}

// Splits text into lines (1-based numbers), dropping '#' comments when asked.
class Lines {
 public:
  Lines(absl::string_view text, bool strip_comments)
      : text_(text), strip_comments_(strip_comments) {}
  // Next line with at least one token; false at the end.
  bool Next(std::vector<absl::string_view>* tokens) {
    while (pos_ < text_.size()) {
      size_t end = text_.find('\n', pos_);
      if (end == absl::string_view::npos) end = text_.size();
      absl::string_view line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++number_;
      if (strip_comments_) {
        const size_t hash = line.find('#');
        if (hash != absl::string_view::npos) line = line.substr(0, hash);
      }
      *tokens = absl::StrSplit(line, absl::ByAnyChar(" \t\r\f\v"), absl::SkipEmpty());
      if (!tokens->empty()) return true;
    }
    return false;
  }
  long number() const { return number_; }

 private:
  absl::string_view text_;
  bool strip_comments_;
  size_t pos_ = 0;
  long number_ = 0;
};

// Whitespace tokens with line numbers (ASCII PLY bodies are token streams).
class Tokens {
 public:
  explicit Tokens(absl::string_view text) : text_(text) {}
  bool Next(absl::string_view* token) {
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
  long line() const { return line_; }

 private:
  absl::string_view text_;
  size_t pos_ = 0;
  long line_ = 1;
};

// [+-]digits: what an iostream reads completely as an integer.
bool IsInteger(absl::string_view t) {
  size_t i = !t.empty() && (t[0] == '+' || t[0] == '-') ? 1 : 0;
  if (i == t.size()) return false;
  for (; i < t.size(); ++i) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(t[i]))) return false;
  }
  return true;
}

// [+-](digits[.digits] | .digits)[(e|E)[+-]digits]: what an iostream reads completely as a
// float. (absl::SimpleAtod also takes "0x10", "inf" and "nan", on which the readers stop.)
bool IsDecimal(absl::string_view t) {
  const size_t n = t.size();
  size_t i = 0, digits = 0;
  auto digit = [&](size_t k) { return k < n && absl::ascii_isdigit(static_cast<unsigned char>(t[k])); };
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

// Checks one coordinate token; *value gets it as the reader's float (correctly rounded, like
// the iostream the reader uses), *exact as a double.
absl::Status ParseCoordinate(absl::string_view token, int axis, long line, long vertex,
                             float* value, double* exact) {
  double x;
  const bool number = absl::SimpleAtod(token, &x);
  if (number && !std::isfinite(x)) {
    return Bad(line, absl::StrCat("vertex ", vertex, " has a non-finite coordinate (",
                                  kAxis[axis], " = ", token, ")"));
  }
  if (!number) {
    return Bad(line, absl::StrCat("vertex ", vertex, ": ", kAxis[axis], " coordinate ",
                                  Quote(token), " is not a number"));
  }
  if (!IsDecimal(token)) {
    return Bad(line, absl::StrCat("vertex ", vertex, ": ", kAxis[axis], " coordinate ",
                                  Quote(token), " is not a plain decimal number"));
  }
  if (std::fabs(x) > std::numeric_limits<float>::max()) {
    return Bad(line, absl::StrCat("vertex ", vertex, ": ", kAxis[axis], " = ", token,
                                  " is beyond single precision (at most 3.4e38 in magnitude), "
                                  "which is what the mesh readers store"));
  }
  if (!absl::SimpleAtof(token, value)) *value = static_cast<float>(x);  // (not reached)
  *exact = x;
  return absl::OkStatus();
}

// Records each face into the digest and, when asked, into a flat list.
class FaceRecorder {
 public:
  explicit FaceRecorder(std::vector<long>* out) : out_(out) {}
  void Face(long size) {
    digest_.Face(size);
    corners_ += size;
    if (out_ != nullptr) out_->push_back(size);
  }
  void Vertex(long id) {
    digest_.Vertex(id);
    if (out_ != nullptr) out_->push_back(id);
  }
  // STL's merged vertices, whose coordinates are floats in the format itself.
  MeshDigest* points() { return &points_; }
  // A vertex: `as_float` as the reader stores it, `exact` as written.
  void Point(const float as_float[3], const double exact[3]) {
    points_.Point(as_float[0], as_float[1], as_float[2]);
    coordinates_.insert(coordinates_.end(), exact, exact + 3);
  }
  void Finish(DeclaredMesh* d) {
    d->has_digests = true;
    d->face_digest = digest_.value();
    d->point_digest = points_.value();
    d->coordinates = std::move(coordinates_);
    d->corners = corners_;
  }

 private:
  MeshDigest digest_;
  MeshDigest points_;
  std::vector<double> coordinates_;
  long corners_ = 0;
  std::vector<long>* out_;
};

// Checks a vertex's three coordinate tokens and records them (unless recorder is null);
// `xyz` (if given) holds them afterwards, as the reader's floats.
absl::Status ParseCoordinates(absl::Span<const absl::string_view> tokens, long line, long vertex,
                              FaceRecorder* recorder, float* xyz = nullptr) {
  float p[3];
  double exact[3];
  for (int c = 0; c < 3; ++c) {
    if (absl::Status s = ParseCoordinate(tokens[c], c, line, vertex, &p[c], &exact[c]); !s.ok()) {
      return s;
    }
  }
  if (recorder != nullptr) recorder->Point(p, exact);
  if (xyz != nullptr) std::copy(p, p + 3, xyz);
  return absl::OkStatus();
}

absl::Status CheckIndex(long value, long num_vertices, long line, long face) {
  if (value < 0 || value >= num_vertices) {
    return Bad(line, absl::StrCat("face ", face, " refers to vertex ", value,
                                  ", which is out of range: the data has ", num_vertices,
                                  " vertices (valid ids 0..", num_vertices - 1, ")"));
  }
  return absl::OkStatus();
}

// The limits of MeshReadLimits, checked while scanning so that no count beyond them costs
// memory (the scan keeps coordinates and a copy of the data). `at_least`: the count so far of
// a format without a header count (OBJ, ASCII STL). Each polygon makes at least one triangle.
absl::Status CheckVertexLimit(long vertices, const MeshReadLimits& limits, absl::string_view fmt,
                              bool at_least = false) {
  if (vertices <= limits.max_vertices) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat("the ", fmt, " data declares ",
                                                   at_least ? "at least " : "", vertices,
                                                   " vertices, more than the limit of ",
                                                   limits.max_vertices));
}

absl::Status CheckFaceLimit(long polygons, const MeshReadLimits& limits, absl::string_view fmt) {
  if (polygons <= limits.max_faces) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat("the ", fmt, " data has at least ", polygons,
                                                   " triangle faces, more than the limit of ",
                                                   limits.max_faces));
}

// A count from a header must be possible at all given the data size (each record takes at
// least `min_bytes`): this is what keeps a corrupt header from reserving gigabytes.
absl::Status CheckCount(long count, size_t min_bytes, size_t data_bytes, absl::string_view what) {
  if (count < 0) return absl::InvalidArgumentError(absl::StrCat("negative ", what, " count"));
  if (static_cast<double>(count) * min_bytes > static_cast<double>(data_bytes)) {
    return absl::InvalidArgumentError(absl::StrCat("the header declares ", count, " ", what,
                                                   " but the data has only ", data_bytes,
                                                   " bytes: it is truncated or the header is wrong"));
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------- OFF

absl::StatusOr<DeclaredMesh> ScanOff(absl::string_view bytes, std::vector<long>* faces,
                                     const MeshReadLimits& limits) {
  Lines lines(bytes, /*strip_comments=*/true);
  std::vector<absl::string_view> t;
  if (!lines.Next(&t)) return absl::InvalidArgumentError("no OFF header");
  const absl::string_view keyword = t[0];
  // [ST][C][N]OFF, in this order (OpenMesh's reader); the dimension variants (4, n) are not
  // surface meshes we read.
  {
    absl::string_view k = keyword;
    absl::ConsumePrefix(&k, "ST");
    absl::ConsumePrefix(&k, "C");
    absl::ConsumePrefix(&k, "N");
    if (k != "OFF") {
      return Bad(lines.number(),
                 absl::StrCat("expected the OFF keyword (OFF, COFF, NOFF, STOFF, ...), found ",
                              Quote(keyword)));
    }
  }
  DeclaredMesh d;
  if (t.size() >= 2 && t[1] == "BINARY") {
    return absl::InvalidArgumentError("binary OFF is not supported: convert it to ASCII OFF or PLY");
  }
  std::vector<absl::string_view> counts(t.begin() + 1, t.end());
  if (counts.empty()) {
    if (!lines.Next(&t)) return absl::InvalidArgumentError("the OFF header has no counts line");
    counts = t;
  }
  if (counts.size() < 2 || !IsInteger(counts[0]) || !IsInteger(counts[1]) ||
      !absl::SimpleAtoi(counts[0], &d.vertices) || !absl::SimpleAtoi(counts[1], &d.faces)) {
    return Bad(lines.number(), "expected the counts '#vertices #faces #edges'");
  }
  if (absl::Status s = CheckCount(d.vertices, 6, bytes.size(), "vertices"); !s.ok()) return s;
  if (absl::Status s = CheckCount(d.faces, 8, bytes.size(), "faces"); !s.ok()) return s;
  if (absl::Status s = CheckVertexLimit(d.vertices, limits, "OFF"); !s.ok()) return s;
  if (absl::Status s = CheckFaceLimit(d.faces, limits, "OFF"); !s.ok()) return s;
  FaceRecorder recorder(faces);
  std::string& out = d.reader_input;
  out.reserve(bytes.size());
  absl::StrAppend(&out, "OFF\n", d.vertices, " ", d.faces, " 0\n");
  for (long v = 0; v < d.vertices; ++v) {
    if (!lines.Next(&t)) {
      return absl::InvalidArgumentError(absl::StrCat("the OFF header declares ", d.vertices,
                                                     " vertices but the data ends after ", v));
    }
    if (t.size() < 3) {
      return Bad(lines.number(), absl::StrCat("vertex ", v, " has ", t.size(),
                                              " coordinates, expected 3"));
    }
    if (absl::Status s = ParseCoordinates(t, lines.number(), v, &recorder); !s.ok()) {
      return s;
    }
    absl::StrAppend(&out, t[0], " ", t[1], " ", t[2], "\n");
  }
  for (long f = 0; f < d.faces; ++f) {
    if (!lines.Next(&t)) {
      return absl::InvalidArgumentError(absl::StrCat("the OFF header declares ", d.faces,
                                                     " faces but the data ends after ", f));
    }
    long n;
    if (!IsInteger(t[0]) || !absl::SimpleAtoi(t[0], &n)) {
      return Bad(lines.number(), absl::StrCat("face ", f, ": vertex count ", Quote(t[0]),
                                              " is not an integer"));
    }
    if (n < 3) {
      return Bad(lines.number(), absl::StrCat("face ", f, " has ", n,
                                              " vertices; a face needs at least 3"));
    }
    if (n > static_cast<long>(t.size()) - 1) {
      return Bad(lines.number(), absl::StrCat("face ", f, " declares ", n, " vertices but lists ",
                                              t.size() - 1));
    }
    recorder.Face(n);
    absl::StrAppend(&out, t[0]);
    for (long j = 1; j <= n; ++j) {
      long idx;
      if (!IsInteger(t[j]) || !absl::SimpleAtoi(t[j], &idx)) {
        return Bad(lines.number(), absl::StrCat("face ", f, ": vertex index ", Quote(t[j]),
                                                " is not an integer"));
      }
      if (absl::Status s = CheckIndex(idx, d.vertices, lines.number(), f); !s.ok()) return s;
      recorder.Vertex(idx);
      absl::StrAppend(&out, " ", t[j]);
    }
    out += '\n';  // what follows the indices (a colour) is not needed
  }
  recorder.Finish(&d);
  return d;
}

// ---------------------------------------------------------------------------------- OBJ

absl::StatusOr<DeclaredMesh> ScanObj(absl::string_view bytes, std::vector<long>* faces,
                                     const MeshReadLimits& limits) {
  Lines lines(bytes, /*strip_comments=*/true);
  std::vector<absl::string_view> t;
  DeclaredMesh d;
  FaceRecorder recorder(faces);
  std::vector<size_t> mtllib;  // offsets of "mtllib" keywords
  struct PendingCheck {
    long line, face, index;  // index is OBJ's 1-based one
  };
  // Positive indices may refer to vertices defined later: checked against the final count.
  std::vector<PendingCheck> forward;
  while (lines.Next(&t)) {
    if (t[0] == "v") {
      if (t.size() < 4) {
        return Bad(lines.number(), absl::StrCat("vertex ", d.vertices, " has ", t.size() - 1,
                                                " coordinates, expected 3"));
      }
      if (absl::Status s = ParseCoordinates(absl::MakeSpan(t).subspan(1), lines.number(),
                                            d.vertices, &recorder);
          !s.ok()) {
        return s;
      }
      ++d.vertices;
      if (absl::Status s = CheckVertexLimit(d.vertices, limits, "OBJ", true); !s.ok()) return s;
    } else if (t[0] == "mtllib") {
      mtllib.push_back(static_cast<size_t>(t[0].data() - bytes.data()));
    } else if (t[0] == "f") {
      if (t.size() < 4) {
        return Bad(lines.number(), absl::StrCat("face ", d.faces, " has ", t.size() - 1,
                                                " vertices; a face needs at least 3"));
      }
      recorder.Face(static_cast<long>(t.size()) - 1);
      for (size_t j = 1; j < t.size(); ++j) {
        const absl::string_view ref = t[j].substr(0, t[j].find('/'));
        long idx;
        if (!IsInteger(ref) || !absl::SimpleAtoi(ref, &idx) || idx == 0) {
          return Bad(lines.number(), absl::StrCat("face ", d.faces, ": vertex reference ",
                                                  Quote(t[j]), " is not a valid OBJ index"));
        }
        // OBJ indices are 1-based; negative ones count back from the last vertex so far.
        if (idx < 0 && d.vertices + idx < 0) {
          return Bad(lines.number(), absl::StrCat("face ", d.faces, " refers to vertex ", idx,
                                                  ", which is out of range: only ", d.vertices,
                                                  " vertices precede it"));
        }
        if (idx > 0) forward.push_back({lines.number(), d.faces, idx});
        recorder.Vertex(idx > 0 ? idx - 1 : d.vertices + idx);
      }
      ++d.faces;
      if (absl::Status s = CheckFaceLimit(d.faces, limits, "OBJ"); !s.ok()) return s;
    }
  }
  for (const PendingCheck& p : forward) {
    if (p.index > d.vertices) {
      return Bad(p.line, absl::StrCat("face ", p.face, " refers to vertex ", p.index,
                                      ", which is out of range: the data has ", d.vertices,
                                      " vertices (OBJ indices 1..", d.vertices, ")"));
    }
  }
  if (d.vertices == 0) return absl::InvalidArgumentError("the OBJ data has no 'v' lines");
  recorder.Finish(&d);
  if (!mtllib.empty()) {
    d.reader_input = std::string(bytes);
    for (size_t at : mtllib) d.reader_input[at] = '#';
  }
  return d;
}

// ---------------------------------------------------------------------------------- PLY

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(absl::string_view name, PlyType* type) {
  static const struct {
    const char* name;
    PlyType type;
  } kTypes[] = {{"char", PlyType::kInt8},    {"int8", PlyType::kInt8},
                {"uchar", PlyType::kUint8},  {"uint8", PlyType::kUint8},
                {"short", PlyType::kInt16},  {"int16", PlyType::kInt16},
                {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},
                {"int", PlyType::kInt32},    {"int32", PlyType::kInt32},
                {"uint", PlyType::kUint32},  {"uint32", PlyType::kUint32},
                {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32},
                {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};
  for (const auto& t : kTypes) {
    if (name == t.name) {
      *type = t.type;
      return true;
    }
  }
  return false;
}

size_t PlySize(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string header_line;  // "property float x", single spaces
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> properties;
};

// Reads one binary value as double; false if out of data.
class BinaryCursor {
 public:
  BinaryCursor(absl::string_view data, bool big_endian) : data_(data), big_endian_(big_endian) {}
  bool Read(PlyType type, double* out) {
    const size_t n = PlySize(type);
    if (pos_ + n > data_.size()) return false;
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    if (big_endian_) std::reverse(b, b + n);
    pos_ += n;
    switch (type) {
      case PlyType::kInt8: *out = static_cast<int8_t>(b[0]); break;
      case PlyType::kUint8: *out = b[0]; break;
      case PlyType::kInt16: { int16_t v; std::memcpy(&v, b, 2); *out = v; break; }
      case PlyType::kUint16: { uint16_t v; std::memcpy(&v, b, 2); *out = v; break; }
      case PlyType::kInt32: { int32_t v; std::memcpy(&v, b, 4); *out = v; break; }
      case PlyType::kUint32: { uint32_t v; std::memcpy(&v, b, 4); *out = v; break; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, b, 4); *out = v; break; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, b, 8); *out = v; break; }
    }
    return true;
  }
  size_t offset() const { return pos_; }

 private:
  absl::string_view data_;
  bool big_endian_;
  size_t pos_ = 0;
};

bool IsIntegerType(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

absl::StatusOr<DeclaredMesh> ScanPly(absl::string_view bytes, std::vector<long>* faces,
                                     const MeshReadLimits& limits) {
  if (!absl::StartsWith(bytes, "ply")) {
    return absl::InvalidArgumentError(
        "not a PLY file: it must start with 'ply' and have an 'end_header' line");
  }
  // The header, line by line. OpenMesh reads it as a token stream instead (an "obj_info" line
  // is keywords to it, and it loops for ever when no token is exactly "end_header"), so it
  // gets a canonical copy: the same elements and properties, no comments.
  Lines header(bytes, /*strip_comments=*/false);
  std::vector<absl::string_view> t;
  std::string format;
  std::vector<PlyElement> elements;
  std::string canonical = "ply\n";
  size_t body = absl::string_view::npos;
  while (header.Next(&t)) {
    if (header.number() == 1) {
      if (t.size() != 1 || t[0] != "ply") return Bad(1, "expected 'ply' alone on the first line");
      continue;
    }
    if (t[0] == "end_header") {
      if (t.size() != 1) return Bad(header.number(), "expected 'end_header' alone on its line");
      const size_t nl = bytes.find('\n', static_cast<size_t>(t[0].data() - bytes.data()));
      body = nl == absl::string_view::npos ? bytes.size() : nl + 1;
      break;
    }
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format") {
      double version;
      if (t.size() != 3 || !IsDecimal(t[2]) || !absl::SimpleAtod(t[2], &version)) {
        return Bad(header.number(), "expected 'format ascii|binary_little_endian|"
                                    "binary_big_endian VERSION'");
      }
      format = std::string(t[1]);
      absl::StrAppend(&canonical, "format ", format, " 1.0\n");
    } else if (t[0] == "element") {
      PlyElement e;
      if (t.size() != 3 || !IsInteger(t[2]) || !absl::SimpleAtoi(t[2], &e.count)) {
        return Bad(header.number(), "expected 'element NAME COUNT'");
      }
      e.name = std::string(t[1]);
      elements.push_back(std::move(e));
    } else if (t[0] == "property") {
      if (elements.empty()) return Bad(header.number(), "'property' before any 'element'");
      PlyProperty p;
      if (t.size() == 5 && t[1] == "list") {
        p.is_list = true;
        if (!ParsePlyType(t[2], &p.count_type) || !ParsePlyType(t[3], &p.type)) {
          return Bad(header.number(), absl::StrCat("unknown list type in ", Quote(t[2]), " ",
                                                   Quote(t[3])));
        }
        p.name = std::string(t[4]);
      } else if (t.size() == 3) {
        if (!ParsePlyType(t[1], &p.type)) {
          return Bad(header.number(), absl::StrCat("unknown property type ", Quote(t[1])));
        }
        p.name = std::string(t[2]);
      } else {
        return Bad(header.number(), "expected 'property TYPE NAME' or 'property list T T NAME'");
      }
      p.header_line = absl::StrJoin(t, " ");
      elements.back().properties.push_back(std::move(p));
    } else {
      return Bad(header.number(),
                 absl::StrCat("unknown PLY header keyword ", Quote(t[0]),
                              " (header lines are format, element, property, comment, obj_info "
                              "and a last 'end_header' line)"));
    }
  }
  if (body == absl::string_view::npos) {
    return absl::InvalidArgumentError(
        "not a PLY file: it must start with 'ply' and have an 'end_header' line");
  }
  const size_t body_bytes = bytes.size() - body;
  for (const PlyElement& e : elements) {
    if (absl::Status s = CheckCount(e.count, 1, body_bytes, absl::StrCat("'", e.name, "' records"));
        !s.ok()) {
      return s;
    }
    absl::StrAppend(&canonical, "element ", e.name, " ", e.count, "\n");
    for (const PlyProperty& p : e.properties) absl::StrAppend(&canonical, p.header_line, "\n");
  }
  canonical += "end_header\n";
  const bool ascii = format == "ascii";
  const bool big = format == "binary_big_endian";
  if (!ascii && !big && format != "binary_little_endian") {
    return absl::InvalidArgumentError(absl::StrCat(
        "unknown PLY format ", Quote(format),
        ": expected ascii, binary_little_endian or binary_big_endian"));
  }
  DeclaredMesh d;
  d.binary = !ascii;
  const PlyElement* vertex = nullptr;
  const PlyElement* face = nullptr;
  for (const auto& e : elements) {
    if (e.name == "vertex") vertex = &e;
    if (e.name == "face") face = &e;
  }
  if (vertex == nullptr) return absl::InvalidArgumentError("the PLY header has no vertex element");
  if (absl::Status s = CheckVertexLimit(vertex->count, limits, "PLY"); !s.ok()) return s;
  if (face != nullptr) {
    if (absl::Status s = CheckFaceLimit(face->count, limits, "PLY"); !s.ok()) return s;
  }
  int axis_property[3] = {-1, -1, -1};
  for (size_t i = 0; i < vertex->properties.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (vertex->properties[i].name == kAxis[c] && !vertex->properties[i].is_list) {
        axis_property[c] = static_cast<int>(i);
      }
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (axis_property[c] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("the PLY vertex element has no '", kAxis[c], "' property"));
    }
  }
  int index_property = -1;
  if (face != nullptr) {
    for (size_t i = 0; i < face->properties.size(); ++i) {
      const auto& p = face->properties[i];
      if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        index_property = static_cast<int>(i);
      }
    }
    if (index_property < 0) {
      return absl::InvalidArgumentError(
          "the PLY face element has no 'vertex_indices' list property");
    }
  }
  d.vertices = vertex->count;
  d.faces = face == nullptr ? 0 : face->count;

  Tokens tokens(bytes.substr(body));
  BinaryCursor cursor(bytes.substr(body), big);
  FaceRecorder recorder(faces);
  const long first_line = header.number() + 1;
  auto where = [&]() {
    return ascii ? absl::StrCat("line ", first_line + tokens.line() - 1, ": ")
                 : absl::StrCat("byte ", body + cursor.offset(), ": ");
  };
  // Reads the next value of the body; InvalidArgument at the end of the data.
  absl::string_view tok;  // the last ASCII token read
  auto next = [&](PlyType type, const PlyElement& e, long record, double* out) -> absl::Status {
    if (ascii) {
      if (!tokens.Next(&tok)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "the PLY header declares ", e.count, " ", e.name, " records but the data ends in ",
            e.name, " ", record));
      }
      if (!absl::SimpleAtod(tok, out)) {
        return absl::InvalidArgumentError(absl::StrCat(where(), e.name, " ", record, ": ",
                                                       Quote(tok), " is not a number"));
      }
      // Non-finite values are refused with their own message below.
      if (std::isfinite(*out) && !(IsIntegerType(type) ? IsInteger(tok) : IsDecimal(tok))) {
        return absl::InvalidArgumentError(absl::StrCat(
            where(), e.name, " ", record, ": ", Quote(tok), " is not a plain ",
            IsIntegerType(type) ? "integer, as its property type says" : "decimal number"));
      }
      return absl::OkStatus();
    }
    if (!cursor.Read(type, out)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the PLY header declares ", e.count, " ", e.name, " records but the data ends in ",
          e.name, " ", record));
    }
    return absl::OkStatus();
  };
  for (const PlyElement& e : elements) {
    for (long r = 0; r < e.count; ++r) {
      float point[3] = {0, 0, 0};
      double exact[3] = {0, 0, 0};
      for (size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        double value;
        if (!p.is_list) {
          if (absl::Status s = next(p.type, e, r, &value); !s.ok()) return s;
          if (&e == vertex) {
            for (int c = 0; c < 3; ++c) {
              if (axis_property[c] != static_cast<int>(pi)) continue;
              // As the reader stores it: an ASCII token parsed as a float, a binary value
              // converted to float.
              if (!ascii || !absl::SimpleAtof(tok, &point[c])) point[c] = static_cast<float>(value);
              exact[c] = value;
              if (!std::isfinite(value)) {
                return absl::InvalidArgumentError(
                    absl::StrCat(where(), "vertex ", r, " has a non-finite coordinate (",
                                 kAxis[c], " = ", value, ")"));
              }
              if (std::fabs(value) > std::numeric_limits<float>::max()) {
                return absl::InvalidArgumentError(absl::StrCat(
                    where(), "vertex ", r, ": ", kAxis[c], " = ", value,
                    " is beyond single precision (at most 3.4e38 in magnitude), which is what "
                    "the mesh readers store"));
              }
            }
          }
          continue;
        }
        double count;
        if (absl::Status s = next(p.count_type, e, r, &count); !s.ok()) return s;
        const bool indices = &e == face && static_cast<int>(pi) == index_property;
        if (count < 0 || count != std::floor(count) ||
            count * PlySize(p.type) > static_cast<double>(body_bytes)) {
          return absl::InvalidArgumentError(
              absl::StrCat(where(), e.name, " ", r, ": invalid list length ", count));
        }
        if (indices && count < 3) {
          return absl::InvalidArgumentError(absl::StrCat(
              where(), "face ", r, " has ", count, " vertices; a face needs at least 3"));
        }
        if (indices) recorder.Face(static_cast<long>(count));
        for (long k = 0; k < static_cast<long>(count); ++k) {
          if (absl::Status s = next(p.type, e, r, &value); !s.ok()) return s;
          if (indices && (value < 0 || value >= d.vertices || value != std::floor(value))) {
            return absl::InvalidArgumentError(absl::StrCat(
                where(), "face ", r, " refers to vertex ", value,
                ", which is out of range: the data has ", d.vertices, " vertices (valid ids 0..",
                d.vertices - 1, ")"));
          }
          if (indices) recorder.Vertex(static_cast<long>(value));
        }
      }
      if (&e == vertex) recorder.Point(point, exact);
    }
  }
  recorder.Finish(&d);
  d.reader_input = canonical + std::string(bytes.substr(body));
  return d;
}

// ---------------------------------------------------------------------------------- STL

bool IsBinaryStl(absl::string_view bytes) {
  if (bytes.size() < 84) return false;
  uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  return bytes.size() == 84 + 50 * static_cast<uint64_t>(n);
}

// STL has no shared vertices: the reader merges corners at the same position (OpenMesh compares
// the floats, so -0 and +0 are one vertex), numbering them in order of first appearance and
// keeping the first corner's coordinates. This does the same, for the digests.
class StlCorners {
 public:
  explicit StlCorners(FaceRecorder* recorder) : recorder_(recorder) {}
  void Facet(const float* c) {  // 9 floats: 3 corners
    recorder_->Face(3);
    for (int k = 0; k < 3; ++k) {
      std::array<uint32_t, 3> key;
      for (int a = 0; a < 3; ++a) {
        // OpenMesh merges corners within FLT_MIN of each other: -0, +0 and every value that
        // small are one position.
        const float x = std::fabs(c[3 * k + a]) <= FLT_MIN ? 0.0f : c[3 * k + a];
        std::memcpy(&key[a], &x, 4);
      }
      const auto [it, inserted] = ids_.try_emplace(key, static_cast<long>(ids_.size()));
      if (inserted) recorder_->points()->Point(c[3 * k], c[3 * k + 1], c[3 * k + 2]);
      recorder_->Vertex(it->second);
    }
  }
  long vertices() const { return static_cast<long>(ids_.size()); }

 private:
  FaceRecorder* recorder_;
  absl::flat_hash_map<std::array<uint32_t, 3>, long> ids_;
};

absl::StatusOr<DeclaredMesh> ScanStl(absl::string_view bytes, std::vector<long>* faces,
                                     const MeshReadLimits& limits) {
  DeclaredMesh d;
  FaceRecorder recorder(faces);
  StlCorners corners_of(&recorder);
  if (IsBinaryStl(bytes)) {
    d.binary = true;
    uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (n == 0) return absl::InvalidArgumentError("the binary STL data has no facets");
    if (absl::Status s = CheckFaceLimit(n, limits, "STL"); !s.ok()) return s;
    for (uint32_t f = 0; f < n; ++f) {
      float c[9];
      std::memcpy(c, bytes.data() + 84 + 50 * static_cast<size_t>(f) + 12, sizeof(c));
      for (int k = 0; k < 9; ++k) {
        if (!std::isfinite(c[k])) {
          return absl::InvalidArgumentError(absl::StrCat(
              "facet ", f, ": corner ", k / 3, " has a non-finite coordinate (", kAxis[k % 3],
              " = ", c[k], ")"));
        }
      }
      corners_of.Facet(c);
      if (absl::Status s = CheckVertexLimit(corners_of.vertices(), limits, "STL", true); !s.ok()) {
        return s;
      }
    }
    d.faces = n;
    d.vertices = corners_of.vertices();
    recorder.Finish(&d);
    return d;
  }
  Lines lines(bytes, /*strip_comments=*/false);
  std::vector<absl::string_view> t;
  if (!lines.Next(&t) || t[0] != "solid") {
    return absl::InvalidArgumentError(
        "not an STL file: ASCII STL starts with 'solid', and the size does not match a binary "
        "STL (84 + 50 * facets bytes)");
  }
  // OpenMesh's ASCII STL reader takes the three lines after any line starting with "outer"
  // as the corners, whatever they hold (a line it cannot parse left the corner uninitialised),
  // and knows no blank lines inside a facet: it reads a canonical copy of what was checked.
  std::string& out = d.reader_input;
  out.reserve(bytes.size());
  out += "solid fuzzygeo\n";
  int corners = -1;  // -1: outside a facet
  float c[9];
  long corner_lines = 0;
  while (lines.Next(&t)) {
    const absl::string_view k = t[0];
    if (k == "facet") {
      if (corners >= 0) return Bad(lines.number(), "'facet' inside another facet");
      corners = 0;
      out += "facet normal 0 0 0\nouter loop\n";
    } else if (k == "vertex") {
      if (corners < 0) return Bad(lines.number(), "'vertex' outside a facet");
      if (corners == 3) {
        return Bad(lines.number(), absl::StrCat("facet ", d.faces,
                                                " has more than 3 vertices; STL facets are "
                                                "triangles"));
      }
      if (t.size() != 4) return Bad(lines.number(), "expected 'vertex X Y Z'");
      if (absl::Status s = ParseCoordinates(absl::MakeSpan(t).subspan(1), lines.number(),
                                            corner_lines, /*recorder=*/nullptr, c + 3 * corners);
          !s.ok()) {
        return s;
      }
      absl::StrAppend(&out, "vertex ", t[1], " ", t[2], " ", t[3], "\n");
      ++corners;
      ++corner_lines;
    } else if (k == "endfacet") {
      if (corners != 3) {
        return Bad(lines.number(), absl::StrCat("facet ", d.faces, " has ", std::max(corners, 0),
                                                " vertices; STL facets are triangles"));
      }
      corners_of.Facet(c);
      out += "endloop\nendfacet\n";
      ++d.faces;
      if (absl::Status s = CheckFaceLimit(d.faces, limits, "STL"); !s.ok()) return s;
      if (absl::Status s = CheckVertexLimit(corners_of.vertices(), limits, "STL", true); !s.ok()) {
        return s;
      }
      corners = -1;
    } else if (k == "endsolid") {
      break;
    } else if (k == "outer") {
      if (t.size() != 2 || t[1] != "loop") return Bad(lines.number(), "expected 'outer loop'");
      if (corners != 0) return Bad(lines.number(), "'outer loop' outside a facet or after a vertex");
    } else if (k == "endloop") {
      if (t.size() != 1) return Bad(lines.number(), "expected 'endloop' alone on its line");
    } else {
      return Bad(lines.number(), absl::StrCat("unexpected ", Quote(k), " in ASCII STL"));
    }
  }
  if (corners >= 0) return absl::InvalidArgumentError("the ASCII STL data ends inside a facet");
  if (d.faces == 0) return absl::InvalidArgumentError("the ASCII STL data has no facets");
  out += "endsolid fuzzygeo\n";
  d.vertices = corners_of.vertices();
  recorder.Finish(&d);
  return d;
}

}  // namespace

absl::StatusOr<DeclaredMesh> ScanMeshBytes(absl::string_view bytes, MeshFormat format,
                                           std::vector<long>* faces,
                                           const MeshReadLimits& limits) {
  switch (format) {
    case MeshFormat::kOff: return ScanOff(bytes, faces, limits);
    case MeshFormat::kObj: return ScanObj(bytes, faces, limits);
    case MeshFormat::kPly: return ScanPly(bytes, faces, limits);
    case MeshFormat::kStl: return ScanStl(bytes, faces, limits);
  }
  return absl::InvalidArgumentError("unknown mesh format");
}

}  // namespace fuzzygeo
