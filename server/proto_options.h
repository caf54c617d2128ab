// The one place where the wire's option messages (proto/fuzzygeo/v1/service.proto) become core's
// option structs and back. Every unset field (0, UNSPECIFIED, an empty oneof) takes core's
// default from a default-constructed core struct, so defaults are spelled only in core (see
// core/pipeline/scoring_options.h). Every refusal names the request field (as a path from the
// request message, e.g. "scoring.hks.num_times"), the value and why. Linked by the server and
// by the CLI (which maps its flags through core's names and these enum conversions).
#ifndef FUZZYGEO_SERVER_PROTO_OPTIONS_H_
#define FUZZYGEO_SERVER_PROTO_OPTIONS_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/features/hks_descriptor.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/intersection_configuration.h"
#include "core/mesh/mesh_topology.h"
#include "core/pipeline/scoring_options.h"
#include "core/search/permutation_ranking.h"
#include "fuzzygeo/v1/service.pb.h"

namespace fuzzygeo::server {

namespace v1 = ::fuzzygeo::v1;

// A Laplace-Beltrami eigenpair count: INVALID_ARGUMENT below 2 (the constant mode and one
// more), RESOURCE_EXHAUSTED above the server's --max-eigenpairs.
absl::Status CheckEigenpairs(absl::string_view field, int value, int max_eigenpairs);

// `field` is the message's path in the request ("distance", "scoring.distance"); unset fields
// take `defaults` (ScoringOptions().distance for a scoring request).
absl::StatusOr<DistanceOptions> FromProto(const v1::DistanceOptions& p, int max_eigenpairs,
                                          absl::string_view field = "distance",
                                          const DistanceOptions& defaults = DistanceOptions());
// INVALID_ARGUMENT naming "<field>.absolute" or "<field>.fraction_of_diameter" and the value
// unless it is positive and finite; unset is fine (the default). Checked before any
// computation, so that a bad sigma fails at once and under the proto's name.
absl::Status CheckSigma(const v1::Sigma& p, absl::string_view field);
// INVALID_ARGUMENT naming both positions ("source.vertex_ids[2] = 1 repeats
// source.vertex_ids[0]") when a vertex id repeats: a repeated point ties every map that
// swaps its copies.
absl::Status CheckDistinctVertexIds(const google::protobuf::RepeatedField<int32_t>& ids,
                                    absl::string_view field);
// Unset: `fallback` (IC's default sigma).
Sigma FromProto(const v1::Sigma& p, const Sigma& fallback = IcOptions().sigma);
// Unset fields take `defaults`: IcOptions' own (the paper's) for GetIntersectionConfiguration,
// ScoringOptions().ic (the cross-validated scoring defaults) for a scoring request.
absl::StatusOr<IcOptions> FromProto(const v1::IcOptions& p, absl::string_view field = "ic",
                                    const IcOptions& defaults = IcOptions());
absl::StatusOr<HksDescriptorOptions> FromProto(const v1::HksDescriptorOptions& p,
                                               int max_eigenpairs,
                                               absl::string_view field = "scoring.hks");
// The options of the scorer chosen (another scorer's options are not read); unset fields take
// a default-constructed ScoringOptions' values.
absl::StatusOr<ScoringOptions> FromProto(const v1::ScoringOptions& p, int max_eigenpairs);

void ToProto(const MeshStats& s, v1::MeshStats* p);

// Core enums as the wire's, for the CLI.
v1::DistanceMethod ToProto(DistanceMethod method);
v1::HeatBoundary ToProto(HeatBoundary boundary);
v1::IcWeighting ToProto(IcWeighting weighting);
v1::IcNormalization ToProto(IcNormalization normalization);
v1::Scorer ToProto(ScorerKind scorer);
v1::SearchMethod ToProto(RankMethod method);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_PROTO_OPTIONS_H_
