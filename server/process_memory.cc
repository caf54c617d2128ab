#include "server/process_memory.h"

#include <malloc.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace fuzzygeo::server {
namespace {

// "Rss:   1234 kB" -> bytes.
int64_t KilobytesField(const std::string& line) {
  std::istringstream in(line.substr(line.find(':') + 1));
  int64_t kb = 0;
  in >> kb;
  return kb * 1024;
}

}  // namespace

ProcessMemory ReadProcessMemory() {
  ProcessMemory m;
  {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("VmRSS:", 0) == 0) m.resident_bytes = KilobytesField(line);
      if (line.rfind("VmHWM:", 0) == 0) m.peak_resident_bytes = KilobytesField(line);
      if (line.rfind("Threads:", 0) == 0) m.threads = std::atoll(line.c_str() + 8);
    }
  }
  // smaps: a header line per mapping ("start-end perms offset dev inode [path]"), then its
  // fields. A thread stack is the main thread's [stack], or glibc's anonymous read-write
  // mapping of whole MiBs (the stack size) right above a small no-access guard page. The
  // no-access tails of malloc's arenas are large, so what follows them does not qualify.
  std::ifstream smaps("/proc/self/smaps");
  enum class Kind { kFile, kStack, kAnonymous } kind = Kind::kAnonymous;
  uint64_t guard_size = 0;  // the previous mapping's size if it was an anonymous guard, else 0
  for (std::string line; std::getline(smaps, line);) {
    const size_t dash = line.find('-'), space = line.find(' ');
    const bool header = dash != std::string::npos && space != std::string::npos &&
                        dash < space && line.find(':') > space;
    if (header) {
      std::istringstream in(line);
      std::string range, perms, offset, dev, inode, path;
      in >> range >> perms >> offset >> dev >> inode;
      std::getline(in, path);
      path.erase(0, path.find_first_not_of(' '));
      const uint64_t size = std::stoull(range.substr(dash + 1), nullptr, 16) -
                            std::stoull(range.substr(0, dash), nullptr, 16);
      const bool anonymous = inode == "0" && path.empty();
      if (inode != "0") {
        kind = Kind::kFile;
      } else if (path == "[stack]" ||
                 (anonymous && perms.rfind("rw", 0) == 0 && guard_size > 0 &&
                  guard_size <= (64u << 10) && size % (1u << 20) == 0)) {
        kind = Kind::kStack;
      } else {
        kind = Kind::kAnonymous;
      }
      guard_size = anonymous && perms.rfind("---", 0) == 0 ? size : 0;
      continue;
    }
    if (line.rfind("Rss:", 0) != 0) continue;
    const int64_t rss = KilobytesField(line);
    switch (kind) {
      case Kind::kFile: m.file_backed_bytes += rss; break;
      case Kind::kStack: m.thread_stack_bytes += rss; break;
      case Kind::kAnonymous: m.anonymous_bytes += rss; break;
    }
  }
  const struct mallinfo2 info = mallinfo2();
  m.allocator_in_use_bytes = static_cast<int64_t>(info.uordblks + info.hblkhd);
  m.allocator_free_bytes = static_cast<int64_t>(info.fordblks);
  return m;
}

void ConfigureAllocator() {
  // An explicit MALLOC_ARENA_MAX / MALLOC_MMAP_THRESHOLD_ in the environment wins.
  if (std::getenv("MALLOC_ARENA_MAX") == nullptr) mallopt(M_ARENA_MAX, 2);
  if (std::getenv("MALLOC_MMAP_THRESHOLD_") == nullptr) mallopt(M_MMAP_THRESHOLD, 1 << 20);
}

void TrimAllocator() { malloc_trim(0); }

}  // namespace fuzzygeo::server
