#include "core/match/dense_match.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/mesh/generators.h"

namespace fuzzygeo {
namespace {

std::shared_ptr<const MeshData> Data(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

// A star with six arms of different lengths in directions with no symmetry between them, and
// a vertex-permuted copy (copy vertex perm[v] = star vertex v).
struct StarPair {
  StarShape star;
  std::vector<int> perm;
  std::shared_ptr<const MeshData> a, b;
  std::vector<VertexId> tips_b;
};

StarPair MakePair() {
  StarPair p;
  p.star = MakeStar({{1, 0.1, 0}, {-0.2, 1, 0.1}, {0, -0.1, 1}, {-1, -0.3, 0.2}, {0.3, -1, -0.4},
                     {0.1, 0.5, -1}},
                    {1.4, 0.9, 1.2, 0.7, 1.0, 1.6}, 0.5, 4);
  const int n = p.star.mesh.num_vertices();
  p.perm.resize(n);
  std::iota(p.perm.begin(), p.perm.end(), 0);
  std::mt19937 rng(3);
  std::shuffle(p.perm.begin(), p.perm.end(), rng);
  Mesh copy = p.star.mesh;
  for (int v = 0; v < n; ++v) copy.vertices.row(p.perm[v]) = p.star.mesh.vertices.row(v);
  for (int f = 0; f < copy.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) copy.faces(f, c) = p.perm[p.star.mesh.faces(f, c)];
  }
  p.a = Data(p.star.mesh);
  p.b = Data(std::move(copy));
  for (VertexId t : p.star.tips) p.tips_b.push_back(p.perm[t]);
  return p;
}

DenseMatchMeshOptions Options(int proxy_vertices) {
  DenseMatchMeshOptions o;
  o.proxy.target_vertices = proxy_vertices;
  // The star's arms stretch its triangles several times over; on the full mesh the heat method
  // at t = h^2 returns d = 0 over whole regions (dense_map_test.cc). 10 h^2 is smooth on both.
  o.distances.heat_time_factor = 10;
  return o;
}

DenseMapOptions Dense() {
  DenseMapOptions o;
  o.samples = 400;
  return o;
}

TEST(MatchDenseTest, ASmallMeshIsItsOwnProxyAndTheMapIsThePermutation) {
  const StarPair p = MakePair();
  const int n = p.a->num_vertices();
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> a =
      PrepareDenseMatchMesh(p.a, Options(n));
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> b =
      PrepareDenseMatchMesh(p.b, Options(n));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE((*a)->proxy.identity);
  EXPECT_EQ((*a)->data, p.a) << "no second copy of a mesh that is its own proxy";
  // It keeps the full mesh alive, so it counts it.
  EXPECT_GE((*a)->MemoryBytes(), p.a->MemoryBytes() + (*a)->spectrum->MemoryBytes() +
                                     (*a)->solver->MemoryBytes());
  absl::StatusOr<DenseMap> map = MatchDense(**a, **b, p.star.tips, p.tips_b, {}, Dense());
  ASSERT_TRUE(map.ok()) << map.status();
  ASSERT_EQ(map->target.size(), static_cast<size_t>(n));
  int wrong = 0;
  for (int v = 0; v < n; ++v) wrong += map->target[v] != p.perm[v];
  EXPECT_EQ(wrong, 0);
}

// Through ~800-vertex proxies of the 2562-vertex star: every full vertex lands within about a
// proxy edge of its true image (the lifting's resolution), none on another arm.
TEST(MatchDenseTest, ThroughProxiesEveryVertexLandsNearItsImage) {
  const StarPair p = MakePair();
  const int n = p.a->num_vertices();
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> a =
      PrepareDenseMatchMesh(p.a, Options(800));
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> b =
      PrepareDenseMatchMesh(p.b, Options(800));
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  ASSERT_FALSE((*a)->proxy.identity);
  EXPECT_LE((*a)->data->num_vertices(), 800);
  EXPECT_GT((*a)->MemoryBytes(), (*a)->spectrum->MemoryBytes());
  absl::StatusOr<DenseMap> map = MatchDense(**a, **b, p.star.tips, p.tips_b, {}, Dense());
  ASSERT_TRUE(map.ok()) << map.status();
  ASSERT_EQ(map->target.size(), static_cast<size_t>(n));
  ASSERT_EQ(map->confidence.size(), n);
  EXPECT_GT(map->confidence.minCoeff(), 0.0);
  EXPECT_LE(map->confidence.maxCoeff(), 1.0);
  const double unit = std::sqrt(p.a->stats.surface_area);
  const double proxy_edge = (*a)->data->stats.mean_edge_length / unit;
  std::vector<double> errors;
  for (int x = 0; x < n; ++x) {
    // The copy's vertex map[x] sits where the star's vertex inverse(map[x]) does.
    errors.push_back(
        (p.b->mesh.vertices.row(map->target[x]) - p.a->mesh.vertices.row(x)).norm() / unit);
  }
  std::sort(errors.begin(), errors.end());
  const double mean = std::accumulate(errors.begin(), errors.end(), 0.0) / n;
  EXPECT_LT(mean, proxy_edge);
  EXPECT_LT(errors[n * 99 / 100], 3 * proxy_edge);
  EXPECT_LT(errors.back(), 0.15) << "no vertex on the wrong arm (tips are >= 0.3 apart)";
  // The matched tips map onto their matches: a tip's proxy vertex is pinned to the matched
  // proxy vertex, which lifts to a full vertex within one proxy cell of the matched tip.
  for (size_t i = 0; i < p.star.tips.size(); ++i) {
    const VertexId image = map->target[p.star.tips[i]];
    EXPECT_LT((p.b->mesh.vertices.row(image) - p.b->mesh.vertices.row(p.tips_b[i])).norm() / unit,
              2 * proxy_edge);
  }
}

TEST(MatchDenseTest, RejectsBadInputNamingIt) {
  const StarPair p = MakePair();
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> a =
      PrepareDenseMatchMesh(p.a, Options(800));
  ASSERT_TRUE(a.ok());
  auto message = [&](std::vector<VertexId> s, std::vector<VertexId> t) {
    return std::string(MatchDense(**a, **a, s, t, {}, Dense()).status().message());
  };
  EXPECT_THAT(message({0, 1, 2}, {0, 1, 99999}), ::testing::HasSubstr("target_points[2] = 99999"));
  EXPECT_THAT(message({-1, 1, 2}, {0, 1, 2}), ::testing::HasSubstr("source_points[0] = -1"));
  EXPECT_THAT(message({0, 1}, {0, 1, 2}), ::testing::HasSubstr("2 entries"));
  DenseMatchMeshOptions bad = Options(800);
  bad.eigenpairs = 1;
  EXPECT_THAT(std::string(PrepareDenseMatchMesh(p.a, bad).status().message()),
              ::testing::HasSubstr("eigenpairs = 1"));
  bad = Options(3);
  EXPECT_EQ(PrepareDenseMatchMesh(p.a, bad).status().code(), absl::StatusCode::kInvalidArgument);
}

// A prepared proxy keeps no reference to its full mesh (the cache counts the two apart, so an
// evicted full mesh must not live on inside a cached proxy), and still checks full ids.
TEST(MatchDenseTest, APreparedProxyDoesNotKeepTheFullMeshAlive) {
  StarPair p = MakePair();
  const int n = p.a->num_vertices();
  const std::weak_ptr<const MeshData> full = p.a;
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> a =
      PrepareDenseMatchMesh(std::move(p.a), Options(800));
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_FALSE((*a)->proxy.identity);
  EXPECT_TRUE(full.expired()) << "the proxy holds the full mesh";
  EXPECT_EQ((*a)->full_num_vertices, n);
  const absl::Status bad = MatchDense(**a, **a, {0, 1, n}, {0, 1, 2}, {}, Dense()).status();
  EXPECT_THAT(std::string(bad.message()),
              ::testing::HasSubstr(absl::StrCat("source_points[2] = ", n)));
}

// The tips as a sparse correspondence of the star onto its copy: tip i -> tip order[i].
SparseCorrespondence TipMap(const StarPair& p, const std::vector<int>& order, double score,
                            bool reversed) {
  SparseCorrespondence c;
  c.reversed = reversed;
  c.best.score = score;
  for (size_t i = 0; i < order.size(); ++i) {
    c.best.matches.push_back({p.star.tips[i], p.tips_b[order[i]], 0.9});
  }
  return c;
}

// The two directions' best maps: the forward one right, the reverse one with the two longest
// arms (0 and 5) swapped but a better ranking score, the case the dense maps are there for. The
// score rule takes the wrong map; the distortion rule measures both and keeps the right one,
// whose dense map is the copy's permutation.
TEST(MatchDenseTest, BothWaysKeepsTheDirectionWhoseDenseMapIsLessDistorted) {
  const StarPair p = MakePair();
  const int n = p.a->num_vertices();
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> a =
      PrepareDenseMatchMesh(p.a, Options(n));
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> b =
      PrepareDenseMatchMesh(p.b, Options(n));
  ASSERT_TRUE(a.ok() && b.ok());
  auto directions = [&] {
    SparseDirections d;
    d.forward = TipMap(p, {0, 1, 2, 3, 4, 5}, 1.0, false);
    d.reverse = TipMap(p, {5, 1, 2, 3, 4, 0}, 0.5, true);
    return d;
  };
  SparseMatchOptions match;
  match.reverse_distortion_ratio = 0;  // the score rule: 0.5 < 0.85 x 1
  absl::StatusOr<DenseMatch> by_score = MatchDenseBothWays(**a, **b, directions(), match, Dense());
  ASSERT_TRUE(by_score.ok()) << by_score.status();
  EXPECT_TRUE(by_score->sparse.reversed);
  EXPECT_EQ(by_score->forward_distortion, -1) << "the score rule measures no distortion";

  match.reverse_distortion_ratio = 1;
  absl::StatusOr<DenseMatch> by_dense = MatchDenseBothWays(**a, **b, directions(), match, Dense());
  ASSERT_TRUE(by_dense.ok()) << by_dense.status();
  EXPECT_FALSE(by_dense->sparse.reversed);
  EXPECT_LT(by_dense->forward_distortion, 0.5 * by_dense->reverse_distortion);
  EXPECT_EQ(by_dense->dense.distortion, by_dense->forward_distortion);
  int wrong = 0;
  for (int v = 0; v < n; ++v) wrong += by_dense->dense.target[v] != p.perm[v];
  EXPECT_EQ(wrong, 0);

  // A ratio below the two's keeps the forward map too; one above takes the reverse one.
  match.reverse_distortion_ratio =
      2 * by_dense->reverse_distortion / by_dense->forward_distortion;
  absl::StatusOr<DenseMatch> lenient = MatchDenseBothWays(**a, **b, directions(), match, Dense());
  ASSERT_TRUE(lenient.ok()) << lenient.status();
  EXPECT_TRUE(lenient->sparse.reversed);
  EXPECT_EQ(lenient->dense.distortion, lenient->reverse_distortion);

  // Without a reverse result there is nothing to judge: the forward map, no distortion.
  SparseDirections forward_only = directions();
  forward_only.reverse.reset();
  absl::StatusOr<DenseMatch> one = MatchDenseBothWays(**a, **b, forward_only, match, Dense());
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_FALSE(one->sparse.reversed);
  EXPECT_EQ(one->reverse_distortion, -1);
}

TEST(MatchDenseTest, StopsAtTheDeadline) {
  const StarPair p = MakePair();
  absl::StatusOr<std::shared_ptr<const DenseMatchMesh>> a =
      PrepareDenseMatchMesh(p.a, Options(800));
  ASSERT_TRUE(a.ok());
  DenseMapOptions o = Dense();
  o.stop.set_deadline(StopCondition::Clock::now());
  EXPECT_EQ(MatchDense(**a, **a, p.star.tips, p.star.tips, {}, o).status().code(),
            absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace fuzzygeo
