#include "server/array_chunks.h"

#include <algorithm>
#include <string>

namespace fuzzygeo::server {

int64_t ArrayChunkBytes(int64_t max_message_bytes) {
  return std::clamp<int64_t>(max_message_bytes / 2, 256, kArrayChunkBytes);
}

absl::Status ForEachArrayChunk(
    absl::string_view name, const void* data, int64_t bytes, int64_t chunk_bytes,
    const std::function<absl::Status(const fuzzygeo::v1::ArrayChunk&)>& emit) {
  const char* p = static_cast<const char*>(data);
  fuzzygeo::v1::ArrayChunk chunk;
  chunk.set_array(std::string(name));
  chunk.set_total_bytes(bytes);
  int64_t offset = 0;
  do {
    const int64_t n = std::min(chunk_bytes, bytes - offset);
    chunk.set_offset(offset);
    chunk.set_data(p + offset, static_cast<size_t>(n));
    if (absl::Status s = emit(chunk); !s.ok()) return s;
    offset += n;
  } while (offset < bytes);
  return absl::OkStatus();
}

}  // namespace fuzzygeo::server
