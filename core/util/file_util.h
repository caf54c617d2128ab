// Small file helpers with absl::Status errors.
#ifndef FUZZYGEO_CORE_UTIL_FILE_UTIL_H_
#define FUZZYGEO_CORE_UTIL_FILE_UTIL_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace fuzzygeo {

// Whole-file read into memory. NotFound when the file cannot be opened.
absl::StatusOr<std::string> ReadFileBytes(const std::string& path);

// Writes `bytes` to `path` durably and atomically: a unique temporary file in the same folder,
// fsync, rename over `path`, fsync of the folder. A reader (or a restart after a crash) sees
// either the old file or the complete new one, never a partial file.
// Fails (Internal) when any step fails, including the fsync of the folder after the rename;
// the complete file may then be in place already.
absl::Status WriteFileAtomically(const std::string& path, absl::string_view bytes);

// fsync of a folder, making the names created, renamed or removed in it durable.
absl::Status SyncFolder(const std::string& path);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_FILE_UTIL_H_
