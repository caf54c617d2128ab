#include "server/postgres_mesh_store.h"

#include <libpq-fe.h>
#include <poll.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <optional>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/mesh/mesh_hash.h"
#include "server/postgres_connection.h"

namespace fuzzygeo::server {
namespace {

// Version 1 of the schema. Applied once, by the first replica to start, under an advisory
// lock (so that replicas starting together do not race on CREATE TABLE).
constexpr int kSchemaVersion = 1;
constexpr int64_t kMigrationLock = 0x66757a7a79676571;  // "fuzzygeq": any constant, shared
constexpr char kSchemaV1[] = R"sql(
CREATE TABLE fuzzygeo_schema (
  version integer PRIMARY KEY,
  applied_at timestamptz NOT NULL DEFAULT now()
);
-- One row per mesh; a row is visible only once the upload's transaction committed, and
-- its chunks commit with it.
CREATE TABLE fuzzygeo_meshes (
  id text COLLATE "C" PRIMARY KEY CHECK (id ~ '^[0-9a-f]{64}$'),  -- SHA-256 of the encoding
  name text NOT NULL,
  created_unix_ms bigint NOT NULL,
  canonical_bytes bigint NOT NULL CHECK (canonical_bytes > 0),   -- size of the encoding
  stats text NOT NULL                                             -- EncodeStoredHeader lines
);
-- The canonical encoding (core/mesh/mesh_hash.h) in chunks, seq = 0, 1, ...
CREATE TABLE fuzzygeo_mesh_chunks (
  mesh_id text COLLATE "C" NOT NULL REFERENCES fuzzygeo_meshes (id) ON DELETE CASCADE,
  seq integer NOT NULL CHECK (seq >= 0),
  data bytea NOT NULL,
  PRIMARY KEY (mesh_id, seq)
);
-- Out of line but uncompressed: float64 coordinates do not compress.
ALTER TABLE fuzzygeo_mesh_chunks ALTER COLUMN data SET STORAGE EXTERNAL;
INSERT INTO fuzzygeo_schema (version) VALUES (1);
)sql";
constexpr char kDeletedChannel[] = "fuzzygeo_mesh_deleted";

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

PostgresMeshStore::PostgresMeshStore(std::string uri, Options options)
    : options_(options),
      pool_(std::make_unique<PostgresPool>(
          std::move(uri), PostgresPool::Options{options.pool_size, options.min_backoff,
                                                options.max_backoff})),
      display_(pool_->display()) {}

PostgresMeshStore::~PostgresMeshStore() {
  stopping_ = true;
  if (listener_.joinable()) listener_.join();
}

namespace {

StoredMeshInfo InfoFromRow(const PGresult* r, int row, int first_column) {
  // Columns: id, name, created_unix_ms, canonical_bytes, stats (text format).
  StoredMeshInfo info;
  DecodeStoredHeader(PQgetvalue(r, row, first_column + 4), &info);  // stats (name, created too)
  info.id = PQgetvalue(r, row, first_column);
  info.name = PQgetvalue(r, row, first_column + 1);
  (void)absl::SimpleAtoi(PQgetvalue(r, row, first_column + 2), &info.created_unix_ms);
  (void)absl::SimpleAtoi(PQgetvalue(r, row, first_column + 3), &info.stored_bytes);
  return info;
}

}  // namespace

absl::Status PostgresMeshStore::Migrate(PGconn* conn) const {
  auto exec = [&](const char* sql) -> absl::Status {
    Result r(PQexec(conn, sql));
    if (r.status() != PGRES_COMMAND_OK && r.status() != PGRES_TUPLES_OK) {
      return StatementError(display_, "schema migration", conn, r.r);
    }
    return absl::OkStatus();
  };
  if (absl::Status s = exec("BEGIN"); !s.ok()) return s;
  const std::string lock = absl::StrCat("SELECT pg_advisory_xact_lock(", kMigrationLock, ")");
  absl::Status s = exec(lock.c_str());
  int version = 0;
  if (s.ok()) {
    Result exists(PQexec(conn, "SELECT to_regclass('fuzzygeo_schema') IS NOT NULL"));
    if (exists.status() != PGRES_TUPLES_OK) {
      s = StatementError(display_, "schema check", conn, exists.r);
    } else if (std::string(PQgetvalue(exists.r, 0, 0)) == "t") {
      Result r(PQexec(conn, "SELECT coalesce(max(version), 0) FROM fuzzygeo_schema"));
      if (r.status() != PGRES_TUPLES_OK) {
        s = StatementError(display_, "schema check", conn, r.r);
      } else {
        (void)absl::SimpleAtoi(PQgetvalue(r.r, 0, 0), &version);
      }
    }
  }
  if (s.ok() && version > kSchemaVersion) {
    s = absl::FailedPreconditionError(absl::StrCat(
        "mesh store ", display_, " has schema version ", version, ", newer than this server's (",
        kSchemaVersion, "): upgrade fuzzygeo-server"));
  }
  if (s.ok() && version < 1) {
    s = exec(kSchemaV1);
    if (s.ok()) spdlog::info("mesh store {}: created schema version {}", display_, kSchemaVersion);
  }
  if (!s.ok()) {
    (void)exec("ROLLBACK");
    return s;
  }
  return exec("COMMIT");
}

absl::StatusOr<std::unique_ptr<PostgresMeshStore>> PostgresMeshStore::Open(const std::string& uri,
                                                                           Options options) {
  char* error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(uri.c_str(), &error);
  if (parsed == nullptr) {
    std::string why = error != nullptr ? error : "cannot parse it";
    PQfreemem(error);
    while (!why.empty() && why.back() == '\n') why.pop_back();
    return absl::InvalidArgumentError(
        absl::StrCat("--store ", RedactPostgresUri(uri), " is not a PostgreSQL URI: ", why));
  }
  std::string bad_port;
  for (PQconninfoOption* o = parsed; o->keyword != nullptr; ++o) {
    if (std::string(o->keyword) != "port" || o->val == nullptr) continue;
    // A comma-separated list for several hosts; each an integer in [1, 65535].
    for (absl::string_view p : absl::StrSplit(o->val, ',')) {
      int port = 0;
      if (!absl::SimpleAtoi(p, &port) || port < 1 || port > 65535) bad_port = std::string(p);
    }
  }
  PQconninfoFree(parsed);
  if (!bad_port.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("--store ", RedactPostgresUri(uri),
                                                   ": port '", bad_port,
                                                   "' is not a number between 1 and 65535"));
  }
  if (options.pool_size < 1 || options.chunk_bytes < 1) {
    return absl::InvalidArgumentError("PostgresMeshStore: pool_size and chunk_bytes must be >= 1");
  }
  std::unique_ptr<PostgresMeshStore> store(new PostgresMeshStore(uri, options));
  const auto give_up = std::chrono::steady_clock::now() + options.startup_wait;
  std::chrono::milliseconds wait = options.min_backoff;
  while (true) {
    absl::StatusOr<PGconn*> conn = store->pool_->Connect();
    absl::Status s = conn.status();
    if (conn.ok()) {
      s = store->Migrate(*conn);
      PQfinish(*conn);
      if (s.ok()) break;
      if (!absl::IsUnavailable(s)) return s;
    } else if (absl::StrContains(s.message(), "does not exist") ||
               absl::StrContains(s.message(), "authentication failed") ||
               absl::StrContains(s.message(), "no password supplied")) {
      // The server answered and refused: waiting will not change that.
      return absl::FailedPreconditionError(s.message());
    }
    if (std::chrono::steady_clock::now() + wait > give_up) {
      return absl::UnavailableError(absl::StrCat(s.message(), " (gave up after ",
                                                 options.startup_wait.count(), " ms)"));
    }
    spdlog::warn("{}; retrying in {} ms", std::string(s.message()), wait.count());
    std::this_thread::sleep_for(wait);
    wait = std::min(options.max_backoff, wait * 2);
  }
  store->listener_ = std::thread([s = store.get()] { s->ListenLoop(); });
  {
    std::unique_lock<std::mutex> lock(store->first_listen_mu_);
    store->first_listen_cv_.wait_for(lock, options.startup_wait,
                                     [&] { return store->first_listen_done_; });
  }
  return store;
}

// ------------------------------------------------------------------------------ operations

absl::StatusOr<bool> PostgresMeshStore::Put(const StoredMeshInfo& info_in, const Mesh& mesh) {
  StoredMeshInfo info = info_in;
  if (info.created_unix_ms == 0) info.created_unix_ms = NowUnixMs();
  const size_t total = CanonicalMeshSize(mesh);
  info.stored_bytes = static_cast<int64_t>(total);
  return pool_->WithConnection<bool>("upload", [&](PGconn* conn) -> absl::StatusOr<bool> {
    auto fail = [&](absl::Status s) {
      if (PQstatus(conn) == CONNECTION_OK) PQclear(PQexec(conn, "ROLLBACK"));
      return s;
    };
    if (auto r = Exec(display_, "upload", conn, "BEGIN", {}, PGRES_COMMAND_OK); !r.ok()) {
      return fail(r.status());
    }
    // Waits for a concurrent uncommitted insert of the same id (another replica's upload).
    auto inserted = Exec(display_, "upload", conn,
                         "INSERT INTO fuzzygeo_meshes (id, name, created_unix_ms, "
                         "canonical_bytes, stats) VALUES ($1, $2, $3, $4, $5) "
                         "ON CONFLICT (id) DO NOTHING",
                         {info.id, info.name, absl::StrCat(info.created_unix_ms),
                          absl::StrCat(total), EncodeStoredHeader(info)},
                         PGRES_COMMAND_OK);
    if (!inserted.ok()) return fail(inserted.status());
    if (std::string(PQcmdTuples((*inserted)->r)) == "0") {
      (void)fail(absl::OkStatus());
      return false;  // already stored, by this or another replica
    }
    const size_t chunk = static_cast<size_t>(options_.chunk_bytes);
    std::string buffer(std::min(chunk, total), '\0');
    for (size_t offset = 0, seq = 0; offset < total; offset += chunk, ++seq) {
      const size_t n = std::min(chunk, total - offset);
      CanonicalMeshChunk(mesh, offset, n, buffer.data());
      const std::string seq_text = absl::StrCat(seq);
      const char* values[3] = {info.id.c_str(), seq_text.c_str(), buffer.data()};
      const int lengths[3] = {0, 0, static_cast<int>(n)};
      const int formats[3] = {0, 0, 1};  // the chunk as binary: no escaping, no copy of it
      Result r(PQexecParams(conn,
                            "INSERT INTO fuzzygeo_mesh_chunks (mesh_id, seq, data) "
                            "VALUES ($1, $2, $3)",
                            3, nullptr, values, lengths, formats, 0));
      if (r.status() != PGRES_COMMAND_OK) {
        return fail(StatementError(display_, "upload", conn, r.r));
      }
    }
    if (auto r = Exec(display_, "upload commit", conn, "COMMIT", {}, PGRES_COMMAND_OK); !r.ok()) {
      return r.status();
    }
    return true;
  });
}

absl::StatusOr<StoredMesh> PostgresMeshStore::Get(const std::string& id) const {
  return pool_->WithConnection<StoredMesh>("read", [&](PGconn* conn) -> absl::StatusOr<StoredMesh> {
    // One statement, one snapshot: a concurrent delete removes the row and its chunks
    // together. Rows come one at a time (single-row mode), each chunk copied into the mesh.
    const char* values[1] = {id.c_str()};
    if (!PQsendQueryParams(conn,
                           "SELECT m.id, m.name, m.created_unix_ms, m.canonical_bytes, m.stats, "
                           "c.seq, c.data FROM fuzzygeo_meshes m LEFT JOIN fuzzygeo_mesh_chunks "
                           "c ON c.mesh_id = m.id WHERE m.id = $1 ORDER BY c.seq",
                           1, nullptr, values, nullptr, nullptr, /*resultFormat=*/1) ||
        !PQsetSingleRowMode(conn)) {
      return StatementError(display_, "read", conn, nullptr);
    }
    absl::Status status;
    std::optional<StoredMesh> out;
    std::optional<CanonicalMeshReader> sink;
    int32_t next_seq = 0;
    while (PGresult* raw = PQgetResult(conn)) {
      Result r(raw);
      if (r.status() == PGRES_TUPLES_OK) continue;  // the end of the rows
      if (r.status() != PGRES_SINGLE_TUPLE) {
        if (status.ok()) status = StatementError(display_, "read", conn, r.r);
        continue;
      }
      if (!status.ok()) continue;  // drain the rest so the connection stays usable
      if (!out) {
        out.emplace();
        StoredMeshInfo& info = out->info;
        DecodeStoredHeader(absl::string_view(PQgetvalue(r.r, 0, 4), PQgetlength(r.r, 0, 4)),
                           &info);
        info.id = id;
        info.name.assign(PQgetvalue(r.r, 0, 1), PQgetlength(r.r, 0, 1));
        info.created_unix_ms = ReadInt8(PQgetvalue(r.r, 0, 2));
        info.stored_bytes = ReadInt8(PQgetvalue(r.r, 0, 3));
        sink.emplace(id, info.stored_bytes);
      }
      if (PQgetisnull(r.r, 0, 5)) continue;  // no chunks: Finish reports the missing bytes
      const int32_t seq = ReadInt4(PQgetvalue(r.r, 0, 5));
      if (seq != next_seq++) {
        status = sink->Corrupt(absl::StrCat("chunk ", next_seq - 1, " is missing"));
        continue;
      }
      status = sink->Append(PQgetvalue(r.r, 0, 6), static_cast<size_t>(PQgetlength(r.r, 0, 6)));
    }
    if (!status.ok()) return status;
    if (!out) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
    absl::StatusOr<Mesh> mesh = sink->Finish();
    if (!mesh.ok()) return mesh.status();
    out->mesh = *std::move(mesh);
    return *std::move(out);
  });
}

absl::StatusOr<StoredMeshInfo> PostgresMeshStore::GetInfo(const std::string& id) const {
  return pool_->WithConnection<StoredMeshInfo>(
      "read", [&](PGconn* conn) -> absl::StatusOr<StoredMeshInfo> {
        auto r = Exec(display_, "read", conn,
                      "SELECT id, name, created_unix_ms, canonical_bytes, stats "
                      "FROM fuzzygeo_meshes WHERE id = $1",
                      {id}, PGRES_TUPLES_OK);
        if (!r.ok()) return r.status();
        if (PQntuples((*r)->r) == 0) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
        return InfoFromRow((*r)->r, 0, 0);
      });
}

absl::StatusOr<bool> PostgresMeshStore::Contains(const std::string& id) const {
  return pool_->WithConnection<bool>("lookup", [&](PGconn* conn) -> absl::StatusOr<bool> {
    auto r = Exec(display_, "lookup", conn, "SELECT 1 FROM fuzzygeo_meshes WHERE id = $1", {id},
                  PGRES_TUPLES_OK);
    if (!r.ok()) return r.status();
    return PQntuples((*r)->r) > 0;
  });
}

absl::Status PostgresMeshStore::Delete(const std::string& id) {
  absl::StatusOr<bool> deleted =
      pool_->WithConnection<bool>("delete", [&](PGconn* conn) -> absl::StatusOr<bool> {
        // One statement: the row, its chunks (ON DELETE CASCADE) and the notification commit
        // together; NOTIFY is delivered to the other replicas at commit.
        auto r = Exec(display_, "delete", conn,
                      "WITH d AS (DELETE FROM fuzzygeo_meshes WHERE id = $1 RETURNING id) "
                      "SELECT pg_notify('fuzzygeo_mesh_deleted', id) FROM d",
                      {id}, PGRES_TUPLES_OK);
        if (!r.ok()) return r.status();
        return PQntuples((*r)->r) > 0;
      });
  if (!deleted.ok()) return deleted.status();
  if (!*deleted) return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  return absl::OkStatus();
}

absl::StatusOr<std::vector<StoredMeshInfo>> PostgresMeshStore::List() const {
  return pool_->WithConnection<std::vector<StoredMeshInfo>>(
      "list", [&](PGconn* conn) -> absl::StatusOr<std::vector<StoredMeshInfo>> {
        auto r = Exec(display_, "list", conn,
                      "SELECT id, name, created_unix_ms, canonical_bytes, stats "
                      "FROM fuzzygeo_meshes ORDER BY id",
                      {}, PGRES_TUPLES_OK);
        if (!r.ok()) return r.status();
        std::vector<StoredMeshInfo> out;
        int64_t bytes = 0;
        for (int i = 0; i < PQntuples((*r)->r); ++i) {
          out.push_back(InfoFromRow((*r)->r, i, 0));
          bytes += out.back().stored_bytes;
        }
        last_count_ = static_cast<int64_t>(out.size());
        last_bytes_ = bytes;
        return out;
      });
}

int64_t PostgresMeshStore::num_meshes() const {
  absl::StatusOr<std::pair<int64_t, int64_t>> totals =
      pool_->WithConnection<std::pair<int64_t, int64_t>>(
          "stats", [&](PGconn* conn) -> absl::StatusOr<std::pair<int64_t, int64_t>> {
            auto r = Exec(display_, "stats", conn,
                          "SELECT count(*), coalesce(sum(canonical_bytes), 0) "
                          "FROM fuzzygeo_meshes",
                          {}, PGRES_TUPLES_OK);
            if (!r.ok()) return r.status();
            std::pair<int64_t, int64_t> t;
            (void)absl::SimpleAtoi(PQgetvalue((*r)->r, 0, 0), &t.first);
            (void)absl::SimpleAtoi(PQgetvalue((*r)->r, 0, 1), &t.second);
            return t;
          });
  if (totals.ok()) {
    last_count_ = totals->first;
    last_bytes_ = totals->second;
  }
  return last_count_;
}

int64_t PostgresMeshStore::total_bytes() const {
  return last_bytes_;  // read with the count by num_meshes(), which stats call first
}

// ------------------------------------------------------------------------------ listener

void PostgresMeshStore::SetDeletionListener(std::function<void(const std::string&)> on_deleted) {
  std::lock_guard<std::mutex> lock(listener_mu_);
  on_deleted_ = std::move(on_deleted);
}

void PostgresMeshStore::ListenLoop() {
  PGconn* conn = nullptr;
  std::chrono::milliseconds wait = options_.min_backoff;
  auto sleep = [&](std::chrono::milliseconds d) {
    for (auto until = std::chrono::steady_clock::now() + d;
         !stopping_ && std::chrono::steady_clock::now() < until;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  };
  auto first_attempt_done = [&] {
    std::lock_guard<std::mutex> lock(first_listen_mu_);
    if (!first_listen_done_) {
      first_listen_done_ = true;
      first_listen_cv_.notify_all();
    }
  };
  while (!stopping_) {
    if (conn == nullptr) {
      absl::StatusOr<PGconn*> c = pool_->Connect();
      if (c.ok()) {
        Result r(PQexec(*c, absl::StrCat("LISTEN ", kDeletedChannel).c_str()));
        if (r.status() == PGRES_COMMAND_OK) {
          conn = *c;
          wait = options_.min_backoff;
          first_attempt_done();
          continue;
        }
        PQfinish(*c);
      }
      first_attempt_done();  // the database is away: deletions are caught by Contains()
      sleep(wait);
      wait = std::min(options_.max_backoff, wait * 2);
      continue;
    }
    pollfd p{PQsocket(conn), POLLIN, 0};
    const int ready = ::poll(&p, 1, 200);
    if (ready < 0 && errno != EINTR) continue;
    if (ready > 0 && (!PQconsumeInput(conn) || PQstatus(conn) != CONNECTION_OK)) {
      // The database went away; deletions meanwhile are caught by Contains() on the next
      // request naming the mesh.
      PQfinish(conn);
      conn = nullptr;
      continue;
    }
    while (PGnotify* n = PQnotifies(conn)) {
      const std::string id = n->extra;
      PQfreemem(n);
      ++notifications_;
      std::lock_guard<std::mutex> lock(listener_mu_);
      if (on_deleted_) on_deleted_(id);
    }
  }
  if (conn != nullptr) PQfinish(conn);
}

}  // namespace fuzzygeo::server
