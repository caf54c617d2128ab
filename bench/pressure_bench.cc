// The server under pressure (issue 16), in one run against the fuzzygeo-server this build made
// (--store memory, on 127.0.0.1 port 0): the latency of a cached RankPermutations (its ICs
// cached, so it needs no compute slot)
//   A. alone,
//   B. while two cold DetectFeatures on ~100k-vertex meshes hold both compute slots,
//   C. while 16 heavy DetectFeatures on fresh ~100k-vertex meshes arrive at once with a 300 ms
//      deadline each (abandoned by their clients),
// as p50 / p99 and as ratios to A (the machine is shared and noisy: ratios within one run are
// the figures to compare). Then, from the server's log, how long after its deadline each
// abandoned computation gave its compute slot back ("release delay"), per stage; the same
// p99 ratio for a chain of thread hand-offs beside two spinning threads, without server or
// gRPC (the scheduler's own share of B's ratio); and the stop checks of each stage in process.
//
//   pressure_bench [--samples 300] [--nu 320 --nv 320] [--threads 2] [--heavy-nice 19]
//
// Goals (issue 16): p99 under load within 3x of p99 alone and under 50 ms; every abandoned
// request frees its slot within 100 ms of its deadline.
#include <grpcpp/grpcpp.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"
#include "core/mesh/operators.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/util/sparse_cholesky.h"
#include "core/util/sparse_ldlt_pivots.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo::bench {
namespace {

using client::FuzzyGeoClient;
namespace v1 = client::v1;
using Clock = std::chrono::steady_clock;
using Wall = std::chrono::system_clock;

struct Options {
  int samples = 300;
  int nu = 320, nv = 320;  // torus grid: nu * nv vertices
  int threads = 2;
  int abandoned = 16;
  int deadline_ms = 300;
  int heavy_nice = 19;  // the server's --heavy-nice (0: heavy work at the cheap lane's priority)
  int stretches_only = 0;  // 1: only the in-process table of stop checks (no server)
};

// ------------------------------------------------------------------------------ the server

struct Server {
  pid_t pid = -1;
  std::string address;
  std::string log_path;
};

absl::StatusOr<Server> StartServer(const Options& o) {
  char dir_template[] = "/tmp/pressure_benchXXXXXX";
  if (::mkdtemp(dir_template) == nullptr) return absl::InternalError("mkdtemp failed");
  Server s;
  s.log_path = std::string(dir_template) + "/server.log";
  const std::string out_path = std::string(dir_template) + "/stdout";
  std::vector<std::string> args = {FUZZYGEO_SERVER_BINARY, "--store", "memory", "--listen",
                                   "127.0.0.1:0", "--threads", std::to_string(o.threads),
                                   "--cache-bytes", std::to_string(int64_t{2} << 30),
                                   "--heavy-nice", std::to_string(o.heavy_nice)};
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(out_path.c_str(), "w", stdout);
    std::freopen(s.log_path.c_str(), "w", stderr);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  s.pid = pid;
  for (int i = 0; i < 2000; ++i) {
    std::ifstream in(out_path);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    const size_t at = text.find("listening on ");
    if (at != std::string::npos && text.find('\n', at) != std::string::npos) {
      s.address = text.substr(at + 13, text.find('\n', at) - at - 13);
      return s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return absl::UnavailableError("the server did not start");
}

// SIGTERM and wait; the exit status as from waitpid.
int StopServer(const Server& s) {
  ::kill(s.pid, SIGTERM);
  int status = -1;
  ::waitpid(s.pid, &status, 0);
  return status;
}

// ------------------------------------------------------------------------------ the workload

Mesh BigMesh(const Options& o, int seed) {
  Mesh m = MakeTorus(1.0, 0.35, o.nu, o.nv);
  for (int v = 0; v < m.num_vertices(); ++v) m.vertices(v, 0) += 1e-4 * std::sin(13.0 * v + seed);
  return m;
}

v1::DetectFeaturesRequest Features(const std::string& id) {
  v1::DetectFeaturesRequest q;
  q.set_mesh_id(id);
  q.set_count(8);
  return q;
}

int64_t SpectrumMisses(FuzzyGeoClient& c) {
  absl::StatusOr<v1::GetServerStatsResponse> s = c.GetServerStats();
  if (!s.ok()) return -1;
  for (const v1::CacheKindStats& k : s->cache()) {
    if (k.kind() == "spectrum") return k.misses();
  }
  return 0;
}

struct Latencies {
  std::vector<double> ms;
  int errors = 0;
  double Quantile(double q) const {
    if (ms.empty()) return NAN;
    std::vector<double> v = ms;
    std::sort(v.begin(), v.end());
    const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(q * v.size())) - 1);
    return v[i];
  }
};

// `n` cached rankings one after the other; the latency of each that succeeded.
Latencies MeasureRankings(FuzzyGeoClient& c, const v1::RankPermutationsRequest& q, int n) {
  Latencies l;
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    const bool ok = c.RankPermutations(q).ok();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (ok) {
      l.ms.push_back(ms);
    } else {
      ++l.errors;
    }
  }
  return l;
}

// One DetectFeatures on its own channel and thread, cancellable, with an optional deadline.
class HeavyCall {
 public:
  HeavyCall(const std::string& address, const std::string& mesh_id, int deadline_ms) {
    thread_ = std::thread([this, address, mesh_id, deadline_ms] {
      auto stub = v1::FuzzyGeo::NewStub(
          grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
      sent_ = Wall::now();
      if (deadline_ms > 0) ctx_.set_deadline(sent_ + std::chrono::milliseconds(deadline_ms));
      auto reader = stub->DetectFeatures(&ctx_, Features(mesh_id));
      v1::DetectFeaturesResponse r;
      while (reader->Read(&r)) {
      }
      status_ = reader->Finish();
      answered_ = Wall::now();
      done_ = true;
    });
  }
  ~HeavyCall() { Join(); }
  void Cancel() {
    cancelled_at_ = Wall::now();
    ctx_.TryCancel();
  }
  void Join() {
    if (thread_.joinable()) thread_.join();
  }
  bool done() const { return done_; }
  const grpc::Status& status() const { return status_; }
  Wall::time_point sent() const { return sent_; }
  Wall::time_point answered() const { return answered_; }
  Wall::time_point cancelled_at() const { return cancelled_at_; }

 private:
  grpc::ClientContext ctx_;
  grpc::Status status_;
  Wall::time_point sent_, answered_, cancelled_at_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

// ------------------------------------------------------------------ the server's log lines

// "2026-12-15T22:10:01.123 info spectrum of mesh 0123456789ab: stopped after 312 ms in its
// slot: ..." (server/main.cc's pattern, local time) -> (time, stage, mesh prefix).
struct StopLine {
  Wall::time_point at;
  std::string stage;
  std::string mesh;
};

std::vector<StopLine> ReadStopLines(const std::string& log_path) {
  std::vector<StopLine> out;
  std::ifstream in(log_path);
  std::string line;
  while (std::getline(in, line)) {
    const size_t stop = line.find(": stopped after ");
    const size_t of = line.find(" of mesh ");
    const size_t level_end = line.find(' ', 24);
    if (stop == std::string::npos || of == std::string::npos || line.size() < 30 ||
        line[10] != 'T' || level_end == std::string::npos || level_end > of) {
      continue;
    }
    std::tm tm{};
    if (::strptime(line.c_str(), "%Y-%m-%dT%H:%M:%S", &tm) == nullptr) continue;
    tm.tm_isdst = -1;
    StopLine s;
    s.at = Wall::from_time_t(::mktime(&tm)) + std::chrono::milliseconds(std::atoi(line.c_str() + 20));
    s.stage = line.substr(level_end + 1, of - level_end - 1);
    s.mesh = line.substr(of + 9, stop - of - 9);
    out.push_back(s);
  }
  return out;
}

std::string Fmt(double v) { return std::isnan(v) ? "-" : absl::StrFormat("%.2f", v); }

// ------------------------------------------------------- what a stop cannot interrupt

// The times of every stop check a computation makes (a checkpoint that only records), and
// the estimated end each look ahead (StopCondition::CheckAhead) asked about, by the index of
// the check it follows.
struct CheckTimes {
  std::vector<Clock::time_point> at;
  std::map<size_t, Clock::time_point> ahead;
  StopCondition Condition() {
    StopCondition s;
    s.set_checkpoint([this] {
      at.push_back(Clock::now());
      return absl::OkStatus();
    });
    s.set_stopped_by_callback([this](Clock::time_point finish) {
      if (!at.empty()) ahead[at.size() - 1] = finish;
      return false;
    });
    return s;
  }
};

// The stretches between two checks (or from the start to the first, the last to the end):
// the longest, ms; how many exceed 50 ms; and the share of deadlines, placed uniformly over
// the computation, that its next check meets within 100 ms (a deadline t ms before the end
// of its stretch is noticed t ms late). A stretch that a look ahead began is refused at its
// start for a deadline before its estimated end: only later deadlines can be noticed late.
struct StretchSummary {
  double worst_ms = 0;
  double latest_ms = 0;  // the latest a deadline is noticed (the longest unforeseen part)
  int over_50 = 0;
  double within_100 = 1;
};
StretchSummary Stretches(Clock::time_point start, const CheckTimes& checks,
                         Clock::time_point end) {
  std::vector<Clock::time_point> t = {start};
  t.insert(t.end(), checks.at.begin(), checks.at.end());
  t.push_back(end);
  StretchSummary s;
  double total = 0, late = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    const double ms = std::chrono::duration<double, std::milli>(t[i] - t[i - 1]).count();
    s.worst_ms = std::max(s.worst_ms, ms);
    s.over_50 += ms > 50;
    total += ms;
    double unforeseen = ms;  // the part of the stretch after its estimated end, if any
    if (i >= 2) {
      if (auto a = checks.ahead.find(i - 2); a != checks.ahead.end()) {
        unforeseen = std::chrono::duration<double, std::milli>(
                         t[i] - std::clamp(a->second, t[i - 1], t[i]))
                         .count();
      }
    }
    s.latest_ms = std::max(s.latest_ms, unforeseen);
    late += std::max(0.0, unforeseen - 100);
  }
  if (total > 0) s.within_100 = 1 - late / total;
  return s;
}

// In this process, one thread, the machine otherwise as it is: each stage the heavy calls
// above run, on one of their meshes, with the longest stretch it runs without a stop check.
// That stretch bounds how late an abandoned request gives its slot back (under load it
// stretches with the cores' share the computation gets).
void PrintUninterruptibleStretches(const Options& o) {
  const Mesh mesh = BigMesh(o, 0);
  const std::string off = EncodeMeshOff(mesh);
  Table t({"stage (" + std::to_string(mesh.num_vertices()) + " vertices)", "total ms",
           "stop checks", "longest stretch without one, ms", "stretches > 50 ms",
           "latest notice of a deadline, ms", "deadlines met within 100 ms"});
  auto add = [&](const std::string& name, Clock::time_point s, const CheckTimes& c,
                 Clock::time_point e) {
    const StretchSummary r = Stretches(s, c, e);
    t.AddRow({name, absl::StrFormat("%.0f", std::chrono::duration<double, std::milli>(e - s).count()),
              std::to_string(c.at.size()), absl::StrFormat("%.0f", r.worst_ms),
              std::to_string(r.over_50), absl::StrFormat("%.0f", r.latest_ms),
              absl::StrFormat("%.0f%%", 100 * r.within_100)});
  };
  {
    const auto s = Clock::now();
    absl::StatusOr<Mesh> parsed = ReadMeshFromBytes(off, MeshFormat::kOff);
    const auto e = Clock::now();
    if (!parsed.ok()) return;
    add(absl::StrFormat("parse the OFF upload (%.1f MB; bounded by --max-mesh-bytes)",
                        off.size() / 1e6),
        s, CheckTimes{}, e);
  }
  CheckTimes prepare_checks;
  const auto s1 = Clock::now();
  absl::StatusOr<std::shared_ptr<const MeshData>> data =
      PrepareMesh(mesh, prepare_checks.Condition());
  const auto e1 = Clock::now();
  if (!data.ok()) return;
  add("prepare the mesh (hash, topology, areas)", s1, prepare_checks, e1);
  // Twice: the first in the process estimates its factorisation from an assumed rate and
  // cannot foresee its first restart; the second has both measured (CheckAhead's estimates).
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum;
  for (const char* when : {"first in the process", "again, estimates measured"}) {
    CheckTimes spectrum_checks;
    const auto s2 = Clock::now();
    spectrum =
        LaplaceBeltramiSpectrum::Compute(*data, SpectrumOptions{}, spectrum_checks.Condition());
    const auto e2 = Clock::now();
    if (!spectrum.ok()) return;
    add(absl::StrCat("Laplace-Beltrami spectrum, k = 20, ", when), s2, spectrum_checks, e2);
  }
  std::string stop_line;
  // Its two factorisations again, alone: L - shift M by CHOLMOD (no check inside its analysis;
  // its supernodal numeric phase checked at supernodes), and the count check's LDL^T of
  // L - mu M (checked every few million multiply-adds), mu between lambda_19 and lambda_20 as
  // in the spectrum.
  {
    const MeshData& d = **data;
    const Eigen::SparseMatrix<double> L = CotanLaplacian(d.mesh, d.topology);
    const double area = d.vertex_areas.sum();
    auto shifted = [&](double mu) {
      Eigen::SparseMatrix<double> A = L;
      for (int i = 0; i < A.rows(); ++i) A.coeffRef(i, i) -= mu * d.vertex_areas[i] / area;
      return A;
    };
    CheckTimes factor_checks;
    const auto s3 = Clock::now();
    absl::StatusOr<std::unique_ptr<const SparseCholesky>> factor = SparseCholesky::Factor(
        shifted(SpectrumOptions{}.shift), CholeskyBackend::kCholmod, factor_checks.Condition());
    const auto e3 = Clock::now();
    if (!factor.ok()) return;
    add("  of which: CHOLMOD factorisation of L - shift M (analysis, numeric)", s3,
        factor_checks, e3);
    // The same factorisation stopped at its middle check: what runs between the check that
    // fired and the return (CHOLMOD's clean-up of a failed factorisation).
    const size_t middle = factor_checks.at.size() / 2;
    size_t seen = 0;
    Clock::time_point fired = Clock::now();
    StopCondition stopping;
    stopping.set_checkpoint([&]() -> absl::Status {
      if (++seen < middle) return absl::OkStatus();
      fired = Clock::now();
      return absl::CancelledError("bench stop");
    });
    const absl::Status stopped =
        SparseCholesky::Factor(shifted(SpectrumOptions{}.shift), CholeskyBackend::kCholmod,
                               stopping)
            .status();
    if (!IsStopStatus(stopped)) {
      stop_line = absl::StrCat("CHOLMOD's factorisation did not stop at its middle check: ",
                               stopped.ToString());
    } else {
      const double cleanup_ms =
          std::chrono::duration<double, std::milli>(Clock::now() - fired).count();
      stop_line = absl::StrFormat(
          "CHOLMOD's factorisation stopped at its middle check (%d of %d): %.1f ms from the "
          "check to the return (%s)",
          static_cast<int>(middle), static_cast<int>(factor_checks.at.size()), cleanup_ms,
          std::string(stopped.message()));
    }
    const Eigen::VectorXd& lambda = (*spectrum)->eigenvalues();
    const double mu = 0.5 * (lambda[19] + lambda[20]);
    const Eigen::SparseMatrix<double> A = shifted(mu);
    CheckTimes count_checks;
    const auto s4 = Clock::now();
    absl::StatusOr<int> below =
        CountNegativeEigenvalues(A, (*factor)->FillReducingOrdering(), count_checks.Condition());
    const auto e4 = Clock::now();
    if (!below.ok()) return;
    add("  of which: count check, LDL^T of L - mu M (CHOLMOD's ordering)", s4, count_checks, e4);
  }
  std::printf("\nStop checks in-process (one thread):\n\n");
  t.Print();
  std::printf("\n%s\n", stop_line.c_str());
}

// ------------------------------------------------------------- the machine's own floor

// What the scheduler alone does to a cached call's latency: a cached RankPermutations hands
// off between ~10 threads (the bench's gRPC threads, the server's pollers and its handler).
// Here a round trip through `hops` threads that wake each other in turn (a condition
// variable, as gRPC's completion queues do), alone and while two threads spin at the heavy
// lane's nice value, one per core of this 2-core machine, as the slot holders do in phase B.
// No server and no gRPC: a p99 ratio here is the floor the server's ratio stands on.
// With `stream_bytes`, each spinner sweeps an array of that size instead of spinning in its
// registers: the caches and memory bus a factorisation shares with the cheap lane.
// With `one_cpu`, the chain and the measuring thread keep to the first CPU this process may use
// (the spinners may use every CPU): the hand-offs then wake threads on their own CPU only.
Latencies MeasureHandOffs(int samples, int hops, int spinners, int nice, size_t stream_bytes,
                          bool one_cpu = false) {
  cpu_set_t all;
  CPU_ZERO(&all);
  (void)::sched_getaffinity(0, sizeof(all), &all);
  cpu_set_t first;
  CPU_ZERO(&first);
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &all)) {
      CPU_SET(c, &first);
      break;
    }
  }
  if (one_cpu) (void)::sched_setaffinity(0, sizeof(first), &first);  // inherited by the chain
  std::atomic<bool> stop{false};
  std::vector<std::thread> spin;
  for (int i = 0; i < spinners; ++i) {
    spin.emplace_back([&stop, nice, stream_bytes, all] {
      (void)::sched_setaffinity(0, sizeof(all), &all);
      (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), nice);
      std::vector<double> a(stream_bytes / sizeof(double), 1.0);
      volatile double x = 1;
      while (!stop.load(std::memory_order_relaxed)) {
        if (a.empty()) {
          for (int k = 0; k < 1000; ++k) x = x * 1.0000001 + 1e-9;
        } else {
          for (double& v : a) v = v * 0.999 + 1e-3;
        }
      }
    });
  }
  std::mutex mu;
  std::condition_variable cv;
  int turn = 0;  // 0: the measuring thread's; h: hop h's; -1: done
  std::vector<std::thread> chain;
  for (int h = 1; h <= hops; ++h) {
    chain.emplace_back([&, h] {
      std::unique_lock<std::mutex> lock(mu);
      while (true) {
        cv.wait(lock, [&] { return turn == h || turn < 0; });
        if (turn < 0) return;
        turn = h == hops ? 0 : h + 1;
        cv.notify_all();
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the spinners run
  Latencies l;
  for (int i = 0; i < samples; ++i) {
    std::this_thread::sleep_for(std::chrono::microseconds(300));  // the chain sleeps, as idle
    const auto t0 = Clock::now();
    {
      std::unique_lock<std::mutex> lock(mu);
      turn = 1;
      cv.notify_all();
      cv.wait(lock, [&] { return turn == 0; });
    }
    l.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    turn = -1;
  }
  cv.notify_all();
  for (std::thread& t : chain) t.join();
  stop = true;
  for (std::thread& t : spin) t.join();
  (void)::sched_setaffinity(0, sizeof(all), &all);
  return l;
}

void PrintHandOffFloor(const Options& o) {
  constexpr int kHops = 6;
  const int samples = std::max(o.samples, 3000);
  constexpr size_t kStreamBytes = size_t{64} << 20;
  const Latencies alone = MeasureHandOffs(samples, kHops, 0, 0, 0);
  const Latencies beside = MeasureHandOffs(samples, kHops, 2, o.heavy_nice, 0);
  const Latencies streaming = MeasureHandOffs(samples, kHops, 2, o.heavy_nice, kStreamBytes);
  const Latencies alone_after = MeasureHandOffs(samples, kHops, 0, 0, 0);
  const Latencies one_cpu = MeasureHandOffs(samples, kHops, 2, o.heavy_nice, 0, true);
  std::printf("\nThe machine's own floor (in this process, no server): a round trip through %d "
              "threads that wake each other, %d times each\n\n",
              kHops, samples);
  Table t({"hand-offs", "p50 ms", "p99 ms", "p99 / p99 alone"});
  const double p99a = alone.Quantile(0.99);
  auto row = [&](const std::string& name, const Latencies& l) {
    t.AddRow({name, Fmt(l.Quantile(0.5)), Fmt(l.Quantile(0.99)), Fmt(l.Quantile(0.99) / p99a)});
  };
  row("alone", alone);
  row(absl::StrCat("beside 2 threads spinning at nice ", o.heavy_nice), beside);
  row(absl::StrCat("beside 2 threads sweeping 64 MB each at nice ", o.heavy_nice), streaming);
  row("alone again", alone_after);
  row(absl::StrCat("beside 2 threads spinning at nice ", o.heavy_nice, ", the chain on one CPU"),
      one_cpu);
  t.Print();
}

int Main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--samples") o.samples = v;
    else if (a == "--nu") o.nu = v;
    else if (a == "--nv") o.nv = v;
    else if (a == "--threads") o.threads = v;
    else if (a == "--abandoned") o.abandoned = v;
    else if (a == "--heavy-nice") o.heavy_nice = v;
    else if (a == "--stretches-only") o.stretches_only = v;
    else {
      std::fprintf(stderr, "unknown flag %s\n", a.c_str());
      return 2;
    }
  }
  if (o.stretches_only) {
    PrintUninterruptibleStretches(o);
    return 0;
  }
  absl::StatusOr<Server> server = StartServer(o);
  if (!server.ok()) {
    std::fprintf(stderr, "%s\n", server.status().ToString().c_str());
    return 1;
  }
  client::ClientOptions co;
  co.timeout = std::chrono::seconds(120);
  FuzzyGeoClient c(server->address, co);

  // The cached ranking: 8 tips of two stars, its ICs computed once here.
  const auto dirs = IcosahedronDirections();
  const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
  const StarShape sa = MakeStar(arms, {1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4}, 0.5, 3);
  const StarShape sb = MakeStar(arms, {1.1, 1.3, 1.4, 1.5, 1.9, 2.1, 2.3, 2.5}, 0.5, 3);
  v1::RankPermutationsRequest rank;
  rank.mutable_source()->set_mesh_id(c.UploadMesh(sa.mesh, "star-a")->mesh().mesh_id());
  rank.mutable_target()->set_mesh_id(c.UploadMesh(sb.mesh, "star-b")->mesh().mesh_id());
  for (int i = 0; i < 8; ++i) {
    rank.mutable_source()->add_vertex_ids(sa.tips[i]);
    rank.mutable_target()->add_vertex_ids(sb.tips[i]);
  }
  rank.set_top_k(4);
  if (absl::Status s = c.RankPermutations(rank).status(); !s.ok()) {
    std::fprintf(stderr, "ranking: %s\n", s.ToString().c_str());
    return 1;
  }

  // The heavy meshes, uploaded first (an upload takes a slot too).
  const int heavy_count = 2 + o.abandoned;
  std::vector<std::string> heavy;
  int heavy_vertices = 0;
  for (int i = 0; i < heavy_count; ++i) {
    const Mesh m = BigMesh(o, i);
    heavy_vertices = m.num_vertices();
    absl::StatusOr<v1::UploadMeshResponse> up = c.UploadMesh(m, absl::StrCat("heavy-", i));
    if (!up.ok()) {
      std::fprintf(stderr, "upload: %s\n", up.status().ToString().c_str());
      return 1;
    }
    heavy.push_back(up->mesh().mesh_id());
  }

  // A. alone.
  MeasureRankings(c, rank, 20);  // warm the channel
  const Latencies alone = MeasureRankings(c, rank, o.samples);

  // B. two cold feature computations hold both slots.
  const int64_t misses0 = SpectrumMisses(c);
  Latencies cold;
  bool cold_held = false;
  std::vector<std::unique_ptr<HeavyCall>> cold_calls;
  for (int i = 0; i < 2; ++i) {
    cold_calls.push_back(std::make_unique<HeavyCall>(server->address, heavy[i], 0));
  }
  while (SpectrumMisses(c) < misses0 + 2) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  cold = MeasureRankings(c, rank, o.samples);
  cold_held = !cold_calls[0]->done() && !cold_calls[1]->done();
  for (auto& call : cold_calls) call->Cancel();

  // C. 16 heavy requests with a 300 ms deadline arrive at once.
  Latencies storm;
  std::vector<std::unique_ptr<HeavyCall>> abandoned;
  for (int i = 0; i < o.abandoned; ++i) {
    abandoned.push_back(std::make_unique<HeavyCall>(server->address, heavy[2 + i], o.deadline_ms));
  }
  storm = MeasureRankings(c, rank, o.samples);
  for (auto& call : abandoned) call->Join();
  for (auto& call : cold_calls) call->Join();
  // A again, once every heavy call has ended: how much "alone" itself varies within the run.
  const Latencies alone_after = MeasureRankings(c, rank, o.samples);

  // Every computation has stopped once nothing is in flight; the log then holds every line.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const int status = StopServer(*server);

  std::printf("## pressure_bench: cached RankPermutations (8 points, ICs cached), %d calls per "
              "phase, --threads %d --heavy-nice %d; heavy meshes: tori of %d vertices\n\n",
              o.samples, o.threads, o.heavy_nice, heavy_vertices);
  Table t({"phase", "p50 ms", "p99 ms", "p99 / p99 alone", "errors"});
  const double p99a = alone.Quantile(0.99);
  auto row = [&](const std::string& name, const Latencies& l) {
    t.AddRow({name, Fmt(l.Quantile(0.5)), Fmt(l.Quantile(0.99)), Fmt(l.Quantile(0.99) / p99a),
              std::to_string(l.errors)});
  };
  row("A. alone", alone);
  row(absl::StrCat("B. 2 cold DetectFeatures hold both slots", cold_held ? "" : " (ended early)"),
      cold);
  row(absl::StrCat("C. ", o.abandoned, " heavy calls, ", o.deadline_ms, " ms deadline"), storm);
  row("A'. alone again, after C", alone_after);
  t.Print();

  // The abandoned calls: how each ended, and when its slot came back.
  std::map<std::string, int> outcomes;
  for (int i = 0; i < o.abandoned; ++i) {
    const grpc::Status& s = abandoned[i]->status();
    std::string what = s.ok() ? "OK" : absl::StrCat("code ", static_cast<int>(s.error_code()));
    if (s.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) what = "DEADLINE_EXCEEDED";
    if (s.error_code() == grpc::StatusCode::UNAVAILABLE) {
      what = absl::StrContains(s.error_message(), "server busy") ? "UNAVAILABLE (server busy)"
                                                                : "UNAVAILABLE";
    }
    ++outcomes[what];
  }
  std::printf("\nThe %d abandoned calls ended:", o.abandoned);
  for (const auto& [what, n] : outcomes) std::printf(" %s x%d;", what.c_str(), n);
  std::printf("\n\n");
  const std::vector<StopLine> stops = ReadStopLines(server->log_path);
  Table r({"stage", "mesh", "how it ended", "slot released after the deadline or cancel, ms"});
  double worst = 0;
  int released = 0;
  // B's two calls, cancelled by the client once its samples were taken, and C's abandoned ones.
  auto add_release = [&](int mesh, Wall::time_point stopped_at, const char* how) {
    const std::string prefix = heavy[mesh].substr(0, 12);
    for (const StopLine& s : stops) {
      if (s.mesh != prefix) continue;
      const double delay = std::chrono::duration<double, std::milli>(s.at - stopped_at).count();
      worst = std::max(worst, delay);
      ++released;
      r.AddRow({s.stage, absl::StrCat("heavy-", mesh), how, absl::StrFormat("%.0f", delay)});
    }
  };
  for (int i = 0; i < 2; ++i) add_release(i, cold_calls[i]->cancelled_at(), "B, cancelled");
  for (int i = 0; i < o.abandoned; ++i) {
    add_release(2 + i, abandoned[i]->sent() + std::chrono::milliseconds(o.deadline_ms),
                "C, deadline");
  }
  r.Print();
  std::printf("\n%d stopped computations held a slot; the worst gave it back %.0f ms after "
              "its deadline or cancel (log times have 1 ms resolution).\n",
              released, worst);
  std::printf("Goals: p99 under load <= 3x alone: B %.2fx, C %.2fx; p99 < 50 ms: B %.1f, C %.1f "
              "ms; release <= 100 ms: %.0f ms.\n",
              cold.Quantile(0.99) / p99a, storm.Quantile(0.99) / p99a, cold.Quantile(0.99),
              storm.Quantile(0.99), worst);
  std::printf("Server exit status %d (0 expected); log %s\n", status, server->log_path.c_str());
  PrintHandOffFloor(o);
  PrintUninterruptibleStretches(o);
  return status == 0 ? 0 : 1;
}

}  // namespace
}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
