// Internal to the PostgreSQL mesh store (postgres_mesh_store.h): a pool of libpq connections
// with reconnection backoff, and the small libpq helpers the store's statements use. Only the
// store includes this header (it brings in libpq-fe.h).
#ifndef FUZZYGEO_SERVER_POSTGRES_CONNECTION_H_
#define FUZZYGEO_SERVER_POSTGRES_CONNECTION_H_

#include <libpq-fe.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace fuzzygeo::server {

// libpq's messages end with a newline and may continue on tab-indented lines: one line.
std::string OneLine(absl::string_view text);

// Binary-format integers in results are big-endian.
int64_t ReadInt8(const char* p);
int32_t ReadInt4(const char* p);

// A PGresult freed on scope exit.
struct Result {
  explicit Result(PGresult* r) : r(r) {}
  Result(const Result&) = delete;
  ~Result() { PQclear(r); }
  ExecStatusType status() const { return PQresultStatus(r); }
  PGresult* r;
};

// The error of a failed statement: UNAVAILABLE when the database is away (or a lock wait
// timed out), INTERNAL otherwise; both name the store and the operation.
absl::Status StatementError(const std::string& display, absl::string_view what, PGconn* conn,
                            const PGresult* r);

// Runs a statement with text parameters; OK when it returned `expect`.
absl::StatusOr<std::unique_ptr<Result>> Exec(const std::string& display, absl::string_view what,
                                             PGconn* conn, const char* sql,
                                             const std::vector<std::string>& params,
                                             ExecStatusType expect, int result_format = 0);

// A pool of at most `pool_size` connections to one database, each used by one thread at a time.
// A lost connection is an UNAVAILABLE error naming the store (its URI without the password);
// when connecting fails, further attempts wait an exponential backoff (min_backoff doubling up
// to max_backoff), during which calls fail at once rather than queueing; the first call after
// the backoff reconnects.
class PostgresPool {
 public:
  struct Options {
    int pool_size = 8;
    std::chrono::milliseconds min_backoff{100};
    std::chrono::milliseconds max_backoff{2000};
  };

  PostgresPool(std::string uri, Options options);
  ~PostgresPool();

  const std::string& display() const { return display_; }  // the URI, password redacted
  const Options& options() const { return options_; }

  // A new connection outside the pool (the caller PQfinishes it), with keepalives and timeouts.
  absl::StatusOr<PGconn*> Connect() const;
  absl::Status Unavailable(absl::string_view what, absl::string_view detail) const;

  // Runs `op` on a pooled connection; if the connection turns out to be broken, drops the
  // pool's idle connections (a restarted database broke them all) and retries once.
  template <typename T>
  absl::StatusOr<T> WithConnection(absl::string_view what,
                                   const std::function<absl::StatusOr<T>(PGconn*)>& op) const;

 private:
  // A pooled connection, returned to the pool (or closed, if it broke) by its destructor.
  class Lease {
   public:
    Lease(const PostgresPool* pool, PGconn* conn, uint64_t generation)
        : pool_(pool), conn_(conn), generation_(generation) {}
    Lease(Lease&& o) noexcept : pool_(o.pool_), conn_(o.conn_), generation_(o.generation_) {
      o.conn_ = nullptr;
    }
    Lease(const Lease&) = delete;
    ~Lease() {
      if (conn_ != nullptr) pool_->Release(conn_, generation_, broken());
    }
    PGconn* get() const { return conn_; }
    bool broken() const { return PQstatus(conn_) != CONNECTION_OK; }

   private:
    const PostgresPool* pool_;
    PGconn* conn_;
    uint64_t generation_;
  };

  absl::StatusOr<Lease> Acquire() const;
  void Release(PGconn* conn, uint64_t generation, bool broken) const;
  void WarnRetry(absl::string_view what, const absl::Status& status) const;

  const std::string uri_;
  const std::string display_;
  const Options options_;

  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  mutable std::vector<PGconn*> idle_;                 // guarded by mu_
  mutable int open_ = 0;                              // connections open or being opened
  mutable uint64_t generation_ = 0;                   // bumped when the connections broke
  mutable std::chrono::steady_clock::time_point retry_at_{};  // no connect before this
  mutable std::chrono::milliseconds backoff_;
  mutable std::string last_error_;
  mutable bool down_ = false;                         // logged once per outage
};

template <typename T>
absl::StatusOr<T> PostgresPool::WithConnection(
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
    WarnRetry(what, result.status());
  }
}

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_POSTGRES_CONNECTION_H_
