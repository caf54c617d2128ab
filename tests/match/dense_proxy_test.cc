#include "core/match/dense_proxy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numeric>
#include <string>

#include "core/geodesic/dijkstra.h"
#include "core/match/dense_picture.h"
#include "core/mesh/generators.h"

namespace fuzzygeo {
namespace {

std::shared_ptr<const MeshData> Data(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

class MeshProxyMethodTest : public ::testing::TestWithParam<ProxyMethod> {};

TEST_P(MeshProxyMethodTest, KeepsFullVerticesAndAssignsTheNearest) {
  const auto full = Data(MakeEllipsoid(4, 1.0, 0.7, 0.4));  // 2562 vertices
  ProxyOptions o;
  o.method = GetParam();
  o.target_vertices = 600;
  absl::StatusOr<MeshProxy> proxy = MakeMeshProxy(*full, o);
  ASSERT_TRUE(proxy.ok()) << proxy.status();
  EXPECT_FALSE(proxy->identity);
  const int np = proxy->mesh.num_vertices();
  // The dual keeps every sample a triangle uses; the decimater stops early when the aspect-ratio
  // limit leaves no legal collapse (measured: 2206 for a target of 1500 on a 10k ellipsoid).
  EXPECT_LE(np, GetParam() == ProxyMethod::kVoronoiDual ? 600 : 1000);
  EXPECT_GE(np, 550);
  const auto coarse = Data(proxy->mesh);
  EXPECT_EQ(coarse->stats.num_components, 1);
  if (GetParam() == ProxyMethod::kQuadricDecimation) {
    EXPECT_EQ(coarse->stats.genus, 0);
    EXPECT_EQ(coarse->stats.num_boundary_loops, 0);
  } else {
    // Where four cells meet, the dual can leave a small hole or a doubled edge that the repair
    // does not resolve (on the SHREC'07 meshes at 3000 samples: 0-5 loops, 0-1 such edges).
    EXPECT_LE(coarse->topology.num_boundary_edges + coarse->topology.num_nonmanifold_edges,
              np / 50);
  }
  EXPECT_NEAR(coarse->stats.surface_area, full->stats.surface_area, 0.02 * full->stats.surface_area);
  for (int p = 0; p < np; ++p) {
    EXPECT_EQ(proxy->mesh.vertices.row(p), full->mesh.vertices.row(proxy->to_full[p]));
    EXPECT_EQ(proxy->from_full[proxy->to_full[p]], p) << "a survivor is its own proxy vertex";
  }
  // from_full against one Dijkstra per proxy vertex, on a few full-resolution vertices.
  absl::StatusOr<std::shared_ptr<const DijkstraDistanceSolver>> dijkstra =
      DijkstraDistanceSolver::Create(full);
  ASSERT_TRUE(dijkstra.ok());
  absl::StatusOr<Eigen::MatrixXd> d = (*dijkstra)->Distances(proxy->to_full);
  ASSERT_TRUE(d.ok());
  for (int x = 0; x < full->num_vertices(); x += 97) {
    EXPECT_NEAR((*d)(x, proxy->from_full[x]), d->row(x).minCoeff(), 1e-12) << "vertex " << x;
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, MeshProxyMethodTest,
                         ::testing::Values(ProxyMethod::kVoronoiDual,
                                           ProxyMethod::kQuadricDecimation),
                         [](const ::testing::TestParamInfo<ProxyMethod>& info) {
                           return std::string(info.param == ProxyMethod::kVoronoiDual
                                                  ? "VoronoiDual"
                                                  : "QuadricDecimation");
                         });

TEST(MeshProxyTest, ASmallMeshIsItsOwnProxyAndLiftsExactly) {
  const auto full = Data(MakeIcosphere(2));
  absl::StatusOr<MeshProxy> proxy = MakeMeshProxy(*full, {});
  ASSERT_TRUE(proxy.ok());
  EXPECT_TRUE(proxy->identity);
  std::vector<VertexId> reversed(full->num_vertices());
  std::iota(reversed.rbegin(), reversed.rend(), 0);
  absl::StatusOr<std::vector<VertexId>> lifted = LiftDenseMap(*proxy, *proxy, reversed);
  ASSERT_TRUE(lifted.ok());
  EXPECT_EQ(*lifted, reversed);
  EXPECT_THAT(std::string(LiftDenseMap(*proxy, *proxy, {1, 2}).status().message()),
              ::testing::HasSubstr("2 entries for 162 proxy vertices"));
  ProxyOptions bad;
  bad.target_vertices = 2;
  EXPECT_EQ(MakeMeshProxy(*full, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(DensePictureTest, ColoursTravelThroughTheMap) {
  const auto a = Data(MakeIcosphere(2));
  const int n = a->num_vertices();
  const VertexColors ca = CoordinateColors(a->mesh);
  std::vector<VertexId> reversed(n);
  std::iota(reversed.rbegin(), reversed.rend(), 0);
  const VertexColors cb = TransferColors(*a, reversed, ca);
  for (int v = 0; v < n; ++v) EXPECT_EQ(cb.row(reversed[v]), ca.row(v));
  // Everything onto vertex 0: every vertex then takes the mean colour.
  const VertexColors one = TransferColors(*a, std::vector<VertexId>(n, 0), ca);
  for (int v = 1; v < n; ++v) EXPECT_EQ(one.row(v), one.row(0));
  absl::StatusOr<std::string> ply = EncodeDenseMapPly(*a, *a, reversed, {0, 5}, {reversed[0], reversed[5]});
  ASSERT_TRUE(ply.ok()) << ply.status();
  EXPECT_THAT(*ply, ::testing::StartsWith("ply\n"));
  EXPECT_THAT(*ply, ::testing::HasSubstr("element vertex " + std::to_string(2 * n)));
  EXPECT_EQ(EncodeDenseMapPly(*a, *a, {0, 1}, {}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace fuzzygeo
