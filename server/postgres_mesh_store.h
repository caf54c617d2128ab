// A mesh store in PostgreSQL, shared by the replicas of a cluster:
// --store postgresql://USER@HOST:PORT/DB (a libpq connection URI; postgres:// works too).
//
// The same contract as FileMeshStore: meshes are content addressed by their id (SHA-256 of
// the canonical arrays, core/mesh/mesh_hash.h); an upload is visible only once its transaction
// has committed; every read verifies the bytes against the id (DataLoss on a mismatch); List is
// sorted by id; re-uploading a stored mesh stores nothing. Concurrent uploads of one mesh from
// several replicas make one row: the second INSERT ... ON CONFLICT waits on the first one's
// uncommitted row, then either sees it committed (already stored) or inserts it itself (the
// first rolled back, e.g. its replica was killed).
//
// Storage (schema in kSchemaV1 of the .cc, created at the first start under an advisory lock and
// versioned in fuzzygeo_schema): a row per mesh in fuzzygeo_meshes (id, name, created, size,
// stats) and its canonical encoding as bytea chunks of Options::chunk_bytes (1 MiB) in
// fuzzygeo_mesh_chunks, stored uncompressed (float bytes do not compress; pglz would only cost
// time). Chunks are produced from the mesh's arrays one at a time and read back in single-row
// mode straight into the arrays, so a replica holds the mesh plus one chunk, never a second
// whole copy of the encoding. (Large objects would stream too, but live outside the row's
// transaction and need their own cleanup on delete.)
//
// Connections: a pool of Options::pool_size libpq connections (each used by one thread at a
// time). A lost connection is an UNAVAILABLE error naming the store (its URI without the
// password); the failed operation is retried once on a fresh connection, and when connecting
// fails, further attempts wait an exponential backoff (Options::min_backoff doubling up to
// max_backoff), during which calls fail at once rather than queueing. No background task is
// needed to recover: the first call after the backoff reconnects.
//
// Coherence across replicas: Delete notifies (NOTIFY fuzzygeo_mesh_deleted, id) in its
// transaction; a listener thread with its own connection passes each deleted id to the
// deletion listener (the server drops the mesh's derived data). Contains() is one indexed
// lookup, which the request handler does before serving a mesh from its cache, so a deletion
// through another replica is seen by the next request even if a notification was missed.
#ifndef FUZZYGEO_SERVER_POSTGRES_MESH_STORE_H_
#define FUZZYGEO_SERVER_POSTGRES_MESH_STORE_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "server/mesh_store.h"

typedef struct pg_conn PGconn;  // libpq's connection; libpq-fe.h stays in the .cc

namespace fuzzygeo::server {

class PostgresPool;

// Whether a --store value is a PostgreSQL URI (postgresql:// or postgres://).
bool IsPostgresUri(const std::string& spec);
// The URI with its password (user:PASSWORD@ or password=...) replaced by "***", for messages.
std::string RedactPostgresUri(const std::string& uri);

class PostgresMeshStore final : public MeshStore {
 public:
  struct Options {
    int pool_size = 8;                 // connections at most (each call holds one)
    int64_t chunk_bytes = 1 << 20;     // bytea chunk size of the canonical encoding
    std::chrono::milliseconds min_backoff{100};   // first wait after a failed connect
    std::chrono::milliseconds max_backoff{2000};  // the wait doubles up to this
    // Open waits this long for the database (a replica may start before it), then fails.
    std::chrono::milliseconds startup_wait{30000};
  };

  // Connects, creates or checks the schema, and starts the deletion listener (returning once
  // its first LISTEN has been answered, or has failed).
  // InvalidArgument for a malformed URI; Unavailable when the database cannot be reached
  // within options.startup_wait; FailedPrecondition for a schema newer than this server's.
  static absl::StatusOr<std::unique_ptr<PostgresMeshStore>> Open(const std::string& uri,
                                                                 Options options);
  static absl::StatusOr<std::unique_ptr<PostgresMeshStore>> Open(const std::string& uri) {
    return Open(uri, Options());
  }
  ~PostgresMeshStore() override;

  absl::StatusOr<bool> Put(const StoredMeshInfo& info, const Mesh& mesh) override;
  absl::StatusOr<StoredMesh> Get(const std::string& id) const override;
  absl::StatusOr<StoredMeshInfo> GetInfo(const std::string& id) const override;
  absl::Status Delete(const std::string& id) override;
  absl::StatusOr<std::vector<StoredMeshInfo>> List() const override;
  // From the database; while it is away, the last values read (stats must not fail).
  int64_t num_meshes() const override;
  int64_t total_bytes() const override;
  absl::StatusOr<bool> Contains(const std::string& id) const override;
  void SetDeletionListener(std::function<void(const std::string& id)> on_deleted) override;

  const std::string& display_name() const { return display_; }
  // Deletion notifications received so far (all replicas' deletes, this one's included).
  int64_t notifications() const { return notifications_.load(); }

 private:
  PostgresMeshStore(std::string uri, Options options);

  absl::Status Migrate(PGconn* conn) const;
  void ListenLoop();

  const Options options_;
  std::unique_ptr<PostgresPool> pool_;  // postgres_connection.h
  const std::string display_;
  mutable std::atomic<int64_t> last_count_{0}, last_bytes_{0};

  std::mutex listener_mu_;
  std::function<void(const std::string&)> on_deleted_;  // guarded by listener_mu_
  std::atomic<bool> stopping_{false};
  std::atomic<int64_t> notifications_{0};
  // Set once the listener's first LISTEN has succeeded or failed: Open() waits for it, so a
  // deletion made right after Open() is not missed for want of a LISTEN yet.
  std::mutex first_listen_mu_;
  std::condition_variable first_listen_cv_;
  bool first_listen_done_ = false;  // guarded by first_listen_mu_
  std::thread listener_;
};

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_POSTGRES_MESH_STORE_H_
