// RequestHandler: the per-mesh field RPCs (DetectFeatures, GetDistanceFields, GetFuzzyGeodesic,
// GetIntersectionConfiguration).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/features/feature_points.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "server/array_chunks.h"
#include "server/proto_options.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {
namespace {

std::vector<VertexId> Points(const google::protobuf::RepeatedField<int32_t>& p) {
  return std::vector<VertexId>(p.begin(), p.end());
}

}  // namespace

absl::Status RequestHandler::GetDistanceFields(const v1::GetDistanceFieldsRequest& request,
                                               const StopCondition& stop,
                                               const Emit<v1::GetDistanceFieldsResponse>& emit) {
  absl::StatusOr<DistanceOptions> options = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!options.ok()) return options.status();
  if (request.source_vertex_ids_size() == 0) {
    return absl::InvalidArgumentError("source_vertex_ids: no source given");
  }
  if (request.source_vertex_ids_size() > limits_.max_distance_sources) {
    return OverLimit("the number of sources", request.source_vertex_ids_size(),
                     limits_.max_distance_sources, "--max-distance-sources",
                     "; split them over several calls");
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  const std::vector<VertexId> sources = Points(request.source_vertex_ids());
  if (absl::Status s = ValidateVertexIds((*mesh)->mesh, sources, "source_vertex_ids"); !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
      pipeline_.Solver(*mesh, *options, stop);
  if (!solver.ok()) return solver.status();
  // One array, (num_sources, #V): each batch's columns are its rows, sent as they are computed.
  const int64_t nv = (*mesh)->num_vertices();
  const int64_t total = 8 * nv * static_cast<int64_t>(sources.size());
  v1::GetDistanceFieldsResponse response;
  response.set_num_sources(static_cast<int>(sources.size()));
  response.set_num_vertices(static_cast<int>(nv));
  v1::ArrayChunk* chunk = response.mutable_chunk();
  chunk->set_array("distances");
  chunk->set_total_bytes(total);
  constexpr size_t kBatch = 32;
  for (size_t start = 0; start < sources.size(); start += kBatch) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    const std::vector<VertexId> batch(sources.begin() + start,
                                      sources.begin() + std::min(sources.size(), start + kBatch));
    absl::StatusOr<Eigen::MatrixXd> fields;
    {
      absl::StatusOr<ComputeGate::Slot> slot = pipeline_.gate().Acquire(
          stop, Work{absl::StrCat("distance_fields:", DistanceMethodName((*solver)->method())),
                     static_cast<double>(batch.size()) * (*mesh)->num_vertices()});
      if (!slot.ok()) return slot.status();
      fields = (*solver)->Distances(batch, stop);
      if (fields.ok()) slot->MarkCompleted();
    }
    if (!fields.ok()) return fields.status();
    // Column-major #V x batch is already (batch, #V) in C order.
    const int64_t base = 8 * nv * static_cast<int64_t>(start);
    if (absl::Status s = ForEachArrayChunk(
            "distances", fields->data(), 8 * fields->size(), ChunkBytes(),
            [&](const v1::ArrayChunk& c) {
              chunk->set_offset(base + c.offset());
              chunk->set_data(c.data());
              return emit(response);
            });
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

absl::Status RequestHandler::GetFuzzyGeodesic(const v1::GetFuzzyGeodesicRequest& request,
                                              const StopCondition& stop,
                                              const Emit<v1::GetFuzzyGeodesicResponse>& emit) {
  absl::StatusOr<DistanceOptions> options = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!options.ok()) return options.status();
  if (absl::Status s = CheckSigma(request.sigma(), "sigma"); !s.ok()) return s;
  if (absl::Status s = CheckDistinctVertexIds(request.vertex_ids(), "vertex_ids"); !s.ok()) {
    return s;
  }
  const std::vector<VertexId> points = Points(request.vertex_ids());
  if (!request.sum_all_pairs() && points.size() != 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "vertex_ids: a fuzzy geodesic needs exactly 2 points (got ", points.size(),
        "); set sum_all_pairs for the sum over all pairs of a larger set"));
  }
  if (request.sum_all_pairs() && points.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("vertex_ids: sum_all_pairs needs at least 2 points (got ", points.size(),
                     ")"));
  }
  if (static_cast<int>(points.size()) > limits_.max_ic_points) {
    return OverLimit("vertex_ids: m", static_cast<int64_t>(points.size()), limits_.max_ic_points,
                     "--max-ic-points");
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  if (absl::Status s = ValidatePointSet(**mesh, points, "vertex_ids"); !s.ok()) return s;
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> d =
      pipeline_.PointDistances(*mesh, *options, points, stop);
  if (!d.ok()) return d.status();
  absl::StatusOr<double> sigma = ResolveSigma(FromProto(request.sigma()), **d);
  if (!sigma.ok()) return sigma.status();
  absl::StatusOr<Eigen::VectorXd> field;
  {  // One pair is a pass over the vertices; the sum over m (m - 1) / 2 pairs may outrun the
     // cheap lane and take a slot (for the sum only, not for the encoding below).
    CheapLane lane(&pipeline_.gate(), stop, Work{"fuzzy_geodesic_sum", 1});
    field = request.sum_all_pairs() ? FuzzyGeodesicSum(**d, *sigma, lane.stop())
                                    : FuzzyGeodesic(**d, 0, 1, *sigma);
    if (field.ok()) lane.MarkCompleted();
  }
  if (!field.ok()) return field.status();
  v1::GetFuzzyGeodesicResponse response;
  response.set_sigma(*sigma);
  response.set_num_vertices(static_cast<int>(field->size()));
  return ForEachArrayChunk("values", field->data(), 8 * int64_t{field->size()}, ChunkBytes(),
                           [&](const v1::ArrayChunk& c) {
                             *response.mutable_chunk() = c;
                             return emit(response);
                           });
}

absl::Status RequestHandler::GetIntersectionConfiguration(
    const v1::GetIntersectionConfigurationRequest& request, const StopCondition& stop,
    const Emit<v1::GetIntersectionConfigurationResponse>& emit) {
  absl::StatusOr<DistanceOptions> distance = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!distance.ok()) return distance.status();
  absl::StatusOr<IcOptions> ic = FromProto(request.ic());
  if (!ic.ok()) return ic.status();
  if (absl::Status s = CheckDistinctVertexIds(request.vertex_ids(), "vertex_ids"); !s.ok()) {
    return s;
  }
  const std::vector<VertexId> points = Points(request.vertex_ids());
  if (points.size() < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "vertex_ids: an intersection configuration needs at least 2 points (got ",
        points.size(), ")"));
  }
  if (static_cast<int>(points.size()) > limits_.max_ic_points) {
    return OverLimit("vertex_ids: m", static_cast<int64_t>(points.size()), limits_.max_ic_points,
                     "--max-ic-points", "; the tensor has m^2 (m+1)^2 / 4 entries");
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  if (absl::Status s = ValidatePointSet(**mesh, points, "vertex_ids"); !s.ok()) return s;
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> c =
      pipeline_.Ic(*mesh, *distance, *ic, points, stop);
  if (!c.ok()) return c.status();
  v1::GetIntersectionConfigurationResponse response;
  response.set_m((*c)->m);
  response.set_num_pairs((*c)->num_pairs());
  response.set_sigma((*c)->sigma);
  // Symmetric: column-major storage is also the row-major matrix.
  const Eigen::MatrixXd& matrix = (*c)->matrix;
  return ForEachArrayChunk("matrix", matrix.data(), 8 * int64_t{matrix.size()}, ChunkBytes(),
                           [&](const v1::ArrayChunk& chunk) {
                             *response.mutable_chunk() = chunk;
                             return emit(response);
                           });
}

absl::Status RequestHandler::DetectFeatures(const v1::DetectFeaturesRequest& request,
                                            const StopCondition& stop,
                                            const Emit<v1::DetectFeaturesResponse>& emit) {
  FeatureOptions fo;
  if (request.count() < 0) {
    return absl::InvalidArgumentError(absl::StrCat("count = ", request.count(),
                                                   " must be >= 1 (0 means ", fo.count, ")"));
  }
  if (request.count() != 0) fo.count = request.count();
  if (fo.count > limits_.max_feature_count) {
    return OverLimit("count", fo.count, limits_.max_feature_count, "--max-feature-count");
  }
  if (!(request.time_scale() >= 0) || !std::isfinite(request.time_scale())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "time_scale = ", request.time_scale(), " must be >= 0 (0 = the default time)"));
  }
  if (!(request.min_separation() >= 0 && request.min_separation() < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_separation = ", request.min_separation(),
                     " must be in [0, 1) (units of sqrt(surface area))"));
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
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum =
      pipeline_.Spectrum(*mesh, so, stop);
  if (!spectrum.ok()) return spectrum.status();
  fo.time = request.time_scale();
  fo.min_separation = request.min_separation();
  std::shared_ptr<const DistanceSolver> solver;
  if (fo.min_separation > 0) {
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> s =
        pipeline_.Solver(*mesh, fo.distance, stop);
    if (!s.ok()) return s.status();
    solver = *s;
  }
  absl::StatusOr<FeaturePoints> f;
  {  // HKS and persistence from a cached spectrum: the cheap lane until it outruns it (then a
     // slot, for the detection only, not for the encoding below).
    CheapLane lane(&pipeline_.gate(), stop, Work{"feature_points", 1});
    f = DetectFeaturePoints(**spectrum, fo, solver.get(), lane.stop());
    if (f.ok()) lane.MarkCompleted();
  }
  if (!f.ok()) return f.status();
  v1::DetectFeaturesResponse response;
  // The essential class (the global maximum) never dies: its persistence is reported as its
  // value minus the field's smallest finite value, with `essential` set.
  double lowest = std::numeric_limits<double>::infinity();
  for (Eigen::Index v = 0; v < f->hks_field.size(); ++v) {
    if (std::isfinite(f->hks_field[v])) lowest = std::min(lowest, f->hks_field[v]);
  }
  for (size_t i = 0; i < f->vertices.size(); ++i) {
    v1::FeaturePoint* p = response.add_features();
    p->set_vertex_id(f->vertices[i]);
    p->set_hks(f->hks[i]);
    const bool essential = std::isinf(f->persistence[i]);
    p->set_persistence(essential ? f->hks[i] - lowest : f->persistence[i]);
    p->set_essential(essential);
  }
  response.set_time_scale(f->time);
  response.set_num_maxima(f->num_maxima);
  response.set_num_vertices(static_cast<int>(f->hks_field.size()));
  if (!request.include_hks_field()) return emit(response);
  return ForEachArrayChunk("hks", f->hks_field.data(), 8 * int64_t{f->hks_field.size()},
                           ChunkBytes(), [&](const v1::ArrayChunk& c) {
                             *response.mutable_chunk() = c;
                             absl::Status s = emit(response);
                             response.clear_features();  // the first message only
                             return s;
                           });
}

}  // namespace fuzzygeo::server
