// Remembers the mesh id (content hash) of mesh files, keyed by the file's path, size, mtime and
// inode, as git's index remembers file hashes: a MESH argument given as a file is read, parsed
// and hashed (about 0.15 s for a 25k-vertex mesh) only when the file changed since the last call.
//
// Like git, it trusts the stat data: a file rewritten with the same size and mtime keeps its old
// id. The racy case git guards against (a file changed within the same clock tick as it was
// hashed) is avoided by remembering only files whose mtime is at least kRacySeconds older than
// the moment their bytes were read.
//
// The cache is one small text file (one line per file, the most recent kMaxEntries kept),
// rewritten through a temporary file and a rename, so concurrent clients can only lose each
// other's entries, never read a torn file. Failures to read or write it are ignored: it is a
// cache.
#ifndef FUZZYGEO_CLIENT_MESH_ID_CACHE_H_
#define FUZZYGEO_CLIENT_MESH_ID_CACHE_H_

#include <cstdint>
#include <ctime>
#include <optional>
#include <string>

namespace fuzzygeo::client {

// What the cache compares: the file's identity and version as stat(2) reports it.
struct FileStamp {
  std::string path;  // absolute
  int64_t size = 0;
  int64_t mtime_ns = 0;
  uint64_t inode = 0;
};

// The stamp of `path` (made absolute), or nullopt if it cannot be stat'ed.
std::optional<FileStamp> StampOf(const std::string& path);

class MeshIdCache {
 public:
  static constexpr int kMaxEntries = 1000;
  static constexpr int kRacySeconds = 2;

  // The default file: $FUZZYGEO_CACHE_DIR/mesh-ids.tsv if that variable is set (an empty value
  // turns the cache off: returns ""), else $XDG_CACHE_HOME/fuzzygeo/mesh-ids.tsv, else
  // $HOME/.cache/fuzzygeo/mesh-ids.tsv; "" if none of them is set.
  static std::string DefaultPath();

  // `path` "" disables the cache (Lookup finds nothing, Remember does nothing).
  explicit MeshIdCache(std::string path) : path_(std::move(path)) {}

  // The id remembered for exactly this stamp, if any.
  std::optional<std::string> Lookup(const FileStamp& stamp) const;

  // Remembers `id` for `stamp` unless the file's mtime is within kRacySeconds of `read_time`
  // (when its bytes were read: a later change could keep the same mtime). Replaces any older
  // entry of the same path.
  void Remember(const FileStamp& stamp, const std::string& id, std::time_t read_time) const;

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace fuzzygeo::client

#endif  // FUZZYGEO_CLIENT_MESH_ID_CACHE_H_
