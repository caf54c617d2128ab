#include "client/mesh_id_cache.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/mesh/mesh_hash.h"

namespace fuzzygeo::client {
namespace {

// One line: id, size, mtime_ns, inode, path, tab-separated (the path last: it may hold spaces).
struct Entry {
  std::string id;
  FileStamp stamp;
};

std::optional<Entry> ParseLine(const std::string& line) {
  std::vector<std::string> f = absl::StrSplit(line, absl::MaxSplits('\t', 4));
  if (f.size() != 5 || !IsMeshId(f[0])) return std::nullopt;
  Entry e;
  e.id = f[0];
  if (!absl::SimpleAtoi(f[1], &e.stamp.size) || !absl::SimpleAtoi(f[2], &e.stamp.mtime_ns) ||
      !absl::SimpleAtoi(f[3], &e.stamp.inode) || f[4].empty()) {
    return std::nullopt;
  }
  e.stamp.path = f[4];
  return e;
}

std::vector<Entry> ReadEntries(const std::string& path) {
  std::vector<Entry> entries;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (std::optional<Entry> e = ParseLine(line)) entries.push_back(*std::move(e));
  }
  return entries;
}

bool SameStamp(const FileStamp& a, const FileStamp& b) {
  return a.path == b.path && a.size == b.size && a.mtime_ns == b.mtime_ns && a.inode == b.inode;
}

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::string(v) : fallback;
}

}  // namespace

std::optional<FileStamp> StampOf(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  if (ec) return std::nullopt;
  struct stat st;
  if (::stat(absolute.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  FileStamp s;
  s.path = absolute.lexically_normal().string();
  s.size = st.st_size;
  s.mtime_ns = int64_t{st.st_mtim.tv_sec} * 1000000000 + st.st_mtim.tv_nsec;
  s.inode = st.st_ino;
  return s;
}

std::string MeshIdCache::DefaultPath() {
  if (const char* dir = std::getenv("FUZZYGEO_CACHE_DIR"); dir != nullptr) {
    return *dir == '\0' ? "" : absl::StrCat(dir, "/mesh-ids.tsv");
  }
  const std::string xdg = EnvOr("XDG_CACHE_HOME", "");
  if (!xdg.empty()) return absl::StrCat(xdg, "/fuzzygeo/mesh-ids.tsv");
  const std::string home = EnvOr("HOME", "");
  if (!home.empty()) return absl::StrCat(home, "/.cache/fuzzygeo/mesh-ids.tsv");
  return "";
}

std::optional<std::string> MeshIdCache::Lookup(const FileStamp& stamp) const {
  if (path_.empty()) return std::nullopt;
  for (const Entry& e : ReadEntries(path_)) {
    if (SameStamp(e.stamp, stamp)) return e.id;
  }
  return std::nullopt;
}

void MeshIdCache::Remember(const FileStamp& stamp, const std::string& id,
                           std::time_t read_time) const {
  if (path_.empty() || !IsMeshId(id) || stamp.path.find_first_of("\n\r") != std::string::npos) {
    return;
  }
  if (stamp.mtime_ns / 1000000000 + kRacySeconds > static_cast<int64_t>(read_time)) return;
  std::vector<Entry> entries = ReadEntries(path_);
  std::erase_if(entries, [&](const Entry& e) { return e.stamp.path == stamp.path; });
  entries.push_back({id, stamp});
  const size_t first =
      entries.size() > kMaxEntries ? entries.size() - static_cast<size_t>(kMaxEntries) : 0;
  std::ostringstream text;
  for (size_t i = first; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    text << e.id << '\t' << e.stamp.size << '\t' << e.stamp.mtime_ns << '\t' << e.stamp.inode
         << '\t' << e.stamp.path << '\n';
  }
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path_).parent_path(), ec);
  const std::string temp = absl::StrCat(path_, ".tmp.", ::getpid());
  {
    std::ofstream out(temp, std::ios::trunc);
    out << text.str();
    if (!out.flush()) {
      std::remove(temp.c_str());
      return;
    }
  }
  if (std::rename(temp.c_str(), path_.c_str()) != 0) std::remove(temp.c_str());
}

}  // namespace fuzzygeo::client
