#include "core/ic/intersection_configuration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Definition 4.2 read literally: for every (i, j, k, l), the p-norm of G_ij * G_kl over the
// vertices, fuzzy geodesics from FuzzyGeodesic(). The reference the Gram product must match.
double ReferenceEntry(const MeshData& data, const PointSetDistances& d, double sigma, double p,
                      IcWeighting weighting, int i, int j, int k, int l) {
  const Eigen::VectorXd gij = FuzzyGeodesic(d, i, j, sigma);
  const Eigen::VectorXd gkl = FuzzyGeodesic(d, k, l, sigma);
  const double total_area = data.vertex_areas.sum();
  double sum = 0.0, mx = 0.0;
  for (int x = 0; x < data.num_vertices(); ++x) {
    const double w =
        weighting == IcWeighting::kAreaNormalized ? data.vertex_areas[x] / total_area : 1.0;
    const double v = gij[x] * gkl[x];
    if (std::isinf(p)) {
      mx = std::max(mx, v);
    } else {
      sum += w * std::pow(v, p);
    }
  }
  return std::isinf(p) ? mx : std::pow(sum, 1.0 / p);
}

struct Fixture {
  std::shared_ptr<const MeshData> data;
  std::vector<VertexId> points;
  PointSetDistances distances;
};

// A star with five arms of different lengths (no symmetry maps one arm onto another), its tips
// as the point set, Dijkstra distances.
Fixture StarFixture(double scale = 1.0, int subdivisions = 3) {
  const std::vector<Eigen::Vector3d> dirs = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, -1, 0},
                                             {0, -0.3, -1}};
  StarShape star = MakeStar(dirs, {0.8, 1.2, 0.5, 1.0, 0.65}, 0.5, subdivisions);
  star.mesh.vertices *= scale;
  Fixture f;
  f.data = *PrepareMesh(std::move(star.mesh));
  f.points = star.tips;
  DistanceOptions o;
  o.method = DistanceMethod::kDijkstra;
  auto solver = *CreateDistanceSolver(f.data, o);
  f.distances = *ComputePointSetDistances(*solver, f.points);
  return f;
}

TEST(IntersectionConfigurationTest, PairIndexEnumeratesUnorderedPairsRowByRow) {
  const int m = 5;
  int expected = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = i; j < m; ++j) {
      EXPECT_EQ(IntersectionConfiguration::PairIndex(i, j, m), expected);
      EXPECT_EQ(IntersectionConfiguration::PairIndex(j, i, m), expected);
      ++expected;
    }
  }
  EXPECT_EQ(expected, m * (m + 1) / 2);
}

TEST(IntersectionConfigurationTest, HasTheThreeSymmetriesOfDefinition42) {
  const Fixture f = StarFixture();
  const IntersectionConfiguration ic =
      *ComputeIntersectionConfiguration(*f.data, f.distances, IcOptions{});
  ASSERT_EQ(ic.m, 5);
  ASSERT_EQ(ic.matrix.rows(), 15);
  EXPECT_EQ(ic.matrix, ic.matrix.transpose());  // exactly: the upper half is a copy
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k) {
        for (int l = 0; l < 5; ++l) {
          EXPECT_EQ(ic(i, j, k, l), ic(j, i, k, l));
          EXPECT_EQ(ic(i, j, k, l), ic(i, j, l, k));
          EXPECT_EQ(ic(i, j, k, l), ic(k, l, i, j));
        }
      }
    }
  }
  EXPECT_NEAR(ic.sigma, 0.1 * f.distances.Diameter(), 1e-15);
  EXPECT_GE(ic.MemoryBytes(), 15 * 15 * sizeof(double));
}

struct GramCase {
  double p;
  IcWeighting weighting;
  DistanceMethod method = DistanceMethod::kDijkstra;
  double sigma_fraction = 0.1;
};

class GramMatchesQuadrupleLoopTest : public ::testing::TestWithParam<GramCase> {};

TEST_P(GramMatchesQuadrupleLoopTest, To1e9Relative) {
  Fixture f = StarFixture();
  if (GetParam().method == DistanceMethod::kHeat) {
    // Heat distances break the triangle inequality slightly: detours d_i + d_j - d_ij < 0 occur
    // and must be taken in absolute value.
    DistanceOptions d;
    d.method = DistanceMethod::kHeat;
    f.distances = *ComputePointSetDistances(**CreateDistanceSolver(f.data, d), f.points);
  }
  IcOptions o;
  o.p = GetParam().p;
  o.weighting = GetParam().weighting;
  o.sigma = Sigma::FractionOfDiameter(GetParam().sigma_fraction);
  o.block_vertices = 100;  // 642 vertices: several blocks and a partial last one
  const IntersectionConfiguration ic = *ComputeIntersectionConfiguration(*f.data, f.distances, o);
  const int m = ic.m;
  double worst = 0.0;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      for (int k = 0; k < m; ++k) {
        for (int l = 0; l < m; ++l) {
          const double ref =
              ReferenceEntry(*f.data, f.distances, ic.sigma, o.p, o.weighting, i, j, k, l);
          if (ref < 1e-250) {  // underflow territory (tiny sigma, large p)
            EXPECT_LT(ic(i, j, k, l), 1e-240);
            continue;
          }
          worst = std::max(worst, std::abs(ic(i, j, k, l) - ref) / ref);
        }
      }
    }
  }
  EXPECT_LT(worst, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(
    NormsAndWeightings, GramMatchesQuadrupleLoopTest,
    ::testing::Values(GramCase{1.0, IcWeighting::kAreaNormalized},
                      GramCase{1.0, IcWeighting::kVertexSum},
                      GramCase{2.0, IcWeighting::kAreaNormalized},
                      GramCase{3.5, IcWeighting::kVertexSum},
                      GramCase{kInf, IcWeighting::kAreaNormalized},
                      GramCase{1.0, IcWeighting::kAreaNormalized, DistanceMethod::kHeat},
                      GramCase{kInf, IcWeighting::kAreaNormalized, DistanceMethod::kHeat},
                      // p d_ij / sigma up to 320: one exponential per entry, no products.
                      GramCase{4.0, IcWeighting::kAreaNormalized, DistanceMethod::kHeat,
                               0.0125}));

TEST(IntersectionConfigurationTest, HeatDistancesDoBreakTheTriangleInequalityHere) {
  Fixture f = StarFixture();
  DistanceOptions d;
  d.method = DistanceMethod::kHeat;
  const PointSetDistances h = *ComputePointSetDistances(**CreateDistanceSolver(f.data, d), f.points);
  const Eigen::VectorXd detour = h.fields.col(0) + h.fields.col(1) - Eigen::VectorXd::Constant(
      h.fields.rows(), h.pairwise(0, 1));
  EXPECT_LT(detour.minCoeff(), 0.0);  // so the test above exercises the 1 / P correction
}

TEST(IntersectionConfigurationTest, AreaNormalizedDoesNotDependOnScale) {
  const Fixture a = StarFixture(1.0), b = StarFixture(7.5);
  const IntersectionConfiguration ia =
      *ComputeIntersectionConfiguration(*a.data, a.distances, IcOptions{});
  const IntersectionConfiguration ib =
      *ComputeIntersectionConfiguration(*b.data, b.distances, IcOptions{});
  EXPECT_NEAR(ib.sigma / ia.sigma, 7.5, 1e-12);
  EXPECT_LT((ia.matrix - ib.matrix).cwiseAbs().maxCoeff(), 1e-12 * ia.matrix.maxCoeff());
}

TEST(IntersectionConfigurationTest, CosineNormalizationDividesByTheDiagonal) {
  const Fixture f = StarFixture();
  for (double p : {1.0, 4.0}) {
    IcOptions plain;
    plain.p = p;
    IcOptions cosine = plain;
    cosine.normalization = IcNormalization::kCosine;
    const IntersectionConfiguration a = *ComputeIntersectionConfiguration(*f.data, f.distances, plain);
    const IntersectionConfiguration c = *ComputeIntersectionConfiguration(*f.data, f.distances, cosine);
    EXPECT_EQ(c.normalization, IcNormalization::kCosine);
    EXPECT_LT((c.matrix.diagonal().array() - 1.0).abs().maxCoeff(), 1e-12);
    for (int x = 0; x < a.num_pairs(); ++x) {
      for (int y = 0; y < a.num_pairs(); ++y) {
        EXPECT_NEAR(c.matrix(x, y), a.matrix(x, y) / std::sqrt(a.matrix(x, x) * a.matrix(y, y)),
                    1e-12);
        // Cauchy-Schwarz: a cosine is at most 1.
        EXPECT_LE(c.matrix(x, y), 1.0 + 1e-12);
      }
    }
    // Under the vertex sum, doubling the resolution roughly doubles every entry; the cosine
    // cancels that.
    IcOptions vertex = cosine;
    vertex.weighting = IcWeighting::kVertexSum;
    const Fixture fine = StarFixture(1.0, 4);
    const IntersectionConfiguration v3 = *ComputeIntersectionConfiguration(*f.data, f.distances, vertex);
    const IntersectionConfiguration v4 =
        *ComputeIntersectionConfiguration(*fine.data, fine.distances, vertex);
    EXPECT_LT((v3.matrix - v4.matrix).cwiseAbs().maxCoeff(), 0.1) << "p = " << p;
  }
  // The scorer refuses to compare a normalised tensor with a plain one.
  IcOptions cosine;
  cosine.normalization = IcNormalization::kCosine;
  const IntersectionConfiguration a = *ComputeIntersectionConfiguration(*f.data, f.distances, {});
  const IntersectionConfiguration c = *ComputeIntersectionConfiguration(*f.data, f.distances, cosine);
  EXPECT_THAT(std::string(MakeIcdScorer(a, c).status().message()), HasSubstr("normalization"));
}

TEST(IntersectionConfigurationTest, AreaNormalizedBarelyDependsOnResolutionUnlikeVertexSum) {
  // The same shape at 642 and 2562 vertices (icosphere 3 and 4). The first 12 icosphere
  // vertices are the icosahedron's at every subdivision level.
  const std::vector<VertexId> points = {0, 3, 5, 8, 11};
  auto ic = [&](int subdivisions, IcWeighting w) {
    auto data = *PrepareMesh(MakeEllipsoid(subdivisions, 1.0, 0.8, 0.6));
    DistanceOptions d;
    d.method = DistanceMethod::kHeat;
    const PointSetDistances dist =
        *ComputePointSetDistances(**CreateDistanceSolver(data, d), points);
    IcOptions o;
    o.weighting = w;
    return ComputeIntersectionConfiguration(*data, dist, o)->matrix;
  };
  const Eigen::MatrixXd a3 = ic(3, IcWeighting::kAreaNormalized);
  const Eigen::MatrixXd a4 = ic(4, IcWeighting::kAreaNormalized);
  const Eigen::MatrixXd v3 = ic(3, IcWeighting::kVertexSum);
  const Eigen::MatrixXd v4 = ic(4, IcWeighting::kVertexSum);
  // Entries move by 5% on average (distances and fuzzy geodesics are resolved better on the finer
  // mesh: an error of 1% of the diameter in a detour changes G by ~10% at sigma = 10%); the
  // vertex sum grows with the vertex count, 4x.
  EXPECT_LT(((a4 - a3).cwiseAbs().array() / a4.array()).mean(), 0.08);
  EXPECT_NEAR((v4.array() / v3.array()).mean(), 2562.0 / 642.0, 0.5);
}

TEST(IntersectionConfigurationTest, RejectsBadOptionsAndForeignDistances) {
  const Fixture f = StarFixture();
  IcOptions o;
  o.p = 0.5;
  EXPECT_THAT(ComputeIntersectionConfiguration(*f.data, f.distances, o).status().message(),
              HasSubstr("p = 0.5"));
  o.p = std::nan("");
  EXPECT_EQ(ComputeIntersectionConfiguration(*f.data, f.distances, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  o = IcOptions{};
  o.block_vertices = 0;
  EXPECT_THAT(ComputeIntersectionConfiguration(*f.data, f.distances, o).status().message(),
              HasSubstr("block_vertices"));
  o = IcOptions{};
  o.sigma = Sigma::Absolute(-1);
  EXPECT_THAT(ComputeIntersectionConfiguration(*f.data, f.distances, o).status().message(),
              HasSubstr("sigma"));
  const Fixture other = StarFixture(1.0, 2);
  const absl::Status s =
      ComputeIntersectionConfiguration(*other.data, f.distances, IcOptions{}).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("another mesh"));
}

// The point list permuted by pi: target position k holds source point inv(k). The map sending
// source i to its own position in the target list is the matching one.
TEST(IntersectionConfigurationDistanceTest, IsZeroOnlyForTheMatchingPermutation) {
  const Fixture f = StarFixture();
  const std::vector<int> pi = {3, 0, 4, 1, 2};  // source i sits at target position pi[i]
  std::vector<VertexId> permuted(5);
  for (int i = 0; i < 5; ++i) permuted[pi[i]] = f.points[i];
  DistanceOptions d;
  d.method = DistanceMethod::kDijkstra;
  auto solver = *CreateDistanceSolver(f.data, d);
  const PointSetDistances target = *ComputePointSetDistances(*solver, permuted);
  const IntersectionConfiguration ic_s =
      *ComputeIntersectionConfiguration(*f.data, f.distances, IcOptions{});
  const IntersectionConfiguration ic_t =
      *ComputeIntersectionConfiguration(*f.data, target, IcOptions{});
  const double scale = ic_s.matrix.sum();
  std::vector<int> map = {0, 1, 2, 3, 4};
  int zero = 0, positive = 0;
  do {
    const double icd = *IcdScore(ic_s, ic_t, map);
    const double gdd = *GddScore(f.distances, target, map);
    if (map == pi) {
      EXPECT_LT(icd, 1e-12 * scale);  // the Gram product may round in another order
      EXPECT_EQ(gdd, 0.0);
      ++zero;
    } else {
      EXPECT_GT(icd, 1e-4 * scale) << ::testing::PrintToString(map);
      EXPECT_GT(gdd, 0.0);
      ++positive;
    }
  } while (std::next_permutation(map.begin(), map.end()));
  EXPECT_EQ(zero, 1);
  EXPECT_EQ(positive, 119);
}

}  // namespace
}  // namespace fuzzygeo
