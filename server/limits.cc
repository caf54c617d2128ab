#include "server/limits.h"

#include "absl/strings/str_cat.h"

namespace fuzzygeo::server {

absl::Status OverLimit(absl::string_view what, int64_t value, int64_t limit,
                       absl::string_view flag, absl::string_view hint) {
  return absl::ResourceExhaustedError(absl::StrCat(what, " = ", value,
                                                   " exceeds the server's limit of ", limit, " (",
                                                   flag, ")", hint));
}

absl::Status CheckResponseBytes(const HandlerLimits& limits, int64_t bytes,
                                absl::string_view what) {
  if (bytes <= limits.max_response_bytes) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(
      what, " would take about ", bytes, " bytes, more than the server's limit of ",
      limits.max_response_bytes, " bytes per message (--max-message-bytes)"));
}

}  // namespace fuzzygeo::server
