#include "server/postgres_connection.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "server/postgres_mesh_store.h"

namespace fuzzygeo::server {
namespace {

// SQLSTATE classes that mean "the database is not there right now": connection exceptions,
// operator intervention (shutdown, restart), insufficient resources (too many connections),
// and lock or idle-transaction timeouts (another replica holds what we wait for).
bool IsTransient(const char* sqlstate) {
  if (sqlstate == nullptr) return true;  // a client-side failure: the connection went away
  const absl::string_view s(sqlstate);
  return absl::StartsWith(s, "08") || absl::StartsWith(s, "57") || absl::StartsWith(s, "53") ||
         s == "55P03" || s == "25P03" || s == "40001" || s == "40P01";
}

}  // namespace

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

absl::StatusOr<std::unique_ptr<Result>> Exec(const std::string& display, absl::string_view what,
                                             PGconn* conn, const char* sql,
                                             const std::vector<std::string>& params,
                                             ExecStatusType expect, int result_format) {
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

PostgresPool::PostgresPool(std::string uri, Options options)
    : uri_(std::move(uri)), display_(RedactPostgresUri(uri_)), options_(options),
      backoff_(options.min_backoff) {}

PostgresPool::~PostgresPool() {
  std::lock_guard<std::mutex> lock(mu_);
  for (PGconn* c : idle_) PQfinish(c);
  idle_.clear();
}

absl::Status PostgresPool::Unavailable(absl::string_view what,
                                            absl::string_view detail) const {
  return absl::UnavailableError(
      absl::StrCat("mesh store ", display_, " is unavailable (", what, "): ", OneLine(detail)));
}

absl::StatusOr<PGconn*> PostgresPool::Connect() const {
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

absl::StatusOr<PostgresPool::Lease> PostgresPool::Acquire() const {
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

void PostgresPool::Release(PGconn* conn, uint64_t generation, bool broken) const {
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

void PostgresPool::WarnRetry(absl::string_view what, const absl::Status& status) const {
  spdlog::warn("mesh store {}: connection lost during {} ({}); retrying on a new connection",
               display_, std::string(what), std::string(status.message()));
}

}  // namespace fuzzygeo::server
