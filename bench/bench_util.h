// Helpers for the table-printing benchmarks in bench/: wall-clock timing with repetitions
// (median) and the data root. Benchmarks compare methods in one process so ratios are
// meaningful on a shared, noisy machine.
#ifndef FUZZYGEO_BENCH_BENCH_UTIL_H_
#define FUZZYGEO_BENCH_BENCH_UTIL_H_

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace fuzzygeo::bench {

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
