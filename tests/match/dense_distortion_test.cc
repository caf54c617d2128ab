#include "core/match/dense_distortion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const DistanceSolver> Solver(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> s = CreateDistanceSolver(*d, {});
  EXPECT_TRUE(s.ok()) << s.status();
  return *s;
}

// The vertex of `mesh` at f(position of v), for a symmetry f of the icosphere.
template <typename F>
std::vector<VertexId> VertexMap(const Mesh& mesh, F f) {
  std::vector<VertexId> map(mesh.num_vertices());
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = f(Eigen::Vector3d(mesh.vertices.row(v)));
    Eigen::Index nearest = 0;
    (mesh.vertices.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&nearest);
    map[v] = static_cast<VertexId>(nearest);
  }
  return map;
}

std::vector<VertexId> Identity(int n) {
  std::vector<VertexId> map(n);
  for (int v = 0; v < n; ++v) map[v] = v;
  return map;
}

// An isometry has distortion 0: the identity, the sphere's antipodal map (the icosphere is
// centrally symmetric, so the heat method's distances are too), and the identity onto a copy
// twice the size (distances in unit-area lengths).
TEST(GeodesicDistortionTest, AnIsometryHasNone) {
  const Mesh sphere = MakeIcosphere(3);
  const std::shared_ptr<const DistanceSolver> a = Solver(sphere);
  const std::shared_ptr<const DistanceSolver> big = Solver(MakeIcosphere(3, 2.0));
  const int n = sphere.num_vertices();
  absl::StatusOr<double> d = GeodesicDistortion(*a, *a, Identity(n), 64);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(*d, 0.0);
  d = GeodesicDistortion(*a, *a, VertexMap(sphere, [](Eigen::Vector3d p) { return -p; }), 64);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_LT(*d, 1e-9);
  d = GeodesicDistortion(*a, *big, Identity(n), 64);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_LT(*d, 1e-6);
}

// Folding the lower hemisphere onto the upper one (z -> |z|) shortens the distances between
// the hemispheres: over uniform pairs on the unit sphere the mean of |d(x, y) - d(f x, f y)| /
// sqrt(4 pi) is 0.0841 (Monte Carlo, 2e5 pairs of great-circle distances). 64 farthest-point
// samples and the heat method's distances land within 20% of it.
TEST(GeodesicDistortionTest, AFoldMatchesTheSpheresAnalyticValue) {
  const Mesh sphere = MakeIcosphere(3);
  const std::shared_ptr<const DistanceSolver> a = Solver(sphere);
  const std::vector<VertexId> fold = VertexMap(sphere, [](Eigen::Vector3d p) {
    p.z() = std::abs(p.z());
    return p;
  });
  absl::StatusOr<double> d = GeodesicDistortion(*a, *a, fold, 64);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_NEAR(*d, 0.0841, 0.2 * 0.0841);
}

TEST(GeodesicDistortionTest, RejectsBadInputNamingIt) {
  const std::shared_ptr<const DistanceSolver> a = Solver(MakeIcosphere(2));
  const int n = a->mesh_data().num_vertices();
  std::vector<VertexId> map = Identity(n);
  EXPECT_THAT(std::string(GeodesicDistortion(*a, *a, map, 1).status().message()),
              HasSubstr("distortion samples = 1"));
  EXPECT_THAT(std::string(GeodesicDistortion(*a, *a, {map.data(), 5}, 8).status().message()),
              HasSubstr("the map has 5 entries but the source has"));
  map[0] = n;  // vertex 0 is the first sample
  EXPECT_THAT(std::string(GeodesicDistortion(*a, *a, map, 8).status().message()),
              HasSubstr("map[0] = " + std::to_string(n)));
  StopCondition stop;
  stop.set_deadline(StopCondition::Clock::now());
  EXPECT_EQ(GeodesicDistortion(*a, *a, Identity(n), 8, stop).status().code(),
            absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace fuzzygeo
