#include "core/pipeline/scorer_factory.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/features/hks_descriptor.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/unary_term_scorer.h"

namespace fuzzygeo {
namespace {

absl::Status Prefixed(const absl::Status& s, const char* side) {
  return absl::Status(s.code(), absl::StrCat(side, ".", s.message()));
}

}  // namespace

absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> MakeScorer(
    DerivedData& data, const MeshPoints& source, const MeshPoints& target,
    const ScoringOptions& options, const StopCondition& stop) {
  if (source.mesh == nullptr || target.mesh == nullptr) {
    return absl::InvalidArgumentError("MakeScorer: no mesh");
  }
  const double lambda = options.hks_weight;
  if (options.scorer == ScorerKind::kGdd) {
    if (lambda != 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "hks_weight = ", lambda,
          ": the HKS term is defined for scorer = ICD only (its weight is per ICD term)"));
    }
    absl::StatusOr<std::shared_ptr<const PointSetDistances>> da =
        data.PointDistances(source.mesh, options.distance, source.points, stop);
    if (!da.ok()) return Prefixed(da.status(), "source");
    absl::StatusOr<std::shared_ptr<const PointSetDistances>> db =
        data.PointDistances(target.mesh, options.distance, target.points, stop);
    if (!db.ok()) return Prefixed(db.status(), "target");
    return MakeGddScorer(**da, **db, options.gdd);
  }
  if (!(lambda >= 0) || !std::isfinite(lambda)) {
    return absl::InvalidArgumentError(
        absl::StrCat("hks_weight = ", lambda, " must be a finite number >= 0 (0 = off)"));
  }
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> ia =
      data.Ic(source.mesh, options.distance, options.ic, source.points, stop);
  if (!ia.ok()) return Prefixed(ia.status(), "source");
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> ib =
      data.Ic(target.mesh, options.distance, options.ic, target.points, stop);
  if (!ib.ok()) return Prefixed(ib.status(), "target");
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> icd = MakeIcdScorer(**ia, **ib);
  if (!icd.ok() || lambda == 0) return icd;
  // ICD + lambda * HKS: the descriptors of both point sets from each mesh's spectrum.
  absl::StatusOr<Eigen::MatrixXd> hs =
      data.HksDescriptorsOf(source.mesh, source.points, options.hks, stop);
  if (!hs.ok()) return Prefixed(hs.status(), "source");
  absl::StatusOr<Eigen::MatrixXd> ht =
      data.HksDescriptorsOf(target.mesh, target.points, options.hks, stop);
  if (!ht.ok()) return Prefixed(ht.status(), "target");
  return AddUnaryTerm(*std::move(icd), HksDescriptorDistances(*hs, *ht),
                      UnaryWeightPerIcdTerm(lambda, static_cast<int>(source.points.size())),
                      "hks");
}

}  // namespace fuzzygeo
