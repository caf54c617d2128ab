// Beyond the paper (issue 7), measured on the SHREC'07 data:
//
//   0. Truncation of the spectral distances: biharmonic and diffusion distances from the
//      manifest points with k = 25, 50, 100, 200 eigenpairs, against k = 300: the largest
//      difference over all vertices, over the point set's diameter.
//   1. Accuracy against sigma: the permutation manifests ranked with the `tuned` preset (heat
//      distances, p = 4, area weights, cosine normalisation) at sigma from 2% to 50% of each
//      point set's geodesic diameter; the fraction of pairs whose first permutation is correct
//      and whose first k are all the k correct ones.
//   2. Theorem 3.2, measured: a mesh X and a perturbed copy Y (Gaussian vertex noise of
//      increasing size, same connectivity; or a decimated copy), a correspondence f: X -> Y (the
//      identity, or the nearest vertex), and for every pair of the manifest's points
//      ||G_pq - G'_f(p)f(q) o f||_inf over the vertices of X, against the bound 4 d_GH / sigma
//      with d_GH estimated by the distortion of f on the distances the bound involves,
//      D = max_{x in X, s in S} |d_X(x, s) - d_Y(f(x), f(s))| (f need not be optimal: the proof
//      of Theorem 3.2 holds for any f with distortion D, so the bound is a valid test).
//
// Usage: beyond_bench [--out DIR] [--skip-truncation] [--skip-sweep] [--skip-theorem]
// Writes DIR/sigma_accuracy.svg and DIR/theorem32.svg (default build/figures; they derive from
// the licensed meshes, so they stay out of the repository) and prints Markdown tables.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/eval/figure5.h"
#include "core/eval/in_process_backend.h"
#include "core/eval/landmarks.h"
#include "core/eval/manifest.h"
#include "core/eval/manifest_eval.h"
#include "core/eval/svg_line_chart.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/intersection_configuration.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"
#include "core/pipeline/derived_data.h"
#include "core/pipeline/scoring_options.h"
#include "core/search/permutation_ranking.h"
#include "core/util/file_util.h"

namespace fuzzygeo::bench {
namespace {

const std::vector<double> kSigmas = {0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5};
const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                         "#9467bd", "#8c564b", "#e377c2", "#17becf"};

DistanceOptions Heat() {
  DistanceOptions d;
  d.method = DistanceMethod::kHeat;
  return d;
}

// ------------------------------------------------------------------------------ 0. truncation

void Truncation(const std::string& shrec) {
  struct Case {
    std::string manifest;
    int id;
  };
  const std::vector<Case> cases = {
      {"octopus-tips", 121}, {"human-extremities", 1}, {"hand-tips", 181}, {"ant-extremities", 81}};
  const std::vector<int> ks = {25, 50, 100, 200};
  constexpr int kReference = 300;
  Table table({"mesh", "#V", "distance", "k = 25", "50", "100", "200", "spectrum k = 300 (s)"});
  for (const Case& c : cases) {
    const Manifest m =
        OrExit(LoadManifest(absl::StrCat(shrec, "/manifests/", c.manifest, ".json")), "manifest");
    auto data = OrExit(PrepareMesh(OrExit(ReadMeshFromFile(m.MeshPath(shrec, c.id)), "read")),
                      "prepare");
    const auto landmarks = OrExit(ReadLandmarkVertexIds(m.LandmarksPath(shrec, c.id)), "gt");
    const std::vector<VertexId> points = OrExit(SelectLandmarks(landmarks, m.points), "points");
    SpectrumOptions so;
    so.num_eigenpairs = kReference;
    std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
    const double seconds = MedianSeconds(
        [&] { spectrum = OrExit(LaplaceBeltramiSpectrum::Compute(data, so), "spectrum"); }, 1,
        false);
    for (DistanceMethod method : {DistanceMethod::kBiharmonic, DistanceMethod::kDiffusion}) {
      DistanceOptions d;
      d.method = method;
      d.diffusion_time_factor = 0.1;  // a small time: the most truncation-sensitive case shown
      auto at = [&](int k) {
        d.spectral_eigenpairs = k;
        return OrExit(ComputePointSetDistances(
                         *OrExit(CreateDistanceSolver(data, d, spectrum), "solver"), points),
                     "distances");
      };
      const PointSetDistances reference = at(kReference);
      std::vector<std::string> row = {absl::StrCat(m.category, " ", c.id),
                                      absl::StrCat(data->num_vertices()),
                                      std::string(DistanceMethodName(method))};
      for (int k : ks) {
        const PointSetDistances dk = at(k);
        row.push_back(absl::StrFormat(
            "%.2g", (dk.fields - reference.fields).cwiseAbs().maxCoeff() / reference.Diameter()));
      }
      row.push_back(absl::StrFormat("%.1f", seconds));
      table.AddRow(row);
    }
  }
  std::printf(
      "\n## Truncation: max |d_k - d_300| over all vertices and the point set's sources, over "
      "the point-set diameter (diffusion at t = 0.1 / lambda_2)\n\n");
  table.Print();
}

// ------------------------------------------------------------------------------ 1. sweep

void SigmaSweep(const std::string& shrec, const std::string& out_dir) {
  const std::vector<std::string> names = {"octopus-tips", "human-extremities-paper",
                                          "human-extremities", "ant-extremities", "hand-tips"};
  LineChart first{"first permutation correct", "sigma / point-set diameter", "fraction of pairs"};
  LineChart all{"first k all correct (k = correct maps)", "sigma / point-set diameter",
                "fraction of pairs"};
  first.log_x = all.log_x = true;
  first.y_min = all.y_min = 0;
  first.y_max = all.y_max = 1;
  Table table({"manifest", "statistic", "0.02", "0.03", "0.05", "0.075", "0.1", "0.15", "0.2",
               "0.3", "0.5"});
  // One pipeline for the whole sweep: each mesh's distances are computed once, the IC per sigma.
  InMemoryDerivedData data;
  InProcessEvalBackend backend(&data, {});
  EvalOptions eval;
  eval.scorers = {"icd"};
  eval.jobs = 1;
  for (size_t n = 0; n < names.size(); ++n) {
    const Manifest m = OrExit(LoadManifest(absl::StrCat(shrec, "/manifests/", names[n], ".json")),
                             names[n]);
    LineSeries s1{m.name, kColors[n % 8]}, s2{m.name, kColors[n % 8]};
    std::vector<std::string> row1 = {m.name, "first = 1"}, row2 = {m.name, "all k in first k"};
    for (double sigma : kSigmas) {
      ScoringOptions scoring;
      scoring.distance = Heat();
      scoring.ic.p = 4;
      scoring.ic.sigma = Sigma::FractionOfDiameter(sigma);
      scoring.ic.normalization = IcNormalization::kCosine;
      backend.SetScorer("icd", scoring);
      const ManifestResult r = OrExit(EvaluateManifest(m, shrec, backend, eval), "eval");
      const Figure5Summary& s = r.permutation.front().summary;
      s1.x.push_back(sigma);
      s1.y.push_back(s.first_correct_is_1);
      s2.x.push_back(sigma);
      s2.y.push_back(s.all_k_in_first_k);
      row1.push_back(absl::StrFormat("%.1f%%", 100 * s.first_correct_is_1));
      row2.push_back(absl::StrFormat("%.1f%%", 100 * s.all_k_in_first_k));
      std::fprintf(stderr, "%s sigma %.3f: first %.3f all %.3f\n", m.name.c_str(), sigma,
                   s.first_correct_is_1, s.all_k_in_first_k);
    }
    first.series.push_back(s1);
    all.series.push_back(s2);
    table.AddRow(row1);
    table.AddRow(row2);
  }
  std::printf("\n## Accuracy against sigma (tuned preset: heat, p = 4, area, cosine; ICD)\n\n");
  table.Print();
  const std::string path = out_dir + "/sigma_accuracy.svg";
  if (absl::Status s = WriteFileAtomically(
          path, RenderLineChartsSvg("ICD ranking against sigma (SHREC'07, tuned preset)",
                                    {first, all}));
      !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
  } else {
    std::printf("\nwrote %s\n", path.c_str());
  }
}

// ------------------------------------------------------------------------------ 2. theorem

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

// Quadric-error decimation (OpenMesh) to about `fraction` of the vertices, with the
// correspondence f: X -> Y it induces. Halfedge collapses keep the surviving vertices where they
// were, so each survivor is its own image; every removed vertex maps to the survivor nearest to
// it along the edges of X (multi-source Dijkstra), a geodesic analogue of the collapse that
// removed it. (Nearest in R^3 would jump between touching arms.)
Mesh Decimate(const MeshData& x, double fraction, std::vector<int>* f) {
  const Mesh& in = x.mesh;
  OmMesh om;
  // The decimater deletes elements through their status flags.
  om.request_vertex_status();
  om.request_edge_status();
  om.request_face_status();
  std::vector<OmMesh::VertexHandle> vh;
  OpenMesh::VPropHandleT<int> original;
  om.add_property(original);
  for (int v = 0; v < in.num_vertices(); ++v) {
    vh.push_back(om.add_vertex(OmMesh::Point(in.vertices(v, 0), in.vertices(v, 1),
                                             in.vertices(v, 2))));
    om.property(original, vh.back()) = v;
  }
  for (int fi = 0; fi < in.num_faces(); ++fi) {
    om.add_face(vh[in.faces(fi, 0)], vh[in.faces(fi, 1)], vh[in.faces(fi, 2)]);
  }
  OpenMesh::Decimater::DecimaterT<OmMesh> decimater(om);
  OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
  decimater.add(quadric);
  decimater.initialize();
  decimater.decimate_to(static_cast<size_t>(fraction * in.num_vertices()));
  om.garbage_collection();
  Mesh out;
  out.vertices.resize(static_cast<int>(om.n_vertices()), 3);
  std::vector<double> dist(in.num_vertices(), std::numeric_limits<double>::infinity());
  f->assign(in.num_vertices(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (const auto& v : om.vertices()) {
    const auto p = om.point(v);
    out.vertices.row(v.idx()) << p[0], p[1], p[2];
    const int o = om.property(original, v);
    (*f)[o] = v.idx();
    dist[o] = 0;
    heap.push({0.0, o});
  }
  const MeshTopology& t = x.topology;
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v]) continue;
    for (int k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      const int u = t.neighbors[k];
      const double du = d + (in.vertices.row(u) - in.vertices.row(v)).norm();
      if (du < dist[u]) {
        dist[u] = du;
        (*f)[u] = (*f)[v];
        heap.push({du, u});
      }
    }
  }
  out.faces.resize(static_cast<int>(om.n_faces()), 3);
  for (const auto& face : om.faces()) {
    int c = 0;
    for (const auto& v : om.fv_range(face)) out.faces(face.idx(), c++) = v.idx();
  }
  return out;
}

struct Perturbation {
  std::string name;
  double size = 0;  // noise sd / mean edge length; 0 for decimation
  Mesh mesh;
  std::vector<int> f;  // X -> Y
};

struct TheoremRow {
  std::string mesh, perturbation;
  double distortion = 0;     // D / diameter of S
  std::vector<double> sup;   // per sigma: max over pairs of ||G - G' o f||_inf
};

void TheoremCheck(const std::string& shrec, const std::string& out_dir, DistanceMethod method) {
  DistanceOptions distance;
  distance.method = method;
  struct Case {
    std::string manifest;
    int id;
  };
  const std::vector<Case> cases = {{"octopus-tips", 121}, {"human-extremities-paper", 1}};
  std::vector<LineChart> charts;
  Table table({"mesh", "perturbation", "D / diam", "sup at 0.05", "bound", "sup at 0.1", "bound",
               "sup at 0.2", "bound", "sup <= 3D/sigma"});
  LineChart vs_noise{"at sigma = 10%: against the noise", "noise sd / mean edge length",
                     "||G - G' o f||_inf"};
  vs_noise.log_x = vs_noise.log_y = true;
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    const Case& c = cases[ci];
    const Manifest m =
        OrExit(LoadManifest(absl::StrCat(shrec, "/manifests/", c.manifest, ".json")), "manifest");
    const Mesh x_mesh = OrExit(ReadMeshFromFile(m.MeshPath(shrec, c.id)), "read");
    const auto landmarks = OrExit(ReadLandmarkVertexIds(m.LandmarksPath(shrec, c.id)), "gt");
    const std::vector<VertexId> points = OrExit(SelectLandmarks(landmarks, m.points), "points");
    auto x = OrExit(PrepareMesh(x_mesh), "prepare");
    const PointSetDistances dx =
        OrExit(ComputePointSetDistances(*OrExit(CreateDistanceSolver(x, distance), "solver"), points),
              "distances");
    const double diameter = dx.Diameter();
    std::vector<Perturbation> perturbations;
    std::mt19937 rng(2010);  // fixed seed: the same noise every run
    const double h = x->stats.mean_edge_length;
    std::vector<int> identity(x_mesh.num_vertices());
    for (int v = 0; v < x_mesh.num_vertices(); ++v) identity[v] = v;
    for (double eps : {0.02, 0.05, 0.1, 0.2, 0.4}) {
      std::normal_distribution<double> noise(0.0, eps * h);
      Perturbation p{absl::StrFormat("noise %.2f h", eps), eps, x_mesh, identity};
      for (Eigen::Index i = 0; i < p.mesh.vertices.size(); ++i) p.mesh.vertices.data()[i] += noise(rng);
      perturbations.push_back(std::move(p));
    }
    for (double keep : {0.5, 0.25}) {
      Perturbation p{absl::StrFormat("decimated to %.0f%%", 100 * keep), 0, {}, {}};
      p.mesh = Decimate(*x, keep, &p.f);
      p.name = absl::StrFormat("decimated to %d vertices", p.mesh.num_vertices());
      perturbations.push_back(std::move(p));
    }
    LineChart chart{absl::StrCat(m.category, " ", c.id, ": ||G - G' o f||_inf (solid), 4 D / sigma (dashed)"),
                    "sigma / point-set diameter", "sup over pairs and vertices"};
    chart.log_x = chart.log_y = true;
    LineSeries noise_series{absl::StrCat(m.category, " ", c.id), kColors[ci % 8]};
    LineSeries noise_bound{absl::StrCat(m.category, " ", c.id, " bound"), kColors[ci % 8]};
    noise_bound.dashed = true;
    for (size_t pi = 0; pi < perturbations.size(); ++pi) {
      const Perturbation& p = perturbations[pi];
      auto y = OrExit(PrepareMesh(p.mesh), "prepare perturbed");
      std::vector<VertexId> fp;
      for (VertexId v : points) fp.push_back(p.f[v]);
      const PointSetDistances dy = OrExit(
          ComputePointSetDistances(*OrExit(CreateDistanceSolver(y, distance), "solver"), fp),
          "distances");
      double distortion = 0;
      for (int s = 0; s < dx.size(); ++s) {
        for (int v = 0; v < x_mesh.num_vertices(); ++v) {
          distortion = std::max(distortion, std::abs(dx.fields(v, s) - dy.fields(p.f[v], s)));
        }
      }
      TheoremRow row{absl::StrCat(m.category, " ", c.id), p.name, distortion / diameter, {}};
      bool within = true;
      LineSeries measured{p.name, kColors[pi % 8]}, bound{"", kColors[pi % 8]};
      bound.dashed = true;
      for (double fraction : kSigmas) {
        const double sigma = fraction * diameter;
        double sup = 0;
        for (int i = 0; i < dx.size(); ++i) {
          for (int j = i + 1; j < dx.size(); ++j) {
            const Eigen::VectorXd g = FuzzyGeodesic(dx, i, j, sigma);
            const Eigen::VectorXd g2 = FuzzyGeodesic(dy, i, j, sigma);
            for (int v = 0; v < x_mesh.num_vertices(); ++v) {
              sup = std::max(sup, std::abs(g[v] - g2[p.f[v]]));
            }
          }
        }
        within = within && sup <= 3 * distortion / sigma * (1 + 1e-9);
        row.sup.push_back(sup);
        measured.x.push_back(fraction);
        measured.y.push_back(sup);
        bound.x.push_back(fraction);
        bound.y.push_back(4 * distortion / sigma);
        if (std::abs(fraction - 0.1) < 1e-12 && p.size > 0) {
          noise_series.x.push_back(p.size);
          noise_series.y.push_back(sup);
          noise_bound.x.push_back(p.size);
          noise_bound.y.push_back(4 * distortion / sigma);
        }
      }
      chart.series.push_back(measured);
      chart.series.push_back(bound);
      auto at = [&](double f) {
        const size_t k = std::find(kSigmas.begin(), kSigmas.end(), f) - kSigmas.begin();
        return std::vector<std::string>{absl::StrFormat("%.3g", row.sup[k]),
                                        absl::StrFormat("%.3g", 4 * row.distortion / f)};
      };
      std::vector<std::string> cells = {row.mesh, row.perturbation,
                                        absl::StrFormat("%.4f", row.distortion)};
      for (double f : {0.05, 0.1, 0.2}) {
        for (const std::string& s : at(f)) cells.push_back(s);
      }
      cells.push_back(within ? "yes" : "NO");
      table.AddRow(cells);
      std::fprintf(stderr, "%s %s: D/diam %.4f\n", row.mesh.c_str(), p.name.c_str(),
                   row.distortion);
    }
    charts.push_back(chart);
    vs_noise.series.push_back(noise_series);
    vs_noise.series.push_back(noise_bound);
  }
  charts.push_back(vs_noise);
  std::printf(
      "\n## Theorem 3.2: measured sup_x |G_pq(x) - G'_f(p)f(q)(f(x))| over all pairs of the "
      "point set, against 4 D / sigma (sigma as a fraction of the point-set diameter; %s "
      "distances; D = distortion of f on the distances from S)\n\n",
      std::string(DistanceMethodName(method)).c_str());
  table.Print();
  const std::string path =
      absl::StrCat(out_dir, "/theorem32-", DistanceMethodName(method), ".svg");
  if (absl::Status s = WriteFileAtomically(
          path, RenderLineChartsSvg(absl::StrCat("Theorem 3.2: stability of fuzzy geodesics, ",
                                                 DistanceMethodName(method), " distances"),
                                    charts));
      !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
  } else {
    std::printf("\nwrote %s\n", path.c_str());
  }
}

}  // namespace
}  // namespace fuzzygeo::bench

int main(int argc, char** argv) {
  std::string out = "build/figures";
  bool truncation = true, sweep = true, theorem = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out = argv[++i];
    } else if (std::strcmp(argv[i], "--skip-truncation") == 0) {
      truncation = false;
    } else if (std::strcmp(argv[i], "--skip-sweep") == 0) {
      sweep = false;
    } else if (std::strcmp(argv[i], "--skip-theorem") == 0) {
      theorem = false;
    } else {
      std::fprintf(stderr,
                   "usage: %s [--out DIR] [--skip-truncation] [--skip-sweep] [--skip-theorem]\n",
                   argv[0]);
      return 2;
    }
  }
  const std::string shrec = fuzzygeo::bench::DataRoot() + "/shrec07";
  if (!fuzzygeo::bench::FileExists(shrec + "/manifests/octopus-tips.json")) {
    std::fprintf(stderr, "no SHREC'07 data under %s (set FUZZYGEO_DATA)\n", shrec.c_str());
    return 1;
  }
  std::string mk = "mkdir -p '" + out + "'";
  if (std::system(mk.c_str()) != 0) return 1;
  if (truncation) fuzzygeo::bench::Truncation(shrec);
  if (theorem) {
    // Dijkstra (the paper's metric) is robust to the decimated copy's obtuse triangles; the
    // heat method is since it solves the sources whose heat flow turns negative there (the cotan
    // Laplacian loses the maximum principle) on the intrinsic Delaunay triangulation.
    fuzzygeo::bench::TheoremCheck(shrec, out, fuzzygeo::DistanceMethod::kDijkstra);
    fuzzygeo::bench::TheoremCheck(shrec, out, fuzzygeo::DistanceMethod::kHeat);
  }
  if (sweep) fuzzygeo::bench::SigmaSweep(shrec, out);
  return 0;
}
