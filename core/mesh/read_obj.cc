#include "core/mesh/read_obj.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_reader_util.h"

namespace fuzzygeo {
namespace {

using mesh_reader_internal::Bad;
using mesh_reader_internal::CheckFaceLimit;
using mesh_reader_internal::CheckVertexLimit;
using mesh_reader_internal::LineTokens;
using mesh_reader_internal::ParseCoordinate;
using mesh_reader_internal::ParseInteger;
using mesh_reader_internal::PolygonSoup;
using mesh_reader_internal::Quote;

// The words of a line as a reader that knows no comments sees it (split at any
// absl::ascii_isspace character), for the checks below.
std::vector<absl::string_view> RawWords(absl::string_view line) {
  std::vector<absl::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && absl::ascii_isspace(static_cast<unsigned char>(line[i]))) ++i;
    const size_t start = i;
    while (i < line.size() && !absl::ascii_isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// A line starting (after blanks, tabs and carriage returns) with a form feed or vertical tab:
// OpenMesh's OBJ reader, which read every OBJ upload before this reader, skipped such lines.
bool StartsWithFormFeed(absl::string_view line) {
  const size_t first = line.find_first_not_of(" \t\r");
  return first != absl::string_view::npos && (line[first] == '\f' || line[first] == '\v');
}

// What `std::istream >> int` reads from the start of `word` (libstdc++, the "C" locale):
// false when it fails (no digits, or beyond int, which it reports as a failure too).
bool IostreamInt(absl::string_view word, long* value) {
  size_t end = !word.empty() && (word[0] == '+' || word[0] == '-') ? 1 : 0;
  const size_t digits = end;
  while (end < word.size() && absl::ascii_isdigit(static_cast<unsigned char>(word[end]))) ++end;
  int32_t v;
  if (end == digits || !absl::SimpleAtoi(word.substr(0, end), &v)) return false;
  *value = v;
  return true;
}

// Whether `std::istream >> float` (libstdc++, the "C" locale) succeeds at the start of `*rest`
// (after whitespace), which it then advances past what the read consumed: the longest prefix
// of the form [+-]digits[.digits][(e|E)[+-]digits] (digits before any exponent), which must
// convert completely and stay finite.
bool IostreamFloat(absl::string_view* rest) {
  size_t i = 0;
  while (i < rest->size() && absl::ascii_isspace(static_cast<unsigned char>((*rest)[i]))) ++i;
  const size_t start = i;
  if (i < rest->size() && ((*rest)[i] == '+' || (*rest)[i] == '-')) ++i;
  bool mantissa = false, point = false, exponent = false;
  while (i < rest->size()) {
    const char c = (*rest)[i];
    if (absl::ascii_isdigit(static_cast<unsigned char>(c))) {
      mantissa = true;
    } else if (c == '.' && !point && !exponent) {
      point = true;
    } else if ((c == 'e' || c == 'E') && !exponent && mantissa) {
      exponent = true;
      if (i + 1 < rest->size() && ((*rest)[i + 1] == '+' || (*rest)[i + 1] == '-')) ++i;
    } else {
      break;
    }
    ++i;
  }
  const absl::string_view number = rest->substr(start, i - start);
  *rest = rest->substr(i);
  float value;
  return !number.empty() && absl::SimpleAtof(number, &value) && std::isfinite(value);
}

// A word after a '#' on a face line, as readers that take comments only at the start of a line
// read it: `*ref` gets the 0-based vertex it adds to the face (`vertices` precede the line),
// false if it adds none. Text before a '/' adds a vertex even when it is no number (0, so -1).
bool ExtraCorner(absl::string_view word, long vertices, long* ref) {
  const size_t slash = word.find('/');
  if (slash == 0) return false;  // no vertex part
  long value = 0;
  if (!IostreamInt(slash == absl::string_view::npos ? word : word.substr(0, slash), &value)) {
    if (slash == absl::string_view::npos) return false;
    // A failed read leaves 0, or the bound of int it went past.
    const absl::string_view part = word.substr(0, slash);
    const size_t d = !part.empty() && (part[0] == '+' || part[0] == '-') ? 1 : 0;
    if (d < part.size() && absl::ascii_isdigit(static_cast<unsigned char>(part[d]))) {
      value = part[0] == '-' ? std::numeric_limits<int32_t>::min()
                             : std::numeric_limits<int32_t>::max();
    }
  }
  if (value < 0) value += vertices + 1;
  *ref = value - 1;
  return true;
}

// The defects of one "f" line that its own tokens do not show (the corners are checked, and
// `ids` holds them 0-based): a repeated vertex, and a comment that reads as other corners to
// OpenMesh's reader (it took '#' as a comment only at the start of a line, and dropped a
// corner repeated in a face: a comment naming corners of the face itself was harmless).
absl::Status CheckFaceLine(absl::string_view line, long line_number, long face, long vertices,
                           const int32_t* ids, size_t n) {
  if (n <= 16) {
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        if (ids[i] == ids[j]) {
          return Bad(line_number, absl::StrCat("face ", face, " lists vertex ", ids[i] + 1,
                                               " twice: a face's vertices must be distinct"));
        }
      }
    }
  } else {
    std::vector<int32_t> sorted(ids, ids + n);
    std::sort(sorted.begin(), sorted.end());
    const auto twice = std::adjacent_find(sorted.begin(), sorted.end());
    if (twice != sorted.end()) {
      return Bad(line_number, absl::StrCat("face ", face, " lists vertex ", *twice + 1,
                                           " twice: a face's vertices must be distinct"));
    }
  }
  if (line.find('#') == absl::string_view::npos) return absl::OkStatus();
  const std::vector<absl::string_view> words = RawWords(line);
  bool in_comment = false;
  for (size_t w = 1; w < words.size(); ++w) {
    const size_t hash = words[w].find('#');
    // A '#' inside a corner ("3#x") ends it where the corner's own digits end.
    if (!in_comment && hash != absl::string_view::npos && hash > 0) {
      in_comment = true;
      continue;
    }
    in_comment = in_comment || hash == 0;
    long ref;
    if (in_comment && ExtraCorner(words[w], vertices, &ref) &&
        std::find(ids, ids + n, ref) == ids + n) {
      return Bad(line_number, absl::StrCat("face ", face, ": the comment after its corners holds ",
                                           Quote(words[w]), ", which reads as another corner"));
    }
  }
  return absl::OkStatus();
}

// "vt u [v [w]]": OpenMesh's reader failed the whole file on a "vt" line whose first two
// numbers (comments included) it could not read as floats. (A line "vt#..." was no "vt" line
// to it.)
absl::Status CheckTexCoordLine(absl::string_view line, long line_number) {
  const size_t start = line.find("vt") + 2;
  if (start < line.size() && !absl::ascii_isspace(static_cast<unsigned char>(line[start]))) {
    return absl::OkStatus();
  }
  absl::string_view rest = line.substr(start);
  if (IostreamFloat(&rest) && IostreamFloat(&rest)) return absl::OkStatus();
  return Bad(line_number,
             "texture coordinate line 'vt' needs two numbers (u v) in single precision");
}

absl::Status ParseObj(absl::string_view bytes, const MeshReadLimits& limits, PolygonSoup* soup) {
  LineTokens lines(bytes, /*strip_comments=*/true);
  long vertices = 0;
  long faces = 0;
  struct PendingCheck {
    long line, face, index;  // index is OBJ's 1-based one
  };
  // Positive indices beyond the vertices so far refer to vertices defined later (or to none):
  // checked against the final count.
  std::vector<PendingCheck> forward;
  while (lines.Next()) {
    const absl::Span<const absl::string_view> t = lines.tokens();
    const bool skipped_by_old_readers = StartsWithFormFeed(lines.line());
    if (t[0] == "v") {
      if (t.size() < 4) {
        return Bad(lines.number(), absl::StrCat("vertex ", vertices, " has ", t.size() - 1,
                                                " coordinates, expected 3"));
      }
      double p[3];
      for (int c = 0; c < 3; ++c) {
        if (absl::Status s = ParseCoordinate(t[1 + c], c, lines.number(), vertices, &p[c]);
            !s.ok()) {
          return s;
        }
      }
      soup->AddVertex(p[0], p[1], p[2]);
      ++vertices;
      if (absl::Status s = CheckVertexLimit(vertices, limits, "OBJ", true); !s.ok()) return s;
      if (skipped_by_old_readers) {
        soup->Defer(
            Bad(lines.number(), "a 'v' line may not start with a form feed or vertical tab"));
      }
    } else if (t[0] == "f") {
      if (t.size() < 4) {
        return Bad(lines.number(), absl::StrCat("face ", faces, " has ", t.size() - 1,
                                                " vertices; a face needs at least 3"));
      }
      const size_t first = soup->corners.size();
      for (size_t j = 1; j < t.size(); ++j) {
        const absl::string_view ref = t[j].substr(0, t[j].find('/'));
        long idx;
        if (!ParseInteger(ref, &idx) || idx == 0) {
          return Bad(lines.number(), absl::StrCat("face ", faces, ": vertex reference ",
                                                  Quote(t[j]), " is not a valid OBJ index"));
        }
        // OBJ indices are 1-based; negative ones count back from the last vertex so far.
        if (idx < 0 && vertices + idx < 0) {
          return Bad(lines.number(), absl::StrCat("face ", faces, " refers to vertex ", idx,
                                                  ", which is out of range: only ", vertices,
                                                  " vertices precede it"));
        }
        if (idx > vertices) {
          forward.push_back({lines.number(), faces, idx});
          idx = std::min<long>(idx, std::numeric_limits<int32_t>::max());  // else out of range
        }
        soup->corners.push_back(static_cast<int32_t>(idx > 0 ? idx - 1 : vertices + idx));
      }
      soup->sizes.push_back(static_cast<int32_t>(t.size() - 1));
      if (soup->deferred.ok()) {
        if (skipped_by_old_readers) {
          soup->Defer(
              Bad(lines.number(), "an 'f' line may not start with a form feed or vertical tab"));
        } else {
          soup->Defer(CheckFaceLine(lines.line(), lines.number(), faces, vertices,
                                    soup->corners.data() + first, soup->corners.size() - first));
        }
      }
      ++faces;
      if (absl::Status s = CheckFaceLimit(faces, limits, "OBJ"); !s.ok()) return s;
    } else if (t[0] == "vt") {
      if (soup->deferred.ok() && !skipped_by_old_readers) {
        soup->Defer(CheckTexCoordLine(lines.line(), lines.number()));
      }
    }
    // Anything else (vn, g, o, s, usemtl, mtllib, l, p, ...) is not part of the mesh.
  }
  for (const PendingCheck& p : forward) {
    if (p.index > vertices) {
      return Bad(p.line, absl::StrCat("face ", p.face, " refers to vertex ", p.index,
                                      ", which is out of range: the data has ", vertices,
                                      " vertices (OBJ indices 1..", vertices, ")"));
    }
  }
  if (vertices == 0) return absl::InvalidArgumentError("the OBJ data has no 'v' lines");
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Mesh> ReadObj(absl::string_view bytes, const MeshReadLimits& limits) {
  return mesh_reader_internal::ReadPolygons(
      bytes, "OBJ", limits, [&](PolygonSoup* soup) { return ParseObj(bytes, limits, soup); });
}

}  // namespace fuzzygeo
