// Feature detection on real data (issue 4): for the SHREC'07 Octopus, Human and Ant meshes, how
// many ground-truth extremities have one of the m most persistent HKS maxima within 5% of the
// extremities' geodesic diameter (m = number of extremities: 8, 5, 9). The meshes and
// extremities are those of the manifests in core/eval/feature_detection.h (kExtremityManifests).
//
//   features_shrec07 [--time_factors=0.3,1,3] [--k=20] [--min_separation=0] [--per_mesh]
//                    [--manifests=octopus-tips,human-extremities,...] [--ply_dir=DIR]
//
// --ply_dir writes <DIR>/<id>_tf<factor>.ply per mesh: the HKS field (viridis), every
// ground-truth extremity as a white disk of the hit radius and every feature point as a red dot
// (a hit is a red dot inside a white disk). They are derived from the licensed meshes: keep them
// out of the repository.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "bench/bench_util.h"
#include "core/eval/feature_detection.h"
#include "core/io/field_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo::bench {
namespace {

bool Flag(const char* arg, const char* name, std::string* value) {
  const size_t n = std::strlen(name);
  if (std::strncmp(arg, name, n) != 0 || arg[n] != '=') return false;
  *value = arg + n + 1;
  return true;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

int Main(int argc, char** argv) {
  std::vector<double> factors = {kDefaultHksTimeFactor};
  std::vector<std::string> wanted(std::begin(kExtremityManifests), std::end(kExtremityManifests));
  SpectrumOptions spectrum_options;
  FeatureOptions feature_options;
  bool per_mesh = false;
  std::string ply_dir;
  for (int i = 1; i < argc; ++i) {
    std::string v;
    if (Flag(argv[i], "--time_factors", &v)) {
      factors.clear();
      for (absl::string_view s : absl::StrSplit(v, ',')) {
        double f;
        if (!absl::SimpleAtod(s, &f)) {
          std::fprintf(stderr, "bad --time_factors entry '%s'\n", std::string(s).c_str());
          return 2;
        }
        factors.push_back(f);
      }
    } else if (Flag(argv[i], "--k", &v)) {
      if (!absl::SimpleAtoi(v, &spectrum_options.num_eigenpairs)) return 2;
    } else if (Flag(argv[i], "--manifests", &v)) {
      wanted = absl::StrSplit(v, ',');
    } else if (Flag(argv[i], "--min_separation", &v)) {
      if (!absl::SimpleAtod(v, &feature_options.min_separation)) return 2;
    } else if (Flag(argv[i], "--ply_dir", &v)) {
      ply_dir = v;
    } else if (std::strcmp(argv[i], "--per_mesh") == 0) {
      per_mesh = true;
    } else {
      std::fprintf(stderr, "unknown argument %s (see the header of features_shrec07.cc)\n",
                   argv[i]);
      return 2;
    }
  }
  const std::string dir = DataRoot() + "/shrec07";
  if (!FileExists(dir + "/meshes")) {
    std::fprintf(stderr, "SHREC'07 data not found at %s; set FUZZYGEO_DATA\n", dir.c_str());
    return 1;
  }
  std::printf(
      "k = %d eigenpairs, t = time_factor / lambda_2, min_separation = %g sqrt(area), "
      "hit radius 5%% of the extremities' geodesic diameter (heat method)\n\n",
      spectrum_options.num_eigenpairs, feature_options.min_separation);
  Table summary({"manifest", "m", "time_factor", "meshes", "all m hit", ">= m-1 hit", "mean hits",
                 "median spectrum s", "median detect s"});
  for (const std::string& name : wanted) {
    absl::StatusOr<Manifest> loaded = LoadExtremityManifest(dir, name);
    if (!loaded.ok()) {
      std::fprintf(stderr, "%s\n", loaded.status().ToString().c_str());
      return 1;
    }
    const Manifest& set = *loaded;
    const int m = set.m();
    for (double factor : factors) {
      feature_options.time_factor = factor;
      Table meshes({"id", "#V", "lambda_2", "t", "hits", "missed (nearest / diameter)", "#maxima",
                    "spectrum s"});
      int all = 0, most = 0, total_hits = 0;
      std::vector<double> spectrum_s, detect_s;
      for (int id : set.ids) {
        absl::StatusOr<DetectionResult> r =
            EvaluateDetection(dir, set, id, spectrum_options, feature_options);
        if (!r.ok()) {
          std::fprintf(stderr, "mesh %d: %s\n", id, r.status().ToString().c_str());
          return 1;
        }
        all += r->hits == m;
        most += r->hits >= m - 1;
        total_hits += r->hits;
        spectrum_s.push_back(r->spectrum_seconds);
        detect_s.push_back(r->detect_seconds);
        std::vector<std::string> missed;
        for (int i = 0; i < m; ++i) {
          if (r->nearest[i] > 0.05) {
            missed.push_back(absl::StrFormat("row %d: %.3f", set.points[i], r->nearest[i]));
          }
        }
        meshes.AddRow(
            {std::to_string(id), std::to_string(r->num_vertices),
             absl::StrFormat("%.3f", r->lambda2), absl::StrFormat("%.4f", r->features.time),
             absl::StrFormat("%d/%d", r->hits, m), absl::StrJoin(missed, ", "),
             std::to_string(r->features.num_maxima), absl::StrFormat("%.3f", r->spectrum_seconds)});
        if (!ply_dir.empty()) {
          const std::string path = absl::StrFormat("%s/%d_tf%g.ply", ply_dir, id, factor);
          // Ground truth as white disks of the hit radius, features as red dots inside them.
          const MeshData& data = *r->data;
          VertexColors colors = ColorizeField(r->features.hks_field);
          const double hit_radius = 0.05 * r->diameter / std::sqrt(data.stats.surface_area);
          PaintVertexDisks(data, r->extremities, hit_radius, {255, 255, 255}, &colors);
          PaintVertexDisks(data, r->features.vertices, 0.4 * hit_radius, {230, 20, 20}, &colors);
          absl::Status s =
              WriteFileAtomically(path, EncodeFieldPly(data.mesh, r->features.hks_field, colors));
          if (!s.ok()) std::fprintf(stderr, "%s: %s\n", path.c_str(), s.ToString().c_str());
        }
      }
      if (per_mesh) {
        std::printf("### %s, time_factor %g\n\n", set.name.c_str(), factor);
        meshes.Print();
        std::printf("\n");
      }
      summary.AddRow({set.name, std::to_string(m), absl::StrFormat("%g", factor),
                      std::to_string(set.ids.size()), std::to_string(all), std::to_string(most),
                      absl::StrFormat("%.2f", static_cast<double>(total_hits) / set.ids.size()),
                      absl::StrFormat("%.3f", Median(spectrum_s)),
                      absl::StrFormat("%.4f", Median(detect_s))});
    }
  }
  summary.Print();
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
