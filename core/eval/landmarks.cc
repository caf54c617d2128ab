#include "core/eval/landmarks.h"

#include <cmath>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/util/file_util.h"

namespace fuzzygeo {

absl::StatusOr<std::vector<VertexId>> ParseLandmarkVertexIds(absl::string_view text,
                                                             absl::string_view name) {
  std::vector<VertexId> ids;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    std::vector<absl::string_view> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (fields.empty()) continue;
    auto bad = [&](absl::string_view why) {
      return absl::InvalidArgumentError(absl::StrCat(name, ":", line_number, ": \"",
                                                     absl::StripAsciiWhitespace(line), "\" ",
                                                     why, " (expected \"vertex_id x y z\")"));
    };
    if (fields.size() != 4) return bad(absl::StrCat("has ", fields.size(), " fields"));
    int64_t id;
    if (!absl::SimpleAtoi(fields[0], &id) || id < 0 || id > INT32_MAX) {
      return bad("does not start with a non-negative integer vertex id");
    }
    for (int c = 1; c < 4; ++c) {
      double x;
      if (!absl::SimpleAtod(fields[c], &x) || !std::isfinite(x)) {
        return bad(absl::StrCat("has a coordinate that is not a finite number: ", fields[c]));
      }
    }
    ids.push_back(static_cast<VertexId>(id));
  }
  return ids;
}

absl::StatusOr<std::vector<VertexId>> ReadLandmarkVertexIds(const std::string& path) {
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  return ParseLandmarkVertexIds(*bytes, path);
}

absl::StatusOr<std::vector<VertexId>> SelectLandmarks(absl::Span<const VertexId> landmarks,
                                                      absl::Span<const int> rows) {
  std::vector<VertexId> out;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i] < 0 || rows[i] >= static_cast<int>(landmarks.size())) {
      return absl::InvalidArgumentError(absl::StrCat("rows[", i, "] = ", rows[i],
                                                     " is out of range: there are ",
                                                     landmarks.size(), " landmarks"));
    }
    out.push_back(landmarks[rows[i]]);
  }
  return out;
}

}  // namespace fuzzygeo
