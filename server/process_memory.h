// Where this process's resident memory goes, read from /proc/self/smaps and the allocator
// (glibc's mallinfo2), for GetServerStats and the load bench: an operator sizing
// --cache-bytes needs to know what comes on top of the cache.
//
//   resident = file-backed (the binary and its libraries' pages)
//            + thread stacks (each thread's stack mapping, the pages it touched)
//            + heap and other anonymous memory
//   heap: the allocator's bytes in use (the cache's values, gRPC's buffers, work in
//         flight) and the bytes it holds free (retained, not returned to the kernel).
#ifndef FUZZYGEO_SERVER_PROCESS_MEMORY_H_
#define FUZZYGEO_SERVER_PROCESS_MEMORY_H_

#include <cstdint>

namespace fuzzygeo::server {

struct ProcessMemory {
  int64_t resident_bytes = 0;       // VmRSS
  int64_t peak_resident_bytes = 0;  // VmHWM
  int64_t file_backed_bytes = 0;    // resident pages of mapped files
  int64_t thread_stack_bytes = 0;   // resident pages of thread stacks
  int64_t anonymous_bytes = 0;      // the rest of the resident pages
  int64_t threads = 0;
  int64_t allocator_in_use_bytes = 0;    // malloc'd and not freed
  int64_t allocator_free_bytes = 0;      // held by the allocator, free (resident or not)
};

// Reads the figures now (zeros where /proc is unreadable).
ProcessMemory ReadProcessMemory();

// The allocator settings the server runs with (called once at start, before threads): at
// most 2 malloc arenas, and blocks from 1 MiB up in their own mappings (returned to the
// kernel when freed, where glibc's default would let its threshold grow to 32 MiB and keep
// evicted distance fields resident). Measured by bench/load_bench (README "Load").
void ConfigureAllocator();

// Returns free heap pages to the kernel (malloc_trim); the server calls it after evictions.
void TrimAllocator();

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_PROCESS_MEMORY_H_
