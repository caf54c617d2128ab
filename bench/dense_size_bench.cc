// Cost of the dense map against mesh size (issue 13b): two SHREC'07 Armadillos (~25k vertices)
// and the same pair subdivided (1 -> 4 midpoint split, geometry unchanged) to ~100k and ~400k
// vertices. Per stage: wall time and peak resident memory (the process's VmHWM, reset before
// each stage through /proc/self/clear_refs), and the accuracy of the result at full resolution
// (BIM protocol on every landmark, with the flip; heat-method ground truth on the full mesh).
//
// Three routes: `direct` (spectrum, distances and dense map on the full meshes; only up to
// --direct_max vertices), `proxy` (everything on a decimated proxy of --proxy vertices, the
// map lifted back, core/match/dense_proxy.h), and `MatchDense` (the same proxy route through
// core/match/dense_match.h, the API the MatchShapes RPC calls). The sparse input is the
// armadillo-beam manifest's ten ground-truth points, so the table isolates the dense stage
// (features and search are the sparse stage's). The baseline for ratios is one Dijkstra pass from
// one source on the same full mesh, in the same process.
//
//   dense_size_bench [--pair=281,282] [--levels=0,1,2] [--proxy=3000] [--k=30]
//   [--direct_max=110000]
//
// Timing matters: run it under the build lock.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/eval/benchmark_error.h"
#include "core/eval/dense_benchmark.h"
#include "core/eval/landmarks.h"
#include "core/eval/manifest.h"
#include "core/geodesic/dijkstra.h"
#include "core/geodesic/distance_solver.h"
#include "core/match/dense_map.h"
#include "core/match/dense_match.h"
#include "core/match/dense_proxy.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo::bench {
namespace {

using Clock = std::chrono::steady_clock;

// One stage: its time and the peak memory while it ran (the process's whole footprint).
struct Stage {
  std::string name;
  double seconds = 0;
  double peak_mb = 0;
};
template <typename F>
auto Run(std::vector<Stage>* stages, const std::string& name, F&& f) {
  ResetPeakMemory();
  const auto start = Clock::now();
  auto result = f();
  stages->push_back({name, std::chrono::duration<double>(Clock::now() - start).count(),
                     ReadProcessMemory().peak_mb});
  return result;
}

struct Args {
  std::pair<int, int> pair = {281, 282};
  std::vector<int> levels = {0, 1, 2};
  int proxy = 3000;
  int k = 30;
  int direct_max = 110000;
};

struct Side {
  std::shared_ptr<const MeshData> full;
  std::vector<VertexId> landmarks;  // every .vts row
  std::vector<VertexId> points;     // the manifest's points
};

}  // namespace

int Main(int argc, char** argv) {
  Args args;
  if (!ParseFlags(argc, argv,
                  {{"--pair", IntPairFlag(&args.pair)},
                   {"--levels", IntListFlag(&args.levels)},
                   {"--proxy", IntFlag(&args.proxy)},
                   {"--k", IntFlag(&args.k)},
                   {"--direct_max", IntFlag(&args.direct_max)}},
                  "see the header of dense_size_bench.cc")) {
    return 2;
  }
  const std::string shrec = DataRoot() + "/shrec07";
  const Manifest manifest =
      OrExit(LoadManifest(shrec + "/manifests/armadillo-beam.json"), "manifest");
  const std::vector<int> flip =
      OrExit(ReadSymmetryFlip(shrec + "/gt/15.sym.info", 28), "symmetry");
  Mesh base[2];
  std::vector<VertexId> base_landmarks[2];
  const int ids[2] = {args.pair.first, args.pair.second};
  for (int s = 0; s < 2; ++s) {
    base[s] = OrExit(ReadMeshFromFile(manifest.MeshPath(shrec, ids[s])), "mesh");
    base_landmarks[s] =
        OrExit(ReadLandmarkVertexIds(manifest.LandmarksPath(shrec, ids[s])), "landmarks");
  }
  DenseMapOptions dense;
  dense.k_end = args.k;
  dense.samples = 500;
  std::printf("Armadillo %d -> %d, dense: ZoomOut 10..%d, %d samples, w %g; proxy %d vertices\n\n",
              ids[0], ids[1], args.k, dense.samples, dense.geodesic_weight, args.proxy);

  Table table({"vertices (A / B)", "route", "stage", "seconds", "peak MB", "x Dijkstra"});
  Table accuracy({"vertices (A / B)", "route", "all landmarks within 0.05 / 0.10 / 0.25 (flip)",
                  "dense stage s (both meshes' derived data + map)", "x Dijkstra"});
  for (int level : args.levels) {
    Side side[2];
    for (int s = 0; s < 2; ++s) {
      Mesh m = base[s];
      for (int l = 0; l < level; ++l) m = SubdivideMidpoint(m);
      side[s].full = OrExit(PrepareMesh(std::move(m)), "prepare");
      side[s].landmarks = base_landmarks[s];
      for (int r : manifest.points) side[s].points.push_back(base_landmarks[s][r]);
    }
    const std::string size = absl::StrCat(side[0].full->num_vertices(), " / ",
                                          side[1].full->num_vertices());
    // Baseline: one single-source Dijkstra on A's full mesh.
    auto dijkstra = OrExit(DijkstraDistanceSolver::Create(side[0].full), "dijkstra");
    Eigen::VectorXd scratch(side[0].full->num_vertices());
    const double baseline =
        MedianSeconds([&] { dijkstra->SingleSource(side[0].points[0], scratch); }, 3);
    dijkstra.reset();
    // Ground truth: heat distances from every landmark on B's full mesh.
    BenchmarkMesh truth_a, truth_b;
    for (int s = 0; s < 2; ++s) {
      BenchmarkMesh& t = s == 0 ? truth_a : truth_b;
      t.landmarks = side[s].landmarks;
      t.surface_area = side[s].full->stats.surface_area;
      auto solver = OrExit(CreateDistanceSolver(side[s].full), "truth solver");
      t.landmark_distances = OrExit(solver->Distances(t.landmarks), "truth distances");
    }
    for (const bool use_proxy : {false, true}) {
      if (!use_proxy && side[0].full->num_vertices() > args.direct_max) continue;
      const std::string route = use_proxy ? "proxy" : "direct";
      std::vector<Stage> stages;
      MeshProxy proxy[2];
      std::shared_ptr<const MeshData> data[2];
      std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum[2];
      Eigen::MatrixXd fields[2];
      std::vector<VertexId> points[2];
      for (int s = 0; s < 2; ++s) {
        const std::string who = s == 0 ? "A: " : "B: ";
        if (use_proxy) {
          ProxyOptions po;
          po.target_vertices = args.proxy;
          proxy[s] = Run(&stages, who + "proxy (Voronoi dual)",
                         [&] { return OrExit(MakeMeshProxy(*side[s].full, po), "proxy"); });
          data[s] = Run(&stages, who + "proxy mesh data",
                        [&] { return OrExit(PrepareMesh(proxy[s].mesh), "proxy data"); });
          for (VertexId v : side[s].points) points[s].push_back(proxy[s].from_full[v]);
        } else {
          proxy[s].identity = true;
          data[s] = side[s].full;
          points[s] = side[s].points;
        }
        SpectrumOptions so;
        so.num_eigenpairs = args.k;
        spectrum[s] = Run(&stages, who + absl::StrCat("spectrum k = ", args.k), [&] {
          return OrExit(LaplaceBeltramiSpectrum::Compute(data[s], so), "spectrum");
        });
        fields[s] = Run(&stages, who + "heat distances from the matched points", [&] {
          auto solver = OrExit(CreateDistanceSolver(data[s]), "solver");
          return OrExit(solver->Distances(points[s]), "distances");
        });
      }
      DenseMapMesh ma{data[0].get(), &spectrum[0]->eigenvectors(), &fields[0],
                      &spectrum[0]->eigenvalues()};
      DenseMapMesh mb{data[1].get(), &spectrum[1]->eigenvectors(), &fields[1],
                      &spectrum[1]->eigenvalues()};
      DenseMap map = Run(&stages, "dense map", [&] {
        return OrExit(ComputeDenseMap(ma, mb, points[0], points[1], {}, dense), "dense map");
      });
      std::vector<VertexId> full_map = map.target;
      if (use_proxy) {
        full_map = Run(&stages, "lift to full resolution", [&] {
          return OrExit(LiftDenseMap(proxy[0], proxy[1], map.target), "lift");
        });
      }
      double total = 0;
      for (const Stage& st : stages) {
        total += st.seconds;
        table.AddRow({size, route, st.name, absl::StrFormat("%.3f", st.seconds),
                      absl::StrFormat("%.0f", st.peak_mb),
                      absl::StrFormat("%.1f", st.seconds / baseline)});
      }
      PairCorrespondence corr{full_map, side[0].points, side[1].points};
      const PairScore score = OrExit(ScorePair(manifest, flip, truth_a, truth_b, corr), "score");
      const std::vector<double> f = FractionWithin(score.landmarks_symmetric, kDenseThresholds);
      accuracy.AddRow({size, route, absl::StrFormat("%.3f / %.3f / %.3f", f[0], f[1], f[2]),
                       absl::StrFormat("%.3f", total), absl::StrFormat("%.1f", total / baseline)});
    }
    {
      // The API the MatchShapes RPC calls (core/match/dense_match.h): the same proxy route in
      // two calls per mesh and one per pair.
      std::vector<Stage> stages;
      DenseMatchMeshOptions po;
      po.proxy.target_vertices = args.proxy;
      po.eigenpairs = args.k;
      std::shared_ptr<const DenseMatchMesh> prepared[2];
      for (int s = 0; s < 2; ++s) {
        prepared[s] =
            Run(&stages, (s == 0 ? "A: " : "B: ") + std::string("PrepareDenseMatchMesh"),
                [&] { return OrExit(PrepareDenseMatchMesh(side[s].full, po), "prepare"); });
      }
      DenseMap map = Run(&stages, "MatchDense", [&] {
        return OrExit(
            MatchDense(*prepared[0], *prepared[1], side[0].points, side[1].points, {}, dense),
            "MatchDense");
      });
      double total = 0;
      for (const Stage& st : stages) {
        total += st.seconds;
        table.AddRow({size, "MatchDense", st.name, absl::StrFormat("%.3f", st.seconds),
                      absl::StrFormat("%.0f", st.peak_mb),
                      absl::StrFormat("%.1f", st.seconds / baseline)});
      }
      PairCorrespondence corr{map.target, side[0].points, side[1].points};
      const PairScore score = OrExit(ScorePair(manifest, flip, truth_a, truth_b, corr), "score");
      const std::vector<double> f = FractionWithin(score.landmarks_symmetric, kDenseThresholds);
      accuracy.AddRow({size, "MatchDense", absl::StrFormat("%.3f / %.3f / %.3f", f[0], f[1], f[2]),
                       absl::StrFormat("%.3f", total), absl::StrFormat("%.1f", total / baseline)});
    }
    std::printf("%s: Dijkstra baseline %.4f s\n", size.c_str(), baseline);
  }
  std::printf("\n");
  table.Print();
  std::printf("\n");
  accuracy.Print();
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
