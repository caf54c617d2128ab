#include "core/ic/correspondence_scorer.h"

#include <vector>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {

absl::Status ValidateMap(absl::Span<const int> map, int source_size, int target_size,
                         absl::string_view field) {
  if (static_cast<int>(map.size()) != source_size) {
    return absl::InvalidArgumentError(absl::StrCat(field, " has ", map.size(),
                                                   " entries; a map needs one per source point (",
                                                   source_size, ")"));
  }
  std::vector<int> first(target_size, -1);
  for (int i = 0; i < source_size; ++i) {
    const int t = map[i];
    if (t < 0 || t >= target_size) {
      return absl::InvalidArgumentError(absl::StrCat(field, "[", i, "] = ", t,
                                                     " is out of range: the target has ",
                                                     target_size, " points (valid 0..",
                                                     target_size - 1, ")"));
    }
    if (first[t] >= 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, "[", first[t], "] and ", field, "[", i, "] both map to ", t,
                       ": a correspondence must be injective"));
    }
    first[t] = i;
  }
  return absl::OkStatus();
}

absl::StatusOr<double> ScoreValidatedMap(const CorrespondenceScorer& scorer,
                                         absl::Span<const int> map) {
  if (absl::Status s = ValidateMap(map, scorer.source_size(), scorer.target_size(), "map");
      !s.ok()) {
    return s;
  }
  return scorer.Score(map);
}

}  // namespace fuzzygeo
