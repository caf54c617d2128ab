#include "core/pipeline/derived_data.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace fuzzygeo {

std::string PointsCacheKey(absl::Span<const VertexId> points) {
  return absl::StrJoin(points, ",");
}

namespace {

// An intersection configuration compares every pair of point pairs over the vertices
// (core/ic): its cost grows as vertices x pairs^2.
double IcUnits(const MeshData& mesh, size_t points) {
  const double m = static_cast<double>(points);
  const double pairs = 0.5 * m * (m - 1);
  return static_cast<double>(mesh.num_vertices()) * std::max(1.0, pairs * pairs);
}

}  // namespace

absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> DerivedData::Spectrum(
    const std::shared_ptr<const MeshData>& mesh, const SpectrumOptions& options,
    const StopCondition& stop) {
  return Get<LaplaceBeltramiSpectrum>(
      kSpectrum, absl::StrCat(mesh->id, "|spectrum|", options.CacheKey()), *mesh,
      mesh->num_vertices(),
      [&](const StopCondition& work) -> Computed {
        absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
            LaplaceBeltramiSpectrum::Compute(mesh, options, work);
        if (!s.ok()) return s.status();
        const int64_t bytes = static_cast<int64_t>((*s)->MemoryBytes());
        return std::make_pair(std::shared_ptr<const void>(*std::move(s)), bytes);
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const DistanceSolver>> DerivedData::Solver(
    const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
    const StopCondition& stop) {
  // The spectral methods share the mesh's spectrum, fetched outside the solver's own
  // computation so that feature detection and the HKS descriptors reuse it too.
  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
  if (IsSpectralDistance(options.method)) {
    SpectrumOptions so;
    so.num_eigenpairs = options.spectral_eigenpairs;
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s = Spectrum(mesh, so, stop);
    if (!s.ok()) return s.status();
    spectrum = *std::move(s);
  }
  return Get<DistanceSolver>(
      kSolver, absl::StrCat(mesh->id, "|solver|", options.CacheKey()), *mesh,
      mesh->num_vertices(),
      [&](const StopCondition& work) -> Computed {
        absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
            CreateDistanceSolver(mesh, options, spectrum, work);
        if (!solver.ok()) return solver.status();
        const int64_t bytes = static_cast<int64_t>((*solver)->MemoryBytes());
        return std::make_pair(std::shared_ptr<const void>(*std::move(solver)), bytes);
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const PointSetDistances>> DerivedData::PointDistances(
    const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
    absl::Span<const VertexId> points, const StopCondition& stop) {
  if (points.empty()) return absl::InvalidArgumentError("points: the point set is empty");
  if (absl::Status s = ValidatePointSet(*mesh, points, "points"); !s.ok()) return s;
  const std::string key =
      absl::StrCat(mesh->id, "|points|", options.CacheKey(), "|", PointsCacheKey(points));
  if (std::shared_ptr<const void> v = Cached(kPointDistances, key); v != nullptr) {
    return std::static_pointer_cast<const PointSetDistances>(std::move(v));
  }
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = Solver(mesh, options, stop);
  if (!solver.ok()) return solver.status();
  return Get<PointSetDistances>(
      kPointDistances, key, *mesh,
      static_cast<double>(mesh->num_vertices()) * static_cast<double>(points.size()),
      [&](const StopCondition& work) -> Computed {
        absl::StatusOr<PointSetDistances> d = ComputePointSetDistances(**solver, points, work);
        if (!d.ok()) return d.status();
        const int64_t bytes = static_cast<int64_t>(d->fields.size() + d->pairwise.size()) * 8;
        return std::make_pair(
            std::shared_ptr<const void>(std::make_shared<const PointSetDistances>(*std::move(d))),
            bytes);
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> DerivedData::Ic(
    const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& distance,
    const IcOptions& ic, absl::Span<const VertexId> points, const StopCondition& stop) {
  if (points.empty()) return absl::InvalidArgumentError("points: the point set is empty");
  if (absl::Status s = ValidatePointSet(*mesh, points, "points"); !s.ok()) return s;
  const std::string key = absl::StrCat(mesh->id, "|ic|", distance.CacheKey(), "|",
                                       PointsCacheKey(points), "|", ic.CacheKey());
  if (std::shared_ptr<const void> v = Cached(kIc, key); v != nullptr) {
    return std::static_pointer_cast<const IntersectionConfiguration>(std::move(v));
  }
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> d =
      PointDistances(mesh, distance, points, stop);
  if (!d.ok()) return d.status();
  return Get<IntersectionConfiguration>(
      kIc, key, *mesh, IcUnits(*mesh, points.size()),
      [&](const StopCondition& work) -> Computed {
        absl::StatusOr<IntersectionConfiguration> c =
            ComputeIntersectionConfiguration(*mesh, **d, ic, work);
        if (!c.ok()) return c.status();
        const int64_t bytes = static_cast<int64_t>(c->MemoryBytes());
        return std::make_pair(std::shared_ptr<const void>(
                                  std::make_shared<const IntersectionConfiguration>(*std::move(c))),
                              bytes);
      },
      stop);
}

absl::StatusOr<Eigen::MatrixXd> DerivedData::HksDescriptorsOf(
    const std::shared_ptr<const MeshData>& mesh, absl::Span<const VertexId> points,
    const HksDescriptorOptions& options, const StopCondition& stop) {
  SpectrumOptions so;
  so.num_eigenpairs = options.num_eigenpairs;
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s = Spectrum(mesh, so, stop);
  if (!s.ok()) return s.status();
  return HksDescriptors(**s, points, options);
}

absl::StatusOr<std::shared_ptr<const void>> InMemoryDerivedData::GetOrCompute(
    absl::string_view /*kind*/, const std::string& key, const MeshData& /*mesh*/,
    double /*units*/, Compute compute, const StopCondition& stop) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = values_.find(key);
    if (it != values_.end()) return it->second;
  }
  if (absl::Status s = stop.Check(); !s.ok()) return s;
  Computed c = compute(stop);
  if (!c.ok()) return c.status();
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, inserted] = values_.emplace(key, c->first);
  if (inserted) {
    ++computations_;
    bytes_ += c->second;
  }
  return it->second;
}

int64_t InMemoryDerivedData::computations() const {
  std::lock_guard<std::mutex> lock(mu_);
  return computations_;
}

int64_t InMemoryDerivedData::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return bytes_;
}

}  // namespace fuzzygeo
