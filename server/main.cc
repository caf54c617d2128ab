// fuzzygeo-server: the fuzzygeo gRPC service.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "server/server.h"

int main(int argc, char** argv) {
  fuzzygeo::server::ServerOptions o;
  std::string log_level = "info";
  CLI::App app{"fuzzygeo-server: fuzzy geodesics and consistent sparse correspondences"};
  app.add_option("--listen", o.listen, "HOST:PORT to listen on (port 0 picks a free port)")
      ->capture_default_str();
  app.add_option("--store", o.store,
                 "mesh store: a folder (the embedded on-disk store, created if missing) or "
                 "'memory'")
      ->capture_default_str();
  app.add_option("--cache-bytes", o.cache_bytes, "byte budget of the derived-data cache")
      ->capture_default_str();
  app.add_option("--max-concurrent-calls", o.max_concurrent_calls,
                 "calls served at once (beyond --threads they wait for a compute slot); more "
                 "are refused with RESOURCE_EXHAUSTED")
      ->capture_default_str();
  app.add_option("--max-message-bytes", o.max_message_bytes,
                 "largest gRPC message accepted or sent, in bytes")
      ->capture_default_str();
  app.add_option("--max-mesh-bytes", o.limits.max_mesh_bytes,
                 "largest mesh upload accepted, in bytes")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "computations run at once (default: the cores)")
      ->capture_default_str();
  app.add_option("--grace-seconds", o.grace_seconds,
                 "on SIGTERM/SIGINT, how long in-flight calls may finish before cancellation")
      ->capture_default_str();
  app.add_option("--request-time-limit", o.default_time_limit_seconds,
                 "seconds a request may run when the client sets no deadline")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (o.threads < 1 || o.cache_bytes < 0 || o.max_message_bytes < 1024 ||
      o.limits.max_mesh_bytes < 1 || o.grace_seconds < 0 || o.default_time_limit_seconds <= 0) {
    std::fprintf(stderr,
                 "fuzzygeo-server: invalid option: --threads must be >= 1, --cache-bytes >= 0, "
                 "--max-message-bytes >= 1024, --max-mesh-bytes >= 1, --grace-seconds >= 0, "
                 "--request-time-limit > 0\n");
    return 2;
  }
  // Logs go to stderr; stdout carries only the "listening on" line scripts wait for.
  spdlog::set_default_logger(spdlog::stderr_color_mt("fuzzygeo"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  absl::Status status = fuzzygeo::server::RunServer(o);
  if (!status.ok()) {
    spdlog::error("{}", status.ToString());
    return 1;
  }
  return 0;
}
