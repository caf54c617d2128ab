// Large arrays of streaming responses as ArrayChunks (proto/fuzzygeo/v1/service.proto):
// little-endian bytes in pieces of at most kArrayChunkBytes, so that no message needs more than
// gRPC's default 4 MiB receive limit.
#ifndef FUZZYGEO_SERVER_ARRAY_CHUNKS_H_
#define FUZZYGEO_SERVER_ARRAY_CHUNKS_H_

#include <bit>
#include <cstdint>
#include <functional>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "fuzzygeo/v1/service.pb.h"

namespace fuzzygeo::server {

// The wire is little-endian; the arrays are copied as they are in memory.
static_assert(std::endian::native == std::endian::little, "fuzzygeo assumes a little-endian host");

inline constexpr int64_t kArrayChunkBytes = int64_t{1} << 20;

// The chunk size for a server whose messages may be at most `max_message_bytes`: 1 MiB, or
// half the message limit if that is smaller (the rest of the message is small).
int64_t ArrayChunkBytes(int64_t max_message_bytes);

// Calls emit(chunk) for each piece of at most `chunk_bytes` of the array, in order (once, with
// no data, for an empty array); stops at the first error emit returns.
absl::Status ForEachArrayChunk(
    absl::string_view name, const void* data, int64_t bytes, int64_t chunk_bytes,
    const std::function<absl::Status(const fuzzygeo::v1::ArrayChunk&)>& emit);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_ARRAY_CHUNKS_H_
