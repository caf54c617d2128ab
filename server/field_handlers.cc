// RequestHandler: the per-mesh field RPCs (DetectFeatures, GetDistanceFields, GetFuzzyGeodesic,
// GetIntersectionConfiguration).
#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/features/feature_points.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "server/proto_options.h"
#include "server/request_handler.h"

namespace fuzzygeo::server {
namespace {

std::vector<VertexId> Points(const google::protobuf::RepeatedField<int32_t>& p) {
  return std::vector<VertexId>(p.begin(), p.end());
}

}  // namespace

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
  if (absl::Status s = CheckResponseBytes(limits_, 8 * int64_t{(*mesh)->num_vertices()} + 64,
                                          "one distance field (a value per vertex)");
      !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
      pipeline_.Solver(*mesh, *options, stop);
  if (!solver.ok()) return solver.status();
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
  if (absl::Status s = CheckResponseBytes(limits_, 8 * int64_t{(*mesh)->num_vertices()} + 64,
                                          "the fuzzy geodesic (a value per vertex)");
      !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> d =
      pipeline_.PointDistances(*mesh, *options, points, stop);
  if (!d.ok()) return d.status();
  absl::StatusOr<double> sigma = ResolveSigma(FromProto(request.sigma()), **d);
  if (!sigma.ok()) return sigma.status();
  // One pair is a pass over the vertices; the sum over m (m - 1) / 2 pairs may outrun the
  // cheap lane.
  CheapLane lane(&pipeline_.gate(), stop, Work{"fuzzy_geodesic_sum", 1});
  absl::StatusOr<Eigen::VectorXd> field = request.sum_all_pairs()
                                              ? FuzzyGeodesicSum(**d, *sigma, lane.stop())
                                              : FuzzyGeodesic(**d, 0, 1, *sigma);
  if (!field.ok()) return field.status();
  lane.MarkCompleted();
  v1::GetFuzzyGeodesicResponse response;
  response.mutable_values()->Add(field->data(), field->data() + field->size());
  response.set_sigma(*sigma);
  return response;
}

absl::StatusOr<v1::GetIntersectionConfigurationResponse>
RequestHandler::GetIntersectionConfiguration(const v1::GetIntersectionConfigurationRequest& request,
                                             const StopCondition& stop) {
  absl::StatusOr<DistanceOptions> distance = FromProto(request.distance(), limits_.max_eigenpairs);
  if (!distance.ok()) return distance.status();
  absl::StatusOr<IcOptions> ic = FromProto(request.ic());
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
  if (absl::Status s = CheckResponseBytes(limits_, 8 * pairs * pairs + 64, "the P x P matrix");
      !s.ok()) {
    return s;
  }
  absl::StatusOr<std::shared_ptr<const MeshData>> mesh = LoadMesh(request.mesh_id(), stop);
  if (!mesh.ok()) return mesh.status();
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> c =
      pipeline_.Ic(*mesh, *distance, *ic, points, stop);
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
    if (absl::Status s = CheckResponseBytes(limits_, 8 * int64_t{(*mesh)->num_vertices()} + 1024,
                                            "the HKS field (a value per vertex)");
        !s.ok()) {
      return s;
    }
  }
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> spectrum =
      pipeline_.Spectrum(*mesh, so, stop);
  if (!spectrum.ok()) return spectrum.status();
  FeatureOptions fo;
  fo.count = request.count();
  fo.time = request.time_scale();
  fo.min_separation = request.min_separation();
  std::shared_ptr<const DistanceSolver> solver;
  if (fo.min_separation > 0) {
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> s =
        pipeline_.Solver(*mesh, fo.distance, stop);
    if (!s.ok()) return s.status();
    solver = *s;
  }
  // HKS and persistence from a cached spectrum: the cheap lane, until it outruns it.
  CheapLane lane(&pipeline_.gate(), stop, Work{"feature_points", 1});
  absl::StatusOr<FeaturePoints> f = DetectFeaturePoints(**spectrum, fo, solver.get(), lane.stop());
  if (!f.ok()) return f.status();
  lane.MarkCompleted();
  v1::DetectFeaturesResponse response;
  response.mutable_vertices()->Add(f->vertices.begin(), f->vertices.end());
  response.mutable_hks()->Add(f->hks.begin(), f->hks.end());
  response.mutable_persistence()->Add(f->persistence.begin(), f->persistence.end());
  response.set_time_scale(f->time);
  if (request.include_hks_field()) {
    response.mutable_hks_field()->Add(f->hks_field.data(),
                                      f->hks_field.data() + f->hks_field.size());
  }
  return response;
}

}  // namespace fuzzygeo::server
