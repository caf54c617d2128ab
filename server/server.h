// Builds and runs the gRPC server: the FuzzyGeo service, health checking and reflection, the
// store and the cache, and graceful shutdown on SIGTERM/SIGINT.
#ifndef FUZZYGEO_SERVER_SERVER_H_
#define FUZZYGEO_SERVER_SERVER_H_

#include <cstdint>
#include <string>
#include <thread>

#include "absl/status/status.h"
#include "server/access.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // HOST:PORT; port 0 picks a free port
  std::string store = "memory";  // a folder (embedded on-disk store), "memory" or postgresql://...
  int64_t cache_bytes = int64_t{2} << 30;  // derived-data cache budget
  int64_t max_message_bytes = int64_t{64} << 20;  // per gRPC message, both directions
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Calls served at once (each holds a gRPC thread, mostly waiting for the compute gate or
  // the cache); one more is refused with RESOURCE_EXHAUSTED "Server Threadpool Exhausted".
  int max_concurrent_calls = 256;
  // Nice value of threads holding a compute slot, so the cheap lane keeps its latency while
  // the cores are busy (compute_gate.h); 0 = off, the default: on a machine shared with other
  // work at normal priority, niced heavy work nearly starves (README "Under pressure"). Off,
  // with a warning, where the process may not restore a thread's priority (needs CAP_SYS_NICE
  // or RLIMIT_NICE 20).
  int heavy_nice = 0;
  double grace_seconds = 10;            // in-flight calls get this long after SIGTERM
  double default_time_limit_seconds = 600;  // for requests that set no deadline
  HandlerLimits limits;
  AccessOptions access;  // TLS and bearer tokens (access.h); none: plaintext
};

// Runs until SIGTERM or SIGINT, then drains: health answers NOT_SERVING at once (for "" and
// fuzzygeo.v1.FuzzyGeo), new calls get UNAVAILABLE, calls in flight have grace_seconds to
// finish, then the rest are cancelled (they stop at their next check), and it returns OK.
// SIGHUP reloads the --auth-tokens file. Prints "listening on HOST:PORT" on stdout once bound.
absl::Status RunServer(const ServerOptions& options);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_SERVER_H_
