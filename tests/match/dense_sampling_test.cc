#include "core/match/dense_sampling.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "core/geodesic/dijkstra.h"
#include "core/match/dense_nearest.h"
#include "core/mesh/generators.h"

namespace fuzzygeo {
namespace {

std::shared_ptr<const MeshData> Data(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

TEST(FarthestPointSamplesTest, CellsAreTheNearestSampleAlongEdges) {
  const auto data = Data(MakeEllipsoid(3, 1.0, 0.6, 0.4));
  const std::vector<VertexId> seeds = {5, 17, 5};
  absl::StatusOr<VertexSamples> s = FarthestPointSamples(*data, 40, seeds);
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->vertices.size(), 40u);
  EXPECT_EQ(s->vertices[0], 5);
  EXPECT_EQ(s->vertices[1], 17) << "a repeated seed counts once";
  // Slow reference: one Dijkstra per sample.
  absl::StatusOr<std::shared_ptr<const DijkstraDistanceSolver>> dijkstra =
      DijkstraDistanceSolver::Create(data);
  ASSERT_TRUE(dijkstra.ok());
  absl::StatusOr<Eigen::MatrixXd> d = (*dijkstra)->Distances(s->vertices);
  ASSERT_TRUE(d.ok());
  double radius = 0;
  for (int v = 0; v < data->num_vertices(); ++v) {
    const double nearest = d->row(v).minCoeff();
    EXPECT_NEAR((*d)(v, s->cell[v]), nearest, 1e-12) << "vertex " << v;
    radius = std::max(radius, nearest);
  }
  EXPECT_NEAR(s->radius, radius, 1e-12);
  EXPECT_NEAR(s->cell_area.sum(), data->stats.surface_area, 1e-9 * data->stats.surface_area);
  // Farthest-point property: each sample after the seeds was the farthest vertex from the
  // samples before it, so it is at least the final radius away from all of them.
  for (size_t i = 2; i < s->vertices.size(); ++i) {
    for (size_t j = 0; j < i; ++j) EXPECT_GE((*d)(s->vertices[i], j), radius - 1e-12);
  }
}

TEST(FarthestPointSamplesTest, StopsWhenEveryVertexIsASample) {
  const auto data = Data(MakeIcosphere(0));
  absl::StatusOr<VertexSamples> s = FarthestPointSamples(*data, 100);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->vertices.size(), 12u);
  EXPECT_EQ(s->radius, 0);
  EXPECT_FALSE(FarthestPointSamples(*data, 0).ok());
  EXPECT_FALSE(FarthestPointSamples(*data, 3, std::vector<VertexId>{12}).ok());
}

TEST(NearestRowsTest, MatchesABruteForceLoop) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  Embedding q(37, 5), x(200, 5);
  for (int i = 0; i < q.size(); ++i) q.data()[i] = g(rng);
  for (int i = 0; i < x.size(); ++i) x.data()[i] = g(rng);
  std::vector<double> sq;
  const std::vector<int32_t> nn = NearestRows(q, x, &sq);
  for (int i = 0; i < q.rows(); ++i) {
    int best = 0;
    for (int j = 1; j < x.rows(); ++j) {
      if ((q.row(i) - x.row(j)).squaredNorm() < (q.row(i) - x.row(best)).squaredNorm()) best = j;
    }
    EXPECT_EQ(nn[i], best);
    EXPECT_DOUBLE_EQ(sq[i], (q.row(i) - x.row(best)).squaredNorm());
  }
}

TEST(DescendToNearestTest, FindsTheVertexOnAConvexSurfaceFromAnyStart) {
  // On a sphere the distance in R^3 to a surface point grows with the geodesic distance, so it
  // has one local minimum on the edge graph: the point itself.
  const auto data = Data(MakeIcosphere(3));
  const Embedding positions = data->mesh.vertices;
  for (int target : {0, 100, 641}) {
    for (int start : {1, 300, 500}) {
      double sq = -1;
      int steps = 0;
      EXPECT_EQ(DescendToNearest(positions.row(target).data(), positions, data->topology, start,
                                 &sq, &steps),
                target);
      EXPECT_EQ(sq, 0);
      EXPECT_GT(steps, 0);
    }
  }
}

}  // namespace
}  // namespace fuzzygeo
