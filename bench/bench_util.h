// Helpers for the table-printing benchmarks in bench/: wall-clock timing with repetitions
// (median) and the data root. Benchmarks compare methods in one process so ratios are
// meaningful on a shared, noisy machine.
#ifndef FUZZYGEO_BENCH_BENCH_UTIL_H_
#define FUZZYGEO_BENCH_BENCH_UTIL_H_

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo::bench {

// "--name=value" flags: each name with the function that takes its value (false: a bad value).
using FlagSetter = std::function<bool(const std::string& value)>;
// Every argument through its flag's setter; false after printing the first unknown or bad one
// and `help` (e.g. "see the header of x.cc").
bool ParseFlags(int argc, char** argv, const std::vector<std::pair<std::string, FlagSetter>>& flags,
                const std::string& help);
FlagSetter IntFlag(int* out);
FlagSetter Int64Flag(int64_t* out);
FlagSetter BoolFlag(bool* out);
FlagSetter StringFlag(std::string* out);
FlagSetter IntListFlag(std::vector<int>* out);              // "1,2,3"
FlagSetter IntPairFlag(std::pair<int, int>* out);           // "281,282"

// The value, or the status printed after `what` and exit(1).
template <typename T>
T OrExit(absl::StatusOr<T> v, const std::string& what) {
  if (!v.ok()) {
    std::fprintf(stderr, "%s: %s\n", what.c_str(), v.status().ToString().c_str());
    std::exit(1);
  }
  return *std::move(v);
}

// 1 -> 4 midpoint subdivision: the original vertices keep their ids (landmarks stay valid), one
// new vertex per edge (ids from #V on), the surface unchanged.
Mesh SubdivideMidpoint(const Mesh& in);

// A process's resident memory from /proc/PID/status (pid 0 = this process), in MB; -1 when
// unreadable. peak = VmHWM, the high-water mark since the process started or the last
// ResetPeakMemory.
struct ProcessMemory {
  double resident_mb = -1;
  double peak_mb = -1;
};
ProcessMemory ReadProcessMemory(pid_t pid = 0);
// Resets VmHWM to the current resident size (writes "5" to /proc/PID/clear_refs); false if the
// kernel refused.
bool ResetPeakMemory(pid_t pid = 0);

// A server binary run as a child process on 127.0.0.1 port 0: started with `args` plus
// --listen 127.0.0.1:0, ready once it printed "listening on HOST:PORT" on stdout; its stderr
// goes to log_path(). The destructor stops a server still running (SIGTERM, then waits).
class ChildServer {
 public:
  static absl::StatusOr<std::unique_ptr<ChildServer>> Start(const std::string& binary,
                                                            const std::vector<std::string>& args);
  ~ChildServer();
  ChildServer(const ChildServer&) = delete;
  ChildServer& operator=(const ChildServer&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& address() const { return address_; }
  const std::string& log_path() const { return log_path_; }
  // SIGTERM and wait: the exit code (128 + signal when killed by one).
  int Stop();

 private:
  ChildServer() = default;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string address_;
  std::string log_path_;
};

// Median wall time in seconds of `repeats` runs of fn (after one warm-up run if warmup).
double MedianSeconds(const std::function<void()>& fn, int repeats, bool warmup = true);

// $FUZZYGEO_DATA or the build's default (../shared/data).
std::string DataRoot();
bool FileExists(const std::string& path);

// Prints rows of cells as an aligned Markdown table.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void AddRow(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void Print() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace fuzzygeo::bench

#endif  // FUZZYGEO_BENCH_BENCH_UTIL_H_
