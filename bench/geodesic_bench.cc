// Geodesic distance benchmark: factorisation and per-source cost of Dijkstra and the heat
// method (CHOLMOD and Eigen LDLT, batches of 1, 8, 32 sources), with accuracy against the
// exact great-circle distance on icospheres. Everything runs in one process, single-threaded,
// so the ratio columns can be trusted on a noisy machine.
//
// A second table sets CHOLMOD's two kinds of factorisation side by side by mesh size (time and
// bytes of the heat solver's factors, per-source solve cost): what the kCholmod backend's size
// rule (core/util/sparse_cholesky.h) rests on.
//
//   geodesic_bench [--quick] [--kinds]   (--quick: fewer repetitions and no 40k sphere;
//                                         --kinds: only the second table)
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/geodesic/dijkstra.h"
#include "core/geodesic/heat_method.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::bench {
namespace {

struct Case {
  std::string name;
  std::shared_ptr<const MeshData> data;
  bool sphere = false;  // unit radius: exact distances are known
};

double SphereError(const MeshData& data, const Eigen::MatrixXd& d,
                   const std::vector<VertexId>& sources) {
  double sum = 0;
  long n = 0;
  for (size_t j = 0; j < sources.size(); ++j) {
    const Eigen::Vector3d s = data.mesh.vertices.row(sources[j]).normalized();
    for (int v = 0; v < data.num_vertices(); ++v) {
      if (v == sources[j]) continue;
      const Eigen::Vector3d p = data.mesh.vertices.row(v).normalized();
      const double exact = std::atan2(s.cross(p).norm(), s.dot(p));
      sum += std::abs(d(v, j) - exact) / exact;
      ++n;
    }
  }
  return sum / n;
}

std::vector<VertexId> Sources(int n, int count) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<VertexId> s(count);
  for (auto& v : s) v = pick(rng);
  return s;
}

std::string Ms(double seconds) { return absl::StrFormat("%.2f", seconds * 1e3); }

// CHOLMOD's simplicial and supernodal factorisations of the heat solver's systems, by size.
void PrintCholmodKinds(const std::vector<Case>& cases, int repeats) {
  std::printf("\n## CHOLMOD's two kinds by size: the heat solver's factors (M + tL, L + eps M), "
              "single thread, median of %d\n\n", repeats);
  Table table({"mesh", "#V", "kind", "factor ms", "factors MB", "b=32 ms/src",
               "simplicial / supernodal: factor", "bytes", "b=32", "cholmod picks"});
  for (const Case& c : cases) {
    const std::vector<VertexId> sources = Sources(c.data->num_vertices(), 32);
    double factor[2], bytes[2], solve[2];
    const CholeskyBackend kinds[2] = {CholeskyBackend::kCholmodSimplicial,
                                      CholeskyBackend::kCholmodSupernodal};
    for (int k = 0; k < 2; ++k) {
      DistanceOptions o;
      o.heat_backend = kinds[k];
      std::shared_ptr<const HeatDistanceSolver> heat;
      factor[k] = MedianSeconds([&] { heat = *HeatDistanceSolver::Create(c.data, o); }, repeats);
      bytes[k] = static_cast<double>(heat->MemoryBytes());
      solve[k] = MedianSeconds([&] { (void)heat->Distances(sources); }, repeats) / 32;
    }
    const bool picks_simplicial = c.data->num_vertices() <= kCholmodSimplicialMaxRows;
    for (int k = 0; k < 2; ++k) {
      const bool last = k == 1;
      table.AddRow({c.name, std::to_string(c.data->num_vertices()),
                    std::string(CholeskyBackendName(kinds[k])), Ms(factor[k]),
                    absl::StrFormat("%.2f", bytes[k] / 1e6), Ms(solve[k]),
                    last ? absl::StrFormat("%.2fx", factor[0] / factor[1]) : "",
                    last ? absl::StrFormat("%.2fx", bytes[0] / bytes[1]) : "",
                    last ? absl::StrFormat("%.2fx", solve[0] / solve[1]) : "",
                    last ? (picks_simplicial ? "simplicial" : "CHOLMOD's rule") : ""});
    }
  }
  table.Print();
}

}  // namespace

int Main(int argc, char** argv) {
  bool quick = false, kinds_only = false;
  for (int i = 1; i < argc; ++i) {
    quick |= std::strcmp(argv[i], "--quick") == 0;
    kinds_only |= std::strcmp(argv[i], "--kinds") == 0;
  }
  const int repeats = quick ? 3 : 7;
  std::vector<Case> cases;
  cases.push_back({"icosphere-5", *PrepareMesh(MakeIcosphere(5)), true});
  if (!quick) cases.push_back({"icosphere-6", *PrepareMesh(MakeIcosphere(6)), true});
  const std::string shrec = DataRoot() + "/shrec07/meshes/281.off";
  if (FileExists(shrec)) {
    absl::StatusOr<Mesh> m = ReadMeshFromFile(shrec);
    if (m.ok()) cases.push_back({"shrec07-281 (armadillo)", *PrepareMesh(*std::move(m)), false});
  } else {
    std::printf("note: %s not found, SHREC'07 row skipped\n", shrec.c_str());
  }
  std::vector<Case> by_size = {{"icosphere-3", *PrepareMesh(MakeIcosphere(3)), true},
                               {"icosphere-4", *PrepareMesh(MakeIcosphere(4)), true},
                               {"grid 60 x 60", *PrepareMesh(MakeGrid(60, 60, 1.0, 1.0)), false},
                               {"grid 90 x 90", *PrepareMesh(MakeGrid(90, 90, 1.0, 1.0)), false}};
  by_size.insert(by_size.end(), cases.begin(), cases.end());
  std::stable_sort(by_size.begin(), by_size.end(), [](const Case& a, const Case& b) {
    return a.data->num_vertices() < b.data->num_vertices();
  });
  if (kinds_only) {
    PrintCholmodKinds(by_size, repeats);
    return 0;
  }

  std::printf("## Per-source distance cost (ms), single thread, median of %d\n\n", repeats);
  Table table({"mesh", "#V", "dijkstra/src", "backend", "factor", "heat b=1/src", "heat b=8/src",
               "heat b=32/src", "b=32 vs dijkstra", "err dijkstra", "err heat"});
  for (const Case& c : cases) {
    const int nv = c.data->num_vertices();
    const std::vector<VertexId> sources = Sources(nv, 32);
    auto dijkstra = *DijkstraDistanceSolver::Create(c.data);
    Eigen::VectorXd scratch(nv);
    const double t_dijkstra =
        MedianSeconds([&] { for (VertexId s : sources) dijkstra->SingleSource(s, scratch); },
                      repeats) /
        sources.size();
    const Eigen::MatrixXd d_dijkstra = *dijkstra->Distances(sources);
    for (CholeskyBackend backend : {CholeskyBackend::kCholmod, CholeskyBackend::kEigenLdlt}) {
      DistanceOptions o;
      o.heat_backend = backend;
      std::shared_ptr<const HeatDistanceSolver> heat;
      const double t_factor = MedianSeconds(
          [&] { heat = *HeatDistanceSolver::Create(c.data, o); }, quick ? 1 : 3, false);
      std::vector<double> per_source;
      for (int batch : {1, 8, 32}) {
        const std::vector<VertexId> sub(sources.begin(), sources.begin() + batch);
        per_source.push_back(MedianSeconds([&] { (void)heat->Distances(sub); }, repeats) / batch);
      }
      const Eigen::MatrixXd d_heat = *heat->Distances(sources);
      std::string err_d = "n/a", err_h;
      if (c.sphere) {
        err_d = absl::StrFormat("%.2f%%", 100 * SphereError(*c.data, d_dijkstra, sources));
        err_h = absl::StrFormat("%.2f%%", 100 * SphereError(*c.data, d_heat, sources));
      } else {
        // No exact distance: report the mean relative difference to Dijkstra.
        double diff = 0;
        long n = 0;
        for (int j = 0; j < d_heat.cols(); ++j) {
          for (int v = 0; v < nv; ++v) {
            if (d_dijkstra(v, j) > 0) {
              diff += std::abs(d_heat(v, j) - d_dijkstra(v, j)) / d_dijkstra(v, j);
              ++n;
            }
          }
        }
        err_h = absl::StrFormat("%.2f%% vs dijkstra", 100 * diff / n);
      }
      table.AddRow({c.name, std::to_string(nv), Ms(t_dijkstra),
                    std::string(CholeskyBackendName(backend)), Ms(t_factor), Ms(per_source[0]),
                    Ms(per_source[1]), Ms(per_source[2]),
                    absl::StrFormat("%.2fx", per_source[2] / t_dijkstra), err_d, err_h});
    }
  }
  table.Print();

  std::printf("\n## Heat method time step t = c * h^2 on icosphere-5: mean relative error\n\n");
  Table steps({"c", "mean relative error", "max relative error (d > 0.1)"});
  const Case& sphere = cases.front();
  const std::vector<VertexId> sources = Sources(sphere.data->num_vertices(), 8);
  for (double c : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0}) {
    DistanceOptions o;
    o.heat_time_factor = c;
    auto heat = *HeatDistanceSolver::Create(sphere.data, o);
    const Eigen::MatrixXd d = *heat->Distances(sources);
    double worst = 0;
    for (size_t j = 0; j < sources.size(); ++j) {
      const Eigen::Vector3d s = sphere.data->mesh.vertices.row(sources[j]).normalized();
      for (int v = 0; v < sphere.data->num_vertices(); ++v) {
        const Eigen::Vector3d p = sphere.data->mesh.vertices.row(v).normalized();
        const double exact = std::atan2(s.cross(p).norm(), s.dot(p));
        if (exact > 0.1) worst = std::max(worst, std::abs(d(v, j) - exact) / exact);
      }
    }
    steps.AddRow({absl::StrFormat("%g", c),
                  absl::StrFormat("%.3f%%", 100 * SphereError(*sphere.data, d, sources)),
                  absl::StrFormat("%.2f%%", 100 * worst)});
  }
  steps.Print();
  PrintCholmodKinds(by_size, repeats);
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
