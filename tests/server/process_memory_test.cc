// ReadProcessMemory (server/process_memory.h) against memory this test makes resident itself:
// a heap block, a thread's stack, and the binary's own pages. No assertion is on a duration.
#include "server/process_memory.h"

#include <cstdlib>
#include <cstring>
#include <latch>
#include <thread>

#include <gtest/gtest.h>

namespace fuzzygeo::server {
namespace {

constexpr int64_t kMiB = int64_t{1} << 20;

// AddressSanitizer replaces glibc's malloc, whose statistics (mallinfo2) are then not its.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kGlibcMalloc = false;
#else
constexpr bool kGlibcMalloc = true;
#endif

TEST(ProcessMemoryTest, ThePartsAddUpToTheResidentSize) {
  const ProcessMemory m = ReadProcessMemory();
  EXPECT_GT(m.resident_bytes, 0);
  EXPECT_GE(m.peak_resident_bytes, m.resident_bytes);
  EXPECT_GT(m.file_backed_bytes, 0);  // this binary's code
  EXPECT_GT(m.thread_stack_bytes, 0);  // the main thread's [stack] at least
  EXPECT_GE(m.threads, 1);
  // smaps and status are read a moment apart: within 5% (and 4 MiB).
  const int64_t sum = m.file_backed_bytes + m.thread_stack_bytes + m.anonymous_bytes;
  EXPECT_NEAR(static_cast<double>(sum), static_cast<double>(m.resident_bytes),
              std::max(0.05 * m.resident_bytes, 4.0 * kMiB));
}

TEST(ProcessMemoryTest, AHeapBlockIsAnonymousAndInUseUntilFreed) {
  const ProcessMemory before = ReadProcessMemory();
  const size_t bytes = 96 * kMiB;
  char* block = static_cast<char*>(std::malloc(bytes));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, bytes);  // resident
  const ProcessMemory held = ReadProcessMemory();
  EXPECT_GE(held.anonymous_bytes - before.anonymous_bytes, 90 * kMiB);
  EXPECT_LT(held.thread_stack_bytes - before.thread_stack_bytes, 8 * kMiB);  // not a stack
  std::free(block);
  const ProcessMemory after = ReadProcessMemory();
  if (kGlibcMalloc) {
    EXPECT_GE(held.allocator_in_use_bytes - before.allocator_in_use_bytes, 96 * kMiB);
    EXPECT_LT(after.allocator_in_use_bytes - before.allocator_in_use_bytes, 8 * kMiB);
  }
}

TEST(ProcessMemoryTest, ATouchedThreadStackCountsAsAStack) {
  const ProcessMemory before = ReadProcessMemory();
  std::latch touched(1), measured(1);
  std::thread t([&] {
    volatile char stack[3 << 20];  // 3 MiB of the default 8 MiB stack, touched
    for (size_t i = 0; i < sizeof(stack); i += 4096) stack[i] = 1;
    touched.count_down();
    measured.wait();
    (void)stack[0];
  });
  touched.wait();
  const ProcessMemory during = ReadProcessMemory();
  measured.count_down();
  t.join();
  EXPECT_GE(during.thread_stack_bytes - before.thread_stack_bytes, 3 * kMiB - 64 * 1024);
  EXPECT_EQ(during.threads, before.threads + 1);
}

}  // namespace
}  // namespace fuzzygeo::server
