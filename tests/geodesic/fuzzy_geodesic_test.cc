#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

// Icosphere vertices 0 and 11 are adjacent icosahedron vertices: the subdivision vertices of
// that icosahedron edge lie exactly on the great-circle arc between them, and the edge chain
// through them is the graph's shortest path.
class FuzzyGeodesicSphereTest : public ::testing::Test {
 protected:
  static std::shared_ptr<const MeshData> Data() {
    static const std::shared_ptr<const MeshData> data = *PrepareMesh(MakeIcosphere(4));
    return data;
  }
  static std::vector<VertexId> ArcVertices(const Mesh& m, int p, int q) {
    const Eigen::Vector3d a = m.vertices.row(p), b = m.vertices.row(q);
    const Eigen::Vector3d n = a.cross(b).normalized();
    std::vector<VertexId> arc;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const Eigen::Vector3d x = m.vertices.row(v);
      // In the plane of the great circle and between a and b.
      if (std::abs(x.dot(n)) < 1e-12 && x.dot(a) >= a.dot(b) - 1e-12 &&
          x.dot(b) >= a.dot(b) - 1e-12) {
        arc.push_back(v);
      }
    }
    return arc;
  }
};

TEST_F(FuzzyGeodesicSphereTest, IsOneOnTheShortestPathAndBelowOneElsewhere) {
  auto data = Data();
  const std::vector<VertexId> arc = ArcVertices(data->mesh, 0, 11);
  ASSERT_EQ(arc.size(), 17u);  // 2^4 + 1 vertices along a subdivided icosahedron edge
  DistanceOptions o;
  o.method = DistanceMethod::kDijkstra;
  auto solver = *CreateDistanceSolver(data, o);
  const PointSetDistances d = *ComputePointSetDistances(*solver, {0, 11});
  const double sigma = *ResolveSigma(Sigma::FractionOfDiameter(0.1), d);
  EXPECT_NEAR(sigma, 0.1 * d.pairwise(0, 1), 1e-15);
  const Eigen::VectorXd g = FuzzyGeodesic(d, 0, 1, sigma);
  EXPECT_DOUBLE_EQ(g[0], 1.0);
  EXPECT_DOUBLE_EQ(g[11], 1.0);
  std::vector<bool> on_arc(data->num_vertices(), false);
  for (VertexId v : arc) {
    on_arc[v] = true;
    EXPECT_NEAR(g[v], 1.0, 1e-12) << v;
  }
  for (int v = 0; v < data->num_vertices(); ++v) {
    if (!on_arc[v]) {
      EXPECT_LT(g[v], 1.0 - 1e-9) << v;
    }
    EXPECT_GT(g[v], 0.0);
  }
}

TEST_F(FuzzyGeodesicSphereTest, HeatFuzzyGeodesicMatchesTheAnalyticOne) {
  auto data = Data();
  auto solver = *CreateDistanceSolver(data, DistanceOptions{});
  const int p = 0, q = 3;  // far apart, not antipodal
  const PointSetDistances d = *ComputePointSetDistances(*solver, {p, q});
  const double sigma = 0.1 * M_PI;  // absolute, radius-1 sphere
  const Eigen::VectorXd g = FuzzyGeodesic(d, 0, 1, sigma);
  const Mesh& m = data->mesh;
  auto arc = [&](int a, int b) {
    const Eigen::Vector3d x = m.vertices.row(a), y = m.vertices.row(b);
    return std::atan2(x.cross(y).norm(), x.dot(y));
  };
  double err = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double exact = std::exp(-std::abs(arc(v, p) + arc(v, q) - arc(p, q)) / sigma);
    err += std::abs(g[v] - exact) / m.num_vertices();
  }
  EXPECT_LT(err, 0.01);
  EXPECT_GT(g[p], 0.97);
  EXPECT_GT(g[q], 0.97);
  for (VertexId v : ArcVertices(m, p, q)) EXPECT_GT(g[v], 0.95);
  EXPECT_LE(g.maxCoeff(), 1.0);
}

// The point set's geodesic diameter (the unit of sigma_fraction) is the largest geodesic
// distance between two of its points, against great circles on the unit sphere: four points
// within 0.6 rad of vertex 0, whose farthest pair (a, b) does not include vertex 0. Their
// distance fields reach about pi on the far side, so "the largest distance" over all vertices
// would be far off; the heat method is within about 1% of the great circles here.
TEST_F(FuzzyGeodesicSphereTest, DiameterIsTheLargestGeodesicDistanceWithinThePointSet) {
  auto data = Data();
  const Mesh& m = data->mesh;
  auto arc = [&](int u, int v) {
    const Eigen::Vector3d x = m.vertices.row(u), y = m.vertices.row(v);
    return std::atan2(x.cross(y).norm(), x.dot(y));
  };
  // The first vertex at an arc from vertex 0 in [lo, hi], farthest from `away` (if >= 0).
  auto pick = [&](double lo, double hi, int away) {
    int best = -1;
    for (int v = 0; v < m.num_vertices(); ++v) {
      if (arc(0, v) < lo || arc(0, v) > hi) continue;
      if (best < 0 || (away >= 0 && arc(away, v) > arc(away, best))) best = v;
    }
    return best;
  };
  const int a = pick(0.55, 0.60, -1);
  const int b = pick(0.35, 0.40, a);
  const int c = pick(0.20, 0.25, -1);
  ASSERT_GE(std::min({a, b, c}), 0);
  const std::vector<VertexId> points = {0, a, b, c};
  Eigen::MatrixXd exact(4, 4);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) exact(i, j) = arc(points[i], points[j]);
  }
  // The farthest pair is (a, b), clear of the others by more than the tolerance below.
  std::vector<double> pair_arcs;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) pair_arcs.push_back(exact(i, j));
  }
  std::sort(pair_arcs.rbegin(), pair_arcs.rend());
  ASSERT_EQ(pair_arcs[0], exact(1, 2));
  ASSERT_LT(pair_arcs[1], 0.9 * pair_arcs[0]);

  auto solver = *CreateDistanceSolver(data, DistanceOptions{});
  const PointSetDistances d = *ComputePointSetDistances(*solver, points);
  ASSERT_GT(d.fields.maxCoeff(), 2.5 * pair_arcs[0]) << "the fields reach the far side";
  EXPECT_NEAR(d.Diameter(), exact(1, 2), 0.03 * exact(1, 2));
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(d.pairwise(i, j), exact(i, j), 0.03 * exact(1, 2)) << i << ", " << j;
    }
  }
  EXPECT_NEAR(*ResolveSigma(Sigma::FractionOfDiameter(0.1), d), 0.1 * exact(1, 2),
              0.003 * exact(1, 2));
}

TEST(FuzzyGeodesicTest, SigmaLargerMakesItFuzzierAndSumAddsPairs) {
  auto data = *PrepareMesh(MakeIcosphere(3));
  auto solver = *CreateDistanceSolver(data, DistanceOptions{});
  const PointSetDistances d = *ComputePointSetDistances(*solver, {0, 5, 7, 200});
  const Eigen::VectorXd narrow = FuzzyGeodesic(d, 0, 1, 0.05);
  const Eigen::VectorXd wide = FuzzyGeodesic(d, 0, 1, 5.0);
  EXPECT_TRUE((wide.array() >= narrow.array() - 1e-15).all());
  // On the unit sphere the detour d(x,p) + d(x,q) - d(p,q) is at most 2 pi (plus a little
  // discretisation error), so G >= exp(-2 pi / sigma).
  EXPECT_GT(wide.minCoeff(), std::exp(-2 * M_PI * 1.02 / 5.0));
  EXPECT_LT(narrow.minCoeff(), 1e-6);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(data->num_vertices());
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) sum += FuzzyGeodesic(d, i, j, 0.3);
  }
  EXPECT_LT((FuzzyGeodesicSum(d, 0.3) - sum).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(FuzzyGeodesicTest, SigmaErrorsNameTheField) {
  auto data = *PrepareMesh(MakeIcosphere(2));
  auto solver = *CreateDistanceSolver(data, DistanceOptions{});
  const PointSetDistances one = *ComputePointSetDistances(*solver, {4});
  EXPECT_THAT(std::string(ResolveSigma(Sigma::FractionOfDiameter(0.1), one).status().message()),
              HasSubstr("positive geodesic diameter"));
  EXPECT_THAT(std::string(ResolveSigma(Sigma::Absolute(-2), one).status().message()),
              HasSubstr("sigma = -2"));
  EXPECT_THAT(std::string(ResolveSigma(Sigma::FractionOfDiameter(NAN), one).status().message()),
              HasSubstr("sigma_fraction"));
  EXPECT_EQ(*ResolveSigma(Sigma::Absolute(0.25), one), 0.25);
  EXPECT_EQ(ComputePointSetDistances(*solver, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(FuzzyGeodesicTest, PointsOnDifferentComponentsAreRefused) {
  Mesh b = MakeIcosphere(1);
  b.vertices.col(2).array() += 4;
  auto data = *PrepareMesh(ConcatenateMeshes({MakeIcosphere(1), b}));
  auto solver = *CreateDistanceSolver(data, DistanceOptions{});
  absl::StatusOr<PointSetDistances> d = ComputePointSetDistances(*solver, {0, 50});
  EXPECT_EQ(d.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(d.status().message()), HasSubstr("different connected components"));
}

}  // namespace
}  // namespace fuzzygeo
