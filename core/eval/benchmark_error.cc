#include "core/eval/benchmark_error.h"

#include <numeric>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/util/file_util.h"

namespace fuzzygeo {

absl::StatusOr<std::vector<int>> ParseSymmetryFlip(absl::string_view text, int num_landmarks,
                                                   absl::string_view name) {
  std::vector<int> flip(num_landmarks);
  std::iota(flip.begin(), flip.end(), 0);
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_no;
    std::vector<int> ids;
    for (absl::string_view tok : absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty())) {
      int k;
      if (!absl::SimpleAtoi(tok, &k) || k < 0 || k >= num_landmarks) {
        return absl::InvalidArgumentError(absl::StrCat(name, ": line ", line_no, ": '", tok,
                                                       "' is not a landmark index in 0..",
                                                       num_landmarks - 1));
      }
      ids.push_back(k);
    }
    for (size_t i = 0; i < ids.size(); ++i) flip[ids[i]] = ids[ids.size() - 1 - i];
  }
  return flip;
}

absl::StatusOr<std::vector<int>> ReadSymmetryFlip(const std::string& path, int num_landmarks) {
  absl::StatusOr<std::string> text = ReadFileBytes(path);
  if (!text.ok()) return text.status();
  return ParseSymmetryFlip(*text, num_landmarks, path);
}

std::vector<double> FractionWithin(const std::vector<double>& errors,
                                   const std::vector<double>& thresholds) {
  std::vector<double> out;
  for (double t : thresholds) {
    int n = 0;
    for (double e : errors) n += e <= t;
    out.push_back(errors.empty() ? 0.0 : static_cast<double>(n) / errors.size());
  }
  return out;
}

}  // namespace fuzzygeo
