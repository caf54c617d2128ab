#include "core/mesh/read_off.h"

#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "core/mesh/mesh_reader_util.h"

namespace fuzzygeo {
namespace {

using mesh_reader_internal::Bad;
using mesh_reader_internal::CheckCount;
using mesh_reader_internal::CheckFaceLimit;
using mesh_reader_internal::CheckVertexLimit;
using mesh_reader_internal::IsInteger;
using mesh_reader_internal::LineTokens;
using mesh_reader_internal::ParseCoordinate;
using mesh_reader_internal::ParseInteger;
using mesh_reader_internal::PolygonSoup;
using mesh_reader_internal::Quote;

absl::Status ParseOff(absl::string_view bytes, const MeshReadLimits& limits, PolygonSoup* soup) {
  LineTokens lines(bytes, /*strip_comments=*/true);
  if (!lines.Next()) return absl::InvalidArgumentError("no OFF header");
  {
    // [ST][C][N]OFF, in this order; the dimension variants (4, n) are not surface meshes.
    absl::string_view k = lines.tokens()[0];
    absl::ConsumePrefix(&k, "ST");
    absl::ConsumePrefix(&k, "C");
    absl::ConsumePrefix(&k, "N");
    if (k != "OFF") {
      return Bad(lines.number(),
                 absl::StrCat("expected the OFF keyword (OFF, COFF, NOFF, STOFF, ...), found ",
                              Quote(lines.tokens()[0])));
    }
  }
  if (lines.tokens().size() >= 2 && lines.tokens()[1] == "BINARY") {
    return absl::InvalidArgumentError(
        "binary OFF is not supported: convert it to ASCII OFF or PLY");
  }
  // The counts follow the keyword on its line or have a line of their own.
  absl::Span<const absl::string_view> counts = lines.tokens().subspan(1);
  if (counts.empty()) {
    if (!lines.Next()) return absl::InvalidArgumentError("the OFF header has no counts line");
    counts = lines.tokens();
  }
  long num_vertices = 0, num_faces = 0;
  if (counts.size() < 2 || !IsInteger(counts[0]) || !IsInteger(counts[1]) ||
      !absl::SimpleAtoi(counts[0], &num_vertices) || !absl::SimpleAtoi(counts[1], &num_faces)) {
    return Bad(lines.number(), "expected the counts '#vertices #faces #edges'");
  }
  if (absl::Status s = CheckCount(num_vertices, 6, bytes.size(), "vertices"); !s.ok()) return s;
  if (absl::Status s = CheckCount(num_faces, 8, bytes.size(), "faces"); !s.ok()) return s;
  if (absl::Status s = CheckVertexLimit(num_vertices, limits, "OFF"); !s.ok()) return s;
  if (absl::Status s = CheckFaceLimit(num_faces, limits, "OFF"); !s.ok()) return s;

  soup->xyz.reserve(3 * static_cast<size_t>(num_vertices));
  for (long v = 0; v < num_vertices; ++v) {
    if (!lines.Next()) {
      return absl::InvalidArgumentError(absl::StrCat("the OFF header declares ", num_vertices,
                                                     " vertices but the data ends after ", v));
    }
    const absl::Span<const absl::string_view> t = lines.tokens();
    if (t.size() < 3) {
      return Bad(lines.number(),
                 absl::StrCat("vertex ", v, " has ", t.size(), " coordinates, expected 3"));
    }
    double p[3];
    for (int c = 0; c < 3; ++c) {
      if (absl::Status s = ParseCoordinate(t[c], c, lines.number(), v, &p[c]); !s.ok()) return s;
    }
    soup->AddVertex(p[0], p[1], p[2]);
  }
  soup->sizes.reserve(static_cast<size_t>(num_faces));
  soup->corners.reserve(3 * static_cast<size_t>(num_faces));
  for (long f = 0; f < num_faces; ++f) {
    if (!lines.Next()) {
      return absl::InvalidArgumentError(absl::StrCat("the OFF header declares ", num_faces,
                                                     " faces but the data ends after ", f));
    }
    const absl::Span<const absl::string_view> t = lines.tokens();
    long n;
    if (!ParseInteger(t[0], &n)) {
      return Bad(lines.number(),
                 absl::StrCat("face ", f, ": vertex count ", Quote(t[0]), " is not an integer"));
    }
    if (n < 3) {
      return Bad(lines.number(),
                 absl::StrCat("face ", f, " has ", n, " vertices; a face needs at least 3"));
    }
    if (n > static_cast<long>(t.size()) - 1) {
      return Bad(lines.number(),
                 absl::StrCat("face ", f, " declares ", n, " vertices but lists ", t.size() - 1));
    }
    // What follows the indices (a colour) is not needed.
    for (long j = 1; j <= n; ++j) {
      long idx;
      if (!ParseInteger(t[j], &idx)) {
        return Bad(lines.number(),
                   absl::StrCat("face ", f, ": vertex index ", Quote(t[j]), " is not an integer"));
      }
      if (idx < 0 || idx >= num_vertices) {
        return Bad(lines.number(),
                   absl::StrCat("face ", f, " refers to vertex ", idx,
                                ", which is out of range: the data has ", num_vertices,
                                " vertices (valid ids 0..", num_vertices - 1, ")"));
      }
      soup->corners.push_back(static_cast<int32_t>(idx));
    }
    soup->sizes.push_back(static_cast<int32_t>(n));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Mesh> ReadOff(absl::string_view bytes, const MeshReadLimits& limits) {
  return mesh_reader_internal::ReadPolygons(
      bytes, "OFF", limits, [&](PolygonSoup* soup) { return ParseOff(bytes, limits, soup); });
}

}  // namespace fuzzygeo
