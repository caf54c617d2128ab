// RequestHandler: MatchShapes (issue 13), two meshes in, the automatic sparse correspondence,
// its alternatives and optionally the dense map out. Every per-mesh stage is memoised in the
// server's cache through the cached pipeline: the spectrum and distance solver (the
// pipeline's own stages, shared with every other RPC on the mesh), the feature set
// ("sparse_features"), the sparse stage's proxy of a mesh above 60k vertices
// ("sparse_proxy", core/match/sparse_proxy.h) and the dense map's proxy ("dense_mesh"); only
// the per-pair search and the dense map itself run on every call.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <new>
#include <optional>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/match/dense_match.h"
#include "core/match/sparse_correspondence.h"
#include "core/match/sparse_features.h"
#include "core/match/sparse_proxy.h"
#include "server/array_chunks.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {
namespace {

// The smallest sparse proxy a request may ask for: below it a proxy cell spans several of the
// extremities' features on a SHREC'07-like shape.
constexpr int kMinSparseProxyVertices = 1000;

// Forwards to the cached pipeline and counts, per lookup, whether it was answered from the
// cache (a hit) or computed (a miss), for the response's cache_hits / cache_misses.
class CountingData final : public DerivedData {
 public:
  explicit CountingData(CachedPipeline* inner) : inner_(inner) {}
  int hits = 0, misses = 0;

  // A value of a kind beyond the pipeline's stages, memoised the same way.
  template <typename T>
  absl::StatusOr<std::shared_ptr<const T>> Memo(absl::string_view kind, const std::string& key,
                                                const MeshData& mesh, Compute compute,
                                                const StopCondition& stop) {
    absl::StatusOr<std::shared_ptr<const void>> v =
        GetOrCompute(kind, key, mesh, mesh.num_vertices(), compute, stop);
    if (!v.ok()) return v.status();
    return std::static_pointer_cast<const T>(*std::move(v));
  }

 protected:
  absl::StatusOr<std::shared_ptr<const void>> GetOrCompute(absl::string_view kind,
                                                           const std::string& key,
                                                           const MeshData& mesh, double units,
                                                           Compute compute,
                                                           const StopCondition& stop) override {
    bool computed = false;
    absl::StatusOr<std::shared_ptr<const void>> v = inner_->Memoised(
        kind, key, mesh, units,
        [&](const StopCondition& work) -> Computed {
          computed = true;
          return compute(work);
        },
        stop);
    ++(computed ? misses : hits);
    return v;
  }
  std::shared_ptr<const void> Cached(absl::string_view kind, const std::string& key) override {
    std::shared_ptr<const void> v = inner_->CachedValue(kind, key);
    if (v != nullptr) ++hits;
    return v;
  }

 private:
  CachedPipeline* inner_;
};

// One side's stages, with what they throw (an allocation that fails inside Eigen or CHOLMOD's
// wrappers) as a status: an exception leaving a thread's function would end the process.
absl::Status GuardedSide(const std::function<absl::Status(int)>& side, int which) {
  try {
    return side(which);
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "out of memory while preparing the ", which == 0 ? "source" : "target", " mesh"));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat(which == 0 ? "source" : "target", ": ", e.what()));
  }
}

// side(1) on a thread of its own while side(0) runs on this one (one after the other when no
// thread can be started), each with its stop condition: the request's, and Cancelled once the
// other side has failed, so a bad source does not wait for the target's cold spectrum. The
// error is the side's that failed first (the other's is then that cancellation).
absl::Status BothSides(const StopCondition& stop,
                       const std::function<absl::Status(int, const StopCondition&)>& side) {
  std::atomic<bool> failed[2] = {false, false};
  std::atomic<int> first{-1};
  const StopCondition stops[2] = {
      stop.AlsoStoppedBy(&failed[1], "the target mesh failed, so the source's work stopped"),
      stop.AlsoStoppedBy(&failed[0], "the source mesh failed, so the target's work stopped")};
  absl::Status status[2];
  auto run = [&](int which) {
    status[which] = GuardedSide([&](int w) { return side(w, stops[w]); }, which);
    if (!status[which].ok()) {
      int none = -1;
      first.compare_exchange_strong(none, which);
      failed[which].store(true, std::memory_order_release);
    }
  };
  std::thread t;
  try {
    t = std::thread(run, 1);
  } catch (const std::system_error&) {
    run(0);
    if (status[0].ok()) run(1);
    return status[0].ok() ? status[1] : status[0];
  }
  run(0);
  t.join();
  return first < 0 ? absl::OkStatus() : status[first];
}

void ToProto(const SparseMap& map, v1::SparseCorrespondence* out) {
  for (const SparseMatch& m : map.matches) {
    v1::VertexMatch* vm = out->add_matches();
    vm->set_source_vertex_id(m.source);
    vm->set_target_vertex_id(m.target);
    vm->set_confidence(m.confidence);
  }
  out->set_score(map.score);
  out->set_score_icd(map.score_icd);
  out->set_residual(map.residual);
}

// The request's options over core's defaults (SparseMatchOptions{}), checked against the
// server's limits; core validates the rest (naming the field).
absl::StatusOr<SparseMatchOptions> MatchOptions(const v1::MatchShapesRequest& r,
                                                const HandlerLimits& limits) {
  SparseMatchOptions o;
  if (r.min_features() < 0 || r.max_features() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        r.min_features() < 0 ? "min_features = " : "max_features = ",
        r.min_features() < 0 ? r.min_features() : r.max_features(), " must be >= 3 (0 = default)"));
  }
  if (r.min_features() != 0) o.count.min_count = r.min_features();
  if (r.max_features() != 0) o.count.max_count = r.max_features();
  if (o.count.max_count < o.count.min_count) {
    return absl::InvalidArgumentError(absl::StrCat("max_features = ", o.count.max_count,
                                                   " is below min_features = ",
                                                   o.count.min_count));
  }
  if (r.min_relative_persistence() != 0) {
    o.count.min_relative_persistence = r.min_relative_persistence();
  }
  if (r.has_extra_target_features()) o.extra_target_features = r.extra_target_features();
  if (o.count.max_count + std::max(o.extra_target_features, o.min_extra_target_features) >
      limits.max_beam_target_points) {
    return OverLimit("max_features + extra_target_features",
                     o.count.max_count + o.extra_target_features, limits.max_beam_target_points,
                     "--max-beam-target-points");
  }
  if (r.alternative_margin() != 0) o.alternative_margin = r.alternative_margin();
  if (r.has_max_alternatives()) o.max_alternatives = r.max_alternatives();
  if (o.max_alternatives > limits.max_top_k) {
    return OverLimit("max_alternatives", o.max_alternatives, limits.max_top_k, "--max-top-k");
  }
  return o;
}

// The sparse stage's proxy options over core's defaults, naming the field of a bad value.
absl::StatusOr<SparseProxyOptions> ProxyOptions(const v1::MatchShapesRequest& r) {
  SparseProxyOptions o;
  if (r.has_sparse_proxy_above_vertices()) {
    if (r.sparse_proxy_above_vertices() < 0) {
      return absl::InvalidArgumentError(absl::StrCat("sparse_proxy_above_vertices = ",
                                                     r.sparse_proxy_above_vertices(),
                                                     " must be >= 0 (0: never)"));
    }
    o.min_vertices = r.sparse_proxy_above_vertices();
  }
  if (r.has_sparse_proxy_vertices()) {
    if (r.sparse_proxy_vertices() < kMinSparseProxyVertices) {
      return absl::InvalidArgumentError(absl::StrCat("sparse_proxy_vertices = ",
                                                     r.sparse_proxy_vertices(), " must be >= ",
                                                     kMinSparseProxyVertices));
    }
    o.proxy_vertices = r.sparse_proxy_vertices();
  }
  if (o.min_vertices != 0 && o.proxy_vertices >= o.min_vertices) {
    return absl::InvalidArgumentError(
        absl::StrCat("sparse_proxy_vertices = ", o.proxy_vertices,
                     r.has_sparse_proxy_vertices() ? "" : " (the default)",
                     " must be below sparse_proxy_above_vertices = ", o.min_vertices,
                     " (a proxy is smaller than its mesh)"));
  }
  return o;
}

}  // namespace

absl::Status RequestHandler::MatchShapes(const v1::MatchShapesRequest& request,
                                         const StopCondition& stop,
                                         const Emit<v1::MatchShapesResponse>& emit) {
  const auto start = std::chrono::steady_clock::now();
  auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  if (absl::Status s = CheckMeshId(request.source_mesh_id(), "source_mesh_id"); !s.ok()) return s;
  if (absl::Status s = CheckMeshId(request.target_mesh_id(), "target_mesh_id"); !s.ok()) return s;
  absl::StatusOr<SparseMatchOptions> options = MatchOptions(request, limits_);
  if (!options.ok()) return options.status();
  options->stop = stop;
  const SparseShapeOptions shape_options;  // core's defaults (the cross-validated ones)

  // Both meshes' stages run at once, one thread each (every stage takes its own compute slot,
  // and the stages are single-threaded): the same computations as one after the other, so the
  // results are the same, in about half the wall time on a cold pair. Each side counts its own
  // cache lookups and times; the error is that of the side that failed first (BothSides).
  CountingData data[2] = {CountingData(&pipeline_), CountingData(&pipeline_)};
  SparseTimings side_timings[2];
  SparseShape shapes[2];
  // Each mesh in full, and as the sparse stage sees it: itself, or above min_vertices its proxy.
  std::shared_ptr<const MeshData> fulls[2];
  std::shared_ptr<const SparseProxyMesh> proxies[2];
  absl::StatusOr<SparseProxyOptions> proxy_options_or = ProxyOptions(request);
  if (!proxy_options_or.ok()) return proxy_options_or.status();
  const SparseProxyOptions& proxy_options = *proxy_options_or;
  double proxy_seconds[2] = {0, 0};
  const std::string* ids[2] = {&request.source_mesh_id(), &request.target_mesh_id()};
  const char* sides[2] = {"source", "target"};
  auto prepare = [&](int side, const StopCondition& side_stop) -> absl::Status {
    absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(*ids[side], side_stop);
    if (!mesh.ok()) return mesh.status();
    fulls[side] = *mesh;
    if (!proxy_options.UsesProxy((*mesh)->num_vertices())) {
      absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> itself =
          MakeSparseProxy(*mesh, proxy_options, side_stop);
      if (!itself.ok()) return itself.status();
      proxies[side] = *itself;
    } else {
      const auto t = std::chrono::steady_clock::now();
      absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> proxy =
          data[side].Memo<SparseProxyMesh>(
              "sparse_proxy", absl::StrCat((*mesh)->id, "|", proxy_options.CacheKey()), **mesh,
              [&](const StopCondition& work) -> DerivedData::Computed {
                absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> p =
                    MakeSparseProxy(*mesh, proxy_options, work);
                if (!p.ok()) return p.status();
                const int64_t bytes = static_cast<int64_t>((*p)->MemoryBytes());
                return std::make_pair(std::shared_ptr<const void>(*p), bytes);
              },
              side_stop);
      if (!proxy.ok()) {
        return absl::Status(proxy.status().code(),
                            absl::StrCat(sides[side], ": ", proxy.status().message()));
      }
      proxies[side] = *proxy;
      proxy_seconds[side] = since(t);
    }
    SparseShape& shape = shapes[side];
    shape.mesh = proxies[side]->data;
    // The spectrum and solver from the pipeline (cached), then the feature set (cached).
    SparseShape stages = shape;
    {
      // PrepareSparseShape fills only what a shape lacks: a placeholder feature set makes it
      // stop at the stages, and the features come from the cache below.
      stages.features = std::make_shared<const SparseFeatures>();
      if (absl::Status s = PrepareSparseShape(shape_options, side_stop, &stages,
                                              &side_timings[side], &data[side]);
          !s.ok()) {
        return absl::Status(s.code(), absl::StrCat(sides[side], ": ", s.message()));
      }
    }
    shape.spectrum = stages.spectrum;
    shape.solver = stages.solver;
    const auto t = std::chrono::steady_clock::now();
    absl::StatusOr<std::shared_ptr<const SparseFeatures>> features =
        data[side].Memo<SparseFeatures>(
            "sparse_features",
            absl::StrCat(shape.mesh->id, "|sparse_features|", shape_options.CacheKey()),
            *shape.mesh,
            [&](const StopCondition& work) -> DerivedData::Computed {
              absl::StatusOr<SparseFeatures> f = ComputeSparseFeatures(
                  *shape.spectrum, *shape.solver, shape_options.features, work);
              if (!f.ok()) return f.status();
              auto p = std::make_shared<const SparseFeatures>(*std::move(f));
              const int64_t bytes = static_cast<int64_t>(p->MemoryBytes());
              return std::make_pair(std::shared_ptr<const void>(p), bytes);
            },
            side_stop);
    if (!features.ok()) {
      return absl::Status(features.status().code(),
                          absl::StrCat(sides[side], ": ", features.status().message()));
    }
    shape.features = *features;
    side_timings[side].features = since(t);
    return absl::OkStatus();
  };
  if (absl::Status s = BothSides(stop, prepare); !s.ok()) return s;
  SparseTimings timings;
  for (const SparseTimings& t : side_timings) {
    timings.spectrum += t.spectrum;
    timings.solver += t.solver;
    timings.features += t.features;
  }

  absl::StatusOr<SparseDirections> both;
  const auto search_start = std::chrono::steady_clock::now();
  {  // a compute slot for the search
    absl::StatusOr<ComputeGate::Slot> slot = pipeline_.gate().Acquire(
        stop, Work{"match_search", static_cast<double>(shapes[0].features->vertices.size())});
    if (!slot.ok()) return slot.status();
    both = MatchSparseBothWays(*shapes[0].mesh, *shapes[0].features, *shapes[1].mesh,
                               *shapes[1].features, *options);
  }
  if (!both.ok()) return both.status();
  // Vertex ids of the full meshes from here on.
  LiftToFull(*proxies[0], *proxies[1], &both->forward);
  if (both->reverse.has_value()) LiftToFull(*proxies[0], *proxies[1], &*both->reverse);
  const double search_seconds = since(search_start);

  // The dense maps judge the two directions (SparseMatchOptions::reverse_distortion_ratio), so
  // they are computed whenever both searches ran, `dense` or not; the score rule otherwise,
  // and the dense map only when asked for.
  const bool judge_by_dense = both->reverse.has_value() && options->reverse_distortion_ratio > 0;
  std::optional<SparseCorrespondence> c;
  DenseMap dense;
  double dense_seconds = 0;
  if (!request.dense() && !judge_by_dense) {
    const bool reversed = ReverseScoresBetter(*both, options->reverse_ratio);
    c = TakeDirection(*std::move(both), reversed);
  } else {
    const auto t = std::chrono::steady_clock::now();
    const DenseMatchMeshOptions dense_mesh_options;
    std::shared_ptr<const DenseMatchMesh> prepared[2];
    auto prepare_dense = [&](int side, const StopCondition& side_stop) -> absl::Status {
      const std::shared_ptr<const MeshData>& full = fulls[side];
      absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> p = data[side].Memo<DenseMatchMesh>(
          kDenseMeshKind,
          absl::StrCat(full->id, "|dense_mesh|", dense_mesh_options.proxy.target_vertices, ",",
                       dense_mesh_options.eigenpairs, ",", dense_mesh_options.distances.CacheKey()),
          *full, [&](const StopCondition& work) -> DerivedData::Computed {
            absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> m =
                PrepareDenseMatchMesh(full, dense_mesh_options, work);
            if (!m.ok()) return m.status();
            const int64_t bytes = static_cast<int64_t>((*m)->MemoryBytes());
            return std::make_pair(std::shared_ptr<const void>(*m), bytes);
          },
          side_stop);
      if (!p.ok()) return p.status();
      prepared[side] = *p;
      return absl::OkStatus();
    };
    if (absl::Status s = BothSides(stop, prepare_dense); !s.ok()) return s;
    DenseMapOptions dense_options;
    dense_options.stop = stop;
    absl::StatusOr<DenseMatch> d;
    {
      absl::StatusOr<ComputeGate::Slot> slot = pipeline_.gate().Acquire(
          stop, Work{"dense_map", static_cast<double>(fulls[0]->num_vertices())});
      if (!slot.ok()) return slot.status();
      d = MatchDenseBothWays(*prepared[0], *prepared[1], *std::move(both), *options,
                             dense_options);
    }
    if (!d.ok()) return d.status();
    c = std::move(d->sparse);
    dense = std::move(d->dense);
    dense_seconds = since(t);
  }

  v1::MatchShapesResponse response;
  ToProto(c->best, response.mutable_best());
  for (const SparseMap& alt : c->alternatives) ToProto(alt, response.add_alternatives());
  response.set_source_features(c->source_count);
  response.set_target_features(c->target_count);
  v1::MatchStageSeconds* s = response.mutable_seconds();
  s->set_spectrum(timings.spectrum);
  s->set_solver(timings.solver);
  s->set_features(timings.features);
  s->set_search(search_seconds);
  s->set_dense(dense_seconds);
  s->set_proxy(proxy_seconds[0] + proxy_seconds[1]);
  s->set_total(since(start));
  response.set_cache_hits(data[0].hits + data[1].hits);
  response.set_cache_misses(data[0].misses + data[1].misses);
  const int nv = fulls[0]->num_vertices();
  response.set_source_num_vertices(nv);
  if (!request.dense()) return emit(response);

  std::vector<int32_t> map(dense.target.begin(), dense.target.end());
  if (static_cast<int>(map.size()) != nv || dense.confidence.size() != nv) {
    return absl::InternalError("the dense map does not cover the source mesh");
  }
  bool first = true;
  auto send = [&](const v1::ArrayChunk& chunk) {
    *response.mutable_chunk() = chunk;
    absl::Status st = emit(response);
    if (first) {  // the correspondence travels in the first message only
      response.clear_best();
      response.clear_alternatives();
      response.clear_seconds();
      first = false;
    }
    return st;
  };
  if (absl::Status st = ForEachArrayChunk("dense_map", map.data(), 4 * int64_t{nv}, ChunkBytes(),
                                          send);
      !st.ok()) {
    return st;
  }
  return ForEachArrayChunk("dense_confidence", dense.confidence.data(), 8 * int64_t{nv},
                           ChunkBytes(), send);
}

}  // namespace fuzzygeo::server
