#include "bench/bench_util.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace fuzzygeo::bench {

double MedianSeconds(const std::function<void()>& fn, int repeats, bool warmup) {
  if (warmup) fn();
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

std::string DataRoot() {
  const char* env = std::getenv("FUZZYGEO_DATA");
  return (env != nullptr && *env != '\0') ? env : FUZZYGEO_DEFAULT_DATA_DIR;
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

void Table::Print() const {
  std::vector<size_t> width(header_.size(), 0);
  for (size_t c = 0; c < header_.size(); ++c) width[c] = header_[c].size();
  for (const auto& r : rows_) {
    for (size_t c = 0; c < r.size() && c < width.size(); ++c) width[c] = std::max(width[c], r[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    std::printf("|");
    for (size_t c = 0; c < width.size(); ++c) {
      std::printf(" %-*s |", static_cast<int>(width[c]), c < cells.size() ? cells[c].c_str() : "");
    }
    std::printf("\n");
  };
  line(header_);
  std::printf("|");
  for (size_t c = 0; c < width.size(); ++c) std::printf("%s|", std::string(width[c] + 2, '-').c_str());
  std::printf("\n");
  for (const auto& r : rows_) line(r);
  std::fflush(stdout);
}

}  // namespace fuzzygeo::bench
