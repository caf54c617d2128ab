#include "core/match/dense_match.h"

#include <algorithm>
#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/match/dense_distortion.h"

namespace fuzzygeo {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Full-resolution ids -> proxy ids, checking each against the full mesh.
absl::StatusOr<std::vector<VertexId>> ToProxy(const DenseMatchMesh& mesh,
                                              absl::Span<const VertexId> points,
                                              const char* list) {
  std::vector<VertexId> out;
  out.reserve(points.size());
  const int n = mesh.full_num_vertices;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i] < 0 || points[i] >= n) {
      return absl::InvalidArgumentError(absl::StrCat(list, "[", i, "] = ", points[i],
                                                     " is not a vertex of the mesh (", n,
                                                     " vertices)"));
    }
    out.push_back(mesh.proxy.from_full[points[i]]);
  }
  return out;
}

}  // namespace

size_t DenseMatchMesh::MemoryBytes() const {
  size_t bytes = sizeof(*this) + (proxy.to_full.size() + proxy.from_full.size()) * sizeof(VertexId);
  if (!proxy.identity) {
    bytes += proxy.mesh.vertices.size() * sizeof(double) +
             proxy.mesh.faces.size() * sizeof(int32_t);
  }
  // The full mesh too when it is its own proxy: this value keeps it alive after the mesh's
  // own cache entry is evicted (counted twice while both are cached; such meshes are small).
  if (data != nullptr) bytes += data->MemoryBytes();
  if (spectrum != nullptr) bytes += spectrum->MemoryBytes();
  if (solver != nullptr) bytes += solver->MemoryBytes();
  return bytes;
}

absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> PrepareDenseMatchMesh(
    std::shared_ptr<const MeshData> full, const DenseMatchMeshOptions& options,
    const StopCondition& stop) {
  if (full == nullptr) return absl::InvalidArgumentError("PrepareDenseMatchMesh: no mesh");
  if (options.eigenpairs < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("dense eigenpairs = ", options.eigenpairs, " must be >= 2"));
  }
  const auto start = Clock::now();
  auto out = std::make_shared<DenseMatchMesh>();
  out->full_num_vertices = full->num_vertices();
  auto stopped = [&](const char* before) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s : StoppedIn(absl::StrCat("the dense map's preparation, before ", before), s);
  };
  if (absl::Status s = stopped("its proxy mesh"); !s.ok()) return s;
  absl::StatusOr<MeshProxy> proxy = MakeMeshProxy(*full, options.proxy, stop);
  if (!proxy.ok()) return proxy.status();
  out->proxy = *std::move(proxy);
  if (out->proxy.identity) {
    out->proxy.mesh = Mesh();  // the full mesh is `full`; no second copy
    out->data = full;
  } else {
    if (absl::Status s = stopped("the proxy's topology"); !s.ok()) return s;
    absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(out->proxy.mesh, stop);
    if (!data.ok()) {
      if (IsStopStatus(data.status())) return data.status();
      return absl::Status(data.status().code(),
                          absl::StrCat("the dense map's proxy mesh: ", data.status().message()));
    }
    out->data = *std::move(data);
  }
  SpectrumOptions spectrum;
  spectrum.num_eigenpairs = std::min(options.eigenpairs, out->data->num_vertices());
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
      LaplaceBeltramiSpectrum::Compute(out->data, spectrum, stop);
  if (!s.ok()) return s.status();
  out->spectrum = *std::move(s);
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
      CreateDistanceSolver(out->data, options.distances, nullptr, stop);
  if (!solver.ok()) return solver.status();
  out->solver = *std::move(solver);
  out->seconds = SecondsSince(start);
  return std::shared_ptr<const DenseMatchMesh>(std::move(out));
}

namespace {

// MatchDense, its distortion measured from `distortion` (the source proxy's half, computed once
// for both directions by MatchDenseBothWays) when given, else from options.distortion_samples.
absl::StatusOr<DenseMap> MatchDenseMeasured(const DenseMatchMesh& source,
                                            const DenseMatchMesh& target,
                                            absl::Span<const VertexId> source_points,
                                            absl::Span<const VertexId> target_points,
                                            absl::Span<const double> confidence,
                                            const DenseMapOptions& options,
                                            const DistortionSamples* distortion) {
  if (source.data == nullptr || target.data == nullptr || source.solver == nullptr ||
      target.solver == nullptr || source.spectrum == nullptr || target.spectrum == nullptr) {
    return absl::InvalidArgumentError(
        "MatchDense: a mesh was not prepared (PrepareDenseMatchMesh)");
  }
  if (source_points.size() != target_points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("source_points has ", source_points.size(),
                                                   " entries but target_points has ",
                                                   target_points.size()));
  }
  absl::StatusOr<std::vector<VertexId>> ps = ToProxy(source, source_points, "source_points");
  if (!ps.ok()) return ps.status();
  absl::StatusOr<std::vector<VertexId>> pt = ToProxy(target, target_points, "target_points");
  if (!pt.ok()) return pt.status();
  if (absl::Status st = options.stop.Check(); !st.ok()) return st;

  const auto start = Clock::now();
  absl::StatusOr<Eigen::MatrixXd> da = source.solver->Distances(*ps);
  if (!da.ok()) return da.status();
  if (absl::Status st = options.stop.Check(); !st.ok()) return st;
  absl::StatusOr<Eigen::MatrixXd> db = target.solver->Distances(*pt);
  if (!db.ok()) return db.status();
  const double distance_seconds = SecondsSince(start);

  const DenseMapMesh ma{source.data.get(), &source.spectrum->eigenvectors(), &*da,
                        &source.spectrum->eigenvalues()};
  const DenseMapMesh mb{target.data.get(), &target.spectrum->eigenvectors(), &*db,
                        &target.spectrum->eigenvalues()};
  // A proxy with fewer vertices than k_end has fewer eigenpairs (PrepareDenseMatchMesh): ZoomOut
  // stops at the smaller basis.
  DenseMapOptions o = options;
  const int k = static_cast<int>(std::min(source.spectrum->eigenvectors().cols(),
                                          target.spectrum->eigenvectors().cols()));
  if (o.k_end > k) {
    o.k_end = k;
    o.k_start = std::min(o.k_start, k);
  }
  absl::StatusOr<DenseMap> map = ComputeDenseMap(ma, mb, *ps, *pt, confidence, o);
  if (!map.ok()) return map.status();
  map->seconds.distances = distance_seconds;
  if (distortion != nullptr || options.distortion_samples > 0) {
    absl::StatusOr<double> d =
        distortion != nullptr
            ? GeodesicDistortion(*distortion, *target.solver, map->target, options.stop)
            : GeodesicDistortion(*source.solver, *target.solver, map->target,
                                 options.distortion_samples, options.stop);
    if (!d.ok()) return d.status();
    map->distortion = *d;
  }
  if (source.proxy.identity && target.proxy.identity) return map;

  const auto lift_start = Clock::now();
  absl::StatusOr<std::vector<VertexId>> lifted =
      LiftDenseMap(source.proxy, target.proxy, map->target);
  if (!lifted.ok()) return lifted.status();
  map->target = *std::move(lifted);
  // A full-resolution vertex carries its proxy vertex's confidence.
  const std::vector<VertexId>& from_full = source.proxy.from_full;
  Eigen::VectorXd confidence_full(static_cast<Eigen::Index>(from_full.size()));
  for (size_t x = 0; x < from_full.size(); ++x) {
    confidence_full[static_cast<Eigen::Index>(x)] = map->confidence[from_full[x]];
  }
  map->confidence = std::move(confidence_full);
  map->seconds.lift = SecondsSince(lift_start);
  return map;
}

}  // namespace

absl::StatusOr<DenseMap> MatchDense(const DenseMatchMesh& source, const DenseMatchMesh& target,
                                    absl::Span<const VertexId> source_points,
                                    absl::Span<const VertexId> target_points,
                                    absl::Span<const double> confidence,
                                    const DenseMapOptions& options) {
  return MatchDenseMeasured(source, target, source_points, target_points, confidence, options,
                            nullptr);
}

absl::StatusOr<DenseMatch> MatchDenseBothWays(const DenseMatchMesh& source,
                                              const DenseMatchMesh& target,
                                              SparseDirections directions,
                                              const SparseMatchOptions& match,
                                              const DenseMapOptions& options) {
  auto dense_map = [&](const SparseCorrespondence& c, const DistortionSamples* distortion) {
    std::vector<VertexId> sp, tp;
    std::vector<double> confidence;
    for (const SparseMatch& m : c.best.matches) {
      sp.push_back(m.source);
      tp.push_back(m.target);
      confidence.push_back(m.confidence);
    }
    return MatchDenseMeasured(source, target, sp, tp, confidence, options, distortion);
  };
  DenseMatch out;
  if (!directions.reverse.has_value() || match.reverse_distortion_ratio == 0) {
    const bool reversed = ReverseScoresBetter(directions, match.reverse_ratio);
    out.sparse = TakeDirection(std::move(directions), reversed);
    absl::StatusOr<DenseMap> d = dense_map(out.sparse, nullptr);
    if (!d.ok()) return d.status();
    out.dense = *std::move(d);
    return out;
  }
  // Both maps start from the source proxy: its samples and their fields are measured once.
  if (source.solver == nullptr) {
    return absl::InvalidArgumentError(
        "MatchDense: a mesh was not prepared (PrepareDenseMatchMesh)");
  }
  absl::StatusOr<DistortionSamples> samples =
      SampleForDistortion(*source.solver, match.distortion_samples, options.stop);
  if (!samples.ok()) return samples.status();
  absl::StatusOr<DenseMap> forward = dense_map(directions.forward, &*samples);
  if (!forward.ok()) return forward.status();
  absl::StatusOr<DenseMap> reverse = dense_map(*directions.reverse, &*samples);
  if (!reverse.ok()) return reverse.status();
  out.forward_distortion = forward->distortion;
  out.reverse_distortion = reverse->distortion;
  const bool reversed =
      reverse->distortion < match.reverse_distortion_ratio * forward->distortion;
  out.sparse = TakeDirection(std::move(directions), reversed);
  out.dense = reversed ? *std::move(reverse) : *std::move(forward);
  return out;
}

}  // namespace fuzzygeo
