#include "core/match/dense_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"
#include "core/match/dense_orientation.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {
namespace {

// A mesh with everything the dense map reads: eigenbasis and distance fields from its points.
struct Prepared {
  std::shared_ptr<const MeshData> data;
  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
  Eigen::MatrixXd distances;
  DenseMapMesh view() const {
    return {data.get(), &spectrum->eigenvectors(), &distances, &spectrum->eigenvalues()};
  }
};

Prepared Prepare(Mesh mesh, const std::vector<VertexId>& points, int k = 50) {
  Prepared p;
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(std::move(mesh));
  EXPECT_TRUE(data.ok()) << data.status();
  p.data = *data;
  SpectrumOptions o;
  o.num_eigenpairs = k;
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
      LaplaceBeltramiSpectrum::Compute(p.data, o);
  EXPECT_TRUE(s.ok()) << s.status();
  p.spectrum = *s;
  // The arms stretch the icosphere's triangles several times over, where the heat method at
  // its default t = h^2 loses the maximum principle and returns d = 0 over whole regions (on
  // this star: a seventh of the vertices at distance 0 from two tips at once). t = 10 h^2 is
  // smooth enough; the SHREC'07 meshes do not show the problem at t = h^2.
  DistanceOptions distance;
  distance.heat_time_factor = 10;
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> solver =
      CreateDistanceSolver(p.data, distance);
  EXPECT_TRUE(solver.ok()) << solver.status();
  absl::StatusOr<Eigen::MatrixXd> d = (*solver)->Distances(points);
  EXPECT_TRUE(d.ok()) << d.status();
  p.distances = *d;
  return p;
}

// Six arms of different lengths in directions with no symmetry between them.
std::vector<Eigen::Vector3d> ArmDirections() {
  return {{1, 0.1, 0}, {-0.2, 1, 0.1}, {0, -0.1, 1}, {-1, -0.3, 0.2}, {0.3, -1, -0.4},
          {0.1, 0.5, -1}};
}
const std::vector<double> kArmLengths = {1.4, 0.9, 1.2, 0.7, 1.0, 1.6};

// new_index[v] is vertex v's index in the copy.
Mesh Permuted(const Mesh& mesh, const std::vector<int>& new_index) {
  Mesh out;
  out.vertices.resize(mesh.num_vertices(), 3);
  out.faces = mesh.faces;
  for (int v = 0; v < mesh.num_vertices(); ++v) out.vertices.row(new_index[v]) = mesh.vertices.row(v);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) out.faces(f, c) = new_index[mesh.faces(f, c)];
  }
  return out;
}

std::vector<int> RandomPermutation(int n, unsigned seed) {
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}

class PermutedCopyTest : public ::testing::TestWithParam<DenseMapOptions> {};

TEST_P(PermutedCopyTest, TheMapIsThePermutation) {
  const StarShape star = MakeStar(ArmDirections(), kArmLengths, 0.5, 4);
  const std::vector<int> perm = RandomPermutation(star.mesh.num_vertices(), 7);
  std::vector<VertexId> tips_b;
  for (VertexId t : star.tips) tips_b.push_back(perm[t]);
  const Prepared a = Prepare(star.mesh, star.tips);
  const Prepared b = Prepare(Permuted(star.mesh, perm), tips_b);
  absl::StatusOr<DenseMap> map =
      ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, GetParam());
  ASSERT_TRUE(map.ok()) << map.status();
  ASSERT_EQ(map->target.size(), perm.size());
  int wrong = 0;
  for (size_t v = 0; v < perm.size(); ++v) wrong += map->target[v] != perm[v];
  EXPECT_EQ(wrong, 0) << "of " << perm.size() << " vertices";
  EXPECT_GT(map->confidence.minCoeff(), 0.0);
  EXPECT_LE(map->confidence.maxCoeff(), 1.0);
}

// The geodesic coordinates alone, and ZoomOut with them, without the orientation columns.
DenseMapOptions Geodesic() {
  DenseMapOptions o;
  o.k_end = 0;
  o.orientation_weight = 0;
  return o;
}
DenseMapOptions ZoomOut(DenseInit init, double w) {
  DenseMapOptions o;
  o.orientation_weight = 0;
  o.init = init;
  o.k_start = 6;
  o.k_end = 30;
  o.k_step = 4;
  o.geodesic_weight = w;
  o.samples = 400;
  return o;
}

INSTANTIATE_TEST_SUITE_P(Methods, PermutedCopyTest,
                         ::testing::Values(DenseMapOptions(),  // the defaults
                                           Geodesic(), ZoomOut(DenseInit::kGeodesic, 10),
                                           ZoomOut(DenseInit::kGeodesic, 0),
                                           ZoomOut(DenseInit::kFunctionalMap, 10)),
                         [](const ::testing::TestParamInfo<DenseMapOptions>& info) {
                           const DenseMapOptions& o = info.param;
                           if (o.k_end == 0) return std::string("GeodesicCoordinates");
                           return std::string(o.init == DenseInit::kGeodesic ? "Geodesic" : "Fmap") +
                                  "ZoomOutWeight" + std::to_string(static_cast<int>(o.geodesic_weight));
                         });

// The true image of a source vertex on the re-meshed copy: the copy's vertex in the same
// direction from the centre (both are the same radial graph over the unit sphere).
TEST(DenseMapTest, RecoversARigidlyMovedReindexedRemeshedStar) {
  const StarShape star = MakeStar(ArmDirections(), kArmLengths, 0.5, 4);
  // The same shape on another mesh: the star built around rotated arm directions, rotated back,
  // so that its vertices sit elsewhere on the surface.
  const Eigen::Matrix3d lattice =
      Eigen::AngleAxisd(0.37, Eigen::Vector3d(0.2, 0.9, 0.4).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> rotated;
  for (const auto& d : ArmDirections()) rotated.push_back(lattice * d);
  StarShape copy = MakeStar(rotated, kArmLengths, 0.5, 4);
  for (int v = 0; v < copy.mesh.num_vertices(); ++v) {
    copy.mesh.vertices.row(v) = (lattice.transpose() * copy.mesh.vertices.row(v).transpose()).transpose();
  }
  const Mesh unmoved = copy.mesh;  // same frame as the source, for the ground truth
  // Rigid motion and re-indexing.
  const Eigen::Matrix3d motion =
      Eigen::AngleAxisd(2.1, Eigen::Vector3d(-0.5, 0.3, 0.8).normalized()).toRotationMatrix();
  for (int v = 0; v < copy.mesh.num_vertices(); ++v) {
    copy.mesh.vertices.row(v) =
        (motion * copy.mesh.vertices.row(v).transpose() + Eigen::Vector3d(5, -2, 3)).transpose();
  }
  const std::vector<int> perm = RandomPermutation(copy.mesh.num_vertices(), 11);
  std::vector<VertexId> tips_b;
  for (VertexId t : copy.tips) tips_b.push_back(perm[t]);
  const Prepared a = Prepare(star.mesh, star.tips);
  const Prepared b = Prepare(Permuted(copy.mesh, perm), tips_b);
  for (const DenseMapOptions& options :
       {Geodesic(), ZoomOut(DenseInit::kGeodesic, 10), DenseMapOptions()}) {
    absl::StatusOr<DenseMap> map =
        ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, options);
    ASSERT_TRUE(map.ok()) << map.status();
    // Error: Euclidean distance (in the source frame) between the image and the copy's vertex in
    // the source vertex's direction, in units of sqrt(area).
    std::vector<int> inverse(perm.size());
    for (size_t v = 0; v < perm.size(); ++v) inverse[perm[v]] = static_cast<int>(v);
    const double unit = std::sqrt(a.data->stats.surface_area);
    const Eigen::MatrixXd directions = unmoved.vertices.rowwise().normalized();
    std::vector<double> errors;
    for (int x = 0; x < star.mesh.num_vertices(); ++x) {
      const Eigen::RowVector3d u = star.mesh.vertices.row(x).normalized();
      Eigen::Index truth;
      (directions * u.transpose()).maxCoeff(&truth);
      const Eigen::RowVector3d image = unmoved.vertices.row(inverse[map->target[x]]);
      errors.push_back((image - unmoved.vertices.row(truth)).norm() / unit);
    }
    std::sort(errors.begin(), errors.end());
    const double mean = std::accumulate(errors.begin(), errors.end(), 0.0) / errors.size();
    const double mean_edge = a.data->stats.mean_edge_length / unit;
    SCOPED_TRACE(options.k_end == 0            ? "geodesic coordinates"
                 : options.orientation_weight > 0 ? "the defaults"
                                                  : "ZoomOut");
    // Measured: mean 0.35 edges, 99th percentile 2.2-2.4 edges (on the stretched arms), the
    // largest 3.3-3.9 edges (the defaults, with the orientation columns: 0.31, 2.2 and 3.9);
    // arm tips are 0.3 or more apart.
    EXPECT_LT(mean, 0.5 * mean_edge);
    EXPECT_LT(errors[errors.size() * 99 / 100], 3 * mean_edge);
    EXPECT_LT(errors.back(), 0.15) << "no vertex on the wrong arm";
  }
}

TEST(DenseMapTest, DropsAMatchThatBreaksTheDistances) {
  const StarShape star = MakeStar(ArmDirections(), kArmLengths, 0.5, 4);
  const std::vector<int> perm = RandomPermutation(star.mesh.num_vertices(), 5);
  std::vector<VertexId> tips_b;
  for (VertexId t : star.tips) tips_b.push_back(perm[t]);
  tips_b[2] = perm[star.tips[4]];  // match 2 now points at the tip of arm 4: wrong
  const Prepared a = Prepare(star.mesh, star.tips);
  const Prepared b = Prepare(Permuted(star.mesh, perm), tips_b);
  DenseMapOptions o = ZoomOut(DenseInit::kGeodesic, 10);
  o.max_distortion = 0.05;
  absl::StatusOr<DenseMap> map = ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, o);
  ASSERT_TRUE(map.ok()) << map.status();
  EXPECT_EQ(map->rejected, std::vector<int>{2});
  int wrong = 0;
  for (size_t v = 0; v < perm.size(); ++v) wrong += map->target[v] != perm[v];
  EXPECT_EQ(wrong, 0);
  // Without rejection the wrong match drags arm 2 onto arm 4.
  o.max_distortion = 0;
  map = ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, o);
  ASSERT_TRUE(map.ok());
  EXPECT_TRUE(map->rejected.empty());
  EXPECT_NE(map->target[star.tips[2]], perm[star.tips[2]]);
}

// s_ij on the unit sphere, points at the north pole and on the equator at +x: at +y the way
// to the pole is +z and the way to +x is +x, so s = y . (z x x) = +1; at -y, -1; on the great
// circle through both points the two ways are opposite, s = 0.
TEST(DenseOrientationTest, AnalyticOnTheSphere) {
  const Mesh sphere = MakeIcosphere(4);
  auto nearest = [&](const Eigen::RowVector3d& u) {
    Eigen::Index v;
    (sphere.vertices * u.transpose()).maxCoeff(&v);
    return static_cast<VertexId>(v);
  };
  const std::vector<VertexId> points = {nearest({0, 0, 1}), nearest({1, 0, 0})};
  const Prepared p = Prepare(sphere, points, 4);
  const Eigen::MatrixXd s = PairOrientationFields(*p.data, p.distances);
  ASSERT_EQ(s.rows(), sphere.num_vertices());
  ASSERT_EQ(s.cols(), 1);
  EXPECT_LE(s.cwiseAbs().maxCoeff(), 1.0 + 1e-12);
  EXPECT_GT(s(nearest({0, 1, 0}), 0), 0.95);
  EXPECT_LT(s(nearest({0, -1, 0}), 0), -0.95);
  EXPECT_LT(std::abs(s(nearest(Eigen::RowVector3d(-1, 0, -1).normalized()), 0)), 0.1);
  // Inside out (the faces rewound): the normals, and so every sign, turn round.
  Mesh inside_out = sphere;
  inside_out.faces.col(1).swap(inside_out.faces.col(2));
  const Prepared q = Prepare(inside_out, points, 4);
  EXPECT_LT((s + PairOrientationFields(*q.data, q.distances)).cwiseAbs().maxCoeff(), 1e-9);
  // The mirror image (y -> -y, rewound to face outwards), the points moved with it: every
  // sign turns round.
  Mesh mirror = inside_out;
  mirror.vertices.col(1) *= -1;
  const Prepared r = Prepare(mirror, points, 4);
  EXPECT_LT((s + PairOrientationFields(*r.data, r.distances)).cwiseAbs().maxCoeff(), 1e-9);
}

// The mirror image (x -> -x, faces rewound to face outwards) is an isometry that reverses the
// orientation: the map onto it is the reflection, with the turn of the tips reversed, whether
// the triples or the first map decide it.
TEST(DenseMapTest, AMirrorImageIsMappedWithItsTurnReversed) {
  const StarShape star = MakeStar(ArmDirections(), kArmLengths, 0.5, 4);
  Mesh mirror = star.mesh;
  mirror.vertices.col(0) *= -1;
  mirror.faces.col(1).swap(mirror.faces.col(2));
  const std::vector<int> perm = RandomPermutation(star.mesh.num_vertices(), 13);
  std::vector<VertexId> tips_b;
  for (VertexId t : star.tips) tips_b.push_back(perm[t]);
  const Prepared a = Prepare(star.mesh, star.tips);
  const Prepared b = Prepare(Permuted(mirror, perm), tips_b);
  const Prepared c = Prepare(Permuted(star.mesh, perm), tips_b);
  DenseMapOptions first_map;
  first_map.triple_orientation_threshold = 1;
  for (const DenseMapOptions& options : {DenseMapOptions(), first_map}) {
    SCOPED_TRACE(options.triple_orientation_threshold < 1 ? "triples" : "first map");
    absl::StatusOr<DenseMap> map =
        ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, options);
    ASSERT_TRUE(map.ok()) << map.status();
    EXPECT_EQ(map->orientation, -1);
    int wrong = 0;
    for (size_t v = 0; v < perm.size(); ++v) wrong += map->target[v] != perm[v];
    EXPECT_EQ(wrong, 0) << "of " << perm.size() << " vertices";
    map = ComputeDenseMap(a.view(), c.view(), star.tips, tips_b, {}, options);
    ASSERT_TRUE(map.ok()) << map.status();
    EXPECT_EQ(map->orientation, 1) << "the unmirrored copy";
  }
}

// A star whose arms lie in one plane is its own mirror image through that plane: a vertex
// above it and its mirror image below are at the same distances from the tips. Matched onto
// the same star on another mesh, the distances alone send parts of the upper half to the lower
// half, and parts not. With the orientation columns the map is one of the two isometries that
// fix the tips, the same one everywhere.
TEST(DenseMapTest, OrientationKeepsAFlatStarsTwoSidesApart) {
  const std::vector<Eigen::Vector3d> flat = {{1, 0.1, 0}, {-0.2, 1, 0}, {-1, -0.3, 0},
                                             {0.3, -1, 0}, {0.8, -0.7, 0}};
  const std::vector<double> lengths = {1.4, 0.9, 1.2, 0.7, 1.0};
  const StarShape star = MakeStar(flat, lengths, 0.5, 4);
  // The copy: the star built around rotated arm directions and rotated back, so that its
  // vertices sit elsewhere on the surface; then re-indexed.
  const Eigen::Matrix3d lattice =
      Eigen::AngleAxisd(0.37, Eigen::Vector3d(0.2, 0.9, 0.4).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> rotated;
  for (const auto& d : flat) rotated.push_back(lattice * d);
  StarShape copy = MakeStar(rotated, lengths, 0.5, 4);
  copy.mesh.vertices = copy.mesh.vertices * lattice;  // rows times lattice = lattice^T applied
  const std::vector<int> perm = RandomPermutation(copy.mesh.num_vertices(), 3);
  std::vector<int> inverse(perm.size());
  for (size_t v = 0; v < perm.size(); ++v) inverse[perm[v]] = static_cast<int>(v);
  std::vector<VertexId> tips_b;
  for (VertexId t : copy.tips) tips_b.push_back(perm[t]);
  const Prepared a = Prepare(star.mesh, star.tips);
  const Prepared b = Prepare(Permuted(copy.mesh, perm), tips_b);
  // Of the vertices well off the plane, those sent to the same side and to the other side.
  auto sides = [&](const DenseMap& map) {
    std::pair<int, int> same_other = {0, 0};
    for (int v = 0; v < star.mesh.num_vertices(); ++v) {
      const double z = star.mesh.vertices(v, 2);
      const double image_z = copy.mesh.vertices(inverse[map.target[v]], 2);
      if (std::abs(z) < 0.1 || std::abs(image_z) < 0.02) continue;
      (z * image_z > 0 ? same_other.first : same_other.second) += 1;
    }
    return same_other;
  };
  DenseMapOptions o = Geodesic();
  absl::StatusOr<DenseMap> map = ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, o);
  ASSERT_TRUE(map.ok()) << map.status();
  const auto [same, other] = sides(*map);
  EXPECT_EQ(map->orientation, 0);
  EXPECT_GT(std::min(same, other), (same + other) / 10) << "the distances alone mix the sides";
  DenseMapOptions oriented = Geodesic();
  oriented.orientation_weight = 1;
  for (const DenseMapOptions& options : {oriented, DenseMapOptions()}) {
    map = ComputeDenseMap(a.view(), b.view(), star.tips, tips_b, {}, options);
    ASSERT_TRUE(map.ok()) << map.status();
    const auto [same_o, other_o] = sides(*map);
    SCOPED_TRACE(options.k_end == 0 ? "geodesic coordinates" : "ZoomOut");
    EXPECT_LT(std::min(same_o, other_o), (same_o + other_o) / 100) << same_o << " / " << other_o;
    // The identity keeps the turn of the tips; the mirror image reverses it.
    EXPECT_EQ(map->orientation, same_o > other_o ? 1 : -1);
  }
}

// The unit sphere's Laplace-Beltrami eigenvalues are l(l + 1) with multiplicity 2l + 1: 0 | 2 x 3
// | 6 x 5 | 12 x 7 | 20 x 9, so the cuts between clusters, after 4, 9 and 16 eigenpairs, have
// ratios 3, 2 and 5/3, and every cut inside a cluster about 1 (the icosphere's splitting).
TEST(DenseMapTest, ZoomOutStartsAtTheLargestEigenvalueGapOfItsWindow) {
  const Mesh sphere = MakeIcosphere(3);
  const std::vector<VertexId> points = {0, 5, 17, 100};
  const Prepared a = Prepare(sphere, points, 20);
  auto start = [&](int k_start, int k_start_max, bool eigenvalues = true, int k_end = 18) {
    DenseMapOptions o = ZoomOut(DenseInit::kGeodesic, 1);
    o.k_start = k_start;
    o.k_start_max = k_start_max;
    o.k_end = k_end;
    o.samples = 200;
    DenseMapMesh view = a.view();
    if (!eigenvalues) view.eigenvalues = nullptr;
    absl::StatusOr<DenseMap> map = ComputeDenseMap(view, view, points, points, {}, o);
    EXPECT_TRUE(map.ok()) << map.status();
    return map.ok() ? map->k_start : -1;
  };
  EXPECT_EQ(start(2, 12), 4);
  EXPECT_EQ(start(5, 12), 9);
  EXPECT_EQ(start(10, 18), 16);
  EXPECT_EQ(start(5, 0), 5) << "k_start_max = 0 is k_start";
  EXPECT_EQ(start(12, 10), 12) << "a window ending before k_start is k_start";
  EXPECT_EQ(start(10, 40), 16);
  const int clamped = start(10, 40, true, 12);
  EXPECT_GE(clamped, 10);
  EXPECT_LE(clamped, 12) << "the window ends at k_end, before the cut after 16";
  EXPECT_EQ(start(5, 12, false), 5) << "without eigenvalues, k_start";
}

TEST(DenseMapTest, RejectsBadInputNamingIt) {
  const StarShape star = MakeStar(ArmDirections(), kArmLengths, 0.5, 3);
  const Prepared a = Prepare(star.mesh, star.tips, 12);
  std::vector<VertexId> tips = star.tips;
  auto message = [&](std::vector<VertexId> src, std::vector<VertexId> dst,
                     std::vector<double> conf, DenseMapOptions o) {
    absl::StatusOr<DenseMap> r = ComputeDenseMap(a.view(), a.view(), src, dst, conf, o);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    return std::string(r.status().message());
  };
  DenseMapOptions o = ZoomOut(DenseInit::kGeodesic, 1);
  o.k_end = 12;
  EXPECT_THAT(message({}, {}, {}, o), ::testing::HasSubstr("at least one matched pair"));
  EXPECT_THAT(message(tips, {tips[0]}, {}, o), ::testing::HasSubstr("target_points 1"));
  std::vector<VertexId> bad = tips;
  bad[2] = 1 << 20;
  EXPECT_THAT(message(tips, bad, {}, o), ::testing::HasSubstr("target_points[2]"));
  EXPECT_THAT(message(tips, tips, {1, 1, 1, 1, 1, 2}, o), ::testing::HasSubstr("confidence[5] = 2"));
  DenseMapOptions big = o;
  big.k_end = 40;
  EXPECT_THAT(message(tips, tips, {}, big), ::testing::HasSubstr("k >= k_end = 40"));
  DenseMapOptions window = o;
  window.k_start_max = -1;
  EXPECT_THAT(message(tips, tips, {}, window),
              ::testing::HasSubstr("k_start_max = -1 must be >= 0"));
  DenseMapOptions step = o;
  step.k_step = 0;
  EXPECT_THAT(message(tips, tips, {}, step), ::testing::HasSubstr("k_step = 0"));
  EXPECT_THAT(message({tips[0]}, {tips[0]}, {}, o), ::testing::HasSubstr("#V x m"));
  DenseMapOptions negative = o;
  negative.max_distortion = -1;
  EXPECT_THAT(message(tips, tips, {}, negative), ::testing::HasSubstr("max_distortion = -1"));
  DenseMapOptions unoriented = o;
  unoriented.orientation_weight = -0.5;
  EXPECT_THAT(message(tips, tips, {}, unoriented),
              ::testing::HasSubstr("orientation_weight = -0.5"));
  DenseMapOptions triples = o;
  triples.triple_orientation_threshold = 1.5;
  EXPECT_THAT(message(tips, tips, {}, triples),
              ::testing::HasSubstr("triple_orientation_threshold = 1.5 must be in [0, 1]"));
}

TEST(DenseMapTest, StopsAtTheDeadline) {
  const StarShape star = MakeStar(ArmDirections(), kArmLengths, 0.5, 3);
  const Prepared a = Prepare(star.mesh, star.tips, 12);
  DenseMapOptions o = ZoomOut(DenseInit::kGeodesic, 1);
  o.k_end = 12;
  o.stop.set_deadline(StopCondition::Clock::now() - std::chrono::seconds(1));
  absl::StatusOr<DenseMap> r = ComputeDenseMap(a.view(), a.view(), star.tips, star.tips, {}, o);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace fuzzygeo
