#include "core/features/persistence.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <vector>

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Graph {
  std::vector<int32_t> offsets, neighbors;
};

Graph FromEdges(int n, const std::vector<std::pair<int, int>>& edges) {
  std::vector<std::vector<int>> adj(n);
  for (auto [a, b] : edges) {
    adj[a].push_back(b);
    adj[b].push_back(a);
  }
  Graph g;
  g.offsets.push_back(0);
  for (const auto& list : adj) {
    for (int u : list) g.neighbors.push_back(u);
    g.offsets.push_back(static_cast<int32_t>(g.neighbors.size()));
  }
  return g;
}

// Reference straight from the definition, without union-find: a local maximum m (in the
// filtration's total order) dies at the first filtration step whose superlevel set connects
// it to a vertex that entered before it; that step's vertex is the saddle.
std::map<int, PersistentMaximum> BruteForce(const Eigen::VectorXd& f, const Graph& g) {
  const int n = static_cast<int>(f.size());
  std::vector<int> order;
  for (int v = 0; v < n; ++v) {
    if (f[v] != -kInf) order.push_back(v);
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return f[a] != f[b] ? f[a] > f[b] : a < b; });
  std::vector<int> rank(n, n);
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
  std::map<int, PersistentMaximum> out;
  for (int m : order) {
    bool is_max = true;
    for (int e = g.offsets[m]; e < g.offsets[m + 1]; ++e) is_max &= rank[g.neighbors[e]] > rank[m];
    if (!is_max) continue;
    PersistentMaximum p{m, f[m], kInf, -1};
    for (size_t i = rank[m] + 1; i < order.size() && p.saddle < 0; ++i) {
      // Flood m's component of {rank <= i}.
      std::vector<bool> seen(n, false);
      std::vector<int> stack = {m};
      seen[m] = true;
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        if (rank[v] < rank[m]) {
          p.saddle = order[i];
          p.persistence = f[m] - f[order[i]];
          break;
        }
        for (int e = g.offsets[v]; e < g.offsets[v + 1]; ++e) {
          const int u = g.neighbors[e];
          if (!seen[u] && rank[u] <= static_cast<int>(i)) {
            seen[u] = true;
            stack.push_back(u);
          }
        }
      }
    }
    out[m] = p;
  }
  return out;
}

TEST(PersistenceTest, PathWithTwoPeaks) {
  // 0 - 1 - 2 - 3 - 4 with values 1 5 2 4 0: peaks 1 (global) and 3, which dies at 2.
  Eigen::VectorXd f(5);
  f << 1, 5, 2, 4, 0;
  const Graph g = FromEdges(5, {{0, 1}, {1, 2}, {2, 3}, {3, 4}});
  absl::StatusOr<std::vector<PersistentMaximum>> m = PersistentMaxima(f, g.offsets, g.neighbors);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0].vertex, 1);
  EXPECT_EQ((*m)[0].persistence, kInf);
  EXPECT_EQ((*m)[0].saddle, -1);
  EXPECT_EQ((*m)[1].vertex, 3);
  EXPECT_EQ((*m)[1].value, 4);
  EXPECT_EQ((*m)[1].persistence, 2);
  EXPECT_EQ((*m)[1].saddle, 2);
}

TEST(PersistenceTest, PlateauIsOneMaximumAndEveryComponentKeepsAnInfiniteOne) {
  // A plateau 0 - 1 (both 3) is one maximum (vertex 0 enters first); 2 - 3 is a second
  // component, whose maximum also never dies.
  Eigen::VectorXd f(5);
  f << 3, 3, 1, 2, 0;
  const Graph g = FromEdges(5, {{0, 1}, {1, 4}, {2, 3}});
  auto m = PersistentMaxima(f, g.offsets, g.neighbors);
  ASSERT_TRUE(m.ok());
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[0].vertex, 0);
  EXPECT_EQ((*m)[1].vertex, 3);
  EXPECT_EQ((*m)[1].persistence, kInf);
}

TEST(PersistenceTest, AgreesWithBruteForceOnRandomGraphs) {
  std::mt19937 rng(20100701);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 30);
    const double p = std::uniform_real_distribution<double>(0.02, 0.4)(rng);
    std::vector<std::pair<int, int>> edges;
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        if (std::uniform_real_distribution<double>(0, 1)(rng) < p) edges.emplace_back(a, b);
      }
    }
    const Graph g = FromEdges(n, edges);
    Eigen::VectorXd f(n);
    const bool ties = trial % 2 == 0;  // half the trials draw from 6 values: many ties
    for (int v = 0; v < n; ++v) {
      f[v] = ties ? static_cast<double>(rng() % 6) : std::normal_distribution<double>()(rng);
      if (rng() % 15 == 0) f[v] = -kInf;  // excluded from the filtration
    }
    auto got = PersistentMaxima(f, g.offsets, g.neighbors);
    ASSERT_TRUE(got.ok()) << got.status();
    const std::map<int, PersistentMaximum> want = BruteForce(f, g);
    ASSERT_EQ(got->size(), want.size()) << "trial " << trial;
    for (size_t i = 0; i < got->size(); ++i) {
      const PersistentMaximum& a = (*got)[i];
      ASSERT_TRUE(want.count(a.vertex)) << "trial " << trial << " vertex " << a.vertex;
      const PersistentMaximum& b = want.at(a.vertex);
      EXPECT_EQ(a.value, b.value);
      EXPECT_EQ(a.persistence, b.persistence) << "trial " << trial << " vertex " << a.vertex;
      EXPECT_EQ(a.saddle, b.saddle) << "trial " << trial << " vertex " << a.vertex;
      if (i > 0) {
        EXPECT_GE((*got)[i - 1].persistence, a.persistence);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(PersistenceTest, RejectsNanAndMismatchedSizes) {
  const Graph g = FromEdges(3, {{0, 1}, {1, 2}});
  Eigen::VectorXd f(3);
  f << 1, std::nan(""), 0;
  auto m = PersistentMaxima(f, g.offsets, g.neighbors);
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(m.status().message(), HasSubstr("field[1]"));
  f << 1, kInf, 0;
  EXPECT_EQ(PersistentMaxima(f, g.offsets, g.neighbors).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(PersistentMaxima(Eigen::VectorXd::Zero(4), g.offsets, g.neighbors).status().code(),
            absl::StatusCode::kInvalidArgument);
  const std::vector<int32_t> bad_neighbors = {1, 0, 7, 1};
  EXPECT_THAT(
      PersistentMaxima(Eigen::VectorXd::Zero(3), g.offsets, bad_neighbors).status().message(),
      HasSubstr("neighbors[2] = 7"));
}

}  // namespace
}  // namespace fuzzygeo
