// Intersection configuration and permutation search benchmark, one process, single-threaded, so
// the ratio columns are meaningful on a noisy machine:
//   1. IC tensor time for m = 8, 18, 20 on a 25k-vertex mesh (SHREC'07 281, or a generated
//      torus when the data is absent), next to a naive quadruple loop, the pair-by-pair dot
//      product loop of the tests, and a plain GEMM of the same shape (fraction of the machine's
//      GEMM throughput the IC code reaches);
//   2. exhaustive vs exact top-16 (time and nodes) for m = 8, 9, 10 and exact top-16 for m = 12
//      on real SHREC'07 landmark sets (generated stars when the data is absent);
//   3. Section 5.2: beam search (the paper's width, and fixed widths) against the exact search
//      over all injective maps, on the paper's armadillo (10 into 20) and fourleg (8 into 15)
//      sets (skipped without the data).
//
//   ic_bench [--quick] [--ic | --search | --beam]
//     --quick: fewer repetitions, no m = 10 exhaustive; --ic / --search / --beam: only that part.
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/eval/landmarks.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/intersection_configuration.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"
#include "core/search/beam_search.h"
#include "core/pipeline/derived_data.h"
#include "core/pipeline/scorer_factory.h"
#include "core/search/permutation_ranking.h"

namespace fuzzygeo::bench {
namespace {

std::string Ms(double seconds) { return absl::StrFormat("%.1f", seconds * 1e3); }
std::string Sec(double seconds) { return absl::StrFormat("%.3f", seconds); }

std::shared_ptr<const MeshData> LoadShrec(int id) {
  const std::string path = absl::StrCat(DataRoot(), "/shrec07/meshes/", id, ".off");
  if (!FileExists(path)) return nullptr;
  absl::StatusOr<Mesh> mesh = ReadMeshFromFile(path);
  if (!mesh.ok()) return nullptr;
  return *PrepareMesh(*std::move(mesh));
}

// Landmark rows of gt/<id>.vts as vertex ids; empty when the data is absent.
std::vector<VertexId> ShrecPoints(int id, const std::vector<int>& rows) {
  absl::StatusOr<std::vector<VertexId>> all =
      ReadLandmarkVertexIds(absl::StrCat(DataRoot(), "/shrec07/gt/", id, ".vts"));
  if (!all.ok()) return {};
  absl::StatusOr<std::vector<VertexId>> points = SelectLandmarks(*all, rows);
  return points.ok() ? *points : std::vector<VertexId>{};
}

PointSetDistances Distances(const std::shared_ptr<const MeshData>& data,
                            const std::vector<VertexId>& points) {
  DistanceOptions o;
  o.method = DistanceMethod::kDijkstra;
  return *ComputePointSetDistances(**CreateDistanceSolver(data, o), points);
}

// Definition 4.2 with nothing precomputed: for each ordered (i, j, k, l), both fuzzy geodesics
// evaluated at every vertex (two exp per vertex) and summed. Timed on the first `tuples` tuples.
double NaiveTuples(const MeshData& data, const PointSetDistances& d, double sigma, int tuples) {
  const int m = d.size();
  const Eigen::VectorXd w = data.vertex_areas / data.vertex_areas.sum();
  double sink = 0.0;
  int done = 0;
  for (int i = 0; i < m && done < tuples; ++i) {
    for (int j = 0; j < m && done < tuples; ++j) {
      for (int k = 0; k < m && done < tuples; ++k) {
        for (int l = 0; l < m && done < tuples; ++l, ++done) {
          double sum = 0.0;
          for (int x = 0; x < data.num_vertices(); ++x) {
            const double gij = std::exp(
                -std::abs(d.fields(x, i) + d.fields(x, j) - d.pairwise(i, j)) / sigma);
            const double gkl = std::exp(
                -std::abs(d.fields(x, k) + d.fields(x, l) - d.pairwise(k, l)) / sigma);
            sum += w[x] * gij * gkl;
          }
          sink += sum;
        }
      }
    }
  }
  return sink;
}

void IcTable(bool quick) {
  std::shared_ptr<const MeshData> data = LoadShrec(281);
  std::string mesh_name = "SHREC'07 281 (armadillo)";
  std::vector<VertexId> landmarks = ShrecPoints(281, [] {
    std::vector<int> rows(28);
    for (int i = 0; i < 28; ++i) rows[i] = i;
    return rows;
  }());
  if (data == nullptr || landmarks.size() < 20) {
    data = *PrepareMesh(MakeTorus(1.0, 0.35, 150, 150));
    mesh_name = "generated torus 150x150 (SHREC'07 281 not found)";
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> pick(0, data->num_vertices() - 1);
    landmarks.clear();
    for (int i = 0; i < 20; ++i) landmarks.push_back(pick(rng));
  }
  const int nv = data->num_vertices();
  const int repeats = quick ? 3 : 5;
  std::printf("## Intersection configuration tensor, %s, #V = %d, p = 1, area weights\n\n",
              mesh_name.c_str(), nv);
  std::printf(
      "Single thread, median of %d. \"IC vs GEMM\" = GEMM time / IC time, GEMM = Eigen X^T X\n"
      "with X #V x P random (the flops of the full Gram product; the IC code computes one\n"
      "triangle, a symmetric rank-k update, so it can exceed 100%%). \"IC vs SYRK\" compares\n"
      "with that rank-k update alone (the IC adds building G: m exp per vertex, P products).\n"
      "\"G with one exp per entry\": FuzzyGeodesic() for each of the P pairs, for scale. The\n"
      "naive loop evaluates Definition 4.2 over all m^4 ordered tuples with two exp per vertex\n"
      "and tuple; it is timed on the first 64 tuples and extrapolated. The pair loop is the\n"
      "tests' reference: one dot product of precomputed G columns per unordered pair of pairs.\n\n",
      repeats);
  Table table({"m", "P", "IC p=1 (ms)", "G with one exp per entry (ms)", "GEMM (ms)",
               "GEMM GFLOP/s", "IC vs GEMM", "SYRK (ms)", "IC vs SYRK", "pair loop (ms)",
               "naive m^4 loop (s, extrap.)", "IC vs naive", "IC p=inf (ms)"});
  for (int m : {8, 18, 20}) {
    const std::vector<VertexId> points(landmarks.begin(), landmarks.begin() + m);
    const PointSetDistances d = Distances(data, points);
    const int num_pairs = m * (m + 1) / 2;
    IcOptions o;
    const double t_ic =
        MedianSeconds([&] { (void)ComputeIntersectionConfiguration(*data, d, o); }, repeats);
    const double sigma = 0.1 * d.Diameter();
    Eigen::MatrixXd g(nv, num_pairs);
    const double t_fields = MedianSeconds(
        [&] {
          int c = 0;
          for (int i = 0; i < m; ++i) {
            for (int j = i; j < m; ++j) g.col(c++) = FuzzyGeodesic(d, i, j, sigma);
          }
        },
        repeats);
    Eigen::MatrixXd x = Eigen::MatrixXd::Random(nv, num_pairs), c(num_pairs, num_pairs);
    const double t_gemm = MedianSeconds([&] { c.noalias() = x.transpose() * x; }, repeats);
    const double t_syrk = MedianSeconds(
        [&] {
          c.setZero();
          c.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());
        },
        repeats);
    const double flops = 2.0 * nv * num_pairs * num_pairs;
    const Eigen::VectorXd w = data->vertex_areas / data->vertex_areas.sum();
    const double t_pairs = MedianSeconds(
        [&] {
          for (int a = 0; a < num_pairs; ++a) {
            for (int b = a; b < num_pairs; ++b) {
              c(a, b) = (g.col(a).array() * g.col(b).array() * w.array()).sum();
            }
          }
        },
        quick ? 1 : 3);
    const int tuples = 64;
    const double t_naive_subset =
        MedianSeconds([&] { (void)NaiveTuples(*data, d, sigma, tuples); }, 1, false);
    const double t_naive = t_naive_subset * std::pow(m, 4) / tuples;
    IcOptions inf = o;
    inf.p = std::numeric_limits<double>::infinity();
    const double t_inf = MedianSeconds(
        [&] { (void)ComputeIntersectionConfiguration(*data, d, inf); }, quick ? 1 : 3);
    table.AddRow({absl::StrCat(m), absl::StrCat(num_pairs), Ms(t_ic), Ms(t_fields), Ms(t_gemm),
                  absl::StrFormat("%.1f", flops / t_gemm * 1e-9),
                  absl::StrFormat("%.0f%%", 100 * t_gemm / t_ic), Ms(t_syrk),
                  absl::StrFormat("%.0f%%", 100 * t_syrk / t_ic), Ms(t_pairs),
                  absl::StrFormat("%.1f", t_naive), absl::StrFormat("%.0fx", t_naive / t_ic),
                  Ms(t_inf)});
  }
  table.Print();
}

struct SearchCase {
  std::string name;
  int m;
  // The scorers of the paper's settings (Dijkstra, sigma 10%, p = 1, area weights) through
  // core's pipeline: ICD, and GDD on distances over each point set's diameter.
  std::unique_ptr<CorrespondenceScorer> icd, gdd;
};

void MakeScorers(const MeshPoints& source, const MeshPoints& target, SearchCase* c) {
  InMemoryDerivedData data;
  ScoringOptions o;
  o.distance.method = DistanceMethod::kDijkstra;
  c->icd = *MakeScorer(data, source, target, o);
  o.scorer = ScorerKind::kGdd;
  o.gdd.normalization = GddNormalization::kPointSetDiameter;
  c->gdd = *MakeScorer(data, source, target, o);
}

// Rows `rows` of mesh a into rows `target_rows` of mesh b (the same rows by default).
SearchCase MakeCase(std::string name, int id_a, int id_b, const std::vector<int>& rows,
                    std::vector<int> target_rows = {}) {
  if (target_rows.empty()) target_rows = rows;
  SearchCase c{std::move(name), static_cast<int>(rows.size())};
  auto a = LoadShrec(id_a), b = LoadShrec(id_b);
  const std::vector<VertexId> pa = ShrecPoints(id_a, rows), pb = ShrecPoints(id_b, target_rows);
  if (a == nullptr || b == nullptr || pa.size() != rows.size() ||
      pb.size() != target_rows.size()) {
    // No data: two deformed stars with as many arms, tips plus random vertices.
    c.name = absl::StrCat("generated stars m=", c.m, " (SHREC'07 not found)");
    std::mt19937 rng(c.m);
    std::uniform_real_distribution<double> len(0.4, 1.4);
    const std::vector<Eigen::Vector3d> dirs = IcosahedronDirections();
    auto star = [&] {
      std::vector<double> lengths;
      for (size_t i = 0; i < dirs.size(); ++i) lengths.push_back(len(rng));
      return MakeStar(dirs, lengths, 0.4, 4);
    };
    StarShape sa = star(), sb = star();
    std::vector<VertexId> points(sa.tips.begin(), sa.tips.begin() + std::min(c.m, 12));
    while (static_cast<int>(points.size()) < c.m) points.push_back(37 * points.size());
    const MeshPoints source{*PrepareMesh(sa.mesh), points}, target{*PrepareMesh(sb.mesh), points};
    MakeScorers(source, target, &c);
  } else {
    MakeScorers({a, pa}, {b, pb}, &c);
  }
  return c;
}

void SearchTable(bool quick) {
  std::vector<int> identity;
  std::vector<SearchCase> cases;
  cases.push_back(MakeCase("octopus 122->124 tips", 122, 124, {2, 4, 6, 8, 10, 12, 14, 16}));
  cases.push_back(MakeCase("ant 81->82 extremities", 81, 82, {0, 2, 4, 6, 8, 10, 12, 14, 20}));
  // Human: toes, middle fingers, top of head, knees, elbows, nose (+ shoulders for 12).
  cases.push_back(MakeCase("human 1->2", 1, 2, {0, 1, 11, 12, 33, 4, 5, 13, 14, 29}));
  // Armadillo: the paper's beam-search set (manifest armadillo-beam, m = 10; + heels for 12).
  cases.push_back(MakeCase("armadillo 281->282", 281, 282, {16, 26, 27, 22, 24, 18, 2, 3, 12, 13}));
  cases.push_back(MakeCase("human 1->2", 1, 2, {0, 1, 11, 12, 33, 4, 5, 13, 14, 29, 17, 18}));
  cases.push_back(
      MakeCase("armadillo 281->282", 281, 282, {16, 26, 27, 22, 24, 18, 2, 3, 12, 13, 23, 25}));

  std::printf("\n## Top-16 permutations: exhaustive vs exact (branch and bound), single thread\n\n");
  std::printf(
      "Exact search: Gilmore-Lawler lookahead bound, initial bound from a beam of 32.\n"
      "\"same\": identical maps, scores and order. GDD distances divided by each point set's\n"
      "diameter. Exhaustive is refused above m = 11.\n\n");
  Table table({"case", "m", "scorer", "exhaustive (s)", "exhaustive nodes", "exact (s)",
               "exact nodes", "speedup", "same", "identity rank"});
  for (const SearchCase& c : cases) {
    std::vector<int> id(c.m);
    for (int i = 0; i < c.m; ++i) id[i] = i;
    for (const CorrespondenceScorer* scorer : {c.icd.get(), c.gdd.get()}) {
      RankOptions o;
      o.top_k = 16;
      RankResult exact, exhaustive;
      const double t_exact = MedianSeconds(
          [&] {
            o.method = RankMethod::kExact;
            exact = *RankPermutations(*scorer, o);
          },
          quick ? 1 : 3, false);
      o.rank_of = {id};
      const int64_t rank = RankPermutations(*scorer, o)->ranks[0].pessimistic_rank();
      o.rank_of.clear();
      std::string t_ex = "refused", n_ex = "-", speedup = "-", same = "-";
      if (c.m <= kMaxExhaustivePoints && !(quick && c.m >= 10)) {
        o.method = RankMethod::kExhaustive;
        const double t = MedianSeconds([&] { exhaustive = *RankPermutations(*scorer, o); }, 1,
                                       false);
        t_ex = Sec(t);
        n_ex = absl::StrCat(exhaustive.nodes);
        speedup = absl::StrFormat("%.0fx", t / t_exact);
        bool equal = exhaustive.top.size() == exact.top.size();
        for (size_t i = 0; equal && i < exact.top.size(); ++i) {
          equal = exact.top[i].map == exhaustive.top[i].map &&
                  exact.top[i].score == exhaustive.top[i].score;
        }
        same = equal ? "yes" : "NO";
      }
      table.AddRow({c.name, absl::StrCat(c.m), std::string(scorer->name()), t_ex, n_ex,
                    Sec(t_exact), absl::StrCat(exact.nodes), speedup, same,
                    absl::StrCat(rank)});
    }
  }
  table.Print();
}

void BeamTable(bool quick) {
  if (LoadShrec(281) == nullptr) {
    std::printf("\nnote: SHREC'07 data not found, beam-search table skipped\n");
    return;
  }
  std::vector<SearchCase> cases;
  // The manifests armadillo-beam and fourleg-beam: m = 10 into m' = 20, m = 8 into m' = 15.
  cases.push_back(MakeCase("armadillo 281->282", 281, 282, {16, 26, 27, 22, 24, 18, 2, 3, 12, 13},
                           {16, 26, 27, 22, 24, 18, 2, 3, 12, 13, 23, 25, 6, 7, 20, 21, 10, 11,
                            17, 19}));
  cases.push_back(MakeCase("fourleg 381->382", 381, 382, {0, 1, 5, 7, 9, 11, 12, 13},
                           {0, 1, 5, 7, 9, 11, 12, 13, 4, 6, 8, 10, 15, 16, 14}));
  std::printf("\n## Section 5.2: beam search vs exact search over injective maps (ICD, p = 1)\n\n");
  std::printf(
      "Beam: full expansion of levels 1-4, then the width given (paper: 1/m' of level 5, then\n"
      "fixed). Exact: the branch and bound of the permutation ranking on injective maps, top 5.\n"
      "\"right\": source points mapped to their ground-truth target in the best map.\n\n");
  Table table({"case", "m -> m'", "search", "width", "time (s)", "nodes", "best ICD",
               "right", "truth ICD"});
  for (const SearchCase& c : cases) {
    const CorrespondenceScorer* icd = c.icd.get();
    std::vector<int> truth(c.m);
    for (int i = 0; i < c.m; ++i) truth[i] = i;
    const std::string sizes = absl::StrCat(c.m, " -> ", icd->target_size());
    auto right = [&](const std::vector<int>& map) {
      int n = 0;
      for (int i = 0; i < c.m; ++i) n += map[i] == i;
      return absl::StrCat(n, "/", c.m);
    };
    for (int64_t width : {int64_t{0}, int64_t{2000}, int64_t{20000}}) {
      if (quick && width == 0) continue;
      BeamOptions o;
      o.beam_width = width;
      o.top_k = 5;
      BeamResult r;
      const double t = MedianSeconds([&] { r = *BeamSearch(*icd, o); }, 1, false);
      table.AddRow({c.name, sizes, "beam", absl::StrCat(r.beam_width), Sec(t),
                    absl::StrCat(r.nodes), absl::StrFormat("%.4f", r.top[0].score),
                    right(r.top[0].map), absl::StrFormat("%.4f", icd->Score(truth))});
    }
    RankOptions o;
    o.top_k = 5;
    RankResult r;
    const double t = MedianSeconds([&] { r = *RankPermutations(*icd, o); }, 1, false);
    table.AddRow({c.name, sizes, "exact", "-", Sec(t), absl::StrCat(r.nodes),
                  absl::StrFormat("%.4f", r.top[0].score), right(r.top[0].map),
                  absl::StrFormat("%.4f", icd->Score(truth))});
  }
  table.Print();
}

}  // namespace

int Main(int argc, char** argv) {
  bool quick = false, ic = true, search = true, beam = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--quick") {
      quick = true;
    } else if (arg == "--ic" || arg == "--search" || arg == "--beam") {
      ic = arg == "--ic";
      search = arg == "--search";
      beam = arg == "--beam";
    } else {
      std::fprintf(stderr, "usage: ic_bench [--quick] [--ic | --search | --beam]\n");
      return 2;
    }
  }
  if (ic) IcTable(quick);
  if (search) SearchTable(quick);
  if (beam) BeamTable(quick);
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
