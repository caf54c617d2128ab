// The heat method on obtuse triangles. The generated star (core/mesh/generators.h MakeStar) is
// an icosphere whose vertices are moved radially into long thin cones, so the triangles along
// the arms are stretched (aspect ratios of 5 and more) and many are obtuse: 430 of its 7680
// edges have a negative cotan weight, and the plain heat flow at t = h^2 is negative on 90% of
// the vertices, which made every tip-to-tip distance 0. These are the parameters of the star
// the matching tests use (tests/eval/generated_benchmark.cc MakeTestStar). Reference: Dijkstra
// on the edge graph, a path on the surface, so never shorter than the geodesic; on this mesh
// it is 3-7% longer than the heat distances between tips.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/geodesic/distance_solver.h"
#include "core/geodesic/heat_method.h"
#include "core/geodesic/intrinsic_delaunay.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

StarShape TestStar() {
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  return MakeStar({ico[0], ico[3], ico[4], ico[7], ico[8], ico[11]},
                  {0.8, 1.0, 1.2, 1.4, 1.6, 1.8}, 0.45, 4);
}

std::shared_ptr<const DistanceSolver> Solver(std::shared_ptr<const MeshData> data,
                                             DistanceMethod method) {
  DistanceOptions o;
  o.method = method;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> s = CreateDistanceSolver(data, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : nullptr;
}

TEST(HeatMethodOnStretchedMeshTest, TipToTipDistancesOnAStarAreCloseToDijkstra) {
  const StarShape star = TestStar();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(star.mesh);
  ASSERT_TRUE(data.ok()) << data.status();
  auto heat_solver = Solver(*data, DistanceMethod::kHeat);
  auto dijkstra_solver = Solver(*data, DistanceMethod::kDijkstra);
  ASSERT_TRUE(heat_solver && dijkstra_solver);
  const Eigen::MatrixXd heat = *heat_solver->Distances(star.tips);
  const Eigen::MatrixXd dijkstra = *dijkstra_solver->Distances(star.tips);
  ASSERT_EQ(heat.cols(), 6);
  for (size_t i = 0; i < star.tips.size(); ++i) {
    for (size_t j = 0; j < star.tips.size(); ++j) {
      if (i == j) continue;
      const double h = heat(star.tips[j], i), d = dijkstra(star.tips[j], i);
      EXPECT_GT(h, 0.92 * d) << "tip " << i << " to tip " << j << ": heat " << h
                             << ", Dijkstra " << d;
      EXPECT_LT(h, 1.0 * d) << "tip " << i << " to tip " << j << ": heat " << h
                            << ", Dijkstra " << d;
      // Symmetric within 2%.
      EXPECT_NEAR(h, heat(star.tips[i], j), 0.02 * d) << i << " " << j;
    }
    // No vertex but the source at distance 0; nowhere far below Dijkstra (the least ratio,
    // 0.76, is next to the tip, where Dijkstra zig-zags across the arm's thin triangles).
    for (int v = 0; v < heat.rows(); ++v) {
      if (v == star.tips[i]) continue;
      ASSERT_GT(heat(v, i), 0.7 * dijkstra(v, i)) << "source tip " << i << ", vertex " << v;
    }
  }
  const auto* hs = dynamic_cast<const HeatDistanceSolver*>(heat_solver.get());
  ASSERT_NE(hs, nullptr);
  EXPECT_TRUE(hs->has_negative_weights());
  EXPECT_EQ(hs->delaunay_sources(), 6);  // every tip needed the intrinsic Delaunay operators
}

// Four threads that need the intrinsic operators at once (one builds them, the others wait)
// get the single-threaded distances to the bit, and the solver's size grows by them then.
TEST(HeatMethodOnStretchedMeshTest, ConcurrentCallersShareOneBuildOfTheIntrinsicOperators) {
  const StarShape star = TestStar();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(star.mesh);
  ASSERT_TRUE(data.ok()) << data.status();
  const Eigen::MatrixXd expected = *Solver(*data, DistanceMethod::kHeat)->Distances(star.tips);
  auto solver = Solver(*data, DistanceMethod::kHeat);
  const auto* hs = dynamic_cast<const HeatDistanceSolver*>(solver.get());
  ASSERT_NE(hs, nullptr);
  const size_t before = solver->MemoryBytes();
  std::vector<Eigen::MatrixXd> got(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] { got[i] = *solver->Distances(star.tips); });
  }
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(got[i] == expected) << "thread " << i;
  EXPECT_EQ(hs->delaunay_sources(), 4 * 6);
  const size_t after = solver->MemoryBytes();
  std::printf("heat solver bytes: %zu before the intrinsic operators, %zu after\n", before,
              after);
  EXPECT_GT(after, before + before / 2) << "the intrinsic operators are about the plain ones' size";
}

TEST(HeatMethodOnStretchedMeshTest, WellShapedMeshesNeverUseTheIntrinsicTriangulation) {
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(MakeIcosphere(4, 1.0));
  ASSERT_TRUE(data.ok());
  auto solver = Solver(*data, DistanceMethod::kHeat);
  ASSERT_TRUE(solver);
  ASSERT_TRUE(solver->Distances({0, 7, 100}).ok());
  const auto* hs = dynamic_cast<const HeatDistanceSolver*>(solver.get());
  ASSERT_NE(hs, nullptr);
  EXPECT_FALSE(hs->has_negative_weights());
  EXPECT_EQ(hs->delaunay_sources(), 0);
  EXPECT_EQ(IntrinsicDelaunay((*data)->mesh, (*data)->topology).flips, 0);
}

TEST(IntrinsicDelaunayTest, FlipsTheStarToDelaunayAndKeepsItsArea) {
  const StarShape star = TestStar();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(star.mesh);
  ASSERT_TRUE(data.ok());
  const IntrinsicTriangulation t = IntrinsicDelaunay((*data)->mesh, (*data)->topology);
  EXPECT_EQ(t.non_delaunay_edges, 430);
  EXPECT_GT(t.flips, 0);
  ASSERT_EQ(t.faces.size(), static_cast<size_t>(star.mesh.num_faces()));
  // Same surface: the faces' areas sum to the mesh's, each laid out from its lengths.
  double area = 0;
  for (const auto& l : t.lengths) {
    const auto p = LayoutTriangle(l[0], l[1], l[2]);
    area += 0.5 * p[1].x() * p[2].y();
    EXPECT_NEAR((p[2] - p[1]).norm(), l[1], 1e-9 * l[1]);
    EXPECT_NEAR(p[2].norm(), l[2], 1e-9 * l[2]);
  }
  EXPECT_NEAR(area, (*data)->vertex_areas.sum(), 1e-9 * area);
  // Every edge Delaunay: summed over its two faces, the cotangents opposite it are >= 0.
  std::map<std::pair<int32_t, int32_t>, double> weight;
  for (size_t f = 0; f < t.faces.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = t.faces[f][c], b = t.faces[f][(c + 1) % 3];
      const double& l = t.lengths[f][c];
      weight[{std::min(a, b), std::max(a, b)}] +=
          OppositeCotangent(l, t.lengths[f][(c + 1) % 3], t.lengths[f][(c + 2) % 3]);
    }
  }
  for (const auto& [edge, w] : weight) {
    EXPECT_GT(w, -1e-9) << edge.first << "-" << edge.second;
  }
}

}  // namespace
}  // namespace fuzzygeo
