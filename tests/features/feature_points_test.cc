#include "core/features/feature_points.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "core/features/persistence.h"
#include "core/geodesic/distance_solver.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "tests/spectral/spectrum_test_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using ::testing::UnorderedElementsAreArray;

using testing::Spectrum;

FeaturePoints Detect(const LaplaceBeltramiSpectrum& s, FeatureOptions o = {}) {
  absl::StatusOr<FeaturePoints> f = DetectFeaturePoints(s, o);
  EXPECT_TRUE(f.ok()) << f.status();
  return *f;
}

// Six arms of different lengths on icosahedron vertex directions (so every tip is a vertex;
// neighbouring directions are 63 degrees apart, wider than two arm half-angles).
StarShape SixArmStar() {
  const std::vector<Eigen::Vector3d> ico = IcosahedronDirections();
  return MakeStar({ico[0], ico[3], ico[4], ico[7], ico[8], ico[11]}, {0.8, 1.0, 1.2, 1.4, 1.6, 1.8},
                  0.45, 4);
}

TEST(FeaturePointsTest, MostPersistentMaximaAreExactlyTheArmTips) {
  const StarShape star = SixArmStar();
  const auto s = Spectrum(star.mesh);
  // (At time_factor 3 the two shortest arms' maxima have merged into the body's: large t sees
  // only the coarse shape. The SHREC'07 categories keep their extremities up to about 3.)
  for (double factor : {0.3, 1.0}) {
    FeatureOptions o;
    o.count = 6;
    o.time_factor = factor;
    const FeaturePoints f = Detect(*s, o);
    EXPECT_THAT(f.vertices, UnorderedElementsAreArray(star.tips)) << "time_factor " << factor;
    ASSERT_EQ(f.persistence.size(), 6u);
    EXPECT_TRUE(std::isinf(f.persistence[0]));
    for (int i = 1; i < 6; ++i) EXPECT_GE(f.persistence[i - 1], f.persistence[i]);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(f.hks[i], f.hks_field[f.vertices[i]]);
    EXPECT_DOUBLE_EQ(f.time, factor / s->eigenvalues()[1]);
    EXPECT_LT(f.truncation_weight, 1e-4);  // k = 30
  }
}

TEST(FeaturePointsTest, ElongatedEllipsoidPolesAreTheTwoMostPersistentMaxima) {
  // Semi-axes 3 : 1 : 0.8 along x : y : z; (+-3, 0, 0) are vertices (edge midpoints of the
  // icosahedron).
  Mesh m = MakeEllipsoid(4, 3.0, 1.0, 0.8);
  std::vector<VertexId> poles;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (std::abs(std::abs(m.vertices(v, 0)) - 3.0) < 1e-12) poles.push_back(v);
  }
  ASSERT_EQ(poles.size(), 2u);
  const auto s = Spectrum(m);
  FeatureOptions o;
  o.count = 2;
  const FeaturePoints f = Detect(*s, o);
  EXPECT_THAT(f.vertices, UnorderedElementsAreArray(poles));
  // The mesh is mirror symmetric, so both poles have the same HKS; the second one's
  // persistence is the drop to the saddle between them.
  EXPECT_NEAR(f.hks[0], f.hks[1], 1e-9 * f.hks[0]);
  EXPECT_GT(f.persistence[1], 0);
}

TEST(FeaturePointsTest, MinimumSeparationIsRespectedAndCanLimitTheCount) {
  const StarShape star = SixArmStar();
  const auto s = Spectrum(star.mesh);
  auto dijkstra = *CreateDistanceSolver(s->mesh_data_ptr(), {.method = DistanceMethod::kDijkstra});
  FeatureOptions o;
  o.count = 0;
  const FeaturePoints all = Detect(*s, o);
  EXPECT_EQ(all.num_maxima, static_cast<int>(all.vertices.size()));
  EXPECT_GE(all.num_maxima, 6);

  o.min_separation = 0.5;  // x sqrt(area)
  absl::StatusOr<FeaturePoints> sep = DetectFeaturePoints(*s, o, dijkstra.get());
  ASSERT_TRUE(sep.ok()) << sep.status();
  const Eigen::MatrixXd d = *dijkstra->Distances(sep->vertices);
  const double min_d = 0.5 * std::sqrt(s->surface_area());
  for (size_t i = 0; i < sep->vertices.size(); ++i) {
    for (size_t j = 0; j < i; ++j) EXPECT_GE(d(sep->vertices[j], i), min_d);
  }
  EXPECT_EQ(sep->vertices[0], all.vertices[0]);

  o.min_separation = 100;                   // nothing is that far from the first point
  const FeaturePoints one = Detect(*s, o);  // builds its own solver
  EXPECT_EQ(one.vertices.size(), 1u);
  EXPECT_EQ(one.vertices[0], all.vertices[0]);
}

TEST(FeaturePointsTest, ExplicitTimeOverridesTheFactorAndCountCaps) {
  const auto s = Spectrum(MakeEllipsoid(3, 3.0, 1.0, 0.8));
  FeatureOptions o;
  o.time = 0.123;
  o.count = 1;
  const FeaturePoints f = Detect(*s, o);
  EXPECT_EQ(f.time, 0.123);
  EXPECT_EQ(f.vertices.size(), 1u);
  const Eigen::VectorXd hks = *HeatKernelSignature(*s, 0.123);
  EXPECT_EQ(f.hks_field, hks);
  Eigen::Index arg;
  hks.maxCoeff(&arg);
  EXPECT_EQ(f.vertices[0], arg);  // the single most persistent maximum is the global one
}

TEST(FeaturePointsTest, RejectsBadOptionsAndForeignSolvers) {
  const auto s = Spectrum(MakeEllipsoid(2, 3.0, 1.0, 0.8), 10);
  FeatureOptions o;
  o.count = -1;
  EXPECT_THAT(DetectFeaturePoints(*s, o).status().message(), HasSubstr("count = -1"));
  o = {};
  o.time = -2;
  EXPECT_THAT(DetectFeaturePoints(*s, o).status().message(), HasSubstr("time = -2"));
  o = {};
  o.time_factor = 0;
  EXPECT_THAT(DetectFeaturePoints(*s, o).status().message(), HasSubstr("time_factor = 0"));
  o = {};
  o.min_separation = -1;
  EXPECT_THAT(DetectFeaturePoints(*s, o).status().message(), HasSubstr("min_separation = -1"));
  auto other = *CreateDistanceSolver(*PrepareMesh(MakeIcosphere(2)));
  o = {};
  o.min_separation = 0.1;
  EXPECT_THAT(DetectFeaturePoints(*s, o, other.get()).status().message(),
              HasSubstr("another mesh"));
}

TEST(FeaturePointsTest, IsolatedVerticesAreNeverChosen) {
  Mesh m = MakeEllipsoid(3, 3.0, 1.0, 0.8);
  const int nv = m.num_vertices();
  m.vertices.conservativeResize(nv + 1, 3);
  m.vertices.row(nv) << 0, 0, 9;
  const auto s = Spectrum(m);
  FeatureOptions o;
  o.count = 0;
  const FeaturePoints f = Detect(*s, o);
  EXPECT_EQ(std::count(f.vertices.begin(), f.vertices.end(), nv), 0);
}

TEST(FeaturePointsTest, DisksPaintTheCenterAndStayLocal) {
  const auto s = Spectrum(MakeEllipsoid(3, 3.0, 1.0, 0.8), 10);
  const MeshData& data = s->mesh_data();
  VertexColors colors = VertexColors::Zero(data.num_vertices(), 3);
  const VertexId center = 0;
  PaintVertexDisks(data, {center}, 0.1, {1, 2, 3}, &colors);
  const double r = 0.1 * std::sqrt(data.stats.surface_area);
  int painted = 0;
  for (int v = 0; v < data.num_vertices(); ++v) {
    const bool on = colors(v, 0) == 1 && colors(v, 1) == 2 && colors(v, 2) == 3;
    painted += on;
    if (on) {
      EXPECT_LE((data.mesh.vertices.row(v) - data.mesh.vertices.row(center)).norm(), r);
    }
  }
  EXPECT_TRUE(colors(center, 0) == 1);
  EXPECT_GT(painted, 1);
  EXPECT_LT(painted, data.num_vertices() / 4);
}

TEST(FeaturePointsTest, PlyHasTheFieldAndRedFeatures) {
  const auto s = Spectrum(MakeEllipsoid(2, 3.0, 1.0, 0.8), 10);
  const FeaturePoints f = Detect(*s);
  const std::string ply = EncodeFeaturePointsPly(s->mesh_data(), f);
  EXPECT_EQ(ply.rfind("ply\n", 0), 0u);
  EXPECT_THAT(ply, HasSubstr("element vertex " + std::to_string(s->mesh_data().num_vertices())));
  EXPECT_THAT(ply, HasSubstr("property uchar red"));
}

}  // namespace
}  // namespace fuzzygeo
