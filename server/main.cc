// fuzzygeo-server: the fuzzygeo gRPC service.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <tuple>

#include "server/process_memory.h"
#include "server/server.h"

int main(int argc, char** argv) {
  fuzzygeo::server::ConfigureAllocator();  // before any thread starts
  using fuzzygeo::server::HandlerLimits;
  fuzzygeo::server::ServerOptions o;
  std::string log_level = "info";
  CLI::App app{"fuzzygeo-server: fuzzy geodesics and consistent sparse correspondences"};
  app.add_option("--listen", o.listen, "HOST:PORT to listen on (port 0 picks a free port)")
      ->capture_default_str();
  app.add_option("--store", o.store,
                 "mesh store: a folder (the embedded on-disk store, created if missing), "
                 "'memory', or a PostgreSQL URI postgresql://USER@HOST:PORT/DB shared by "
                 "several replicas")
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
  HandlerLimits& l = o.limits;
  app.add_option("--max-mesh-vertices", l.max_mesh_vertices, "largest mesh accepted, in vertices")
      ->capture_default_str();
  app.add_option("--max-mesh-faces", l.max_mesh_faces,
                 "largest mesh accepted, in triangles (after triangulating polygons)")
      ->capture_default_str();
  app.add_option("--max-distance-sources", l.max_distance_sources,
                 "most sources in one GetDistanceFields call")
      ->capture_default_str();
  app.add_option("--max-ic-points", l.max_ic_points,
                 "most points in an intersection configuration, a fuzzy-geodesic sum, or either "
                 "side of an ICD ranking or beam search")
      ->capture_default_str();
  app.add_option("--max-exhaustive-points", l.max_exhaustive_points,
                 "largest m for RankPermutations with search = EXHAUSTIVE (m! maps)")
      ->capture_default_str();
  app.add_option("--max-exact-points", l.max_exact_points,
                 "largest m for RankPermutations with search = EXACT (branch and bound)")
      ->capture_default_str();
  app.add_option("--max-beam-target-points", l.max_beam_target_points,
                 "largest m' (target points) for BeamSearch")
      ->capture_default_str();
  app.add_option("--max-beam-width", l.max_beam_width, "largest BeamSearch beam_width")
      ->capture_default_str();
  app.add_option("--max-beam-level-nodes", l.max_beam_level_nodes,
                 "most nodes BeamSearch may generate on one level (about 8 + 4 * level bytes "
                 "each)")
      ->capture_default_str();
  app.add_option("--max-top-k", l.max_top_k, "most maps a ranking or beam search returns")
      ->capture_default_str();
  app.add_option("--max-feature-count", l.max_feature_count,
                 "most feature points DetectFeatures returns")
      ->capture_default_str();
  app.add_option("--max-eigenpairs", l.max_eigenpairs,
                 "most Laplace-Beltrami eigenpairs DetectFeatures computes")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "computations run at once (default: the cores)")
      ->capture_default_str();
  app.add_option("--heavy-nice", o.heavy_nice,
                 "nice value (0-19) of threads doing heavy work, so cheap calls keep their "
                 "latency while the cores are busy (for a machine dedicated to the server); "
                 "0 = off")
      ->capture_default_str();
  app.add_option("--grace-seconds", o.grace_seconds,
                 "on SIGTERM/SIGINT, how long in-flight calls may finish before cancellation")
      ->capture_default_str();
  app.add_option("--request-time-limit", o.default_time_limit_seconds,
                 "seconds a request may run when the client sets no deadline")
      ->capture_default_str();
  app.add_option("--tls-cert", o.access.tls_cert_file,
                 "serve TLS with this PEM certificate chain (with --tls-key)");
  app.add_option("--tls-key", o.access.tls_key_file, "the certificate's PEM private key");
  app.add_option("--tls-client-ca", o.access.tls_client_ca_file,
                 "mutual TLS: accept only clients whose certificate this PEM CA signed");
  app.add_option("--auth-tokens", o.access.auth_tokens_file,
                 "accept only calls with 'authorization: Bearer <token>' for a token in this "
                 "file (one per line, '#' comments; reread on SIGHUP; needs TLS); the health "
                 "service stays open");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (o.heavy_nice < 0 || o.heavy_nice > 19) {
    std::fprintf(stderr, "fuzzygeo-server: invalid option: --heavy-nice = %d must be 0-19\n",
                 o.heavy_nice);
    return 2;
  }
  if (o.threads < 1 || o.cache_bytes < 0 || o.max_message_bytes < 1024 ||
      o.max_message_bytes > std::numeric_limits<int>::max() || o.grace_seconds < 0 ||
      !(o.default_time_limit_seconds > 0) || !(o.default_time_limit_seconds <= 1e7)) {
    std::fprintf(stderr,
                 "fuzzygeo-server: invalid option: --threads must be >= 1, --cache-bytes >= 0, "
                 "--max-message-bytes between 1024 and 2^31 - 1, --grace-seconds >= 0, "
                 "--request-time-limit in (0, 1e7] seconds\n");
    return 2;
  }
  // Every --max-* limit must be at least 1 (2 for point counts, which need a pair).
  for (const auto& [flag, value, least] : std::initializer_list<std::tuple<const char*, int64_t, int>>{
           {"--max-mesh-bytes", l.max_mesh_bytes, 1},
           {"--max-mesh-vertices", l.max_mesh_vertices, 3},
           {"--max-mesh-faces", l.max_mesh_faces, 1},
           {"--max-distance-sources", l.max_distance_sources, 1},
           {"--max-ic-points", l.max_ic_points, 2},
           {"--max-exhaustive-points", l.max_exhaustive_points, 2},
           {"--max-exact-points", l.max_exact_points, 2},
           {"--max-beam-target-points", l.max_beam_target_points, 2},
           {"--max-beam-width", l.max_beam_width, 1},
           {"--max-beam-level-nodes", l.max_beam_level_nodes, 1},
           {"--max-top-k", l.max_top_k, 1},
           {"--max-feature-count", l.max_feature_count, 1},
           {"--max-eigenpairs", l.max_eigenpairs, 2}}) {
    if (value < least) {
      std::fprintf(stderr, "fuzzygeo-server: invalid option: %s = %lld must be >= %d\n", flag,
                   static_cast<long long>(value), least);
      return 2;
    }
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
