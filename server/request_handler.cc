#include "server/request_handler.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/mesh/mesh_hash.h"
#include "core/features/feature_points.h"
#include "core/features/hks_descriptor.h"
#include "core/features/laplace_beltrami.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/unary_term_scorer.h"
#include "core/mesh/mesh_io.h"
#include "core/search/beam_search.h"
#include "core/search/permutation_ranking.h"

namespace fuzzygeo::server {
namespace {

constexpr char kVersion[] = "fuzzygeo 0.1.0";

// A time factor of DistanceOptions: 0 keeps the default, otherwise positive and finite.
absl::Status SetFactor(double value, const char* field, double* out) {
  if (value == 0) return absl::OkStatus();
  if (!(value > 0) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(
        absl::StrCat("distance.", field, " = ", value, " must be a positive finite number"));
  }
  *out = value;
  return absl::OkStatus();
}

// A Laplace-Beltrami eigenpair count: INVALID_ARGUMENT below 2 (the constant mode and one
// more), RESOURCE_EXHAUSTED above the server's --max-eigenpairs.
absl::Status CheckEigenpairs(absl::string_view field, int value, int max_eigenpairs) {
  if (value < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", value, " must be at least 2 (0 = the default)"));
  }
  if (value > max_eigenpairs) {
    return absl::ResourceExhaustedError(absl::StrCat(field, " = ", value,
                                                     " exceeds the server's limit of ",
                                                     max_eigenpairs, " (--max-eigenpairs)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<DistanceOptions> FromProto(const v1::DistanceOptions& p, int max_eigenpairs) {
  DistanceOptions o;
  switch (p.method()) {
    case v1::DISTANCE_METHOD_UNSPECIFIED:
    case v1::DISTANCE_METHOD_HEAT: o.method = DistanceMethod::kHeat; break;
    case v1::DISTANCE_METHOD_DIJKSTRA: o.method = DistanceMethod::kDijkstra; break;
    case v1::DISTANCE_METHOD_DIFFUSION: o.method = DistanceMethod::kDiffusion; break;
    case v1::DISTANCE_METHOD_BIHARMONIC: o.method = DistanceMethod::kBiharmonic; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("distance.method = ", p.method(), " is not a known distance method"));
  }
  if (absl::Status s = SetFactor(p.heat_time_factor(), "heat_time_factor", &o.heat_time_factor);
      !s.ok()) {
    return s;
  }
  switch (p.heat_boundary()) {
    case v1::HEAT_BOUNDARY_UNSPECIFIED:
    case v1::HEAT_BOUNDARY_AVERAGED: o.heat_boundary = HeatBoundary::kAveraged; break;
    case v1::HEAT_BOUNDARY_NEUMANN: o.heat_boundary = HeatBoundary::kNeumann; break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "distance.heat_boundary = ", p.heat_boundary(), " is not a known boundary condition"));
  }
  if (p.spectral_eigenpairs() != 0) {
    if (absl::Status s = CheckEigenpairs("distance.spectral_eigenpairs", p.spectral_eigenpairs(),
                                         max_eigenpairs);
        !s.ok()) {
      return s;
    }
    o.spectral_eigenpairs = p.spectral_eigenpairs();
  }
  if (absl::Status s = SetFactor(p.diffusion_time_factor(), "diffusion_time_factor",
                                 &o.diffusion_time_factor);
      !s.ok()) {
    return s;
  }
  // Only the chosen method's parameters may enter its cache key.
  if (o.method != DistanceMethod::kHeat) {
    o.heat_time_factor = DistanceOptions().heat_time_factor;
    o.heat_boundary = DistanceOptions().heat_boundary;
  }
  if (!IsSpectralDistance(o.method)) {
    o.spectral_eigenpairs = DistanceOptions().spectral_eigenpairs;
    o.diffusion_time_factor = DistanceOptions().diffusion_time_factor;
  }
  return o;
}

absl::StatusOr<HksDescriptorOptions> FromProto(const v1::HksDescriptorOptions& p,
                                               int* num_eigenpairs, int max_eigenpairs) {
  HksDescriptorOptions o;
  if (p.num_times() < 0 || p.num_times() > 64) {
    return absl::InvalidArgumentError(absl::StrCat("scoring.hks.num_times = ", p.num_times(),
                                                   " must be between 1 and 64 (0 = 6)"));
  }
  if (p.num_times() != 0) o.num_times = p.num_times();
  if (p.min_time_factor() != 0) o.min_time_factor = p.min_time_factor();
  if (p.max_time_factor() != 0) o.max_time_factor = p.max_time_factor();
  if (!(o.min_time_factor > 0) || !std::isfinite(o.min_time_factor) ||
      !(o.max_time_factor >= o.min_time_factor) || !std::isfinite(o.max_time_factor)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "scoring.hks: min_time_factor = ", o.min_time_factor, " and max_time_factor = ",
        o.max_time_factor, " must be positive, finite and ordered"));
  }
  *num_eigenpairs = p.num_eigenpairs() == 0 ? 100 : p.num_eigenpairs();
  if (absl::Status s =
          CheckEigenpairs("scoring.hks.num_eigenpairs", *num_eigenpairs, max_eigenpairs);
      !s.ok()) {
    return s;
  }
  return o;
}

Sigma FromProto(const v1::Sigma& p) {
  switch (p.kind_case()) {
    case v1::Sigma::kAbsolute: return Sigma::Absolute(p.absolute());
    case v1::Sigma::kFractionOfDiameter: return Sigma::FractionOfDiameter(p.fraction_of_diameter());
    default: return Sigma::FractionOfDiameter(0.1);
  }
}

std::string SigmaKey(const Sigma& s) {
  return absl::StrFormat("%s%.17g", s.kind == Sigma::Kind::kAbsolute ? "abs" : "frac", s.value);
}

std::vector<VertexId> Points(const google::protobuf::RepeatedField<int32_t>& p) {
  return std::vector<VertexId>(p.begin(), p.end());
}

std::string PointsKey(const std::vector<VertexId>& points) { return absl::StrJoin(points, ","); }

void ToProto(const MeshStats& s, v1::MeshStats* p) {
  p->set_num_vertices(s.num_vertices);
  p->set_num_faces(s.num_faces);
  p->set_num_edges(s.num_edges);
  p->set_surface_area(s.surface_area);
  p->clear_bbox_min();
  p->clear_bbox_max();
  for (int c = 0; c < 3; ++c) {
    p->add_bbox_min(s.bbox_min[c]);
    p->add_bbox_max(s.bbox_max[c]);
  }
  p->set_mean_edge_length(s.mean_edge_length);
  p->set_num_components(s.num_components);
  p->set_genus(s.genus);
  p->set_num_degenerate_faces(s.num_degenerate_faces);
  p->set_num_boundary_loops(s.num_boundary_loops);
  p->set_num_nonmanifold_edges(s.num_nonmanifold_edges);
  p->set_num_isolated_vertices(s.num_isolated_vertices);
}

void ToProto(const StoredMeshInfo& info, v1::MeshInfo* p) {
  p->set_mesh_id(info.id);
  p->set_name(info.name);
  ToProto(info.stats, p->mutable_stats());
  p->set_stored_bytes(info.stored_bytes);
  p->set_created_unix_ms(info.created_unix_ms);
}

// RESOURCE_EXHAUSTED naming the value, the limit and the flag that sets it.
absl::Status OverLimit(absl::string_view what, int64_t value, int64_t limit,
                       absl::string_view flag, absl::string_view hint = "") {
  return absl::ResourceExhaustedError(absl::StrCat(what, " = ", value,
                                                   " exceeds the server's limit of ", limit, " (",
                                                   flag, ")", hint));
}

absl::Status CheckMeshId(const std::string& id, absl::string_view field) {
  if (!IsMeshId(id)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " = '", id.substr(0, 80), "' is not a mesh id (64 lower-case hex digits)"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ComputeGate::Slot> ComputeGate::Acquire(const StopCondition& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  while (free_ == 0) {
    cv_.wait_for(lock, std::chrono::milliseconds(50));
    if (free_ == 0) {
      if (absl::Status s = stop.Check(); !s.ok()) return s;
    }
  }
  --free_;
  return Slot(this);
}

void ComputeGate::Release() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++free_;
  }
  cv_.notify_one();
}

absl::Status RequestHandler::CheckTopK(int top_k) const {
  if (top_k < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("top_k = ", top_k, " must be >= 1 (0 means 16, or --max-top-k if smaller)"));
  }
  if (top_k > limits_.max_top_k) return OverLimit("top_k", top_k, limits_.max_top_k, "--max-top-k");
  return absl::OkStatus();
}

absl::Status RequestHandler::CheckResponseBytes(int64_t bytes, absl::string_view what) const {
  if (bytes <= limits_.max_response_bytes) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(
      what, " would take about ", bytes, " bytes, more than the server's limit of ",
      limits_.max_response_bytes, " bytes per message (--max-message-bytes)"));
}

RequestHandler::RequestHandler(MeshStore* store, DerivedCache* cache, int compute_threads,
                               HandlerLimits limits)
    : store_(store), cache_(cache), gate_(compute_threads), limits_(limits) {}

// ------------------------------------------------------------------------------ meshes

absl::StatusOr<v1::UploadMeshResponse> RequestHandler::UploadMesh(const v1::UploadHeader& header,
                                                                  absl::string_view bytes) {
  absl::StatusOr<MeshFormat> format = ParseMeshFormat(header.format());
  if (!format.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("header.format: ", format.status().message()));
  }
  if (static_cast<int>(header.name().size()) > limits_.max_name_bytes) {
    return absl::InvalidArgumentError(absl::StrCat("header.name is ", header.name().size(),
                                                   " bytes; the limit is ",
                                                   limits_.max_name_bytes));
  }
  if (static_cast<int64_t>(bytes.size()) > limits_.max_mesh_bytes) {
    return OverLimit("the mesh's size in bytes", static_cast<int64_t>(bytes.size()),
                     limits_.max_mesh_bytes, "--max-mesh-bytes");
  }
  MeshReadLimits read_limits;
  read_limits.max_vertices = limits_.max_mesh_vertices;
  read_limits.max_faces = limits_.max_mesh_faces;
  absl::StatusOr<Mesh> mesh = ReadMeshFromBytes(bytes, *format, read_limits);
  if (!mesh.ok()) {
    if (absl::IsResourceExhausted(mesh.status())) {
      // Core names the count; the flag is the server's.
      const bool faces = absl::StrContains(mesh.status().message(), "triangle faces");
      return absl::ResourceExhaustedError(absl::StrCat(
          mesh.status().message(), " (", faces ? "--max-mesh-faces" : "--max-mesh-vertices", ")"));
    }
    return mesh.status();
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(*std::move(mesh));
  if (!data.ok()) return data.status();
  StoredMeshInfo info;
  info.id = (*data)->id;
  info.name = header.name();
  info.stats = (*data)->stats;
  absl::StatusOr<bool> added = store_->Put(info, (*data)->mesh);
  if (!added.ok()) return added.status();
  absl::StatusOr<StoredMeshInfo> stored = store_->GetInfo(info.id);
  if (!stored.ok()) return stored.status();
  // Seed the cache: the first request on a fresh upload should not re-read the store.
  std::shared_ptr<const MeshData> prepared = *data;
  (void)cache_->GetOrCompute<MeshData>("mesh", info.id + "|mesh", [&] {
    return DerivedCache::Computed<MeshData>(std::make_pair(prepared,
                                                           static_cast<int64_t>(prepared->MemoryBytes())));
  });
  v1::UploadMeshResponse response;
  ToProto(*stored, response.mutable_mesh());
  response.set_already_stored(!*added);
  return response;
}

absl::StatusOr<std::shared_ptr<const MeshData>> RequestHandler::LoadMesh(const std::string& id,
                                                                         const StopCondition& stop) {
  if (absl::Status s = CheckMeshId(id, "mesh_id"); !s.ok()) return s;
  // Coherence across replicas: with a shared store the mesh may have been deleted through
  // another replica; then its derived data must not answer. While the store is unreachable
  // (no delete can commit then), cached meshes are served as they are.
  if (absl::StatusOr<bool> stored = store_->Contains(id); stored.ok() && !*stored) {
    cache_->EraseKeysWithPrefix(id + "|");
    return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  }
  return cache_->GetOrCompute<MeshData>(
      "mesh", id + "|mesh",
      [&]() -> DerivedCache::Computed<MeshData> {
        absl::StatusOr<StoredMesh> stored = store_->Get(id);
        if (!stored.ok()) return stored.status();
        absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(std::move(stored->mesh));
        if (!data.ok()) return data.status();
        if ((*data)->id != id) {
          return absl::DataLossError(absl::StrCat("stored mesh ", id, " hashes to ", (*data)->id));
        }
        return std::make_pair(*data, static_cast<int64_t>((*data)->MemoryBytes()));
      },
      stop);
}

absl::StatusOr<v1::GetMeshResponse> RequestHandler::GetMesh(const v1::GetMeshRequest& request) {
  if (absl::Status s = CheckMeshId(request.mesh_id(), "mesh_id"); !s.ok()) return s;
  absl::StatusOr<StoredMeshInfo> info = store_->GetInfo(request.mesh_id());
  if (!info.ok()) return info.status();
  v1::GetMeshResponse response;
  ToProto(*info, response.mutable_mesh());
  if (request.include_geometry()) {
    const MeshStats& st = info->stats;
    if (absl::Status s = CheckResponseBytes(24 * int64_t{st.num_vertices} +
                                                12 * int64_t{st.num_faces} + 1024,
                                            "the mesh's geometry");
        !s.ok()) {
      return s;
    }
    absl::StatusOr<std::shared_ptr<const MeshData>> data = LoadMesh(request.mesh_id(), {});
    if (!data.ok()) return data.status();
    const Mesh& m = (*data)->mesh;
    auto* g = response.mutable_geometry();
    g->mutable_vertices()->Add(m.vertices.data(), m.vertices.data() + m.vertices.size());
    g->mutable_faces()->Add(m.faces.data(), m.faces.data() + m.faces.size());
  }
  return response;
}

absl::StatusOr<v1::ListMeshesResponse> RequestHandler::ListMeshes(const v1::ListMeshesRequest&) {
  absl::StatusOr<std::vector<StoredMeshInfo>> list = store_->List();
  if (!list.ok()) return list.status();
  v1::ListMeshesResponse response;
  for (const StoredMeshInfo& info : *list) ToProto(info, response.add_meshes());
  return response;
}

absl::StatusOr<v1::DeleteMeshResponse> RequestHandler::DeleteMesh(
    const v1::DeleteMeshRequest& request) {
  if (absl::Status s = CheckMeshId(request.mesh_id(), "mesh_id"); !s.ok()) return s;
  if (absl::Status s = store_->Delete(request.mesh_id()); !s.ok()) return s;
  cache_->EraseKeysWithPrefix(request.mesh_id() + "|");
  return v1::DeleteMeshResponse();
}

// ------------------------------------------------------------------------------ distances

absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> RequestHandler::Spectrum(
    const std::shared_ptr<const MeshData>& mesh, const SpectrumOptions& options,
    const StopCondition& stop) {
  return cache_->GetOrCompute<LaplaceBeltramiSpectrum>(
      "spectrum", absl::StrCat(mesh->id, "|spectrum|", options.CacheKey()),
      [&]() -> DerivedCache::Computed<LaplaceBeltramiSpectrum> {
        absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
        if (!slot.ok()) return slot.status();
        absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
            LaplaceBeltramiSpectrum::Compute(mesh, options);
        if (!s.ok()) return s.status();
        return std::make_pair(*s, static_cast<int64_t>((*s)->MemoryBytes()));
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const DistanceSolver>> RequestHandler::Solver(
    const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
    const StopCondition& stop) {
  // The spectral methods share the mesh's cached spectrum (computed outside the solver's
  // single-flight, so that DetectFeatures and the HKS descriptors reuse it too).
  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
  if (IsSpectralDistance(options.method)) {
    SpectrumOptions so;
    so.num_eigenpairs = options.spectral_eigenpairs;
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s = Spectrum(mesh, so, stop);
    if (!s.ok()) return s.status();
    spectrum = *std::move(s);
  }
  return cache_->GetOrCompute<DistanceSolver>(
      "distance_solver", absl::StrCat(mesh->id, "|solver|", options.CacheKey()),
      [&]() -> DerivedCache::Computed<DistanceSolver> {
        absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
        if (!slot.ok()) return slot.status();
        absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
            CreateDistanceSolver(mesh, options, spectrum);
        if (!solver.ok()) return solver.status();
        return std::make_pair(*solver, static_cast<int64_t>((*solver)->MemoryBytes()));
      },
      stop);
}

absl::StatusOr<std::shared_ptr<const PointSetDistances>> RequestHandler::PointDistances(
    const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
    const std::vector<VertexId>& points, const StopCondition& stop) {
  // Validate before touching the cache, so bad points give their own error.
  if (points.empty()) return absl::InvalidArgumentError("points: the point set is empty");
  if (absl::Status s = ValidatePointSet(*mesh, points, "points"); !s.ok()) return s;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = Solver(mesh, options, stop);
  if (!solver.ok()) return solver.status();
  return cache_->GetOrCompute<PointSetDistances>(
      "point_distances",
      absl::StrCat(mesh->id, "|points|", options.CacheKey(), "|", PointsKey(points)),
      [&]() -> DerivedCache::Computed<PointSetDistances> {
        absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
        if (!slot.ok()) return slot.status();
        absl::StatusOr<PointSetDistances> d = ComputePointSetDistances(**solver, points);
        if (!d.ok()) return d.status();
        const int64_t bytes = static_cast<int64_t>(d->fields.size() + d->pairwise.size()) * 8;
        return std::make_pair(std::make_shared<const PointSetDistances>(*std::move(d)), bytes);
      },
      stop);
}

absl::Status RequestHandler::GetDistanceFields(
    const v1::GetDistanceFieldsRequest& request, const StopCondition& stop,
    const std::function<absl::Status(const v1::DistanceField&)>& emit) {
  absl::StatusOr<DistanceOptions> options = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!options.ok()) return options.status();
  if (request.sources_size() == 0) return absl::InvalidArgumentError("sources: no source given");
  if (request.sources_size() > limits_.max_distance_sources) {
    return OverLimit("the number of sources", request.sources_size(),
                     limits_.max_distance_sources, "--max-distance-sources",
                     "; split them over several calls");
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  const std::vector<VertexId> sources = Points(request.sources());
  if (absl::Status s = ValidateVertexIds((*mesh)->mesh, sources, "sources"); !s.ok()) return s;
  if (absl::Status s = CheckResponseBytes(8 * int64_t{(*mesh)->num_vertices()} + 64,
                                          "one distance field (a value per vertex)");
      !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = Solver(*mesh, *options, stop);
  if (!solver.ok()) return solver.status();
  constexpr size_t kBatch = 32;
  for (size_t start = 0; start < sources.size(); start += kBatch) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    const std::vector<VertexId> batch(sources.begin() + start,
                                      sources.begin() + std::min(sources.size(), start + kBatch));
    absl::StatusOr<Eigen::MatrixXd> fields;
    {
      absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
      if (!slot.ok()) return slot.status();
      fields = (*solver)->Distances(batch);
    }
    if (!fields.ok()) return fields.status();
    for (size_t j = 0; j < batch.size(); ++j) {
      v1::DistanceField field;
      field.set_source(batch[j]);
      field.mutable_values()->Add(fields->col(j).data(), fields->col(j).data() + fields->rows());
      if (absl::Status s = emit(field); !s.ok()) return s;
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::GetFuzzyGeodesicResponse> RequestHandler::GetFuzzyGeodesic(
    const v1::GetFuzzyGeodesicRequest& request, const StopCondition& stop) {
  absl::StatusOr<DistanceOptions> options = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!options.ok()) return options.status();
  const std::vector<VertexId> points = Points(request.points());
  if (!request.sum_all_pairs() && points.size() != 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "points: a fuzzy geodesic needs exactly 2 points (got ", points.size(),
        "); set sum_all_pairs for the sum over all pairs of a larger set"));
  }
  if (request.sum_all_pairs() && points.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("points: sum_all_pairs needs at least 2 points (got ", points.size(), ")"));
  }
  if (static_cast<int>(points.size()) > limits_.max_ic_points) {
    return OverLimit("points: m", static_cast<int64_t>(points.size()), limits_.max_ic_points,
                     "--max-ic-points");
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  if (absl::Status s = CheckResponseBytes(8 * int64_t{(*mesh)->num_vertices()} + 64,
                                          "the fuzzy geodesic (a value per vertex)");
      !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> d =
      PointDistances(*mesh, *options, points, stop);
  if (!d.ok()) return d.status();
  absl::StatusOr<double> sigma = ResolveSigma(FromProto(request.sigma()), **d);
  if (!sigma.ok()) return sigma.status();
  const Eigen::VectorXd field = request.sum_all_pairs() ? FuzzyGeodesicSum(**d, *sigma)
                                                        : FuzzyGeodesic(**d, 0, 1, *sigma);
  v1::GetFuzzyGeodesicResponse response;
  response.mutable_values()->Add(field.data(), field.data() + field.size());
  response.set_sigma(*sigma);
  return response;
}

// ------------------------------------------------------------------------------ IC and search

absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> RequestHandler::Ic(
    const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& distance,
    const IcOptions& ic, const std::vector<VertexId>& points, const StopCondition& stop) {
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> d =
      PointDistances(mesh, distance, points, stop);
  if (!d.ok()) return d.status();
  const std::string key = absl::StrFormat(
      "%s|ic|%s|%s|%s|p=%.17g|w=%d|n=%d", mesh->id, distance.CacheKey(), PointsKey(points),
      SigmaKey(ic.sigma), ic.p, static_cast<int>(ic.weighting), static_cast<int>(ic.normalization));
  return cache_->GetOrCompute<IntersectionConfiguration>(
      "ic", key,
      [&]() -> DerivedCache::Computed<IntersectionConfiguration> {
        absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
        if (!slot.ok()) return slot.status();
        absl::StatusOr<IntersectionConfiguration> c =
            ComputeIntersectionConfiguration(*mesh, **d, ic);
        if (!c.ok()) return c.status();
        const int64_t bytes = static_cast<int64_t>(c->MemoryBytes());
        return std::make_pair(std::make_shared<const IntersectionConfiguration>(*std::move(c)),
                              bytes);
      },
      stop);
}

absl::StatusOr<IcOptions> RequestHandler::IcFromProto(const v1::IcOptions& p) const {
  IcOptions o;
  o.sigma = FromProto(p.sigma());
  if (p.p_norm_infinity()) {
    o.p = std::numeric_limits<double>::infinity();
  } else if (p.p_norm() != 0) {
    if (!(p.p_norm() >= 1) || !std::isfinite(p.p_norm())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "ic.p_norm = ", p.p_norm(), " must be a finite number >= 1 (or set p_norm_infinity)"));
    }
    o.p = p.p_norm();
  }
  switch (p.weighting()) {
    case v1::IC_WEIGHTING_UNSPECIFIED:
    case v1::IC_WEIGHTING_AREA_NORMALIZED: o.weighting = IcWeighting::kAreaNormalized; break;
    case v1::IC_WEIGHTING_VERTEX_SUM: o.weighting = IcWeighting::kVertexSum; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("ic.weighting = ", p.weighting(), " is not a known weighting"));
  }
  switch (p.normalization()) {
    case v1::IC_NORMALIZATION_UNSPECIFIED:
    case v1::IC_NORMALIZATION_NONE: o.normalization = IcNormalization::kNone; break;
    case v1::IC_NORMALIZATION_COSINE: o.normalization = IcNormalization::kCosine; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("ic.normalization = ", p.normalization(), " is not a known normalization"));
  }
  return o;
}

absl::StatusOr<v1::GetIntersectionConfigurationResponse>
RequestHandler::GetIntersectionConfiguration(const v1::GetIntersectionConfigurationRequest& request,
                                             const StopCondition& stop) {
  absl::StatusOr<DistanceOptions> distance = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!distance.ok()) return distance.status();
  absl::StatusOr<IcOptions> ic = IcFromProto(request.ic());
  if (!ic.ok()) return ic.status();
  const std::vector<VertexId> points = Points(request.points());
  if (points.size() < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "points: an intersection configuration needs at least 2 points (got ", points.size(), ")"));
  }
  if (static_cast<int>(points.size()) > limits_.max_ic_points) {
    return OverLimit("points: m", static_cast<int64_t>(points.size()), limits_.max_ic_points,
                     "--max-ic-points", "; the tensor has m^2 (m+1)^2 / 4 entries");
  }
  const int64_t pairs = static_cast<int64_t>(points.size()) * (points.size() + 1) / 2;
  if (absl::Status s = CheckResponseBytes(8 * pairs * pairs + 64, "the P x P matrix"); !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> c =
      Ic(*mesh, *distance, *ic, points, stop);
  if (!c.ok()) return c.status();
  v1::GetIntersectionConfigurationResponse response;
  const int P = (*c)->num_pairs();
  response.set_m((*c)->m);
  response.set_num_pairs(P);
  response.set_sigma((*c)->sigma);
  auto* out = response.mutable_matrix();
  out->Reserve(P * P);
  for (int i = 0; i < P; ++i) {
    for (int j = 0; j < P; ++j) out->Add((*c)->matrix(i, j));
  }
  return response;
}

absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> RequestHandler::Scorer(
    const v1::PointSet& source, const v1::PointSet& target, const v1::ScoringOptions& scoring,
    const StopCondition& stop) {
  absl::StatusOr<DistanceOptions> distance = FromProto(scoring.distance(), limits_.max_eigenpairs);
  if (!distance.ok()) return distance.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> a = LoadMesh(source.mesh_id(), stop);
  if (!a.ok()) {
    return absl::Status(a.status().code(), absl::StrCat("source: ", a.status().message()));
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> b = LoadMesh(target.mesh_id(), stop);
  if (!b.ok()) {
    return absl::Status(b.status().code(), absl::StrCat("target: ", b.status().message()));
  }
  const std::vector<VertexId> sp = Points(source.points()), tp = Points(target.points());
  auto prefixed = [](const absl::Status& s, const char* side) {
    return absl::Status(s.code(), absl::StrCat(side, ".", s.message()));
  };
  if (scoring.scorer() == v1::SCORER_GDD) {
    if (scoring.hks_weight() != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "scoring.hks_weight = ", scoring.hks_weight(),
          ": the HKS term is defined for scorer = ICD only (its weight is per ICD term)"));
    }
    absl::StatusOr<std::shared_ptr<const PointSetDistances>> da =
        PointDistances(*a, *distance, sp, stop);
    if (!da.ok()) return prefixed(da.status(), "source");
    absl::StatusOr<std::shared_ptr<const PointSetDistances>> db =
        PointDistances(*b, *distance, tp, stop);
    if (!db.ok()) return prefixed(db.status(), "target");
    GddOptions o;
    o.normalization = scoring.gdd_normalize() ? GddNormalization::kPointSetDiameter
                                              : GddNormalization::kNone;
    return MakeGddScorer(**da, **db, o);
  }
  if (scoring.scorer() != v1::SCORER_UNSPECIFIED && scoring.scorer() != v1::SCORER_ICD) {
    return absl::InvalidArgumentError(
        absl::StrCat("scoring.scorer = ", scoring.scorer(), " is not a known scorer"));
  }
  absl::StatusOr<IcOptions> ic = IcFromProto(scoring.ic());
  if (!ic.ok()) return ic.status();
  const double lambda = scoring.hks_weight();
  if (!(lambda >= 0) || !std::isfinite(lambda)) {
    return absl::InvalidArgumentError(absl::StrCat("scoring.hks_weight = ", lambda,
                                                   " must be a finite number >= 0 (0 = off)"));
  }
  int hks_eigenpairs = 0;
  absl::StatusOr<HksDescriptorOptions> hks =
      FromProto(scoring.hks(), &hks_eigenpairs, limits_.max_eigenpairs);
  if (!hks.ok()) return hks.status();
  // ICD compares the two tensors: m'^2 (m'+1)^2 / 4 entries on the target side (8.7 GB for
  // m' = 256), so both sides are bounded like GetIntersectionConfiguration.
  for (const auto& [side, n] : {std::pair<const char*, size_t>{"source", sp.size()},
                                {"target", tp.size()}}) {
    if (static_cast<int64_t>(n) > limits_.max_ic_points) {
      return OverLimit(absl::StrCat(side, ".points with scorer = ICD: m"),
                       static_cast<int64_t>(n), limits_.max_ic_points, "--max-ic-points",
                       "; the intersection configuration has m^2 (m+1)^2 / 4 entries (use "
                       "scorer = GDD for larger sets)");
    }
  }
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> ia =
      Ic(*a, *distance, *ic, sp, stop);
  if (!ia.ok()) return prefixed(ia.status(), "source");
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> ib =
      Ic(*b, *distance, *ic, tp, stop);
  if (!ib.ok()) return prefixed(ib.status(), "target");
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> icd = MakeIcdScorer(**ia, **ib);
  if (!icd.ok() || lambda == 0) return icd;
  // ICD + lambda * HKS: the descriptors of both point sets from each mesh's cached spectrum.
  SpectrumOptions so;
  so.num_eigenpairs = hks_eigenpairs;
  Eigen::MatrixXd descriptors[2];
  for (int side = 0; side < 2; ++side) {
    const char* name = side == 0 ? "source" : "target";
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
        Spectrum(side == 0 ? *a : *b, so, stop);
    if (!s.ok()) return prefixed(s.status(), name);
    absl::StatusOr<Eigen::MatrixXd> d = HksDescriptors(**s, side == 0 ? sp : tp, *hks);
    if (!d.ok()) return prefixed(d.status(), name);
    descriptors[side] = *std::move(d);
  }
  return AddUnaryTerm(*std::move(icd), HksDescriptorDistances(descriptors[0], descriptors[1]),
                      UnaryWeightPerIcdTerm(lambda, static_cast<int>(sp.size())), "hks");
}

absl::StatusOr<v1::RankPermutationsResponse> RequestHandler::RankPermutations(
    const v1::RankPermutationsRequest& request, const StopCondition& stop) {
  const int m = request.source().points_size();
  if (m < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("source.points: ranking needs at least 2 points (got ", m, ")"));
  }
  if (request.target().points_size() != m) {
    return absl::InvalidArgumentError(absl::StrCat(
        "target.points has ", request.target().points_size(), " points but source.points has ",
        m, ": permutations need two point sets of the same size (use BeamSearch for m < m')"));
  }
  RankOptions options;
  options.method = request.search() == v1::SEARCH_METHOD_EXHAUSTIVE ? RankMethod::kExhaustive
                                                                    : RankMethod::kExact;
  if (options.method == RankMethod::kExhaustive && m > limits_.max_exhaustive_points) {
    return OverLimit("search = EXHAUSTIVE enumerates all m! permutations: m", m,
                     limits_.max_exhaustive_points, "--max-exhaustive-points",
                     "; use search = EXACT (branch and bound)");
  }
  if (options.method == RankMethod::kExact && m > limits_.max_exact_points) {
    return OverLimit("search = EXACT: m", m, limits_.max_exact_points, "--max-exact-points");
  }
  if (absl::Status s = CheckTopK(request.top_k()); !s.ok()) return s;
  options.top_k = request.top_k() == 0 ? std::min(16, limits_.max_top_k) : request.top_k();
  for (const v1::Map& map : request.rank_of()) {
    options.rank_of.emplace_back(map.map().begin(), map.map().end());
  }
  options.stop = stop;
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      Scorer(request.source(), request.target(), request.scoring(), stop);
  if (!scorer.ok()) return scorer.status();
  absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
  if (!slot.ok()) return slot.status();
  absl::StatusOr<RankResult> result = fuzzygeo::RankPermutations(**scorer, options);
  if (!result.ok()) return result.status();
  v1::RankPermutationsResponse response;
  for (const ScoredMap& sm : result->top) {
    v1::ScoredMap* out = response.add_results();
    out->mutable_map()->Add(sm.map.begin(), sm.map.end());
    out->set_score(sm.score);
  }
  for (const MapRank& r : result->ranks) {
    v1::PermutationRank* out = response.add_ranks();
    out->set_better(r.better);
    out->set_tied(r.tied);
    out->set_rank(r.rank());
    out->set_score(r.score);
  }
  response.set_nodes(result->nodes);
  return response;
}

absl::StatusOr<v1::BeamSearchResponse> RequestHandler::BeamSearch(
    const v1::BeamSearchRequest& request, const StopCondition& stop) {
  const int m = request.source().points_size(), mt = request.target().points_size();
  if (m < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("source.points: beam search needs at least 2 points (got ", m, ")"));
  }
  if (mt < m) {
    return absl::InvalidArgumentError(absl::StrCat(
        "target.points has ", mt, " points, fewer than source.points (", m,
        "): maps are injective, so m' >= m"));
  }
  if (mt > limits_.max_beam_target_points) {
    return OverLimit("target.points: m'", mt, limits_.max_beam_target_points,
                     "--max-beam-target-points");
  }
  if (request.beam_width() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "beam_width = ", request.beam_width(), " must be >= 0 (0 means the paper's rule)"));
  }
  if (request.beam_width() > limits_.max_beam_width) {
    return OverLimit("beam_width", request.beam_width(), limits_.max_beam_width,
                     "--max-beam-width");
  }
  if (request.prune_from_level() < 0 || request.prune_from_level() > m) {
    return absl::InvalidArgumentError(absl::StrCat("prune_from_level = ",
                                                   request.prune_from_level(),
                                                   " must be between 1 and m = ", m,
                                                   " (0 means the paper's 5)"));
  }
  BeamOptions options;
  options.prune_from_level = request.prune_from_level() == 0 ? std::min(5, m)
                                                             : request.prune_from_level();
  options.beam_width = request.beam_width();
  options.max_nodes_per_level = limits_.max_beam_level_nodes;
  if (absl::Status s = CheckTopK(request.top_k()); !s.ok()) return s;
  options.top_k = request.top_k() == 0 ? std::min(16, limits_.max_top_k) : request.top_k();
  options.stop = stop;
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      Scorer(request.source(), request.target(), request.scoring(), stop);
  if (!scorer.ok()) return scorer.status();
  absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
  if (!slot.ok()) return slot.status();
  absl::StatusOr<fuzzygeo::BeamResult> result = fuzzygeo::BeamSearch(**scorer, options);
  if (absl::IsResourceExhausted(result.status())) {
    return absl::ResourceExhaustedError(
        absl::StrCat(result.status().message(), " (--max-beam-level-nodes)"));
  }
  if (!result.ok()) return result.status();
  v1::BeamSearchResponse response;
  for (const ScoredMap& sm : result->top) {
    v1::ScoredMap* out = response.add_results();
    out->mutable_map()->Add(sm.map.begin(), sm.map.end());
    out->set_score(sm.score);
  }
  response.set_nodes(result->nodes);
  return response;
}

// ------------------------------------------------------------------------------ features

absl::StatusOr<v1::DetectFeaturesResponse> RequestHandler::DetectFeatures(
    const v1::DetectFeaturesRequest& request, const StopCondition& stop) {
  if (request.count() < 1) {
    return absl::InvalidArgumentError(absl::StrCat("count = ", request.count(), " must be >= 1"));
  }
  if (request.count() > limits_.max_feature_count) {
    return OverLimit("count", request.count(), limits_.max_feature_count, "--max-feature-count");
  }
  if (!(request.time_scale() >= 0) || !std::isfinite(request.time_scale())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "time_scale = ", request.time_scale(), " must be >= 0 (0 = the default time)"));
  }
  if (!(request.min_separation() >= 0 && request.min_separation() < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_separation = ", request.min_separation(),
                     " must be a fraction of the geodesic diameter in [0, 1)"));
  }
  SpectrumOptions so;
  if (request.num_eigenpairs() != 0) so.num_eigenpairs = request.num_eigenpairs();
  if (so.num_eigenpairs < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_eigenpairs = ", so.num_eigenpairs, " must be >= 2 (0 = the default)"));
  }
  if (so.num_eigenpairs > limits_.max_eigenpairs) {
    return OverLimit("num_eigenpairs", so.num_eigenpairs, limits_.max_eigenpairs,
                     "--max-eigenpairs");
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  if (request.include_hks_field()) {
    if (absl::Status s = CheckResponseBytes(8 * int64_t{(*mesh)->num_vertices()} + 1024,
                                            "the HKS field (a value per vertex)");
        !s.ok()) {
      return s;
    }
  }
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum =
      Spectrum(*mesh, so, stop);
  if (!spectrum.ok()) return spectrum.status();
  FeatureOptions fo;
  fo.count = request.count();
  fo.time = request.time_scale();
  fo.min_separation = request.min_separation();
  std::shared_ptr<const DistanceSolver> solver;
  if (fo.min_separation > 0) {
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> s = Solver(*mesh, fo.distance, stop);
    if (!s.ok()) return s.status();
    solver = *s;
  }
  absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
  if (!slot.ok()) return slot.status();
  absl::StatusOr<FeaturePoints> f = DetectFeaturePoints(**spectrum, fo, solver.get());
  if (!f.ok()) return f.status();
  v1::DetectFeaturesResponse response;
  response.mutable_vertices()->Add(f->vertices.begin(), f->vertices.end());
  response.mutable_hks()->Add(f->hks.begin(), f->hks.end());
  response.mutable_persistence()->Add(f->persistence.begin(), f->persistence.end());
  response.set_time_scale(f->time);
  if (request.include_hks_field()) {
    response.mutable_hks_field()->Add(f->hks_field.data(), f->hks_field.data() + f->hks_field.size());
  }
  return response;
}

// ------------------------------------------------------------------------------ stats

absl::StatusOr<v1::GetServerStatsResponse> RequestHandler::GetServerStats(
    const v1::GetServerStatsRequest& request) {
  v1::GetServerStatsResponse response;
  for (const CacheKindStats& k : cache_->Stats()) {
    v1::CacheKindStats* p = response.add_cache();
    p->set_kind(k.kind);
    p->set_entries(k.entries);
    p->set_bytes(k.bytes);
    p->set_hits(k.hits);
    p->set_misses(k.misses);
    p->set_waits(k.waits);
    p->set_evictions(k.evictions);
  }
  response.set_cache_bytes(cache_->total_bytes());
  response.set_cache_budget_bytes(cache_->budget_bytes());
  response.set_store_meshes(store_->num_meshes());
  response.set_store_bytes(store_->total_bytes());
  response.set_uptime_seconds(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
  response.set_version(kVersion);
  response.set_requests(requests_.load());
  if (request.include_meshes()) {
    for (const MeshCacheStats& m : cache_->MeshStats()) {
      v1::MeshCacheStats* p = response.add_meshes();
      p->set_mesh_id(m.mesh_id);
      p->set_entries(m.entries);
      p->set_bytes(m.bytes);
      p->set_hits(m.hits);
      p->set_computations(m.computations);
      p->set_loads(m.loads);
    }
  }
  return response;
}

}  // namespace fuzzygeo::server
