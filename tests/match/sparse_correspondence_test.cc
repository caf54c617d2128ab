#include "core/match/sparse_correspondence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "core/match/sparse_features.h"
#include "core/match/sparse_proxy.h"
#include "core/match/sparse_verification.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/pipeline/derived_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const MeshData> Prepare(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  return d.ok() ? *d : nullptr;
}

// Six arms of different lengths on icosahedron vertex directions (every tip is a vertex; the
// directions are at least 63 degrees apart, wider than two arm half-angles).
const std::vector<Eigen::Vector3d> kSixDirections = [] {
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  return std::vector<Eigen::Vector3d>{ico[0], ico[3], ico[4], ico[7], ico[8], ico[11]};
}();
const std::vector<double> kSixLengths = {0.8, 1.0, 1.2, 1.4, 1.6, 1.8};

StarShape SixArmStar(int subdivisions = 4) {
  return MakeStar(kSixDirections, kSixLengths, 0.45, subdivisions);
}

// `mesh` rotated, translated and re-indexed: vertex v becomes vertex perm[v].
Mesh MovedAndReindexed(const Mesh& mesh, std::vector<VertexId>* perm) {
  return RigidlyMovedAndReindexed(mesh, 7, 0.9, Eigen::Vector3d(1, 2, -0.5),
                                  Eigen::Vector3d(3.0, -1.0, 0.5), perm);
}

// The HKS scale at which a star's feature points are exactly its tips: the matcher's tests below
// know the correspondence of the tips. At the default, finer scale (0.25, cross-validated on
// SHREC'07) the body between the arms adds maxima of relative persistence 0.035-0.21, which the
// rigid copy's test covers.
SparseShapeOptions TipScale(SparseShapeOptions o = {}) {
  o.features.hks_time_factor = 1.0;
  return o;
}

// The generated stars are matched with Dijkstra distances, chosen when the heat method still
// returned d = 0 over their long, thin arm triangles (it now falls back to an intrinsic
// Delaunay triangulation there: tests/geodesic/stretched_star_test.cc); the default (heat) is
// tested on the rigid copy.
SparseShapeOptions StarOptions() {
  SparseShapeOptions o = TipScale();
  o.distance.method = DistanceMethod::kDijkstra;
  return o;
}

SparseShape Shape(Mesh m) {
  SparseShape s;
  s.mesh = Prepare(std::move(m));
  return s;
}

// Index of the tip nearest (Euclidean) to vertex v of `mesh`.
int NearestTip(const Mesh& mesh, const std::vector<VertexId>& tips, VertexId v) {
  int best = 0;
  for (size_t i = 1; i < tips.size(); ++i) {
    if ((mesh.vertices.row(v) - mesh.vertices.row(tips[i])).norm() <
        (mesh.vertices.row(v) - mesh.vertices.row(tips[best])).norm()) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

TEST(SparseCorrespondenceTest, RecoversARigidlyMovedReindexedCopy) {
  const StarShape star = SixArmStar();
  std::vector<VertexId> perm;
  const Mesh copy = MovedAndReindexed(star.mesh, &perm);
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(Shape(star.mesh), Shape(copy), SparseShapeOptions(), SparseMatchOptions());
  ASSERT_TRUE(c.ok()) << c.status();
  // The six tips are the most persistent features (at the default scale the body between the
  // arms adds two more), and every feature goes to its own image.
  ASSERT_GE(c->source_count, 6);
  std::vector<VertexId> sources;
  for (const SparseMatch& m : c->best.matches) {
    sources.push_back(m.source);
    EXPECT_EQ(m.target, perm[m.source]) << "source " << m.source;
    EXPECT_GE(m.confidence, 0.0);
    EXPECT_LT(m.confidence, 1.0 + 1e-12);
  }
  sources.resize(6);
  EXPECT_THAT(sources, ::testing::UnorderedElementsAreArray(star.tips));
  // The same intrinsic geometry: the intersection configurations agree up to rounding.
  EXPECT_LT(c->best.score_icd, 1e-6 * std::pow(6.0, 4));
  EXPECT_LT(c->best.residual, 1e-6);
  // Every stage was timed.
  EXPECT_GT(c->timings.spectrum, 0);
  EXPECT_GT(c->timings.solver, 0);
  EXPECT_GT(c->timings.features, 0);
  EXPECT_GT(c->timings.ic, 0);
  EXPECT_GT(c->timings.search, 0);
  EXPECT_GE(c->timings.total, c->timings.spectrum + c->timings.search);
}

// With the orientation term on (sparse_orientation.h), the rigid copy keeps every triple's
// orientation (O = 1, no penalty), so the map is the same; a mirrored copy (x -> -x, faces
// rewound outwards) is matched with O = -1 (all of it mirrored, no penalty either).
TEST(SparseCorrespondenceTest, TheOrientationTermKeepsRigidAndMirroredCopiesAndIsValidated) {
  const StarShape star = SixArmStar();
  std::vector<VertexId> perm;
  const Mesh copy = MovedAndReindexed(star.mesh, &perm);
  SparseMatchOptions options;
  options.orientation_weight = 0.1;
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(Shape(star.mesh), Shape(copy), SparseShapeOptions(), options);
  ASSERT_TRUE(c.ok()) << c.status();
  for (const SparseMatch& m : c->best.matches) EXPECT_EQ(m.target, perm[m.source]);
  EXPECT_GT(c->best.orientation, 0.99);
  Mesh mirror = star.mesh;
  mirror.vertices.col(0) *= -1;
  mirror.faces.col(1).swap(mirror.faces.col(2));
  c = MatchShapesSparse(Shape(star.mesh), Shape(mirror), SparseShapeOptions(), options);
  ASSERT_TRUE(c.ok()) << c.status();
  for (const SparseMatch& m : c->best.matches) EXPECT_EQ(m.target, m.source);
  EXPECT_LT(c->best.orientation, -0.99);
  options.orientation_weight = -1;
  EXPECT_THAT(std::string(MatchShapesSparse(Shape(star.mesh), Shape(copy), SparseShapeOptions(),
                                            options)
                              .status()
                              .message()),
              HasSubstr("orientation_weight = -1 must be a finite number >= 0"));
}

TEST(SparseCorrespondenceTest, RecoversTheArmsOnARemeshedCopy) {
  // The same star built on a finer icosphere: other vertices, the same arms.
  const StarShape a = SixArmStar(4), b = SixArmStar(5);
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), SparseMatchOptions());
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->source_count, 6);
  for (const SparseMatch& m : c->best.matches) {
    EXPECT_EQ(NearestTip(b.mesh, b.tips, m.target), NearestTip(a.mesh, a.tips, m.source))
        << "source " << m.source << " -> " << m.target;
  }
}

// A self-match: the identity's samples would coincide with themselves (residual 0) while the
// mirror's cannot (0.019: the face sample is not mirror symmetric), which put the mirror
// (ranking score 0.0257, its ICD 1.62 = 0.006 per term) outside best (0) x 1.1 + the slack
// 0.02. The target side is now checked against its offset sample when both meshes have the
// same faces (sparse_verification.h): identity 0.0215, mirror 0.0252, within the limit.
TEST(SparseCorrespondenceTest, ReportsTheMirrorImageOfASymmetricShapeAsAnAlternative) {
  // Two equal arms mirrored by x -> -x (the icosphere is mirror symmetric), two other arms on
  // the mirror plane: the map that swaps the two equal arms fits exactly as well.
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  const StarShape star = MakeStar({ico[9], ico[11], ico[7], ico[6]}, {1.2, 1.2, 0.7, 1.5}, 0.45, 4);
  const int left = star.tips[0], right = star.tips[1];
  absl::StatusOr<SparseCorrespondence> c = MatchShapesSparse(
      Shape(star.mesh), Shape(star.mesh), StarOptions(), SparseMatchOptions());
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->source_count, 4);
  for (const SparseMatch& m : c->best.matches) EXPECT_EQ(m.target, m.source);
  ASSERT_FALSE(c->alternatives.empty()) << "best score " << c->best.score;
  const SparseMap& mirror = c->alternatives[0];
  EXPECT_LE(mirror.score, c->best.score * 1.1 + 0.02);
  for (const SparseMatch& m : mirror.matches) {
    const VertexId expected = m.source == left ? right : m.source == right ? left : m.source;
    EXPECT_EQ(m.target, expected) << "source " << m.source;
  }
}

// A mesh above min_vertices is matched on its proxy (sparse_proxy.h): here a 10k-vertex star
// and a rigidly moved, re-indexed copy on proxies of at most 2500 vertices. Each proxy vertex
// is a full vertex, the proxy's id is keyed under the full mesh's, and the lifted matches are
// full-resolution vertices at the right tips.
TEST(SparseProxyTest, MatchesALargeMeshOnItsProxyAndLiftsTheIdsBack) {
  const StarShape star = SixArmStar(5);
  std::vector<VertexId> perm;
  const Mesh copy = MovedAndReindexed(star.mesh, &perm);
  std::vector<VertexId> copy_tips;
  for (VertexId t : star.tips) copy_tips.push_back(perm[t]);
  const std::shared_ptr<const MeshData> a = Prepare(star.mesh), b = Prepare(copy);
  SparseProxyOptions po;
  po.min_vertices = 4000;
  po.proxy_vertices = 2500;
  absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> pa = MakeSparseProxy(a, po),
                                                         pb = MakeSparseProxy(b, po);
  ASSERT_TRUE(pa.ok() && pb.ok()) << pa.status() << pb.status();
  ASSERT_FALSE((*pa)->identity());
  EXPECT_GT(a->num_vertices(), 10000);
  EXPECT_LE((*pa)->data->num_vertices(), 2500);
  EXPECT_GT((*pa)->data->num_vertices(), 2000);
  EXPECT_EQ((*pa)->data->id.rfind(a->id + "|", 0), 0u) << (*pa)->data->id;
  ASSERT_EQ(static_cast<int>((*pa)->to_full.size()), (*pa)->data->num_vertices());
  for (int i = 0; i < (*pa)->data->num_vertices(); ++i) {
    ASSERT_EQ((*pa)->data->mesh.vertices.row(i), a->mesh.vertices.row((*pa)->to_full[i])) << i;
  }
  SparseShape sa, sb;
  sa.mesh = (*pa)->data;
  sb.mesh = (*pb)->data;
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(sa, sb, StarOptions(), SparseMatchOptions());
  ASSERT_TRUE(c.ok()) << c.status();
  LiftToFull(**pa, **pb, &*c);
  ASSERT_GE(c->source_count, 5);
  for (const SparseMatch& m : c->best.matches) {
    EXPECT_EQ(NearestTip(copy, copy_tips, m.target), NearestTip(star.mesh, star.tips, m.source))
        << "source " << m.source << " -> " << m.target;
    // A lifted match sits within a proxy cell (a few edges) of its tip.
    EXPECT_LT((star.mesh.vertices.row(m.source) -
               star.mesh.vertices.row(star.tips[NearestTip(star.mesh, star.tips, m.source)]))
                  .norm(),
              0.2);
  }
  for (VertexId v : c->target_points) EXPECT_LT(v, b->num_vertices());
  // Up to min_vertices a mesh is its own proxy; bad sizes are refused by name.
  po.min_vertices = a->num_vertices();
  absl::StatusOr<std::shared_ptr<const SparseProxyMesh>> itself = MakeSparseProxy(a, po);
  ASSERT_TRUE(itself.ok());
  EXPECT_TRUE((*itself)->identity());
  EXPECT_EQ((*itself)->data, a);
  po.proxy_vertices = 3;
  EXPECT_THAT(std::string(MakeSparseProxy(a, po).status().message()),
              HasSubstr("proxy_vertices = 3 must be >= 4"));
}

TEST(SparseCorrespondenceTest, TakesTheSpectrumAndSolverFromThePipelinesMemo) {
  const StarShape star = SixArmStar(3);
  std::vector<VertexId> perm;
  const std::shared_ptr<const MeshData> a = Prepare(star.mesh),
                                        b = Prepare(MovedAndReindexed(star.mesh, &perm));
  InMemoryDerivedData memo;
  SparseShape sa, sb;
  sa.mesh = a;
  sb.mesh = b;
  absl::StatusOr<SparseCorrespondence> first =
      MatchShapesSparse(sa, sb, SparseShapeOptions(), SparseMatchOptions(), &memo);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(memo.computations(), 4);  // a spectrum and a solver per mesh
  absl::StatusOr<SparseCorrespondence> second =
      MatchShapesSparse(sa, sb, SparseShapeOptions(), SparseMatchOptions(), &memo);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(memo.computations(), 4);  // nothing new
  EXPECT_EQ(second->best.map, first->best.map);
  for (const SparseMatch& m : second->best.matches) EXPECT_EQ(m.target, perm[m.source]);
}

TEST(SparseCorrespondenceTest, TooFewFeaturesIsAFailedPreconditionWithTheCount) {
  // An elongated ellipsoid has two features, its poles; at the default HKS scale its equator
  // adds two maxima of relative persistence ~0.0003, ripples below min_feature_persistence.
  const SparseShape star = Shape(SixArmStar().mesh);
  const SparseShape ellipsoid = Shape(MakeEllipsoid(4, 3.0, 1.0, 0.8));
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(star, ellipsoid, SparseShapeOptions(), SparseMatchOptions());
  ASSERT_EQ(c.status().code(), absl::StatusCode::kFailedPrecondition) << c.status();
  EXPECT_THAT(c.status().message(), HasSubstr("target mesh has 2 feature points"));
  EXPECT_THAT(c.status().message(), HasSubstr("relative persistence >= 0.001, of 4 maxima"));
  EXPECT_THAT(c.status().message(), HasSubstr("at least 3"));
  // Counting the ripples, it would be matched through them.
  SparseMatchOptions every_maximum;
  every_maximum.count.min_feature_persistence = 0;
  EXPECT_TRUE(MatchShapesSparse(star, ellipsoid, SparseShapeOptions(), every_maximum).ok());
  // Bad floors are refused by name.
  every_maximum.count.min_feature_persistence = 1;
  EXPECT_THAT(std::string(MatchShapesSparse(star, ellipsoid, SparseShapeOptions(),
                                            every_maximum)
                              .status()
                              .message()),
              HasSubstr("count.min_feature_persistence = 1 must be in [0, 1)"));
}

// A stop condition that cancels at its k-th check (never when k = 0) and counts checks.
struct CountingStop {
  int cancel_at = 0;
  std::shared_ptr<std::atomic<int>> calls = std::make_shared<std::atomic<int>>(0);
  StopCondition Make() const {
    auto c = calls;
    const int k = cancel_at;
    return StopCondition().set_cancel_callback([c, k] { return ++*c == k; });
  }
};

TEST(SparseCorrespondenceTest, AStopConditionStopsEveryStage) {
  const StarShape a = SixArmStar();
  std::vector<VertexId> perm;
  const Mesh b = MovedAndReindexed(a.mesh, &perm);
  SparseShapeOptions shape_options;
  SparseMatchOptions options;
  options.max_outliers = 1;  // the outlier stage checks too

  // From bare meshes: count the checks of a full run, then cancel at each of them.
  CountingStop counter;
  options.stop = counter.Make();
  ASSERT_TRUE(MatchShapesSparse(Shape(a.mesh), Shape(b), shape_options, options).ok());
  const int checks = *counter.calls;
  ASSERT_GT(checks, 8);  // spectrum, solver, features (several), IC, search, verify, output
  std::vector<int> stop_at;
  for (int k = 1; k <= checks; ++k) stop_at.push_back(k);
  const SparseShape sa = Shape(a.mesh), sb = Shape(b);
  for (int k : stop_at) {
    CountingStop at;
    at.cancel_at = k;
    options.stop = at.Make();
    absl::StatusOr<SparseCorrespondence> c = MatchShapesSparse(sa, sb, shape_options, options);
    EXPECT_EQ(c.status().code(), absl::StatusCode::kCancelled) << "check " << k << " of " << checks;
  }
  // A deadline already past stops before any work.
  options.stop = StopCondition().set_deadline(StopCondition::Clock::now());
  EXPECT_EQ(MatchShapesSparse(sa, sb, shape_options, options).status().code(),
            absl::StatusCode::kDeadlineExceeded);
}

// The six-arm star without its 1.2 arm (arm 2): the target of the two tests below.
StarShape StarWithoutArm2() {
  std::vector<Eigen::Vector3d> dirs = kSixDirections;
  std::vector<double> lengths = kSixLengths;
  dirs.erase(dirs.begin() + 2);
  lengths.erase(lengths.begin() + 2);
  return MakeStar(dirs, lengths, 0.45, 4);
}

// A match of the six-arm star `a` onto StarWithoutArm2 `b` goes to its own arm, never from arm 2.
void ExpectOwnArmSkippingArm2(const StarShape& a, const StarShape& b, const SparseMatch& m) {
  const int arm = NearestTip(a.mesh, a.tips, m.source);
  EXPECT_NE(arm, 2) << "the arm without a counterpart was matched";
  EXPECT_EQ(NearestTip(b.mesh, b.tips, m.target), arm < 2 ? arm : arm - 1)
      << "source " << m.source;
}

TEST(SparseCorrespondenceTest, LeavesOutASourceFeatureWithoutCounterpart) {
  // The target lacks the source's 1.2 arm.
  const StarShape a = SixArmStar(), b = StarWithoutArm2();
  SparseMatchOptions options;
  options.max_outliers = 1;
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), options);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->source_count, 4);  // 5 (the target's count) less the arm it lacks
  for (const SparseMatch& m : c->best.matches) ExpectOwnArmSkippingArm2(a, b, m);
}

// Forced the other way (every reverse map taken), the target-to-source search is inverted: the
// matches go from the source to the target, and the source's arm without a counterpart is
// simply not reached. reverse_ratio 0 keeps the forward search.
TEST(SparseCorrespondenceTest, TheReverseSearchIsInvertedIntoASourceToTargetMap) {
  const StarShape a = SixArmStar(), b = StarWithoutArm2();
  SparseMatchOptions options;
  options.reverse_ratio = std::numeric_limits<double>::max();
  absl::StatusOr<SparseCorrespondence> c =
      MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), options);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_TRUE(c->reversed);
  ASSERT_EQ(c->best.matches.size(), static_cast<size_t>(c->source_count));
  EXPECT_GE(c->source_count, 4);
  for (int i = 0; i < c->source_count; ++i) {
    const SparseMatch& m = c->best.matches[i];
    EXPECT_EQ(m.source, c->source_points[i]);
    EXPECT_EQ(m.target, c->target_points[c->best.map[i]]);
    ExpectOwnArmSkippingArm2(a, b, m);
  }
  options.reverse_ratio = 0;
  c = MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), options);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_FALSE(c->reversed);
  options.reverse_ratio = -1;
  c = MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), options);
  EXPECT_THAT(c.status().message(), HasSubstr("reverse_ratio = -1"));
  options.reverse_ratio = 0.85;
  options.reverse_distortion_ratio = -1;
  c = MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), options);
  EXPECT_THAT(c.status().message(), HasSubstr("reverse_distortion_ratio = -1"));
  options.reverse_distortion_ratio = 1;
  options.distortion_samples = 1;
  c = MatchShapesSparse(Shape(a.mesh), Shape(b.mesh), StarOptions(), options);
  EXPECT_THAT(c.status().message(), HasSubstr("distortion_samples = 1"));
}

TEST(SparseCorrespondenceTest, BadOptionsNameTheField) {
  const SparseShape s = Shape(SixArmStar().mesh);
  SparseMatchOptions options;
  options.count.min_count = 2;
  absl::StatusOr<SparseCorrespondence> c = MatchShapesSparse(s, s, SparseShapeOptions(), options);
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(c.status().message(), HasSubstr("count.min_count = 2"));
  options = SparseMatchOptions();
  options.alternative_margin = -1;
  c = MatchShapesSparse(s, s, SparseShapeOptions(), options);
  EXPECT_THAT(c.status().message(), HasSubstr("alternative_margin = -1"));
  SparseShapeOptions shape_options;
  shape_options.features.max_candidates = 0;
  c = MatchShapesSparse(s, s, shape_options, SparseMatchOptions());
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(c.status().message(), HasSubstr("max_candidates = 0"));
}

TEST(SparseCorrespondenceTest, CacheKeysChangeWithEveryOption) {
  const SparseMatchOptions base;
  std::vector<SparseMatchOptions> variants(9, base);
  variants[0].count.min_relative_persistence = 0.07;
  variants[1].extra_target_features = 5;
  variants[2].ic.p = 2;
  variants[3].hks_weight = 0.5;
  variants[4].residual_weight = 0.2;
  variants[5].alternative_margin = 0.3;
  variants[6].max_outliers = 1;
  variants[7].distance_weight = 0.2;
  variants[8].extra_source_features = 1;
  variants.push_back(base);
  variants.back().alternative_slack = 0.1;
  variants.push_back(base);
  variants.back().count.min_feature_persistence = 0.01;
  variants.push_back(base);
  variants.back().reverse_ratio = 0;
  variants.push_back(base);
  variants.back().min_beam_width = 0;
  variants.push_back(base);
  variants.back().reverse_distortion_ratio = 0;
  variants.push_back(base);
  variants.back().distortion_samples = 32;
  variants.push_back(base);
  variants.back().outlier_candidates = 3;
  for (const SparseMatchOptions& v : variants) EXPECT_NE(v.CacheKey(), base.CacheKey());
  SparseShapeOptions shape, other;
  other.features.min_separation = 0.3;
  EXPECT_NE(shape.CacheKey(), other.CacheKey());
  other = shape;
  other.features.hks_time_factor = 1.0;
  EXPECT_NE(shape.CacheKey(), other.CacheKey());
  // The stop condition is not an option of the result.
  SparseMatchOptions stopped = base;
  stopped.stop = StopCondition().set_timeout(std::chrono::seconds(1));
  EXPECT_EQ(stopped.CacheKey(), base.CacheKey());
}

TEST(FeatureCountTest, ThresholdAndGapRules) {
  const std::vector<double> p = {1.0, 0.9, 0.8, 0.5, 0.04, 0.03, 0.01};
  FeatureCountOptions o;
  o.min_relative_persistence = 0.05;
  EXPECT_EQ(ChooseFeatureCount(p, o), 4);
  o.min_relative_persistence = 0.6;
  EXPECT_EQ(ChooseFeatureCount(p, o), 3);  // clamped up to min_count
  o.min_relative_persistence = 0.02;
  o.max_count = 5;
  EXPECT_EQ(ChooseFeatureCount(p, o), 5);  // clamped down to max_count
  o = FeatureCountOptions();
  o.rule = FeatureCountRule::kLargestGap;
  EXPECT_EQ(ChooseFeatureCount(p, o), 4);  // 0.5 / 0.04 is the widest ratio
  // Fewer candidates than min_count: all of them (the caller reports the shortage).
  EXPECT_EQ(ChooseFeatureCount(std::vector<double>{1.0, 0.5}, o), 2);
}

TEST(SparseVerificationTest, ProfileResidualIsZeroForTheIdentityAndPositiveForASwap) {
  const StarShape star = SixArmStar();
  const auto data = Prepare(star.mesh);
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver = CreateDistanceSolver(data);
  ASSERT_TRUE(solver.ok());
  absl::StatusOr<Eigen::MatrixXd> fields = (*solver)->Distances(star.tips);
  ASSERT_TRUE(fields.ok());
  const FieldSample s = SampleFields(*data, *fields, 300);
  EXPECT_NEAR(s.weights.sum(), 1.0, 1e-12);
  EXPECT_GE(s.size(), 250);
  EXPECT_LE(s.size(), 300);
  const std::vector<int> identity = {0, 1, 2, 3, 4, 5};
  EXPECT_NEAR(ProfileResidual(s, identity, s, identity), 0.0, 1e-8);  // sqrt of rounding
  // Swapping the shortest and the longest arm: no vertex of the short arm has a counterpart.
  EXPECT_GT(ProfileResidual(s, identity, s, {5, 1, 2, 3, 4, 0}), 0.05);
}

TEST(SparseFeaturesTest, DistanceQuantilesOfAKnownDistribution) {
  // Four vertices of equal area at distances 1, 2, 3, 4 (and one without area, ignored).
  Eigen::MatrixXd fields(5, 1);
  fields << 1, 2, 3, 4, 100;
  Eigen::VectorXd areas(5);
  areas << 1, 1, 1, 1, 0;
  const Eigen::MatrixXd q = DistanceQuantiles(fields, areas, {0.2, 0.5, 0.99}, 0.5);
  EXPECT_DOUBLE_EQ(q(0, 0), 0.5);  // the first value reaching 20% of the area: 1
  EXPECT_DOUBLE_EQ(q(0, 1), 1.0);  // 50%: 2
  EXPECT_DOUBLE_EQ(q(0, 2), 2.0);  // 99%: 4
}

}  // namespace
}  // namespace fuzzygeo
