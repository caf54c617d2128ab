#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cerrno>
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "server/postgres_mesh_store.h"
#include "server/service.h"

namespace fuzzygeo::server {

namespace {

// SIGTERM/SIGINT may arrive on any thread (gRPC starts some before main), so the handler only
// writes the signal number to a pipe; a watcher thread reads it and shuts the server down.
int g_signal_pipe[2] = {-1, -1};

void OnSignal(int sig) {
  const char c = static_cast<char>(sig);
  [[maybe_unused]] ssize_t n = ::write(g_signal_pipe[1], &c, 1);
}

}  // namespace

absl::Status RunServer(const ServerOptions& options) {
  if (::pipe(g_signal_pipe) != 0) return absl::InternalError("cannot create the signal pipe");
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);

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
  RequestHandler handler(store->get(), &cache, options.threads, limits);
  FuzzyGeoService service(&handler, std::chrono::milliseconds(static_cast<int64_t>(
                                        options.default_time_limit_seconds * 1000)));

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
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
  const std::string host = options.listen.substr(0, options.listen.rfind(':'));
  std::printf("listening on %s:%d\n", host.c_str(), port);
  std::fflush(stdout);
  spdlog::info("fuzzygeo-server listening on {}:{}, store {} ({} meshes), cache budget {} bytes, "
               "{} compute threads",
               host, port, RedactPostgresUri(options.store), (*store)->num_meshes(), options.cache_bytes,
               options.threads);

  std::thread waiter([&] {
    char c = 0;
    while (::read(g_signal_pipe[0], &c, 1) < 0 && errno == EINTR) {
    }
    const int sig = c;
    spdlog::info("signal {}: shutting down (grace {} s)", sig, options.grace_seconds);
    server->Shutdown(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(static_cast<int64_t>(options.grace_seconds * 1000)));
  });
  server->Wait();
  waiter.join();
  spdlog::info("fuzzygeo-server stopped");
  return absl::OkStatus();
}

}  // namespace fuzzygeo::server
