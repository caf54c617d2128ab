// Inputs for scorer and search tests: random intersection configurations and distance matrices,
// and pairs of deformed star meshes whose point sets correspond by construction.
#ifndef FUZZYGEO_TESTS_SEARCH_SEARCH_FIXTURES_H_
#define FUZZYGEO_TESTS_SEARCH_SEARCH_FIXTURES_H_

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/intersection_configuration.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo::testing {

// An IC-like matrix: the Gram matrix of random positive features (symmetric, positive entries).
inline IntersectionConfiguration RandomIc(int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  IntersectionConfiguration ic;
  ic.m = m;
  ic.sigma = 1.0;
  Eigen::MatrixXd g(40, ic.num_pairs());
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = u(rng);
  ic.matrix = g.transpose() * g / 40.0;
  return ic;
}

// Euclidean distances between m random points in the unit cube (a metric).
inline PointSetDistances RandomPointSetDistances(int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd x(m, 3);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = u(rng);
  PointSetDistances d;
  d.points.resize(m);
  std::iota(d.points.begin(), d.points.end(), 0);
  d.pairwise.resize(m, m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) d.pairwise(i, j) = (x.row(i) - x.row(j)).norm();
  }
  return d;
}

// A random injective map of m points into mt.
inline std::vector<int> RandomInjectiveMap(int m, int mt, std::mt19937& rng) {
  std::vector<int> all(mt);
  std::iota(all.begin(), all.end(), 0);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(m);
  return all;
}

// Two stars with the same six arm directions but random arm lengths, built on the same icosphere
// (so vertex v of one corresponds to vertex v of the other). The source point set is m random
// vertices; the target holds the same vertices plus mt - m others, shuffled. `truth` maps each
// source point to its vertex's position in the target list.
struct StarPair {
  IntersectionConfiguration ic_source, ic_target;
  PointSetDistances source, target;
  std::vector<int> truth;
};

inline StarPair MakeStarPair(int m, int mt, unsigned seed, IcOptions ic_options = {}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> len(0.3, 1.5);
  const std::vector<Eigen::Vector3d> dirs = {{1, 0, 0},  {-1, 0.2, 0}, {0, 1, 0},
                                             {0, -1, 0.3}, {0, 0, 1},  {0.2, 0, -1}};
  auto make = [&] {
    std::vector<double> lengths;
    for (size_t i = 0; i < dirs.size(); ++i) lengths.push_back(len(rng));
    return *PrepareMesh(MakeStar(dirs, lengths, 0.5, 3).mesh);
  };
  const std::shared_ptr<const MeshData> a = make(), b = make();
  std::vector<VertexId> all(a->num_vertices());
  std::iota(all.begin(), all.end(), 0);
  std::shuffle(all.begin(), all.end(), rng);
  const std::vector<VertexId> source_ids(all.begin(), all.begin() + m);
  std::vector<VertexId> target_ids(all.begin(), all.begin() + mt);
  std::shuffle(target_ids.begin(), target_ids.end(), rng);
  StarPair p;
  for (VertexId v : source_ids) {
    p.truth.push_back(static_cast<int>(
        std::find(target_ids.begin(), target_ids.end(), v) - target_ids.begin()));
  }
  DistanceOptions d;
  d.method = DistanceMethod::kDijkstra;
  p.source = *ComputePointSetDistances(**CreateDistanceSolver(a, d), source_ids);
  p.target = *ComputePointSetDistances(**CreateDistanceSolver(b, d), target_ids);
  p.ic_source = *ComputeIntersectionConfiguration(*a, p.source, ic_options);
  p.ic_target = *ComputeIntersectionConfiguration(*b, p.target, ic_options);
  return p;
}

}  // namespace fuzzygeo::testing

#endif  // FUZZYGEO_TESTS_SEARCH_SEARCH_FIXTURES_H_
