#include "core/mesh/read_stl.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/functional/function_ref.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_reader_util.h"

namespace fuzzygeo {
namespace {

using mesh_reader_internal::Bad;
using mesh_reader_internal::CheckFaceLimit;
using mesh_reader_internal::CheckVertexLimit;
using mesh_reader_internal::kAxis;
using mesh_reader_internal::LineTokens;
using mesh_reader_internal::ParseCoordinate;
using mesh_reader_internal::PolygonSoup;
using mesh_reader_internal::Quote;

using Corner = std::array<float, 3>;

// Below this magnitude two different floats can lie within FLT_MIN of each other, where
// OpenMesh's merge tolerance (see OpenMeshMergeAgrees) stops being exact equality.
const float kTiny = std::ldexp(1.0f, -100);

bool IsBinaryStl(absl::string_view bytes) {
  if (bytes.size() < 84) return false;
  uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  return bytes.size() == 84 + 50 * static_cast<uint64_t>(n);
}

// "line 12: facet 3 " or "byte 434: facet 7 ", to start a message.
std::string FacetPlace(bool binary, long line, long facet) {
  return binary ? absl::StrCat("byte ", 84 + 50 * facet, ": facet ", facet, " ")
                : absl::StrCat("line ", line, ": facet ", facet, " ");
}

// Walks the facets, calling fn(facet, line, corners) with the 9 coordinates of each (line is
// that of its "endfacet", 0 in binary data). Errors name the line or the facet.
absl::Status ForEachFacet(absl::string_view bytes, const MeshReadLimits& limits,
                          absl::FunctionRef<absl::Status(long, long, const float*)> fn) {
  if (IsBinaryStl(bytes)) {
    uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (n == 0) return absl::InvalidArgumentError("the binary STL data has no facets");
    if (absl::Status s = CheckFaceLimit(n, limits, "STL"); !s.ok()) return s;
    for (uint32_t f = 0; f < n; ++f) {
      float c[9];
      std::memcpy(c, bytes.data() + 84 + 50 * static_cast<size_t>(f) + 12, sizeof(c));
      for (int k = 0; k < 9; ++k) {
        if (!std::isfinite(c[k])) {
          return absl::InvalidArgumentError(absl::StrCat("facet ", f, ": corner ", k / 3,
                                                         " has a non-finite coordinate (",
                                                         kAxis[k % 3], " = ", c[k], ")"));
        }
      }
      if (absl::Status s = fn(f, 0, c); !s.ok()) return s;
    }
    return absl::OkStatus();
  }
  LineTokens lines(bytes, /*strip_comments=*/false);
  if (!lines.Next() || lines.tokens()[0] != "solid") {
    return absl::InvalidArgumentError(
        "not an STL file: ASCII STL starts with 'solid', and the size does not match a binary "
        "STL (84 + 50 * facets bytes)");
  }
  int corners = -1;  // -1: outside a facet
  float c[9];
  long facets = 0;
  long corner_lines = 0;
  while (lines.Next()) {
    const absl::Span<const absl::string_view> t = lines.tokens();
    const absl::string_view k = t[0];
    if (k == "facet") {
      if (corners >= 0) return Bad(lines.number(), "'facet' inside another facet");
      corners = 0;
    } else if (k == "vertex") {
      if (corners < 0) return Bad(lines.number(), "'vertex' outside a facet");
      if (corners == 3) {
        return Bad(lines.number(), absl::StrCat("facet ", facets,
                                                " has more than 3 vertices; STL facets are "
                                                "triangles"));
      }
      if (t.size() != 4) return Bad(lines.number(), "expected 'vertex X Y Z'");
      for (int a = 0; a < 3; ++a) {
        double exact;
        if (absl::Status s = ParseCoordinate(t[1 + a], a, lines.number(), corner_lines, &exact);
            !s.ok()) {
          return s;
        }
        // Single precision, correctly rounded, as STL stores it.
        if (!absl::SimpleAtof(t[1 + a], &c[3 * corners + a])) {
          c[3 * corners + a] = static_cast<float>(exact);
        }
      }
      ++corners;
      ++corner_lines;
    } else if (k == "endfacet") {
      if (corners != 3) {
        return Bad(lines.number(), absl::StrCat("facet ", facets, " has ", std::max(corners, 0),
                                                " vertices; STL facets are triangles"));
      }
      if (absl::Status s = CheckFaceLimit(facets + 1, limits, "STL"); !s.ok()) return s;
      if (absl::Status s = fn(facets, lines.number(), c); !s.ok()) return s;
      ++facets;
      corners = -1;
    } else if (k == "endsolid") {
      break;
    } else if (k == "outer") {
      if (t.size() != 2 || t[1] != "loop") return Bad(lines.number(), "expected 'outer loop'");
      if (corners != 0) {
        return Bad(lines.number(), "'outer loop' outside a facet or after a vertex");
      }
    } else if (k == "endloop") {
      if (t.size() != 1) return Bad(lines.number(), "expected 'endloop' alone on its line");
    } else {
      return Bad(lines.number(), absl::StrCat("unexpected ", Quote(k), " in ASCII STL"));
    }
  }
  if (corners >= 0) return absl::InvalidArgumentError("the ASCII STL data ends inside a facet");
  if (facets == 0) return absl::InvalidArgumentError("the ASCII STL data has no facets");
  return absl::OkStatus();
}

// OpenMesh's STL reader merged corners with a std::map ordered by this comparison: two corners
// are one vertex when every coordinate differs by at most FLT_MIN. Away from 0 that is exact
// equality (distinct floats of magnitude >= 2^-100 differ by more than FLT_MIN, and b - FLT_MIN
// rounds back to b); nearer 0 it is no equivalence relation, and which corners merged depended
// on the map's tree. Replaying the same map operations in the same order reproduces its merge.
struct OpenMeshCornerLess {
  bool operator()(const Corner& a, const Corner& b) const {
    if (std::fabs(a[0] - b[0]) <= FLT_MIN) {
      if (std::fabs(a[1] - b[1]) <= FLT_MIN) return a[2] < b[2] - FLT_MIN;
      return a[1] < b[1] - FLT_MIN;
    }
    return a[0] < b[0] - FLT_MIN;
  }
};

// For data with coordinates below kTiny: whether OpenMesh's merge gives the same vertices and
// facets as ours (else the data is refused, as it was: OpenMesh's result disagreed with the
// strict scan that checked it).
absl::Status OpenMeshMergeAgrees(absl::string_view bytes, const MeshReadLimits& limits,
                                 const std::vector<int32_t>& ids) {
  const bool binary = IsBinaryStl(bytes);
  std::map<Corner, int32_t, OpenMeshCornerLess> merged;
  int32_t next_id = 0;
  return ForEachFacet(bytes, limits, [&](long f, long line, const float* c) -> absl::Status {
    int32_t om[3];
    for (int k = 0; k < 3; ++k) {
      const Corner p = {c[3 * k], c[3 * k + 1], c[3 * k + 2]};
      auto it = merged.find(p);
      if (it == merged.end()) {
        om[k] = next_id++;
        merged[p] = om[k];  // operator[], as OpenMesh did: it may overwrite a near neighbour
      } else {
        om[k] = it->second;
      }
    }
    if (om[0] == om[1] || om[0] == om[2] || om[1] == om[2]) {
      return absl::InvalidArgumentError(absl::StrCat(
          FacetPlace(binary, line, f),
          "has two corners within FLT_MIN (1.2e-38) of each other in every coordinate: a "
          "degenerate facet"));
    }
    for (int k = 0; k < 3; ++k) {
      if (om[k] != ids[3 * f + k]) {
        return absl::InvalidArgumentError(absl::StrCat(
            FacetPlace(binary, line, f), "corner ", k, " at (", c[3 * k], ", ", c[3 * k + 1], ", ",
            c[3 * k + 2],
            "): corners this near 0 (a coordinate below 2^-100) merge one way by their floats "
            "and another within FLT_MIN (1.2e-38) per coordinate, so the vertices cannot be "
            "merged unambiguously"));
      }
    }
    return absl::OkStatus();
  });
}

absl::Status ParseStl(absl::string_view bytes, const MeshReadLimits& limits, PolygonSoup* soup) {
  soup->merged_vertices = true;
  const bool binary = IsBinaryStl(bytes);
  // Key: the coordinates' bits, every value within FLT_MIN of 0 (-0 included) as +0.
  absl::flat_hash_map<std::array<uint32_t, 3>, int32_t> ids;
  bool tiny = false;
  absl::Status status = ForEachFacet(bytes, limits, [&](long f, long line, const float* c) {
    int32_t facet[3];
    for (int k = 0; k < 3; ++k) {
      std::array<uint32_t, 3> key;
      for (int a = 0; a < 3; ++a) {
        const float x = c[3 * k + a];
        tiny = tiny || (x != 0 && std::fabs(x) < kTiny);
        const float merged = std::fabs(x) <= FLT_MIN ? 0.0f : x;
        std::memcpy(&key[a], &merged, 4);
      }
      const auto [it, inserted] = ids.try_emplace(key, static_cast<int32_t>(ids.size()));
      if (inserted) soup->AddVertex(c[3 * k], c[3 * k + 1], c[3 * k + 2]);
      facet[k] = it->second;
      soup->corners.push_back(it->second);
    }
    soup->sizes.push_back(3);
    if (facet[0] == facet[1] || facet[0] == facet[2] || facet[1] == facet[2]) {
      soup->Defer(absl::InvalidArgumentError(
          absl::StrCat(FacetPlace(binary, line, f),
                       "has two corners at the same position: a degenerate facet")));
    }
    return CheckVertexLimit(static_cast<long>(ids.size()), limits, "STL", true);
  });
  if (!status.ok()) return status;
  if (tiny && soup->deferred.ok()) {
    soup->Defer(OpenMeshMergeAgrees(bytes, limits, soup->corners));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Mesh> ReadStl(absl::string_view bytes, const MeshReadLimits& limits) {
  return mesh_reader_internal::ReadPolygons(
      bytes, "STL", limits, [&](PolygonSoup* soup) { return ParseStl(bytes, limits, soup); });
}

}  // namespace fuzzygeo
