#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <thread>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/geodesic/dijkstra.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/heat_method.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const MeshData> Prepare(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

std::shared_ptr<const DistanceSolver> Solver(std::shared_ptr<const MeshData> d,
                                             DistanceMethod method,
                                             CholeskyBackend backend = CholeskyBackend::kCholmod) {
  DistanceOptions o;
  o.method = method;
  o.heat_backend = backend;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> s = CreateDistanceSolver(d, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return *s;
}

// Great-circle distance on the sphere of radius r centred at the origin.
Eigen::VectorXd SphereDistances(const Mesh& m, int source, double r) {
  Eigen::VectorXd d(m.num_vertices());
  const Eigen::Vector3d s = m.vertices.row(source).normalized();
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d p = m.vertices.row(v).normalized();
    d[v] = r * std::atan2(s.cross(p).norm(), s.dot(p));
  }
  return d;
}

double MeanRelativeError(const Eigen::VectorXd& d, const Eigen::VectorXd& exact, int source) {
  double sum = 0;
  int n = 0;
  for (int v = 0; v < d.size(); ++v) {
    if (v == source) continue;
    sum += std::abs(d[v] - exact[v]) / exact[v];
    ++n;
  }
  return sum / n;
}

// One 10242-vertex icosphere of radius 2 shared by the accuracy tests.
class SphereAccuracyTest : public ::testing::Test {
 protected:
  static constexpr double kRadius = 2.0;
  static std::shared_ptr<const MeshData> Data() {
    static const std::shared_ptr<const MeshData> data = Prepare(MakeIcosphere(5, kRadius));
    return data;
  }
  void SetUp() override { data_ = Data(); }
  std::shared_ptr<const MeshData> data_;
};

TEST_F(SphereAccuracyTest, HeatIsWithinOnePointFivePercentAndDijkstraInTheLiteratureBand) {
  ASSERT_GE(data_->num_vertices(), 10000);
  const std::vector<VertexId> sources = {0, 17, 999, 5000, 10241};
  const Eigen::MatrixXd heat = *Solver(Data(), DistanceMethod::kHeat)->Distances(sources);
  const Eigen::MatrixXd dijkstra = *Solver(Data(), DistanceMethod::kDijkstra)->Distances(sources);
  double heat_err = 0, dijkstra_err = 0;
  for (size_t j = 0; j < sources.size(); ++j) {
    const Eigen::VectorXd exact = SphereDistances(data_->mesh, sources[j], kRadius);
    heat_err += MeanRelativeError(heat.col(j), exact, sources[j]) / sources.size();
    dijkstra_err += MeanRelativeError(dijkstra.col(j), exact, sources[j]) / sources.size();
    // Graph paths are never shorter than chords, chords never longer than arcs: the graph
    // distance is at least the chord length 2 r sin(theta / 2).
    for (int v = 0; v < data_->num_vertices(); ++v) {
      EXPECT_GE(dijkstra(v, j) + 1e-12, 2 * kRadius * std::sin(exact[v] / (2 * kRadius)));
    }
  }
  EXPECT_LE(heat_err, 0.015);
  EXPECT_GE(dijkstra_err, 0.05);
  EXPECT_LE(dijkstra_err, 0.08);
  RecordProperty("heat_mean_relative_error", std::to_string(heat_err));
  RecordProperty("dijkstra_mean_relative_error", std::to_string(dijkstra_err));
}

TEST_F(SphereAccuracyTest, DistancesAreSymmetric) {
  const std::vector<VertexId> pts = {3, 400, 2222, 7777, 9001};
  for (DistanceMethod method : {DistanceMethod::kHeat, DistanceMethod::kDijkstra}) {
    const Eigen::MatrixXd d = *Solver(Data(), method)->Distances(pts);
    for (size_t i = 0; i < pts.size(); ++i) {
      EXPECT_EQ(d(pts[i], i), 0.0);
      for (size_t j = 0; j < pts.size(); ++j) {
        const double a = d(pts[j], i), b = d(pts[i], j);
        if (method == DistanceMethod::kDijkstra) {
          EXPECT_NEAR(a, b, 1e-12);
        } else {
          EXPECT_NEAR(a, b, 0.01 * std::max(a, b)) << i << "," << j;
        }
      }
    }
  }
}

TEST_F(SphereAccuracyTest, CholmodAndLdltAgree) {
  const std::vector<VertexId> sources = {5, 6000};
  const Eigen::MatrixXd a =
      *Solver(Data(), DistanceMethod::kHeat, CholeskyBackend::kCholmod)->Distances(sources);
  const Eigen::MatrixXd b =
      *Solver(Data(), DistanceMethod::kHeat, CholeskyBackend::kEigenLdlt)->Distances(sources);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-8);
}

TEST_F(SphereAccuracyTest, BatchesMatchSingleSourcesAndThreadsAgree) {
  DistanceOptions o;
  o.heat_batch = 3;
  auto solver = *CreateDistanceSolver(Data(), o);
  const std::vector<VertexId> sources = {1, 2, 3, 4, 5, 6, 7};
  const Eigen::MatrixXd batch = *solver->Distances(sources);
  for (size_t j = 0; j < sources.size(); ++j) {
    const Eigen::MatrixXd one = *solver->Distances({sources[j]});
    EXPECT_LT((one.col(0) - batch.col(j)).cwiseAbs().maxCoeff(), 1e-9);
  }
  std::vector<Eigen::MatrixXd> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] { results[t] = *solver->Distances(sources); });
  }
  for (auto& t : threads) t.join();
  for (const auto& r : results) EXPECT_LT((r - batch).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(HeatMethodTest, MatchesEuclideanDistanceOnAPlane) {
  const int n = 80;
  auto data = Prepare(MakeGrid(n, n, 1.0, 1.0));
  const VertexId center = (n / 2) * (n + 1) + n / 2;
  const Eigen::VectorXd d = Solver(data, DistanceMethod::kHeat)->Distances({center})->col(0);
  const Eigen::Vector3d c = data->mesh.vertices.row(center);
  double sum = 0;
  int count = 0;
  for (int v = 0; v < data->num_vertices(); ++v) {
    const double exact = (Eigen::Vector3d(data->mesh.vertices.row(v)) - c).norm();
    if (v == center) continue;
    sum += std::abs(d[v] - exact) / exact;
    ++count;
  }
  EXPECT_LT(sum / count, 0.02);
}

// Mean and max relative error of heat distances against Euclidean ones on an n x n unit
// square grid, from `source`, with the given boundary condition.
std::pair<double, double> PlaneErrors(const std::shared_ptr<const MeshData>& data, VertexId source,
                                      HeatBoundary boundary) {
  DistanceOptions o;
  o.method = DistanceMethod::kHeat;
  o.heat_boundary = boundary;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> s = CreateDistanceSolver(data, o);
  EXPECT_TRUE(s.ok()) << s.status();
  const Eigen::VectorXd d = (*s)->Distances({source}).value().col(0);
  const Eigen::Vector3d c = data->mesh.vertices.row(source);
  double sum = 0, worst = 0;
  int count = 0;
  for (int v = 0; v < data->num_vertices(); ++v) {
    if (v == source) continue;
    const double exact = (Eigen::Vector3d(data->mesh.vertices.row(v)) - c).norm();
    const double e = std::abs(d[v] - exact) / exact;
    sum += e;
    worst = std::max(worst, e);
    ++count;
  }
  return {sum / count, worst};
}

// Averaging Neumann and Dirichlet heat flow cancels the boundary's mirror image of the source
// (exactly, for a straight boundary in the continuum), so the worst error near a boundary
// falls. Measured on this 60 x 60 grid: the worst relative error drops from 0.68 / 0.38 /
// 0.41 / 0.35 / 0.12 to 0.30 / 0.10 / 0.30 / 0.30 / 0.09 for sources 1 / 2 / 3 / 5 / 10 rows in
// from an edge and from 0.20 to 0.09 at (3, 3); the mean error moves by at most +0.5 points
// (it rises for some sources: the Dirichlet row pins far-field values that were already
// small). A source on the boundary gets the Neumann result (its Dirichlet solution is 0).
TEST(HeatMethodTest, AveragedBoundaryConditionsCutTheWorstErrorNearTheBoundary) {
  const int n = 60;
  auto data = Prepare(MakeGrid(n, n, 1.0, 1.0));
  auto at = [&](int row, int col) { return static_cast<VertexId>(row * (n + 1) + col); };
  // {row, column, the factor the worst error must at least fall by}
  for (const auto& [row, col, factor] : std::vector<std::tuple<int, int, double>>{
           {1, n / 2, 2}, {2, n / 2, 2}, {3, n / 2, 1}, {5, n / 2, 1}, {10, n / 2, 1},
           {3, 3, 2}, {10, 10, 1}}) {
    const auto [neumann_mean, neumann_max] = PlaneErrors(data, at(row, col), HeatBoundary::kNeumann);
    const auto [averaged_mean, averaged_max] =
        PlaneErrors(data, at(row, col), HeatBoundary::kAveraged);
    SCOPED_TRACE(::testing::Message() << "source at row " << row << ", column " << col
                                      << ": mean " << neumann_mean << " -> " << averaged_mean
                                      << ", max " << neumann_max << " -> " << averaged_max);
    EXPECT_LT(averaged_max * factor, neumann_max);
    EXPECT_LT(averaged_mean, neumann_mean + 0.006);
    EXPECT_LT(averaged_mean, 0.02);
  }
  for (VertexId on_boundary : {at(0, n / 2), at(0, 0)}) {
    const auto neumann = PlaneErrors(data, on_boundary, HeatBoundary::kNeumann);
    const auto averaged = PlaneErrors(data, on_boundary, HeatBoundary::kAveraged);
    EXPECT_NEAR(averaged.first, neumann.first, 1e-12);
    EXPECT_NEAR(averaged.second, neumann.second, 1e-12);
  }
}

TEST(HeatMethodTest, ClosedMeshesIgnoreTheBoundaryCondition) {
  auto data = Prepare(MakeIcosphere(3));
  DistanceOptions o;
  o.method = DistanceMethod::kHeat;
  o.heat_boundary = HeatBoundary::kNeumann;
  const Eigen::MatrixXd neumann = CreateDistanceSolver(data, o).value()->Distances({0, 7}).value();
  o.heat_boundary = HeatBoundary::kAveraged;
  auto averaged = HeatDistanceSolver::Create(data, o).value();
  EXPECT_FALSE(averaged->averages_boundary_conditions());
  EXPECT_EQ((averaged->Distances({0, 7}).value() - neumann).cwiseAbs().maxCoeff(), 0.0);
  // A grid has a boundary, so the same option adds the Dirichlet solve there.
  EXPECT_TRUE(HeatDistanceSolver::Create(Prepare(MakeGrid(4, 4, 1.0, 1.0)), o)
                  .value()
                  ->averages_boundary_conditions());
}

TEST(HeatMethodTest, BoundaryConditionNamesParse) {
  EXPECT_EQ(ParseHeatBoundary("Neumann").value(), HeatBoundary::kNeumann);
  EXPECT_EQ(ParseHeatBoundary("averaged").value(), HeatBoundary::kAveraged);
  EXPECT_THAT(ParseHeatBoundary("dirichlet").status().message(), HasSubstr("averaged or neumann"));
  DistanceOptions o;
  o.heat_boundary = HeatBoundary::kNeumann;
  DistanceOptions p;
  EXPECT_NE(o.CacheKey(), p.CacheKey());
}

TEST(DistanceSolverTest, DegenerateFacesGiveFiniteDistancesAndComponentsGiveInfinity) {
  // Two components: a grid with a zero-area face stitched on, and a sphere far away.
  Mesh grid = MakeGrid(6, 6, 1.0, 1.0);
  grid.faces.conservativeResize(grid.num_faces() + 1, 3);
  grid.faces.row(grid.num_faces() - 1) << 0, 1, 2;  // collinear: zero area
  Mesh sphere = MakeIcosphere(2);
  sphere.vertices.col(0).array() += 10;
  auto data = Prepare(ConcatenateMeshes({grid, sphere}));
  ASSERT_EQ(data->stats.num_degenerate_faces, 1);
  ASSERT_EQ(data->stats.num_components, 2);
  for (DistanceMethod method : {DistanceMethod::kHeat, DistanceMethod::kDijkstra}) {
    const Eigen::MatrixXd d = *Solver(data, method)->Distances({0, 20, grid.num_vertices() + 3});
    for (int v = 0; v < data->num_vertices(); ++v) {
      const bool on_grid = v < grid.num_vertices();
      EXPECT_FALSE(std::isnan(d(v, 0)) || std::isnan(d(v, 1)) || std::isnan(d(v, 2)));
      EXPECT_EQ(std::isfinite(d(v, 0)), on_grid) << v;
      EXPECT_EQ(std::isfinite(d(v, 2)), !on_grid) << v;
    }
    // Vertex 1 is at distance 1/6 from vertex 0.
    EXPECT_NEAR(d(1, 0), 1.0 / 6, 0.02);
  }
}

TEST(DistanceSolverTest, VertexOnlyOnDegenerateFacesGetsADistance) {
  // An extra vertex on the line through neighbours 0 and 1 of a sphere, beyond vertex 1, used
  // only by the zero-area face (0, 1, extra): it has no area, so the heat method alone cannot
  // give it a value.
  Mesh m = MakeIcosphere(3);
  const Eigen::RowVector3d p0 = m.vertices.row(0);
  auto data0 = Prepare(m);
  const auto& t = data0->topology;
  const VertexId v1 = t.neighbors[t.offsets[0]];
  const Eigen::RowVector3d p1 = m.vertices.row(v1);
  const int extra = m.num_vertices();
  m.vertices.conservativeResize(extra + 1, 3);
  m.vertices.row(extra) = p1 + (p1 - p0);
  m.faces.conservativeResize(m.num_faces() + 1, 3);
  m.faces.row(m.num_faces() - 1) << 0, v1, extra;
  auto data = Prepare(m);
  ASSERT_EQ(data->stats.num_degenerate_faces, 1);
  const double expect = 2 * (p1 - p0).norm();
  for (DistanceMethod method : {DistanceMethod::kHeat, DistanceMethod::kDijkstra}) {
    auto solver = Solver(data, method);
    const Eigen::MatrixXd d = *solver->Distances({0});
    EXPECT_NEAR(d(extra, 0), expect, 0.1 * expect) << DistanceMethodName(method);
    const Eigen::MatrixXd from_extra = *solver->Distances({extra});
    EXPECT_TRUE(from_extra.allFinite());
    EXPECT_NEAR(from_extra(0, 0), expect, 0.1 * expect) << DistanceMethodName(method);
    EXPECT_NEAR(from_extra(extra, 0), 0.0, 0.0);
    // Far away the field from the extra vertex is the field from its neighbour plus the edge.
    EXPECT_NEAR(from_extra(300, 0), solver->Distances({v1})->coeff(300, 0) + (p1 - p0).norm(),
                0.05 * from_extra(300, 0));
  }
}

TEST(DistanceSolverTest, RejectsBadSourcesAndNames) {
  auto data = Prepare(MakeIcosphere(1));
  auto solver = Solver(data, DistanceMethod::kDijkstra);
  absl::StatusOr<Eigen::MatrixXd> d = solver->Distances({0, 42});
  EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(d.status().message()), HasSubstr("sources[1] = 42 is out of range"));
  EXPECT_THAT(std::string(ParseDistanceMethod("exact").status().message()),
              HasSubstr("expected dijkstra, heat, diffusion or biharmonic"));
  EXPECT_EQ(*ParseDistanceMethod("Heat"), DistanceMethod::kHeat);
  DistanceOptions o;
  o.heat_time_factor = -1;
  EXPECT_THAT(std::string(CreateDistanceSolver(data, o).status().message()),
              HasSubstr("heat_time_factor"));
}

}  // namespace
}  // namespace fuzzygeo
