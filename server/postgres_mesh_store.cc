#include "server/postgres_mesh_store.h"

#include <libpq-fe.h>
#include <openssl/evp.h>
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

constexpr char kMagic[] = "fuzzygeo.mesh.v1\n";  // the canonical encoding's (mesh_hash.h)
constexpr size_t kMagicSize = sizeof(kMagic) - 1;
constexpr size_t kHeaderSize = kMagicSize + 16;  // magic, uint64 #V, uint64 #F
static_assert(std::endian::native == std::endian::little,
              "the canonical mesh encoding is written for little-endian hosts");

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) {
    EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr);
  }
  void Update(const char* data, size_t size) { EVP_DigestUpdate(ctx_.get(), data, size); }
  std::string HexDigest() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    EVP_DigestFinal_ex(ctx_.get(), digest, &size);
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out(2 * size, '0');
    for (unsigned int i = 0; i < size; ++i) {
      out[2 * i] = kHex[digest[i] >> 4];
      out[2 * i + 1] = kHex[digest[i] & 15];
    }
    return out;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};

size_t CanonicalSize(const Mesh& mesh) {
  return kHeaderSize + static_cast<size_t>(mesh.num_vertices()) * 3 * sizeof(double) +
         static_cast<size_t>(mesh.num_faces()) * 3 * sizeof(int32_t);
}

// Bytes [offset, offset + n) of EncodeCanonicalMesh(mesh), written to `out` from the arrays
// without building the whole encoding. The encoding writes -0.0 as +0.0; the two differ only
// in the sign bit, the last byte of a little-endian double, which is cleared for zeros.
void CanonicalChunk(const Mesh& mesh, size_t offset, size_t n, char* out) {
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  char header[kHeaderSize];
  std::memcpy(header, kMagic, kMagicSize);
  const uint64_t counts[2] = {nv, nf};
  std::memcpy(header + kMagicSize, counts, sizeof(counts));
  const size_t vbytes = nv * 3 * sizeof(double);
  const char* vdata = reinterpret_cast<const char*>(mesh.vertices.data());
  const char* fdata = reinterpret_cast<const char*>(mesh.faces.data());
  const double* v = mesh.vertices.data();
  for (size_t done = 0; done < n;) {
    const size_t at = offset + done;
    size_t take;
    if (at < kHeaderSize) {
      take = std::min(n - done, kHeaderSize - at);
      std::memcpy(out + done, header + at, take);
    } else if (at < kHeaderSize + vbytes) {
      const size_t rel = at - kHeaderSize;
      take = std::min(n - done, vbytes - rel);
      std::memcpy(out + done, vdata + rel, take);
      // Sign bytes inside [rel, rel + take): byte 7 of each double k.
      for (size_t k = rel / 8; k * 8 < rel + take; ++k) {
        const size_t sign = k * 8 + 7;
        if (sign >= rel && sign < rel + take && v[k] == 0.0) out[done + sign - rel] = 0;
      }
    } else {
      const size_t rel = at - kHeaderSize - vbytes;
      take = n - done;
      std::memcpy(out + done, fdata + rel, take);
    }
    done += take;
  }
}

// Receives the canonical encoding in pieces, hashing them and copying them straight into the
// mesh's arrays once the header has given their sizes.
class CanonicalSink {
 public:
  CanonicalSink(std::string id, int64_t expected_bytes)
      : id_(std::move(id)), expected_(expected_bytes) {}

  absl::Status Append(const char* data, size_t n) {
    sha_.Update(data, n);
    size_t used = 0;
    if (received_ < kHeaderSize) {
      used = std::min(n, kHeaderSize - static_cast<size_t>(received_));
      std::memcpy(header_ + received_, data, used);
      received_ += used;
      if (received_ == kHeaderSize) {
        if (absl::Status s = Allocate(); !s.ok()) return s;
      }
    }
    if (used == n) return absl::OkStatus();
    const size_t rest = n - used;
    if (received_ + rest > static_cast<size_t>(expected_)) {
      return Corrupt("more bytes than its recorded size");
    }
    size_t rel = received_ - kHeaderSize;
    const char* src = data + used;
    size_t left = rest;
    const size_t vbytes = static_cast<size_t>(mesh_.vertices.size()) * sizeof(double);
    if (rel < vbytes) {
      const size_t take = std::min(left, vbytes - rel);
      std::memcpy(reinterpret_cast<char*>(mesh_.vertices.data()) + rel, src, take);
      src += take;
      left -= take;
      rel += take;
    }
    if (left > 0) {
      std::memcpy(reinterpret_cast<char*>(mesh_.faces.data()) + (rel - vbytes), src, left);
    }
    received_ += rest;
    return absl::OkStatus();
  }

  absl::StatusOr<Mesh> Finish() {
    if (received_ != static_cast<size_t>(expected_)) {
      return Corrupt(absl::StrCat("its chunks hold ", received_, " bytes, not the recorded ",
                                  expected_));
    }
    if (sha_.HexDigest() != id_) return Corrupt("its content does not match its id (SHA-256)");
    return std::move(mesh_);
  }

  absl::Status Corrupt(absl::string_view why) const {
    return absl::DataLossError(absl::StrCat("stored mesh ", id_, " is corrupt: ", why));
  }

 private:
  absl::Status Allocate() {
    if (std::memcmp(header_, kMagic, kMagicSize) != 0) return Corrupt("bad magic");
    uint64_t counts[2];
    std::memcpy(counts, header_ + kMagicSize, sizeof(counts));
    if (counts[0] > (1u << 30) || counts[1] > (1u << 30) ||
        kHeaderSize + counts[0] * 3 * sizeof(double) + counts[1] * 3 * sizeof(int32_t) !=
            static_cast<uint64_t>(expected_)) {
      return Corrupt("its vertex and face counts do not match its recorded size");
    }
    mesh_.vertices.resize(static_cast<Eigen::Index>(counts[0]), 3);
    mesh_.faces.resize(static_cast<Eigen::Index>(counts[1]), 3);
    return absl::OkStatus();
  }

  std::string id_;
  int64_t expected_;
  Sha256 sha_;
  char header_[kHeaderSize];
  size_t received_ = 0;
  Mesh mesh_;
};

// Binary-format integers in results are big-endian.
int64_t ReadInt8(const char* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return static_cast<int64_t>(__builtin_bswap64(v));
}
int32_t ReadInt4(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return static_cast<int32_t>(__builtin_bswap32(v));
}

// SQLSTATE classes that mean "the database is not there right now": connection exceptions,
// operator intervention (shutdown, restart), insufficient resources (too many connections),
// and lock or idle-transaction timeouts (another replica holds what we wait for).
bool IsTransient(const char* sqlstate) {
  if (sqlstate == nullptr) return true;  // a client-side failure: the connection went away
  const absl::string_view s(sqlstate);
  return absl::StartsWith(s, "08") || absl::StartsWith(s, "57") || absl::StartsWith(s, "53") ||
         s == "55P03" || s == "25P03" || s == "40001" || s == "40P01";
}

// libpq's messages end with a newline and may continue on tab-indented lines: one line.
std::string OneLine(absl::string_view text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\t') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// A PGresult freed on scope exit.
struct Result {
  explicit Result(PGresult* r) : r(r) {}
  Result(const Result&) = delete;
  ~Result() { PQclear(r); }
  ExecStatusType status() const { return PQresultStatus(r); }
  PGresult* r;
};

}  // namespace

bool IsPostgresUri(const std::string& spec) {
  return absl::StartsWith(spec, "postgresql://") || absl::StartsWith(spec, "postgres://");
}

std::string RedactPostgresUri(const std::string& uri) {
  std::string out = uri;
  const size_t scheme = out.find("://");
  if (scheme != std::string::npos) {
    const size_t at = out.find('@', scheme + 3);
    const size_t colon = out.find(':', scheme + 3);
    if (at != std::string::npos && colon != std::string::npos && colon < at) {
      out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  const size_t pw = out.find("password=");
  if (pw != std::string::npos) {
    const size_t end = out.find('&', pw);
    out.replace(pw + 9, (end == std::string::npos ? out.size() : end) - pw - 9, "***");
  }
  return out;
}

// ------------------------------------------------------------------------------ connections

class PostgresMeshStore::Lease {
 public:
  Lease(const PostgresMeshStore* store, PGconn* conn, uint64_t generation)
      : store_(store), conn_(conn), generation_(generation) {}
  Lease(Lease&& o) noexcept : store_(o.store_), conn_(o.conn_), generation_(o.generation_) {
    o.conn_ = nullptr;
  }
  Lease(const Lease&) = delete;
  ~Lease() {
    if (conn_ != nullptr) store_->Release(conn_, generation_, broken());
  }
  PGconn* get() const { return conn_; }
  bool broken() const { return PQstatus(conn_) != CONNECTION_OK; }

 private:
  const PostgresMeshStore* store_;
  PGconn* conn_;
  uint64_t generation_;
};

PostgresMeshStore::PostgresMeshStore(std::string uri, Options options)
    : uri_(std::move(uri)),
      display_(RedactPostgresUri(uri_)),
      options_(options),
      backoff_(options.min_backoff) {}

PostgresMeshStore::~PostgresMeshStore() {
  stopping_ = true;
  if (listener_.joinable()) listener_.join();
  std::lock_guard<std::mutex> lock(mu_);
  for (PGconn* c : idle_) PQfinish(c);
  idle_.clear();
}

absl::Status PostgresMeshStore::Unavailable(absl::string_view what,
                                            absl::string_view detail) const {
  return absl::UnavailableError(
      absl::StrCat("mesh store ", display_, " is unavailable (", what, "): ", OneLine(detail)));
}

absl::StatusOr<PGconn*> PostgresMeshStore::Connect() const {
  // Defaults first; the URI's own parameters override them. The keepalives and the TCP user
  // timeout turn a database that vanished without closing its sockets into an error within
  // about 10 s instead of a call that hangs; lock_timeout and
  // idle_in_transaction_session_timeout bound how long another replica's stalled upload can
  // hold the row of the mesh we want to store.
  const char* keys[] = {"connect_timeout", "keepalives",     "keepalives_idle",
                        "keepalives_interval", "keepalives_count", "tcp_user_timeout",
                        "application_name", "options",     "dbname",
                        nullptr};
  const char* values[] = {"3", "1", "5", "2", "2", "10000", "fuzzygeo-server",
                          "-c lock_timeout=30s -c idle_in_transaction_session_timeout=60s",
                          uri_.c_str(), nullptr};
  PGconn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn == nullptr) return Unavailable("connect", "out of memory");
  if (PQstatus(conn) != CONNECTION_OK) {
    absl::Status s = Unavailable("connect", PQerrorMessage(conn));
    PQfinish(conn);
    return s;
  }
  return conn;
}

absl::StatusOr<PostgresMeshStore::Lease> PostgresMeshStore::Acquire() const {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    if (!idle_.empty()) {
      PGconn* c = idle_.back();
      idle_.pop_back();
      return Lease(this, c, generation_);
    }
    if (open_ < options_.pool_size) {
      const auto now = std::chrono::steady_clock::now();
      if (now < retry_at_) {
        const auto wait =
            std::chrono::duration_cast<std::chrono::milliseconds>(retry_at_ - now).count();
        return Unavailable(absl::StrCat("reconnecting, next attempt in ", wait, " ms"),
                           last_error_);
      }
      ++open_;
      const uint64_t generation = generation_;
      lock.unlock();
      absl::StatusOr<PGconn*> c = Connect();
      lock.lock();
      if (!c.ok()) {
        --open_;
        last_error_ = std::string(c.status().message());
        retry_at_ = std::chrono::steady_clock::now() + backoff_;
        backoff_ = std::min(options_.max_backoff, backoff_ * 2);
        if (!down_) {
          down_ = true;
          spdlog::warn("{}; serving cached meshes, retrying with backoff up to {} ms",
                       last_error_, options_.max_backoff.count());
        }
        cv_.notify_all();
        return c.status();
      }
      backoff_ = options_.min_backoff;
      if (down_) {
        down_ = false;
        spdlog::info("mesh store {}: connected again", display_);
      }
      return Lease(this, *c, generation);
    }
    cv_.wait(lock);
  }
}

void PostgresMeshStore::Release(PGconn* conn, uint64_t generation, bool broken) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (broken || generation != generation_) {
      PQfinish(conn);
      --open_;
      if (broken && generation == generation_) {
        // The database went away or restarted: every idle connection is broken too.
        ++generation_;
        open_ -= static_cast<int>(idle_.size());
        for (PGconn* c : idle_) PQfinish(c);
        idle_.clear();
      }
    } else {
      idle_.push_back(conn);
    }
  }
  cv_.notify_one();
}

template <typename T>
absl::StatusOr<T> PostgresMeshStore::WithConnection(
    absl::string_view what, const std::function<absl::StatusOr<T>(PGconn*)>& op) const {
  for (int attempt = 0;; ++attempt) {
    absl::StatusOr<Lease> lease = Acquire();
    if (!lease.ok()) return lease.status();
    absl::StatusOr<T> result = op(lease->get());
    if (!lease->broken() || attempt == 1) {
      if (lease->broken() && !result.ok() && !absl::IsUnavailable(result.status())) {
        return Unavailable(what, result.status().message());
      }
      return result;
    }
    spdlog::warn("mesh store {}: connection lost during {} ({}); retrying on a new connection",
                 display_, std::string(what),
                 result.ok() ? std::string() : std::string(result.status().message()));
  }
}

namespace {

// The error of a failed statement: UNAVAILABLE when the database is away (or a lock wait
// timed out), INTERNAL otherwise; both name the store and the operation.
absl::Status StatementError(const std::string& display, absl::string_view what, PGconn* conn,
                            const PGresult* r) {
  const char* state = r == nullptr ? nullptr : PQresultErrorField(r, PG_DIAG_SQLSTATE);
  const std::string msg = OneLine(r != nullptr && *PQresultErrorMessage(r)
                                     ? PQresultErrorMessage(r)
                                     : PQerrorMessage(conn));
  if (PQstatus(conn) != CONNECTION_OK || IsTransient(state)) {
    return absl::UnavailableError(
        absl::StrCat("mesh store ", display, " is unavailable (", what, "): ", msg));
  }
  return absl::InternalError(absl::StrCat("mesh store ", display, ": ", what, " failed (SQLSTATE ",
                                          state == nullptr ? "?" : state, "): ", msg));
}

// Runs a statement with text parameters; OK when it returned `expect`.
absl::StatusOr<std::unique_ptr<Result>> Exec(const std::string& display, absl::string_view what,
                                             PGconn* conn, const char* sql,
                                             const std::vector<std::string>& params,
                                             ExecStatusType expect, int result_format = 0) {
  std::vector<const char*> values;
  for (const std::string& p : params) values.push_back(p.c_str());
  auto r = std::make_unique<Result>(PQexecParams(conn, sql, static_cast<int>(values.size()),
                                                 nullptr, values.data(), nullptr, nullptr,
                                                 result_format));
  if (r->r == nullptr || r->status() != expect) {
    return StatementError(display, what, conn, r->r);
  }
  return r;
}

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
    absl::StatusOr<PGconn*> conn = store->Connect();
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
  return store;
}

// ------------------------------------------------------------------------------ operations

absl::StatusOr<bool> PostgresMeshStore::Put(const StoredMeshInfo& info_in, const Mesh& mesh) {
  StoredMeshInfo info = info_in;
  if (info.created_unix_ms == 0) info.created_unix_ms = NowUnixMs();
  const size_t total = CanonicalSize(mesh);
  info.stored_bytes = static_cast<int64_t>(total);
  return WithConnection<bool>("upload", [&](PGconn* conn) -> absl::StatusOr<bool> {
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
      CanonicalChunk(mesh, offset, n, buffer.data());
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
  return WithConnection<StoredMesh>("read", [&](PGconn* conn) -> absl::StatusOr<StoredMesh> {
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
    std::optional<CanonicalSink> sink;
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
  return WithConnection<StoredMeshInfo>(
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
  return WithConnection<bool>("lookup", [&](PGconn* conn) -> absl::StatusOr<bool> {
    auto r = Exec(display_, "lookup", conn, "SELECT 1 FROM fuzzygeo_meshes WHERE id = $1", {id},
                  PGRES_TUPLES_OK);
    if (!r.ok()) return r.status();
    return PQntuples((*r)->r) > 0;
  });
}

absl::Status PostgresMeshStore::Delete(const std::string& id) {
  absl::StatusOr<bool> deleted =
      WithConnection<bool>("delete", [&](PGconn* conn) -> absl::StatusOr<bool> {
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
  return WithConnection<std::vector<StoredMeshInfo>>(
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
      WithConnection<std::pair<int64_t, int64_t>>(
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
  while (!stopping_) {
    if (conn == nullptr) {
      absl::StatusOr<PGconn*> c = Connect();
      if (c.ok()) {
        Result r(PQexec(*c, absl::StrCat("LISTEN ", kDeletedChannel).c_str()));
        if (r.status() == PGRES_COMMAND_OK) {
          conn = *c;
          wait = options_.min_backoff;
          continue;
        }
        PQfinish(*c);
      }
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
