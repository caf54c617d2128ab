// Feature-point benchmark (issue 4): Laplace-Beltrami eigen-solve time for k = 20, 50, 100 on
// ~10k and ~25k vertex meshes with both Cholesky backends, the cost of HKS and persistence,
// end-to-end feature detection, and how much the HKS at the default time depends on k.
// Single-threaded, one process, medians of repeated runs.
//
//   features_bench [--quick]      (--quick: one repetition)
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/features/feature_points.h"
#include "core/features/heat_kernel_signature.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/features/persistence.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::bench {
namespace {

struct Case {
  std::string name;
  std::shared_ptr<const MeshData> data;
};

// Radial noise of 5% of the mean edge length: breaks the icosahedral symmetry, whose exactly
// repeated eigenvalues would make the timings measure deflation passes instead.
Mesh Perturbed(Mesh m, double mean_edge) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.05 * mean_edge, 0.05 * mean_edge);
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Eigen::RowVector3d p = m.vertices.row(v);
    m.vertices.row(v) = p * (1 + u(rng) / p.norm());
  }
  return m;
}

std::string S(double seconds) { return absl::StrFormat("%.3f", seconds); }
std::string Ms(double seconds) { return absl::StrFormat("%.2f", seconds * 1e3); }

}  // namespace

int Main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int repeats = quick ? 1 : 3;
  std::vector<Case> cases;
  {
    auto sphere = *PrepareMesh(MakeIcosphere(5));
    cases.push_back({"icosphere-5 perturbed",
                     *PrepareMesh(Perturbed(MakeIcosphere(5), sphere->stats.mean_edge_length))});
  }
  cases.push_back({"torus 250x100", *PrepareMesh(MakeTorus(1.0, 0.3, 250, 100))});
  const std::string shrec = DataRoot() + "/shrec07/meshes/281.off";
  if (FileExists(shrec)) {
    absl::StatusOr<Mesh> m = ReadMeshFromFile(shrec);
    if (m.ok()) cases.push_back({"shrec07-281 (armadillo)", *PrepareMesh(*std::move(m))});
  } else {
    std::printf("note: %s not found, SHREC'07 row skipped\n", shrec.c_str());
  }

  std::printf("## Eigen-solve (LaplaceBeltramiSpectrum::Compute), seconds, median of %d\n\n",
              repeats);
  Table solve({"mesh", "#V", "backend", "k", "total", "factor", "lanczos", "verify",
               "Lanczos steps", "passes", "max residual"});
  for (const Case& c : cases) {
    for (CholeskyBackend backend : {CholeskyBackend::kCholmod, CholeskyBackend::kEigenLdlt}) {
      for (int k : {20, 50, 100}) {
        SpectrumOptions o;
        o.num_eigenpairs = k;
        o.backend = backend;
        std::shared_ptr<const LaplaceBeltramiSpectrum> s;
        bool failed = false;
        const double total = MedianSeconds(
            [&] {
              auto r = LaplaceBeltramiSpectrum::Compute(c.data, o);
              if (!r.ok()) {
                std::printf("%s k=%d: %s\n", c.name.c_str(), k, r.status().ToString().c_str());
                failed = true;
                return;
              }
              s = *std::move(r);
            },
            repeats, false);
        if (failed) continue;
        const SpectrumStats& st = s->stats();
        solve.AddRow({c.name, std::to_string(c.data->num_vertices()),
                      std::string(CholeskyBackendName(backend)), std::to_string(k), S(total),
                      S(st.factor_seconds), S(st.lanczos_seconds), S(st.verify_seconds),
                      std::to_string(st.operator_applications), std::to_string(st.passes),
                      absl::StrFormat("%.1e", st.max_residual)});
      }
    }
  }
  solve.Print();

  std::printf("\n## Feature detection (default options: m = 8, t = 1 / lambda_2)\n\n");
  Table detect({"mesh", "#V", "k", "spectrum s", "HKS (1 t) ms", "HKS (16 t) ms",
                "persistence ms", "DetectFeaturePoints ms", "spectrum + detect s", "#maxima"});
  for (const Case& c : cases) {
    for (int k : {20, 50}) {
      SpectrumOptions o;
      o.num_eigenpairs = k;
      std::shared_ptr<const LaplaceBeltramiSpectrum> s;
      const double t_spectrum =
          MedianSeconds([&] { s = *LaplaceBeltramiSpectrum::Compute(c.data, o); }, repeats, false);
      const double t = *HksTime(*s);
      Eigen::VectorXd hks;
      const double t_hks = MedianSeconds([&] { hks = *HeatKernelSignature(*s, t); }, 5 * repeats);
      const std::vector<double> times = *LogSpacedHksTimes(*s, 16);
      const double t_hks16 =
          MedianSeconds([&] { (void)*HeatKernelSignature(*s, times); }, 5 * repeats);
      std::vector<PersistentMaximum> maxima;
      const double t_pers =
          MedianSeconds([&] { maxima = *PersistentMaxima(hks, c.data->topology); }, 5 * repeats);
      const double t_detect = MedianSeconds([&] { (void)*DetectFeaturePoints(*s); }, 5 * repeats);
      detect.AddRow({c.name, std::to_string(c.data->num_vertices()), std::to_string(k),
                     S(t_spectrum), Ms(t_hks), Ms(t_hks16), Ms(t_pers), Ms(t_detect),
                     S(t_spectrum + t_detect), std::to_string(maxima.size())});
    }
  }
  detect.Print();

  std::printf("\n## Truncation: HKS at t = 1 / lambda_2 with k eigenpairs vs k = 100\n\n");
  Table trunc({"mesh", "k", "exp(-lambda_k t)", "max |HKS_k - HKS_100| / max HKS_100",
               "same 8 most persistent maxima"});
  for (const Case& c : cases) {
    SpectrumOptions o;
    o.num_eigenpairs = 100;
    auto ref = *LaplaceBeltramiSpectrum::Compute(c.data, o);
    const double t = *HksTime(*ref);
    const Eigen::VectorXd h_ref = *HeatKernelSignature(*ref, t);
    FeatureOptions f;
    f.time = t;
    const FeaturePoints p_ref = *DetectFeaturePoints(*ref, f);
    for (int k : {10, 20, 50}) {
      o.num_eigenpairs = k;
      auto s = *LaplaceBeltramiSpectrum::Compute(c.data, o);
      const Eigen::VectorXd h = *HeatKernelSignature(*s, t);
      const FeaturePoints p = *DetectFeaturePoints(*s, f);
      trunc.AddRow({c.name, std::to_string(k), absl::StrFormat("%.1e", HksTruncationWeight(*s, t)),
                    absl::StrFormat("%.1e", (h - h_ref).cwiseAbs().maxCoeff() / h_ref.maxCoeff()),
                    p.vertices == p_ref.vertices ? "yes" : "no"});
    }
  }
  trunc.Print();
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
