#include "server/mesh_store.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "core/mesh/mesh_hash.h"
#include "core/util/file_util.h"
#include "server/postgres_mesh_store.h"

namespace fuzzygeo::server {
namespace {

constexpr char kObjectMagic[] = "FGSTORE1\n";
constexpr size_t kObjectMagicSize = sizeof(kObjectMagic) - 1;

std::string ErrnoText() { return std::strerror(errno); }

// Creates a folder if missing. A folder just created is only durable once its parent is
// synced: without that, a power loss after an acknowledged upload into a new objects/<xx>/
// folder could lose the folder, and the object with it, although the object file itself and
// its rename were synced. Serialised, so that a concurrent upload into the same new folder
// (which sees EEXIST) cannot go on before the creator's sync is done.
absl::Status MakeDir(const std::string& path) {
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  // On EEXIST the parent is synced again: the creator's sync may have failed.
  if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
    return absl::InternalError(absl::StrCat("cannot create folder '", path, "': ", ErrnoText()));
  }
  const size_t slash = path.find_last_of('/');
  return SyncFolder(slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash));
}

}  // namespace

std::string EncodeStoredHeader(const StoredMeshInfo& info) {
  const MeshStats& s = info.stats;
  std::string h = absl::StrCat("name ", absl::CEscape(info.name), "\ncreated ",
                               info.created_unix_ms, "\n");
  absl::StrAppend(&h, "vertices ", s.num_vertices, "\nfaces ", s.num_faces, "\nedges ",
                  s.num_edges, "\ncomponents ", s.num_components, "\ngenus ", s.genus,
                  "\ndegenerate ", s.num_degenerate_faces, "\nboundary_loops ",
                  s.num_boundary_loops, "\nnonmanifold_edges ", s.num_nonmanifold_edges,
                  "\nisolated ", s.num_isolated_vertices, "\n");
  absl::StrAppendFormat(&h, "area %.17g\nmean_edge %.17g\nbbox %.17g %.17g %.17g %.17g %.17g %.17g\n",
                        s.surface_area, s.mean_edge_length, s.bbox_min[0], s.bbox_min[1],
                        s.bbox_min[2], s.bbox_max[0], s.bbox_max[1], s.bbox_max[2]);
  return h;
}

bool DecodeStoredHeader(absl::string_view header, StoredMeshInfo* info) {
  MeshStats& s = info->stats;
  for (absl::string_view line : absl::StrSplit(header, '\n', absl::SkipEmpty())) {
    const size_t sp = line.find(' ');
    if (sp == absl::string_view::npos) return false;
    const absl::string_view key = line.substr(0, sp), value = line.substr(sp + 1);
    bool ok = true;
    if (key == "name") {
      ok = absl::CUnescape(value, &info->name);
    } else if (key == "created") {
      ok = absl::SimpleAtoi(value, &info->created_unix_ms);
    } else if (key == "vertices") {
      ok = absl::SimpleAtoi(value, &s.num_vertices);
    } else if (key == "faces") {
      ok = absl::SimpleAtoi(value, &s.num_faces);
    } else if (key == "edges") {
      ok = absl::SimpleAtoi(value, &s.num_edges);
    } else if (key == "components") {
      ok = absl::SimpleAtoi(value, &s.num_components);
    } else if (key == "genus") {
      ok = absl::SimpleAtoi(value, &s.genus);
    } else if (key == "degenerate") {
      ok = absl::SimpleAtoi(value, &s.num_degenerate_faces);
    } else if (key == "boundary_loops") {
      ok = absl::SimpleAtoi(value, &s.num_boundary_loops);
    } else if (key == "nonmanifold_edges") {
      ok = absl::SimpleAtoi(value, &s.num_nonmanifold_edges);
    } else if (key == "isolated") {
      ok = absl::SimpleAtoi(value, &s.num_isolated_vertices);
    } else if (key == "area") {
      ok = absl::SimpleAtod(value, &s.surface_area);
    } else if (key == "mean_edge") {
      ok = absl::SimpleAtod(value, &s.mean_edge_length);
    } else if (key == "bbox") {
      std::vector<absl::string_view> v = absl::StrSplit(value, ' ');
      ok = v.size() == 6;
      for (int i = 0; ok && i < 3; ++i) {
        ok = absl::SimpleAtod(v[i], &s.bbox_min[i]) && absl::SimpleAtod(v[i + 3], &s.bbox_max[i]);
      }
    }  // unknown keys: written by a newer version; ignored
    if (!ok) return false;
  }
  return true;
}

namespace {

// Reads at most `max_bytes` from the start of a file (the object header).
absl::StatusOr<std::string> ReadPrefix(const std::string& path, size_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return absl::NotFoundError(absl::StrCat("cannot open '", path, "': ", ErrnoText()));
  std::string out(max_bytes, '\0');
  size_t got = 0;
  while (got < max_bytes) {
    const ssize_t n = ::read(fd, out.data() + got, max_bytes - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  out.resize(got);
  return out;
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

std::string EncodeStoredObject(const StoredMeshInfo& info, const Mesh& mesh) {
  const std::string header = EncodeStoredHeader(info);
  std::string out(kObjectMagic, kObjectMagicSize);
  const uint32_t len = static_cast<uint32_t>(header.size());
  out.append(reinterpret_cast<const char*>(&len), sizeof(len));
  out += header;
  out += EncodeCanonicalMesh(mesh);
  return out;
}

absl::StatusOr<StoredMesh> DecodeStoredObject(absl::string_view bytes, const std::string& id,
                                              bool header_only) {
  auto corrupt = [&](absl::string_view why) {
    return absl::DataLossError(absl::StrCat("stored mesh ", id, " is corrupt: ", why));
  };
  if (bytes.size() < kObjectMagicSize + 4 || bytes.substr(0, kObjectMagicSize) != kObjectMagic) {
    return corrupt("bad magic");
  }
  uint32_t len = 0;
  std::memcpy(&len, bytes.data() + kObjectMagicSize, sizeof(len));
  const size_t payload = kObjectMagicSize + 4 + static_cast<size_t>(len);
  if (bytes.size() < payload) return corrupt("truncated header");
  StoredMesh out;
  out.info.id = id;
  if (!DecodeStoredHeader(bytes.substr(kObjectMagicSize + 4, len), &out.info)) {
    return corrupt("unreadable header");
  }
  if (header_only) return out;
  const absl::string_view body = bytes.substr(payload);
  if (Sha256Hex(body) != id) return corrupt("its content does not match its id (SHA-256)");
  absl::StatusOr<Mesh> mesh = DecodeCanonicalMesh(body);
  if (!mesh.ok()) return corrupt(mesh.status().message());
  out.mesh = *std::move(mesh);
  out.info.stored_bytes = static_cast<int64_t>(bytes.size());
  return out;
}

absl::StatusOr<std::unique_ptr<MeshStore>> OpenMeshStore(const std::string& spec) {
  if (spec == "memory") return std::unique_ptr<MeshStore>(new MemoryMeshStore());
  if (IsPostgresUri(spec)) {
    absl::StatusOr<std::unique_ptr<PostgresMeshStore>> store = PostgresMeshStore::Open(spec);
    if (!store.ok()) return store.status();
    return std::unique_ptr<MeshStore>(*std::move(store));
  }
  absl::StatusOr<std::unique_ptr<FileMeshStore>> store = FileMeshStore::Open(spec);
  if (!store.ok()) return store.status();
  return std::unique_ptr<MeshStore>(*std::move(store));
}

// ------------------------------------------------------------------------------ FileMeshStore

std::string FileMeshStore::ObjectPath(const std::string& id) const {
  return absl::StrCat(dir_, "/objects/", id.substr(0, 2), "/", id, ".mesh");
}

absl::StatusOr<std::unique_ptr<FileMeshStore>> FileMeshStore::Open(const std::string& dir) {
  if (dir.empty()) return absl::InvalidArgumentError("--store: empty folder path");
  std::unique_ptr<FileMeshStore> store(new FileMeshStore(dir));
  if (absl::Status s = MakeDir(dir); !s.ok()) return s;
  if (absl::Status s = MakeDir(dir + "/objects"); !s.ok()) return s;
  DIR* top = ::opendir((dir + "/objects").c_str());
  if (top == nullptr) {
    return absl::InternalError(absl::StrCat("cannot list '", dir, "/objects': ", ErrnoText()));
  }
  std::vector<std::string> subdirs;
  while (dirent* e = ::readdir(top)) {
    const std::string name = e->d_name;
    if (name.size() == 2) subdirs.push_back(dir + "/objects/" + name);
  }
  ::closedir(top);
  for (const std::string& sub : subdirs) {
    DIR* d = ::opendir(sub.c_str());
    if (d == nullptr) continue;
    std::vector<std::string> names;
    while (dirent* e = ::readdir(d)) names.push_back(e->d_name);
    ::closedir(d);
    for (const std::string& name : names) {
      const std::string path = sub + "/" + name;
      if (name.find(".tmp.") != std::string::npos) {
        // A write interrupted before its rename: never visible, safe to remove.
        ::unlink(path.c_str());
        ++store->removed_temporary_files_;
        continue;
      }
      if (!absl::EndsWith(name, ".mesh")) continue;
      const std::string id = name.substr(0, name.size() - 5);
      if (!IsMeshId(id)) continue;
      absl::StatusOr<std::string> prefix = ReadPrefix(path, 65536);
      if (!prefix.ok()) continue;
      absl::StatusOr<StoredMesh> head = DecodeStoredObject(*prefix, id, /*header_only=*/true);
      if (!head.ok()) continue;  // reported by Get when asked for
      struct stat st;
      head->info.stored_bytes = ::stat(path.c_str(), &st) == 0 ? st.st_size : 0;
      store->index_.emplace(id, head->info);
    }
  }
  return store;
}

absl::StatusOr<bool> FileMeshStore::Put(const StoredMeshInfo& info_in, const Mesh& mesh) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (index_.count(info_in.id)) return false;
  }
  StoredMeshInfo info = info_in;
  if (info.created_unix_ms == 0) info.created_unix_ms = NowUnixMs();
  const std::string bytes = EncodeStoredObject(info, mesh);
  info.stored_bytes = static_cast<int64_t>(bytes.size());
  if (absl::Status s = MakeDir(absl::StrCat(dir_, "/objects/", info.id.substr(0, 2))); !s.ok()) {
    return s;
  }
  // Concurrent uploads of one mesh write identical bytes; the rename makes either complete.
  if (absl::Status s = WriteFileAtomically(ObjectPath(info.id), bytes); !s.ok()) return s;
  std::lock_guard<std::mutex> lock(mu_);
  return index_.emplace(info.id, info).second;
}

absl::StatusOr<StoredMesh> FileMeshStore::Get(const std::string& id) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!index_.count(id)) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  }
  absl::StatusOr<std::string> bytes = ReadFileBytes(ObjectPath(id));
  if (!bytes.ok()) {
    return absl::DataLossError(
        absl::StrCat("stored mesh ", id, " is indexed but unreadable: ", bytes.status().message()));
  }
  return DecodeStoredObject(*bytes, id, /*header_only=*/false);
}

absl::StatusOr<StoredMeshInfo> FileMeshStore::GetInfo(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = index_.find(id);
  if (it == index_.end()) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  return it->second;
}

absl::Status FileMeshStore::Delete(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!index_.count(id)) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  const std::string path = ObjectPath(id);
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
    return absl::InternalError(absl::StrCat("cannot delete '", path, "': ", ErrnoText()));
  }
  const std::string folder = path.substr(0, path.find_last_of('/'));
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  index_.erase(id);
  return absl::OkStatus();
}

absl::StatusOr<std::vector<StoredMeshInfo>> FileMeshStore::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<StoredMeshInfo> out;
  for (const auto& [id, info] : index_) out.push_back(info);
  return out;
}

int64_t FileMeshStore::num_meshes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int64_t>(index_.size());
}

absl::StatusOr<bool> FileMeshStore::Contains(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  return index_.count(id) > 0;
}

int64_t FileMeshStore::total_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  int64_t total = 0;
  for (const auto& [id, info] : index_) total += info.stored_bytes;
  return total;
}

// ------------------------------------------------------------------------------ MemoryMeshStore

absl::StatusOr<bool> MemoryMeshStore::Put(const StoredMeshInfo& info, const Mesh& mesh) {
  std::lock_guard<std::mutex> lock(mu_);
  if (meshes_.count(info.id)) return false;
  // The canonical copy, as the other stores return it (-0.0 written as +0.0).
  const std::string canonical = EncodeCanonicalMesh(mesh);
  absl::StatusOr<Mesh> copy = DecodeCanonicalMesh(canonical);
  if (!copy.ok()) return copy.status();
  StoredMesh m{info, *std::move(copy)};
  if (m.info.created_unix_ms == 0) m.info.created_unix_ms = NowUnixMs();
  m.info.stored_bytes = static_cast<int64_t>(canonical.size());
  meshes_.emplace(info.id, std::move(m));
  return true;
}

absl::StatusOr<StoredMesh> MemoryMeshStore::Get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = meshes_.find(id);
  if (it == meshes_.end()) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  return it->second;
}

absl::StatusOr<StoredMeshInfo> MemoryMeshStore::GetInfo(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = meshes_.find(id);
  if (it == meshes_.end()) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  return it->second.info;
}

absl::Status MemoryMeshStore::Delete(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  if (meshes_.erase(id) == 0) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  return absl::OkStatus();
}

absl::StatusOr<std::vector<StoredMeshInfo>> MemoryMeshStore::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<StoredMeshInfo> out;
  for (const auto& [id, m] : meshes_) out.push_back(m.info);
  return out;
}

int64_t MemoryMeshStore::num_meshes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int64_t>(meshes_.size());
}

absl::StatusOr<bool> MemoryMeshStore::Contains(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  return meshes_.count(id) > 0;
}

int64_t MemoryMeshStore::total_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  int64_t total = 0;
  for (const auto& [id, m] : meshes_) total += m.info.stored_bytes;
  return total;
}

}  // namespace fuzzygeo::server
