#include "server/server.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include "absl/strings/str_cat.h"
#include "fuzzygeo/health/v1/health.pb.h"
#include "server/postgres_mesh_store.h"
#include "server/process_memory.h"
#include "server/reflection_service.h"
#include "server/service.h"

namespace fuzzygeo::server {

namespace {

// Signals may arrive on any thread (gRPC starts some before main), so the handler only writes
// the signal number to a pipe; a watcher thread reads it and acts.
int g_signal_pipe[2] = {-1, -1};

void OnSignal(int sig) {
  const char c = static_cast<char>(sig);
  [[maybe_unused]] ssize_t n = ::write(g_signal_pipe[1], &c, 1);
}

int NextSignal() {
  char c = 0;
  while (::read(g_signal_pipe[0], &c, 1) < 0 && errno == EINTR) {
  }
  return c;
}

constexpr char kServiceName[] = "fuzzygeo.v1.FuzzyGeo";
constexpr char kHealthName[] = "grpc.health.v1.Health";

}  // namespace

absl::Status RunServer(const ServerOptions& options) {
  if (::pipe(g_signal_pipe) != 0) return absl::InternalError("cannot create the signal pipe");
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  ::sigaction(SIGHUP, &action, nullptr);

  std::shared_ptr<TokenAuthenticator> tokens;
  if (!options.access.auth_tokens_file.empty()) {
    absl::StatusOr<std::shared_ptr<TokenAuthenticator>> t =
        TokenAuthenticator::Load(options.access.auth_tokens_file);
    if (!t.ok()) return t.status();
    tokens = *std::move(t);
  }
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      MakeServerCredentials(options.access, tokens);
  if (!credentials.ok()) return credentials.status();

  absl::StatusOr<std::unique_ptr<MeshStore>> store = OpenMeshStore(options.store);
  if (!store.ok()) return store.status();
  DerivedCache cache(options.cache_bytes);
  // A mesh deleted through another replica of a shared store: drop its derived data here too.
  (*store)->SetDeletionListener(
      [&cache](const std::string& id) { cache.EraseKeysWithPrefix(id + "|"); });
  struct ListenerReset {  // destroyed before the cache, on every return path
    MeshStore* store;
    ~ListenerReset() { store->SetDeletionListener(nullptr); }
  } listener_reset{store->get()};
  HandlerLimits limits = options.limits;
  limits.max_response_bytes = options.max_message_bytes;
  int heavy_nice = options.heavy_nice;
  if (heavy_nice > 0 && !ComputeGate::MayLowerHeavyPriority(heavy_nice)) {
    spdlog::warn("--heavy-nice {}: off, this process may not restore a thread's CPU priority "
                 "(needs CAP_SYS_NICE or RLIMIT_NICE 20: systemd LimitNICE=20, podman/docker "
                 "--ulimit nice=20:20); cheap calls share the cores equally with heavy work",
                 heavy_nice);
    heavy_nice = 0;
  }
  RequestHandler handler(store->get(), &cache, options.threads, limits, heavy_nice);
  FuzzyGeoService service(&handler, std::chrono::milliseconds(static_cast<int64_t>(
                                        options.default_time_limit_seconds * 1000)));
  // Reflection resolves services from the generated pool: link the health service's
  // descriptor in (gRPC's own health service is not built from it).
  (void)grpc::health::v1::HealthCheckRequest::descriptor();
  const std::vector<std::string> services = {kServiceName, kHealthName, kReflectionV1,
                                             kReflectionV1Alpha};
  std::unique_ptr<grpc::Service> reflection_v1 = MakeReflectionV1(services);
  std::unique_ptr<grpc::Service> reflection_v1alpha = MakeReflectionV1Alpha(services);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.listen, *credentials, &port);
  builder.RegisterService(&service);
  builder.RegisterService(reflection_v1.get());
  builder.RegisterService(reflection_v1alpha.get());
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options.max_message_bytes));
  // gRPC threads wait for the cache and the compute gate; the gate keeps at most `threads`
  // computations running, so allow many more transport threads than cores: a waiting call
  // costs a blocked thread, while a call over the quota is refused outright. (The quota was
  // max(16, 8 * threads): on 2 cores, 64 clients saw 70% of their calls refused.) Poller
  // threads count against the quota too, hence the margin.
  if (options.max_concurrent_calls < 1) {
    return absl::InvalidArgumentError("--max-concurrent-calls must be >= 1");
  }
  grpc::ResourceQuota quota("fuzzygeo");
  quota.SetMaxThreads(options.max_concurrent_calls + 8);
  builder.SetResourceQuota(quota);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.listen));
  }
  grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService();
  health->SetServingStatus(kServiceName, true);  // "" is SERVING from the start
  const std::string host = options.listen.substr(0, options.listen.rfind(':'));
  std::printf("listening on %s:%d\n", host.c_str(), port);
  std::fflush(stdout);
  spdlog::info("fuzzygeo-server listening on {}:{} ({}), store {} ({} meshes), cache budget {} "
               "bytes, {} compute threads (nice {} while computing)",
               host, port,
               options.access.tls_cert_file.empty()
                   ? "plaintext"
                   : (options.access.tls_client_ca_file.empty() ? "TLS" : "mutual TLS") +
                         std::string(tokens != nullptr ? ", bearer tokens" : ""),
               RedactPostgresUri(options.store), (*store)->num_meshes(), options.cache_bytes,
               options.threads, heavy_nice);

  std::thread waiter([&] {
    int sig = 0;
    while ((sig = NextSignal()) == SIGHUP) {
      if (tokens == nullptr) {
        spdlog::info("SIGHUP: no --auth-tokens file to reload");
        continue;
      }
      absl::StatusOr<int> n = tokens->Reload();
      if (n.ok()) {
        spdlog::info("SIGHUP: reloaded {} bearer tokens from {}", *n,
                     options.access.auth_tokens_file);
      } else {
        spdlog::error("SIGHUP: kept the previous bearer tokens: {}", n.status().ToString());
      }
    }
    // Drain: probes see NOT_SERVING first, then new calls are refused; calls in flight get
    // the grace period, and whatever is left is cancelled and stops at its next check.
    const auto grace = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<int64_t>(options.grace_seconds * 1000));
    health->SetServingStatus(false);
    service.BeginDrain();
    spdlog::info("signal {}: shutting down (grace {} s): NOT_SERVING, new calls refused, {} calls "
                 "in flight",
                 sig, options.grace_seconds, service.in_flight());
    if (!service.WaitIdle(grace)) {
      spdlog::info("grace period over: cancelling {} calls still in flight",
                   service.in_flight());
      service.CancelInFlight();
      // They stop at their next check (well under a second; a running factorisation finishes
      // first).
      service.WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(30));
    }
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  });
  // Evicted values free heap the allocator keeps: return it once a second after evictions
  // (README "Load": the free heap was a third of the overhead of a thrashing cache).
  std::mutex trim_mu;
  std::condition_variable trim_cv;
  bool stopping = false;
  std::thread trimmer([&] {
    int64_t evictions_seen = 0;
    std::unique_lock<std::mutex> lock(trim_mu);
    while (!trim_cv.wait_for(lock, std::chrono::seconds(1), [&] { return stopping; })) {
      int64_t evictions = 0;
      for (const CacheKindStats& k : cache.Stats()) evictions += k.evictions;
      if (evictions != evictions_seen) TrimAllocator();
      evictions_seen = evictions;
    }
  });
  server->Wait();
  {
    std::lock_guard<std::mutex> lock(trim_mu);
    stopping = true;
  }
  trim_cv.notify_all();
  trimmer.join();
  waiter.join();
  spdlog::info("fuzzygeo-server stopped");
  return absl::OkStatus();
}

}  // namespace fuzzygeo::server
