#include "server/proto_options.h"

#include <cmath>
#include <limits>
#include <unordered_map>

#include "absl/strings/str_cat.h"

namespace fuzzygeo::server {
namespace {

// A positive factor of DistanceOptions: 0 keeps the default, otherwise positive and finite.
absl::Status SetFactor(double value, absl::string_view field, double* out) {
  if (value == 0) return absl::OkStatus();
  if (!(value > 0) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", value, " must be a positive finite number"));
  }
  *out = value;
  return absl::OkStatus();
}

}  // namespace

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

absl::StatusOr<DistanceOptions> FromProto(const v1::DistanceOptions& p, int max_eigenpairs,
                                          absl::string_view field,
                                          const DistanceOptions& defaults) {
  DistanceOptions o = defaults;
  switch (p.method()) {
    case v1::DISTANCE_METHOD_UNSPECIFIED: break;
    case v1::DISTANCE_METHOD_HEAT: o.method = DistanceMethod::kHeat; break;
    case v1::DISTANCE_METHOD_DIJKSTRA: o.method = DistanceMethod::kDijkstra; break;
    case v1::DISTANCE_METHOD_DIFFUSION: o.method = DistanceMethod::kDiffusion; break;
    case v1::DISTANCE_METHOD_BIHARMONIC: o.method = DistanceMethod::kBiharmonic; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".method = ", p.method(), " is not a known distance method"));
  }
  if (absl::Status s = SetFactor(p.heat_time_factor(), absl::StrCat(field, ".heat_time_factor"),
                                 &o.heat_time_factor);
      !s.ok()) {
    return s;
  }
  switch (p.heat_boundary()) {
    case v1::HEAT_BOUNDARY_UNSPECIFIED: break;
    case v1::HEAT_BOUNDARY_AVERAGED: o.heat_boundary = HeatBoundary::kAveraged; break;
    case v1::HEAT_BOUNDARY_NEUMANN: o.heat_boundary = HeatBoundary::kNeumann; break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".heat_boundary = ", p.heat_boundary(), " is not a known boundary condition"));
  }
  if (p.spectral_eigenpairs() != 0) {
    if (absl::Status s = CheckEigenpairs(absl::StrCat(field, ".spectral_eigenpairs"),
                                         p.spectral_eigenpairs(), max_eigenpairs);
        !s.ok()) {
      return s;
    }
    o.spectral_eigenpairs = p.spectral_eigenpairs();
  }
  if (absl::Status s = SetFactor(p.diffusion_time_factor(),
                                 absl::StrCat(field, ".diffusion_time_factor"),
                                 &o.diffusion_time_factor);
      !s.ok()) {
    return s;
  }
  // Only the chosen method's parameters may enter its cache key.
  if (o.method != DistanceMethod::kHeat) {
    o.heat_time_factor = defaults.heat_time_factor;
    o.heat_boundary = defaults.heat_boundary;
  }
  if (!IsSpectralDistance(o.method)) {
    o.spectral_eigenpairs = defaults.spectral_eigenpairs;
    o.diffusion_time_factor = defaults.diffusion_time_factor;
  }
  return o;
}

absl::Status CheckSigma(const v1::Sigma& p, absl::string_view field) {
  double value = 0;
  absl::string_view name;
  switch (p.kind_case()) {
    case v1::Sigma::kAbsolute: value = p.absolute(); name = "absolute"; break;
    case v1::Sigma::kFractionOfDiameter:
      value = p.fraction_of_diameter();
      name = "fraction_of_diameter";
      break;
    default: return absl::OkStatus();  // unset: the default
  }
  if (value > 0 && std::isfinite(value)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(field, ".", name, " = ", value,
                                                 " must be a positive finite number (or leave ",
                                                 field, " unset for the default)"));
}

absl::Status CheckDistinctVertexIds(const google::protobuf::RepeatedField<int32_t>& ids,
                                    absl::string_view field) {
  std::unordered_map<int32_t, int> first;  // id -> its first position
  for (int i = 0; i < ids.size(); ++i) {
    auto [it, inserted] = first.emplace(ids[i], i);
    if (!inserted) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, "[", i, "] = ", ids[i], " repeats ", field, "[", it->second,
          "]: the points of a set must be distinct (a repeated point ties every map that swaps "
          "its copies)"));
    }
  }
  return absl::OkStatus();
}

Sigma FromProto(const v1::Sigma& p, const Sigma& fallback) {
  switch (p.kind_case()) {
    case v1::Sigma::kAbsolute: return Sigma::Absolute(p.absolute());
    case v1::Sigma::kFractionOfDiameter: return Sigma::FractionOfDiameter(p.fraction_of_diameter());
    default: return fallback;
  }
}

absl::StatusOr<IcOptions> FromProto(const v1::IcOptions& p, absl::string_view field,
                                     const IcOptions& defaults) {
  IcOptions o = defaults;
  if (absl::Status s = CheckSigma(p.sigma(), absl::StrCat(field, ".sigma")); !s.ok()) return s;
  o.sigma = FromProto(p.sigma(), o.sigma);
  if (p.p_norm_infinity()) {
    o.p = std::numeric_limits<double>::infinity();
  } else if (p.p_norm() != 0) {
    if (!(p.p_norm() >= 1) || !std::isfinite(p.p_norm())) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".p_norm = ", p.p_norm(),
                       " must be a finite number >= 1 (or set p_norm_infinity)"));
    }
    o.p = p.p_norm();
  }
  switch (p.weighting()) {
    case v1::IC_WEIGHTING_UNSPECIFIED: break;
    case v1::IC_WEIGHTING_AREA_NORMALIZED: o.weighting = IcWeighting::kAreaNormalized; break;
    case v1::IC_WEIGHTING_VERTEX_SUM: o.weighting = IcWeighting::kVertexSum; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".weighting = ", p.weighting(), " is not a known weighting"));
  }
  switch (p.normalization()) {
    case v1::IC_NORMALIZATION_UNSPECIFIED: break;
    case v1::IC_NORMALIZATION_NONE: o.normalization = IcNormalization::kNone; break;
    case v1::IC_NORMALIZATION_COSINE: o.normalization = IcNormalization::kCosine; break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(field, ".normalization = ",
                                                     p.normalization(),
                                                     " is not a known normalization"));
  }
  return o;
}

absl::StatusOr<HksDescriptorOptions> FromProto(const v1::HksDescriptorOptions& p,
                                               int max_eigenpairs, absl::string_view field) {
  HksDescriptorOptions o;
  if (p.num_times() < 0 || p.num_times() > 64) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".num_times = ", p.num_times(),
                                                   " must be between 1 and 64 (0 = ",
                                                   o.num_times, ")"));
  }
  if (p.num_times() != 0) o.num_times = p.num_times();
  if (p.min_time_factor() != 0) o.min_time_factor = p.min_time_factor();
  if (p.max_time_factor() != 0) o.max_time_factor = p.max_time_factor();
  if (!(o.min_time_factor > 0) || !std::isfinite(o.min_time_factor) ||
      !(o.max_time_factor >= o.min_time_factor) || !std::isfinite(o.max_time_factor)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": min_time_factor = ", o.min_time_factor, " and max_time_factor = ",
        o.max_time_factor, " must be positive, finite and ordered"));
  }
  if (p.num_eigenpairs() != 0) o.num_eigenpairs = p.num_eigenpairs();
  if (absl::Status s = CheckEigenpairs(absl::StrCat(field, ".num_eigenpairs"), o.num_eigenpairs,
                                       max_eigenpairs);
      !s.ok()) {
    return s;
  }
  return o;
}

absl::StatusOr<ScoringOptions> FromProto(const v1::ScoringOptions& p, int max_eigenpairs) {
  ScoringOptions o;
  absl::StatusOr<DistanceOptions> distance =
      FromProto(p.distance(), max_eigenpairs, "scoring.distance", o.distance);
  if (!distance.ok()) return distance.status();
  o.distance = *distance;
  switch (p.scorer()) {
    case v1::SCORER_UNSPECIFIED: break;
    case v1::SCORER_ICD: o.scorer = ScorerKind::kIcd; break;
    case v1::SCORER_GDD: o.scorer = ScorerKind::kGdd; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("scoring.scorer = ", p.scorer(), " is not a known scorer"));
  }
  if (o.scorer == ScorerKind::kGdd) {
    if (p.hks_weight() != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "scoring.hks_weight = ", p.hks_weight(),
          ": the HKS term is defined for scorer = ICD only (its weight is per ICD term)"));
    }
    o.gdd.normalization = p.gdd_normalize() ? GddNormalization::kPointSetDiameter
                                            : GddNormalization::kNone;
    return o;
  }
  absl::StatusOr<IcOptions> ic = FromProto(p.ic(), "scoring.ic", o.ic);
  if (!ic.ok()) return ic.status();
  o.ic = *ic;
  o.hks_weight = p.hks_weight();
  if (!(o.hks_weight >= 0) || !std::isfinite(o.hks_weight)) {
    return absl::InvalidArgumentError(absl::StrCat("scoring.hks_weight = ", o.hks_weight,
                                                   " must be a finite number >= 0 (0 = off)"));
  }
  // The eigenpair limit binds only a term that is computed: with hks_weight 0 a server with a
  // small --max-eigenpairs still scores with the HKS defaults unused.
  absl::StatusOr<HksDescriptorOptions> hks =
      FromProto(p.hks(), o.hks_weight > 0 ? max_eigenpairs : std::numeric_limits<int>::max());
  if (!hks.ok()) return hks.status();
  o.hks = *hks;
  return o;
}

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

v1::DistanceMethod ToProto(DistanceMethod method) {
  switch (method) {
    case DistanceMethod::kDijkstra: return v1::DISTANCE_METHOD_DIJKSTRA;
    case DistanceMethod::kHeat: return v1::DISTANCE_METHOD_HEAT;
    case DistanceMethod::kDiffusion: return v1::DISTANCE_METHOD_DIFFUSION;
    case DistanceMethod::kBiharmonic: return v1::DISTANCE_METHOD_BIHARMONIC;
  }
  return v1::DISTANCE_METHOD_UNSPECIFIED;
}

v1::HeatBoundary ToProto(HeatBoundary boundary) {
  return boundary == HeatBoundary::kNeumann ? v1::HEAT_BOUNDARY_NEUMANN
                                            : v1::HEAT_BOUNDARY_AVERAGED;
}

v1::IcWeighting ToProto(IcWeighting weighting) {
  return weighting == IcWeighting::kVertexSum ? v1::IC_WEIGHTING_VERTEX_SUM
                                              : v1::IC_WEIGHTING_AREA_NORMALIZED;
}

v1::IcNormalization ToProto(IcNormalization normalization) {
  return normalization == IcNormalization::kCosine ? v1::IC_NORMALIZATION_COSINE
                                                   : v1::IC_NORMALIZATION_NONE;
}

v1::Scorer ToProto(ScorerKind scorer) {
  return scorer == ScorerKind::kGdd ? v1::SCORER_GDD : v1::SCORER_ICD;
}

v1::SearchMethod ToProto(RankMethod method) {
  return method == RankMethod::kExhaustive ? v1::SEARCH_METHOD_EXHAUSTIVE
                                           : v1::SEARCH_METHOD_EXACT;
}

}  // namespace fuzzygeo::server
