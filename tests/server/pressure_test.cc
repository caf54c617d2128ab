// The server under pressure, end to end (the real fuzzygeo-server on port 0): abandoned work
// stops and frees its slot, cached calls do not queue behind heavy ones, a busy server refuses
// at once, deletes free the cache, probes and reflection see every service, SIGTERM drains.
// Event order comes from the server's log and statistics, never from sleeps.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/wait.h>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "fuzzygeo/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

using ::testing::AnyOf;
using ::testing::HasSubstr;
using client::FuzzyGeoClient;
namespace v1 = client::v1;
namespace pb = ::google::protobuf;

std::string ReadLog(const ServerProcess& s) {
  std::ifstream in(s.log_path());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Waits (up to 120 s, a backstop for a broken server) for `text` in the server's log.
bool WaitForLog(const ServerProcess& s, const std::string& text) {
  for (int i = 0; i < 12000; ++i) {
    if (ReadLog(s).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// A torus of ~41k vertices, perturbed by `seed` so that each call gives a new mesh (id):
// its spectrum takes seconds, long enough to be running while the test acts.
Mesh HeavyMesh(int seed) {
  Mesh m = MakeTorus(1.0, 0.35, 256, 160);
  for (int v = 0; v < m.num_vertices(); ++v) {
    m.vertices(v, 0) += 1e-4 * std::sin(13.0 * v + seed);
  }
  return m;
}

std::string Upload(FuzzyGeoClient& c, const Mesh& m, const std::string& name) {
  absl::StatusOr<v1::UploadMeshResponse> r = c.UploadMesh(m, name);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? r->mesh().mesh_id() : "";
}

// A ranking of 6 tips between two small stars: once its ICs are cached it takes ~ms.
struct CachedRanking {
  v1::RankPermutationsRequest request;
  static CachedRanking Make(FuzzyGeoClient& c) {
    const auto dirs = IcosahedronDirections();
    const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 6);
    const StarShape a = MakeStar(arms, {1.0, 1.2, 1.4, 1.6, 1.8, 2.0}, 0.5, 3);
    const StarShape b = MakeStar(arms, {1.1, 1.3, 1.4, 1.5, 1.9, 2.1}, 0.5, 3);
    CachedRanking r;
    r.request.mutable_source()->set_mesh_id(Upload(c, a.mesh, "star-a"));
    r.request.mutable_target()->set_mesh_id(Upload(c, b.mesh, "star-b"));
    for (int i = 0; i < 6; ++i) {
      r.request.mutable_source()->add_vertex_ids(a.tips[i]);
      r.request.mutable_target()->add_vertex_ids(b.tips[i]);
    }
    r.request.set_top_k(2);
    EXPECT_TRUE(c.RankPermutations(r.request).ok());  // computes and caches both ICs
    return r;
  }
};

v1::DetectFeaturesRequest Features(const std::string& id) {
  v1::DetectFeaturesRequest q;
  q.set_mesh_id(id);
  q.set_count(4);
  return q;
}

int64_t Misses(FuzzyGeoClient& c, const std::string& kind) {
  absl::StatusOr<v1::GetServerStatsResponse> s = c.GetServerStats();
  if (!s.ok()) return -1;
  for (const v1::CacheKindStats& k : s->cache()) {
    if (k.kind() == kind) return k.misses();
  }
  return 0;
}

void WaitForMisses(FuzzyGeoClient& c, const std::string& kind, int64_t n) {
  while (Misses(c, kind) < n) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

// A DetectFeatures call on its own thread that the test can cancel.
class BackgroundCall {
 public:
  BackgroundCall(const std::string& address, v1::DetectFeaturesRequest request,
                 std::chrono::milliseconds deadline = std::chrono::milliseconds(0)) {
    thread_ = std::thread([this, address, request, deadline] {
      auto stub = v1::FuzzyGeo::NewStub(
          grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
      if (deadline.count() > 0) ctx_.set_deadline(std::chrono::system_clock::now() + deadline);
      std::unique_ptr<grpc::ClientReader<v1::DetectFeaturesResponse>> reader =
          stub->DetectFeatures(&ctx_, request);
      v1::DetectFeaturesResponse response;
      while (reader->Read(&response)) {
      }
      status_ = reader->Finish();
      done_ = true;
    });
  }
  ~BackgroundCall() { Join(); }
  void Cancel() { ctx_.TryCancel(); }
  const grpc::Status& Join() {
    if (thread_.joinable()) thread_.join();
    return status_;
  }
  bool done() const { return done_; }

 private:
  grpc::ClientContext ctx_;
  grpc::Status status_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

TEST(PressureTest, AnAbandonedComputationStopsAndFreesItsSlot) {
  ServerProcess server({"--store", "memory", "--threads", "1"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  const std::string heavy = Upload(c, HeavyMesh(1), "heavy");
  {
    BackgroundCall abandoned(server.address(), Features(heavy), std::chrono::milliseconds(300));
    EXPECT_EQ(abandoned.Join().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  // The server stops the spectrum itself (its only waiter gave up) and logs where.
  ASSERT_TRUE(WaitForLog(server, "spectrum of mesh " + heavy.substr(0, 12) + ": stopped after"))
      << ReadLog(server);
  // The one compute slot is free again: a computation of another mesh gets it.
  const std::string small = Upload(c, MakeIcosphere(3), "small");
  v1::GetDistanceFieldsRequest q;
  q.set_mesh_id(small);
  q.add_source_vertex_ids(0);
  client::ClientOptions o;
  o.timeout = std::chrono::seconds(60);
  FuzzyGeoClient bounded(server.address(), o);
  EXPECT_TRUE(bounded.GetDistanceFields(q).ok());
  EXPECT_EQ(server.Stop(), 0);
}

TEST(PressureTest, CachedCallsDoNotQueueBehindHeavyWork) {
  ServerProcess server({"--store", "memory", "--threads", "1"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  const CachedRanking ranking = CachedRanking::Make(c);
  const std::string heavy = Upload(c, HeavyMesh(2), "heavy");
  BackgroundCall cold(server.address(), Features(heavy));
  WaitForMisses(c, "spectrum", 1);  // it holds the only compute slot now
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(c.RankPermutations(ranking.request).ok());
    ASSERT_TRUE(c.GetServerStats().ok());
    ASSERT_TRUE(c.ListMeshes().ok());
  }
  EXPECT_FALSE(cold.done()) << "the cached calls must have finished while the heavy one ran";
  cold.Cancel();
  EXPECT_EQ(cold.Join().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_EQ(server.Stop(), 0);
}

TEST(PressureTest, ABusyServerRefusesAtOnceWhatCouldNotStartInTime) {
  ServerProcess server({"--store", "memory", "--threads", "1"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  // One complete spectrum teaches the server what one costs.
  ASSERT_TRUE(c.DetectFeatures(Features(Upload(c, HeavyMesh(3), "a"))).ok());
  // Both uploads first: an upload takes a slot too, so one sent while `b`'s spectrum runs
  // would wait for it, and the hurried call would meet whatever stage `b` had reached.
  const std::string b = Upload(c, HeavyMesh(4), "b");
  const std::string late = Upload(c, HeavyMesh(5), "c");
  BackgroundCall running(server.address(), Features(b));
  WaitForMisses(c, "spectrum", 2);  // `b`'s spectrum holds the only slot, seconds to go
  client::ClientOptions o;
  o.timeout = std::chrono::milliseconds(300);
  FuzzyGeoClient hurried(server.address(), o);
  absl::StatusOr<client::DetectedFeatures> refused = hurried.DetectFeatures(Features(late));
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("server busy: 0 queued"));
  running.Cancel();
  running.Join();
  EXPECT_EQ(server.Stop(), 0);
}

// Once the server knows what a spectrum costs, a computation whose waiters' deadlines all fall
// before its expected end is not started: the slot goes back at once, and the caller hears
// why before its own deadline (without it, the client's deadline would expire first and say
// nothing).
TEST(PressureTest, WorkThatCouldNotEndBeforeTheDeadlineIsNotStarted) {
  ServerProcess server({"--store", "memory", "--threads", "1"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  ASSERT_TRUE(c.DetectFeatures(Features(Upload(c, HeavyMesh(6), "a"))).ok());  // the lesson
  const std::string fresh = Upload(c, HeavyMesh(7), "b");
  client::ClientOptions o;
  // Well under half the lesson's cost (~1 s here), and long enough for the refusal to be sent
  // on a busy machine.
  o.timeout = std::chrono::milliseconds(200);
  FuzzyGeoClient hurried(server.address(), o);
  absl::StatusOr<client::DetectedFeatures> refused = hurried.DetectFeatures(Features(fresh));
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kDeadlineExceeded) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()),
              HasSubstr("would pass before the computation finished (stopped in the spectrum's "
                        "start, about"));
  // Logged as a stop in the slot, at its start.
  ASSERT_TRUE(WaitForLog(server, "(stopped in the spectrum's start, about")) << ReadLog(server);
  // Without a deadline the same computation runs.
  EXPECT_TRUE(c.DetectFeatures(Features(fresh)).ok());
  EXPECT_EQ(server.Stop(), 0);
}

int64_t CacheBytes(FuzzyGeoClient& c) {
  absl::StatusOr<v1::GetServerStatsResponse> s = c.GetServerStats();
  return s.ok() ? s->cache_bytes() : -1;
}

TEST(PressureTest, DeleteMeshFreesEveryCachedValueOfTheMesh) {
  ServerProcess server({"--store", "memory"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  auto ic = [&](const std::string& id) {
    v1::GetIntersectionConfigurationRequest q;
    q.set_mesh_id(id);
    for (int p : {0, 100, 200, 300}) q.add_vertex_ids(p);
    ASSERT_TRUE(c.GetIntersectionConfiguration(q).ok());
  };
  const std::string keep = Upload(c, MakeIcosphere(3), "keep");
  ic(keep);
  const int64_t keep_bytes = CacheBytes(c);
  const std::string drop = Upload(c, MakeTorus(1.0, 0.3, 48, 24), "drop");
  ic(drop);
  ASSERT_TRUE(c.DetectFeatures(Features(drop)).ok());
  ASSERT_GT(CacheBytes(c), keep_bytes);
  ASSERT_TRUE(c.DeleteMesh(drop).ok());
  EXPECT_EQ(CacheBytes(c), keep_bytes) << "every value of the deleted mesh must be freed";
  absl::StatusOr<v1::GetServerStatsResponse> stats = c.GetServerStats();
  ASSERT_TRUE(stats.ok());
  for (const v1::CacheKindStats& k : stats->cache()) {
    EXPECT_EQ(k.entries(), k.kind() == "spectrum" ? 0 : 1) << k.kind() << ": only `keep` is left";
  }
  EXPECT_EQ(server.Stop(), 0);
}

TEST(PressureTest, DeleteStopsTheMeshsComputationsInFlightAndKeepsThemOut) {
  ServerProcess server({"--store", "memory"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  const int64_t empty = CacheBytes(c);
  const std::string heavy = Upload(c, HeavyMesh(6), "heavy");
  BackgroundCall running(server.address(), Features(heavy));
  WaitForMisses(c, "spectrum", 1);
  ASSERT_TRUE(c.DeleteMesh(heavy).ok());
  const grpc::Status s = running.Join();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << s.error_message();
  EXPECT_THAT(s.error_message(), HasSubstr("was deleted"));
  EXPECT_EQ(CacheBytes(c), empty) << "the deleted mesh's values must all be gone";
  EXPECT_EQ(server.Stop(), 0);
}

// MatchShapes prepares both meshes at once; when one side fails the other stops instead of
// finishing its cold spectrum for nothing. Here the source was never uploaded (NOT_FOUND at
// once) and the target is a fresh ~41k-vertex torus: when the call returns, the target's side
// has ended, and its spectrum is not in the cache (it either never started or stops at its
// next check and logs so). Before, the call returned only once that spectrum was computed
// and cached.
TEST(PressureTest, AFailedSideOfMatchShapesStopsTheOther) {
  ServerProcess server({"--store", "memory", "--threads", "2"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  const std::string heavy = Upload(c, HeavyMesh(7), "heavy");
  v1::MatchShapesRequest q;
  q.set_source_mesh_id(std::string(64, 'f'));
  q.set_target_mesh_id(heavy);
  absl::StatusOr<client::ShapeMatch> r = c.MatchShapes(q);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound) << r.status();
  EXPECT_THAT(r.status().message(), HasSubstr(std::string(12, 'f')));
  auto spectrum = [&]() {
    absl::StatusOr<v1::GetServerStatsResponse> stats = c.GetServerStats();
    EXPECT_TRUE(stats.ok()) << stats.status();
    v1::CacheKindStats out;
    for (const v1::CacheKindStats& k : stats->cache()) {
      if (k.kind() == "spectrum") out = k;
    }
    return out;
  };
  ASSERT_EQ(spectrum().entries(), 0) << "the target's spectrum must not have been finished";
  if (spectrum().misses() > 0) {
    ASSERT_TRUE(WaitForLog(server, "spectrum of mesh " + heavy.substr(0, 12) + ": stopped after"))
        << ReadLog(server);
    EXPECT_EQ(spectrum().entries(), 0);
  }
  EXPECT_EQ(server.Stop(), 0);
}

TEST(PressureTest, HealthAnswersPerServiceName) {
  ServerProcess server({"--store", "memory"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  auto health = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  for (const char* name : {"", "fuzzygeo.v1.FuzzyGeo"}) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest q;
    q.set_service(name);
    grpc::health::v1::HealthCheckResponse r;
    ASSERT_TRUE(health->Check(&ctx, q, &r).ok()) << name;
    EXPECT_EQ(r.status(), grpc::health::v1::HealthCheckResponse::SERVING) << name;
  }
  grpc::ClientContext ctx;
  grpc::health::v1::HealthCheckRequest q;
  q.set_service("no.such.Service");
  grpc::health::v1::HealthCheckResponse r;
  EXPECT_EQ(health->Check(&ctx, q, &r).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(server.Stop(), 0);
}

// ------------------------------------------------------------- a reflection-only client

// Everything a client learns from reflection alone, in one stream: the services, and a
// descriptor pool built only from the files the server sent.
// The generated types of one reflection version.
template <typename S, typename Q, typename R>
struct Version {
  using ServerReflection = S;
  using ServerReflectionRequest = Q;
  using ServerReflectionResponse = R;
};
namespace r1 = ::grpc::reflection::v1;
namespace r1a = ::grpc::reflection::v1alpha;
using V1 = Version<r1::ServerReflection, r1::ServerReflectionRequest, r1::ServerReflectionResponse>;
using V1Alpha =
    Version<r1a::ServerReflection, r1a::ServerReflectionRequest, r1a::ServerReflectionResponse>;

template <typename Reflection>
struct Reflected {
  std::vector<std::string> services;
  pb::DescriptorPool pool;
  std::string error;

  explicit Reflected(const std::shared_ptr<grpc::Channel>& channel) {
    auto stub = Reflection::ServerReflection::NewStub(channel);
    grpc::ClientContext ctx;
    auto stream = stub->ServerReflectionInfo(&ctx);
    typename Reflection::ServerReflectionRequest q;
    typename Reflection::ServerReflectionResponse r;
    q.set_list_services("*");
    if (!stream->Write(q) || !stream->Read(&r)) {
      error = "no list_services answer";
      return;
    }
    for (const auto& s : r.list_services_response().service()) services.push_back(s.name());
    for (const std::string& service : services) {
      q.set_file_containing_symbol(service);
      if (!stream->Write(q) || !stream->Read(&r)) {
        error = "stream closed";
        return;
      }
      if (r.has_error_response()) {
        error = absl::StrCat(service, ": ", r.error_response().error_message());
        return;
      }
      for (const std::string& bytes : r.file_descriptor_response().file_descriptor_proto()) {
        pb::FileDescriptorProto file;
        file.ParseFromString(bytes);
        if (pool.FindFileByName(file.name()) == nullptr && pool.BuildFile(file) == nullptr) {
          error = absl::StrCat("cannot build ", file.name(), " (a dependency missing?)");
          return;
        }
      }
      if (pool.FindServiceByName(service) == nullptr) {
        error = absl::StrCat(service, " does not resolve");
        return;
      }
    }
    stream->WritesDone();
    stream->Finish();
  }
};

// Calls grpc.health.v1.Health/Check with messages built from the reflected descriptors only.
std::string HealthStatusByReflection(const std::shared_ptr<grpc::Channel>& channel,
                                     const pb::DescriptorPool& pool, const std::string& service) {
  const pb::MethodDescriptor* check =
      pool.FindServiceByName("grpc.health.v1.Health")->FindMethodByName("Check");
  pb::DynamicMessageFactory factory(&pool);
  std::unique_ptr<pb::Message> request(factory.GetPrototype(check->input_type())->New());
  request->GetReflection()->SetString(request.get(),
                                      check->input_type()->FindFieldByName("service"), service);
  const std::string bytes = request->SerializeAsString();
  grpc::Slice slice(bytes);
  grpc::ByteBuffer buffer(&slice, 1);
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  auto call = stub.PrepareUnaryCall(&ctx, "/grpc.health.v1.Health/Check", buffer, &cq);
  call->StartCall();
  grpc::ByteBuffer reply;
  grpc::Status status;
  call->Finish(&reply, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  if (!status.ok()) return "error " + status.error_message();
  std::vector<grpc::Slice> slices;
  (void)reply.Dump(&slices);
  std::string out;
  for (const grpc::Slice& s : slices) out.append(reinterpret_cast<const char*>(s.begin()), s.size());
  std::unique_ptr<pb::Message> response(factory.GetPrototype(check->output_type())->New());
  response->ParseFromString(out);
  const pb::FieldDescriptor* field = check->output_type()->FindFieldByName("status");
  return response->GetReflection()->GetEnum(*response, field)->name();
}

template <typename Reflection>
void ExpectReflectionServesEverything(const std::string& address) {
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  Reflected<Reflection> r(channel);
  ASSERT_EQ(r.error, "");
  EXPECT_THAT(r.services, ::testing::IsSupersetOf(
                              {"fuzzygeo.v1.FuzzyGeo", "grpc.health.v1.Health",
                               "grpc.reflection.v1.ServerReflection",
                               "grpc.reflection.v1alpha.ServerReflection"}));
  const pb::ServiceDescriptor* fg = r.pool.FindServiceByName("fuzzygeo.v1.FuzzyGeo");
  ASSERT_NE(fg, nullptr);
  EXPECT_NE(fg->FindMethodByName("RankPermutations"), nullptr);
  EXPECT_EQ(HealthStatusByReflection(channel, r.pool, ""), "SERVING");
  EXPECT_EQ(HealthStatusByReflection(channel, r.pool, "fuzzygeo.v1.FuzzyGeo"), "SERVING");
}

TEST(PressureTest, AReflectionOnlyClientResolvesAndCallsEveryService) {
  ServerProcess server({"--store", "memory"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  ExpectReflectionServesEverything<V1>(server.address());
  ExpectReflectionServesEverything<V1Alpha>(server.address());
  EXPECT_EQ(server.Stop(), 0);
}

// ------------------------------------------------------------------------------- drain

TEST(PressureTest, SigtermUnderLoadDrainsAndExitsZero) {
  // A grace period shorter than what is left of the heavy calls' spectra (40,960 vertices,
  // ~0.8 s of CPU each, SIGTERM ~0.1 s after they start): with 1 s, on a quiet machine a heavy
  // call could finish inside it and answer OK (seen once in a parallel ctest run).
  ServerProcess server({"--store", "memory", "--grace-seconds", "0.3"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  FuzzyGeoClient c(server.address());
  const CachedRanking ranking = CachedRanking::Make(c);
  BackgroundCall heavy1(server.address(), Features(Upload(c, HeavyMesh(7), "h1")));
  BackgroundCall heavy2(server.address(), Features(Upload(c, HeavyMesh(8), "h2")));
  WaitForMisses(c, "spectrum", 2);

  std::atomic<bool> stop{false};
  std::atomic<int> ok_calls{0}, unavailable{0}, other{0};
  std::vector<std::string> others;
  std::mutex mu;
  std::vector<std::thread> cheap;
  for (int i = 0; i < 8; ++i) {
    cheap.emplace_back([&] {
      client::ClientOptions o;
      o.timeout = std::chrono::seconds(60);  // a hanging call would fail the test, not hang it
      FuzzyGeoClient mine(server.address(), o);
      while (!stop) {
        absl::Status s = mine.RankPermutations(ranking.request).status();
        if (s.ok()) {
          ++ok_calls;
        } else if (absl::IsUnavailable(s)) {
          ++unavailable;
          if (unavailable > 40) break;  // refused or gone: the drain has begun
        } else {
          ++other;
          std::lock_guard<std::mutex> lock(mu);
          others.push_back(s.ToString());
        }
      }
    });
  }
  while (ok_calls < 50) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(::kill(server.pid(), SIGTERM), 0);
  // Probes see NOT_SERVING while the server drains.
  auto health = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  bool saw_not_serving = false;
  for (int i = 0; i < 2000 && !saw_not_serving; ++i) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest q;
    q.set_service("fuzzygeo.v1.FuzzyGeo");
    grpc::health::v1::HealthCheckResponse r;
    const grpc::Status s = health->Check(&ctx, q, &r);
    if (!s.ok()) break;  // the server closed its port
    saw_not_serving = r.status() == grpc::health::v1::HealthCheckResponse::NOT_SERVING;
  }
  EXPECT_TRUE(saw_not_serving);
  const grpc::Status h1 = heavy1.Join(), h2 = heavy2.Join();
  stop = true;
  for (std::thread& t : cheap) t.join();
  const int status = server.Stop();  // already exiting: this waits for it
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status << "\n" << ReadLog(server);
  // The heavy calls were cancelled at the end of the grace period; the cheap ones finished or
  // were refused, none failed otherwise or hung.
  for (const grpc::Status& h : {h1, h2}) {
    EXPECT_THAT(h.error_code(), AnyOf(grpc::StatusCode::CANCELLED, grpc::StatusCode::UNAVAILABLE))
        << h.error_message();
  }
  EXPECT_THAT(h1.error_message() + h2.error_message(), HasSubstr("shutting down"));
  EXPECT_EQ(other.load(), 0) << (others.empty() ? "" : others[0]);
  EXPECT_GT(unavailable.load(), 0);
  EXPECT_TRUE(WaitForLog(server, "grace period over"));
}

}  // namespace
}  // namespace fuzzygeo::testing
