// Content-addressed mesh storage behind a small interface, so that a shared backend can replace
// the embedded one when several replicas serve the same meshes.
//
//   FileMeshStore    the default: one file per mesh under DIR/objects/<id[0:2]>/<id>.mesh,
//                    written atomically (temporary file, fsync, rename, fsync of the folder;
//                    a new objects/<xx> folder is synced into objects/ before use)
//                    and verified against its id (SHA-256) on every read. A crash mid-upload
//                    leaves at most a temporary file, which the next start removes.
//   MemoryMeshStore  for tests (--store memory).
//   PostgresMeshStore (postgres_mesh_store.h) shared by several replicas
//                    (--store postgresql://USER@HOST:PORT/DB).
#ifndef FUZZYGEO_SERVER_MESH_STORE_H_
#define FUZZYGEO_SERVER_MESH_STORE_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_topology.h"

namespace fuzzygeo::server {

struct StoredMeshInfo {
  std::string id;
  std::string name;
  int64_t created_unix_ms = 0;
  int64_t stored_bytes = 0;
  MeshStats stats;
};

struct StoredMesh {
  StoredMeshInfo info;
  Mesh mesh;
};

class MeshStore {
 public:
  virtual ~MeshStore() = default;
  // Stores `mesh` under `info.id` (its content hash). Returns false, storing nothing, when the
  // id is already present (uploads are idempotent).
  virtual absl::StatusOr<bool> Put(const StoredMeshInfo& info, const Mesh& mesh) = 0;
  // NotFound for an unknown id; DataLoss when the stored object fails verification.
  virtual absl::StatusOr<StoredMesh> Get(const std::string& id) const = 0;
  virtual absl::StatusOr<StoredMeshInfo> GetInfo(const std::string& id) const = 0;
  // NotFound for an unknown id.
  virtual absl::Status Delete(const std::string& id) = 0;
  virtual absl::StatusOr<std::vector<StoredMeshInfo>> List() const = 0;  // sorted by id
  virtual int64_t num_meshes() const = 0;
  virtual int64_t total_bytes() const = 0;

  // Whether `id` is stored now. A shared store answers for every replica (a mesh deleted
  // through another replica is gone); the request handler asks before it serves derived data
  // from its cache. Unavailable when a shared store cannot be reached.
  virtual absl::StatusOr<bool> Contains(const std::string& id) const = 0;
  // A shared store calls `on_deleted` (from a thread of its own) with the id of each mesh
  // deleted through any replica, so that derived data is dropped without waiting for a
  // request to name it. Stores only this process writes never call it.
  virtual void SetDeletionListener(std::function<void(const std::string& id)> on_deleted) {}
};

// "memory", a PostgreSQL connection URI (postgresql://USER@HOST:PORT/DB, see
// postgres_mesh_store.h) or a folder path (created if missing).
absl::StatusOr<std::unique_ptr<MeshStore>> OpenMeshStore(const std::string& spec);

class FileMeshStore final : public MeshStore {
 public:
  // Creates DIR/objects if needed, removes temporary files left by a crash, and indexes the
  // objects present (reading only their headers).
  static absl::StatusOr<std::unique_ptr<FileMeshStore>> Open(const std::string& dir);

  absl::StatusOr<bool> Put(const StoredMeshInfo& info, const Mesh& mesh) override;
  absl::StatusOr<StoredMesh> Get(const std::string& id) const override;
  absl::StatusOr<StoredMeshInfo> GetInfo(const std::string& id) const override;
  absl::Status Delete(const std::string& id) override;
  absl::StatusOr<std::vector<StoredMeshInfo>> List() const override;
  int64_t num_meshes() const override;
  int64_t total_bytes() const override;
  absl::StatusOr<bool> Contains(const std::string& id) const override;

  std::string ObjectPath(const std::string& id) const;
  int removed_temporary_files() const { return removed_temporary_files_; }

 private:
  explicit FileMeshStore(std::string dir) : dir_(std::move(dir)) {}

  std::string dir_;
  mutable std::mutex mu_;
  std::map<std::string, StoredMeshInfo> index_;  // guarded by mu_
  int removed_temporary_files_ = 0;
};

class MemoryMeshStore final : public MeshStore {
 public:
  absl::StatusOr<bool> Put(const StoredMeshInfo& info, const Mesh& mesh) override;
  absl::StatusOr<StoredMesh> Get(const std::string& id) const override;
  absl::StatusOr<StoredMeshInfo> GetInfo(const std::string& id) const override;
  absl::Status Delete(const std::string& id) override;
  absl::StatusOr<std::vector<StoredMeshInfo>> List() const override;
  int64_t num_meshes() const override;
  int64_t total_bytes() const override;
  absl::StatusOr<bool> Contains(const std::string& id) const override;

 private:
  mutable std::mutex mu_;
  std::map<std::string, StoredMesh> meshes_;  // guarded by mu_
};

// The on-disk object format (exposed for tests): "FGSTORE1\n", a uint32 header length, a
// header of "key value" lines (name, created, stats), then EncodeCanonicalMesh bytes, whose
// SHA-256 is the id.
// The header's "key value" lines alone (name, created, stats), also the PostgreSQL store's
// stats column; unknown keys are ignored when decoding (written by a newer version).
std::string EncodeStoredHeader(const StoredMeshInfo& info);
bool DecodeStoredHeader(absl::string_view header, StoredMeshInfo* info);
std::string EncodeStoredObject(const StoredMeshInfo& info, const Mesh& mesh);
absl::StatusOr<StoredMesh> DecodeStoredObject(absl::string_view bytes, const std::string& id,
                                              bool header_only);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_MESH_STORE_H_
