#include "core/pipeline/scoring_options.h"

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace fuzzygeo {

absl::StatusOr<ScorerKind> ParseScorerKind(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "icd") return ScorerKind::kIcd;
  if (n == "gdd") return ScorerKind::kGdd;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown scorer '", name, "': expected icd or gdd"));
}

absl::string_view ScorerKindName(ScorerKind kind) {
  return kind == ScorerKind::kGdd ? "gdd" : "icd";
}

std::string ScoringOptions::CacheKey() const {
  if (scorer == ScorerKind::kGdd) {
    return absl::StrCat("gdd|", distance.CacheKey(), "|", gdd.CacheKey());
  }
  std::string key = absl::StrCat("icd|", distance.CacheKey(), "|", ic.CacheKey());
  if (hks_weight != 0) {
    absl::StrAppend(&key, absl::StrFormat("|hks=%.17g:", hks_weight), hks.CacheKey());
  }
  return key;
}

}  // namespace fuzzygeo
