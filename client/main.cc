// fuzzygeo: the command-line client of the fuzzygeo service.
//
//   fuzzygeo [--server HOST:PORT] [--json] [--timeout S] [--tls-ca PEM] [--token-file F] VERB ...
//
// The global flags may also follow the verb (`fuzzygeo rank A B ... --json`).
// The default server is $FUZZYGEO_SERVER or 127.0.0.1:50051. A MESH argument is a file path
// (uploaded first, by content hash, if the server lacks it) or a mesh id. Point lists are
// comma-separated vertex ids (0-based).
#include <cstdio>
#include <cstdlib>

#include <CLI/CLI.hpp>

#include "absl/strings/str_cat.h"
#include "client/commands.h"
#include "client/eval.h"
#include "core/features/feature_points.h"
#include "core/geodesic/distance_solver.h"
#include "core/ic/intersection_configuration.h"
#include "core/pipeline/scoring_options.h"
#include "core/search/beam_search.h"
#include "core/search/permutation_ranking.h"
#include "core/spectral/laplace_beltrami.h"

namespace {

using namespace fuzzygeo::client;
using fuzzygeo::BeamOptions;
using fuzzygeo::DistanceOptions;
using fuzzygeo::FeatureOptions;
using fuzzygeo::HksDescriptorOptions;
using fuzzygeo::IcOptions;
using fuzzygeo::RankOptions;
using fuzzygeo::ScoringOptions;

// Help text with core's default for an option left unset (the server applies it).
template <typename T>
std::string WithDefault(const std::string& help, const T& value) {
  return absl::StrCat(help, " (default ", value, ")");
}

// `ic` holds the defaults the verb gets: IcOptions' own (the paper's) for `fuzzy` and `ic`,
// ScoringOptions().ic (cross-validated) for the scoring verbs.
std::string SigmaDefault(const IcOptions& ic) {
  const fuzzygeo::Sigma s = ic.sigma;
  return s.kind == fuzzygeo::Sigma::Kind::kAbsolute
             ? absl::StrCat("unset: an absolute sigma of ", s.value)
             : absl::StrCat(s.value);
}

// The parameters of every distance method (--method itself is added by the caller).
void AddMethodParameters(CLI::App* cmd, DistanceArgs* d) {
  const DistanceOptions defaults;
  cmd->add_option("--heat-time", d->heat_time_factor,
                  WithDefault("heat method time step factor c in t = c * mean_edge_length^2",
                              defaults.heat_time_factor));
  cmd->add_option("--heat-boundary", d->heat_boundary,
                  WithDefault("heat method on meshes with boundary: averaged (Neumann and "
                              "Dirichlet, Crane et al.) or neumann",
                              fuzzygeo::HeatBoundaryName(defaults.heat_boundary)));
  cmd->add_option("--spectral-eigenpairs", d->spectral_eigenpairs,
                  WithDefault("diffusion, biharmonic: Laplace-Beltrami eigenpairs",
                              defaults.spectral_eigenpairs));
  cmd->add_option("--diffusion-time", d->diffusion_time_factor,
                  WithDefault("diffusion: time t = factor / lambda_2 on the unit-area mesh",
                              defaults.diffusion_time_factor));
}

void AddDistance(CLI::App* cmd, DistanceArgs* d,
                 const DistanceOptions& defaults = DistanceOptions()) {
  cmd->add_option("--method", d->method,
                  WithDefault("distance: dijkstra, heat, diffusion or biharmonic",
                              fuzzygeo::DistanceMethodName(defaults.method)));
  AddMethodParameters(cmd, d);
}

void AddHks(CLI::App* cmd, ScoringArgs* s) {
  const HksDescriptorOptions hks;
  cmd->add_option("--hks-weight", s->hks_weight,
                  WithDefault("ICD + lambda * HKS descriptor distance of matched points, lambda "
                              "per ICD term (0: plain ICD)",
                              ScoringOptions().hks_weight));
  cmd->add_option("--hks-times", s->hks_times,
                  WithDefault("HKS descriptor: number of times", hks.num_times));
  cmd->add_option("--hks-min-time", s->hks_min_time,
                  WithDefault("HKS descriptor: smallest time, times lambda_2", hks.min_time_factor));
  cmd->add_option("--hks-max-time", s->hks_max_time,
                  WithDefault("HKS descriptor: largest time, times lambda_2", hks.max_time_factor));
  cmd->add_option("--hks-eigenpairs", s->hks_eigenpairs,
                  WithDefault("HKS descriptor: Laplace-Beltrami eigenpairs", hks.num_eigenpairs));
}

void AddSigma(CLI::App* cmd, SigmaArgs* s, const IcOptions& defaults = IcOptions()) {
  cmd->add_option("--sigma", s->sigma, "absolute sigma of Eq. 1, in mesh units");
  cmd->add_option("--sigma-fraction", s->sigma_fraction,
                  "sigma as a fraction of the point set's geodesic diameter (default " +
                      SigmaDefault(defaults) + ")");
}

// The IC's p-norm, weighting and normalization (Definition 4.2 and beyond).
void AddIcNorm(CLI::App* cmd, std::string* p, std::string* weighting, std::string* normalize,
               const IcOptions& ic = IcOptions()) {
  cmd->add_option("--p", *p, WithDefault("IC p-norm: a number >= 1 or inf", ic.p));
  cmd->add_option("--weighting", *weighting,
                  WithDefault("IC weighting: area or vertex", fuzzygeo::IcWeightingName(ic.weighting)));
  cmd->add_option("--normalize", *normalize,
                  WithDefault("IC normalization: none or cosine",
                              fuzzygeo::IcNormalizationName(ic.normalization)));
}

void AddScoring(CLI::App* cmd, ScoringArgs* s) {
  cmd->add_option("--scorer", s->scorer,
                  WithDefault("icd or gdd", fuzzygeo::ScorerKindName(ScoringOptions().scorer)));
  const ScoringOptions defaults;
  AddSigma(cmd, &s->sigma, defaults.ic);
  AddIcNorm(cmd, &s->p, &s->weighting, &s->normalize, defaults.ic);
  cmd->add_flag("--gdd-normalize", s->gdd_normalize,
                "GDD: divide distances by each mesh's point-set diameter");
  AddDistance(cmd, &s->distance, defaults.distance);
  AddHks(cmd, s);
}

}  // namespace

int main(int argc, char** argv) {
  GlobalArgs g;
  const char* env = std::getenv("FUZZYGEO_SERVER");
  g.server = (env != nullptr && *env != '\0') ? env : "127.0.0.1:50051";

  CLI::App app{"fuzzygeo: fuzzy geodesics and consistent sparse correspondences (client)"};
  app.require_subcommand(1);
  // Global flags after the verb too: a verb passes the flags it does not know to the app (set
  // before the subcommands are added: they inherit it).
  app.fallthrough();
  app.add_option("--server", g.server, "server HOST:PORT (default $FUZZYGEO_SERVER or 127.0.0.1:50051)");
  app.add_flag("--json", g.json, "print JSON instead of text");
  app.add_option("--timeout", g.timeout_seconds, "deadline of each call, in seconds (0: none)");
  app.add_flag("--tls", g.access.tls,
               "connect with TLS, verifying the server against the system's roots");
  app.add_option("--tls-ca", g.access.tls_ca_file,
                 "connect with TLS, verifying the server against this PEM file (default "
                 "$FUZZYGEO_TLS_CA)");
  app.add_option("--tls-cert", g.access.tls_cert_file,
                 "client certificate (PEM) for mutual TLS (default $FUZZYGEO_TLS_CERT)");
  app.add_option("--tls-key", g.access.tls_key_file,
                 "the client certificate's private key (PEM) (default $FUZZYGEO_TLS_KEY)");
  app.add_option("--tls-server-name", g.access.tls_server_name,
                 "name to check in the server's certificate instead of the address's host");
  app.add_option("--token-file", g.access.token_file,
                 "file holding the bearer token sent with every call (needs TLS) (default "
                 "$FUZZYGEO_TOKEN_FILE)");
  app.add_option("--retries", g.retries,
                 "repeat a call that fails with UNAVAILABLE this many times (a replica "
                 "restarting behind a router), waiting 0.1 s, 0.2 s, ... up to 2 s")
      ->capture_default_str();

  int code = 0;

  std::vector<std::string> files;
  auto* upload = app.add_subcommand("upload", "upload mesh files (OFF, OBJ, PLY, STL)");
  upload->add_option("files", files, "mesh files")->required();
  upload->callback([&] { code = Upload(g, files); });

  std::string mesh;
  auto* info = app.add_subcommand("info", "statistics of a mesh");
  info->add_option("mesh", mesh, "mesh file or id")->required();
  info->callback([&] { code = Info(g, mesh); });

  app.add_subcommand("list", "list stored meshes")->callback([&] { code = List(g); });

  std::vector<std::string> ids;
  auto* del = app.add_subcommand("delete", "delete stored meshes");
  del->add_option("ids", ids, "mesh ids")->required();
  del->callback([&] { code = Delete(g, ids); });

  app.add_subcommand("stats", "server statistics (cache, store, uptime)")->callback([&] {
    code = Stats(g);
  });
  app.add_subcommand("health", "check the server's health service")->callback([&] {
    code = Health(g);
  });

  FeaturesArgs fa;
  auto* features = app.add_subcommand("features", "feature points: most persistent HKS maxima");
  features->add_option("mesh", fa.mesh, "mesh file or id")->required();
  features->add_option("--count", fa.count, WithDefault("how many points (m)", FeatureOptions().count));
  features->add_option("--time", fa.time_scale, "HKS time scale on the unit-area mesh (0: default)");
  features->add_option("--min-separation", fa.min_separation,
                       "minimum geodesic distance between points, as a fraction of the diameter");
  features->add_option("--eigenpairs", fa.num_eigenpairs,
                       WithDefault("Laplace-Beltrami eigenpairs",
                                   fuzzygeo::SpectrumOptions().num_eigenpairs));
  features->add_option("--out", fa.out, "also write the HKS field (.ply, .csv, .npy)");
  features->callback([&] { code = Features(g, fa); });

  MatchArgs ma;
  auto* match = app.add_subcommand(
      "match", "match two shapes without landmarks: sparse correspondence, alternatives, dense map");
  match->add_option("source", ma.source, "source mesh file or id")->required();
  match->add_option("target", ma.target, "target mesh file or id")->required();
  match->add_option("--min-features", ma.min_features, "fewest feature points m (0: default)");
  match->add_option("--max-features", ma.max_features, "most feature points m (0: default)");
  match->add_option("--min-persistence", ma.min_relative_persistence,
                    "relative persistence a feature point needs, in (0, 1] (0: default)");
  match->add_option("--extra-target", ma.extra_target_features,
                    "m' minus the target's own count (default: core's)");
  match->add_option("--alternative-margin", ma.alternative_margin,
                    "relative score margin of the alternatives (0: default)");
  match->add_option("--max-alternatives", ma.max_alternatives, "at most this many (default: core's)");
  match->add_option("--sparse-proxy-above", ma.sparse_proxy_above,
                    "match the sparse stage of a mesh with more vertices on a proxy (default "
                    "60000; 0: never)");
  match->add_option("--sparse-proxy-vertices", ma.sparse_proxy_vertices,
                    "the sparse stage's proxy size (default 25000)");
  match->add_option("--dense", ma.dense,
                    "also the dense map, written as .npy or .csv (columns target, confidence)");
  match->add_option("--html", ma.html,
                    "write a viewer page: both meshes side by side, the matches numbered, the "
                    "dense map as transferred colours (asks for the dense map)");
  match->add_option("--picture", ma.picture,
                    "write both meshes side by side in one PLY: the source coloured by its "
                    "coordinates, the target by the colours the dense map carries over, the "
                    "sparse matches marked (asks for the dense map)");
  match->callback([&] { code = Match(g, ma); });

  DistancesArgs da;
  auto* distances = app.add_subcommand("distances", "geodesic distance fields");
  distances->add_option("mesh", da.mesh, "mesh file or id")->required();
  distances->add_option("--from", da.from, "source vertex ids, comma-separated")->required();
  AddDistance(distances, &da.distance);
  distances->add_option("--out", da.out, "output file: .csv, .npy (#V x sources) or .ply (1 source)")
      ->required();
  distances->callback([&] { code = Distances(g, da); });

  FuzzyArgs fz;
  auto* fuzzy = app.add_subcommand("fuzzy", "a fuzzy geodesic field (Eq. 1), or the sum over pairs");
  fuzzy->add_option("mesh", fz.mesh, "mesh file or id")->required();
  fuzzy->add_option("--pair", fz.pair, "P,Q: the two endpoints");
  fuzzy->add_option("--points", fz.points, "with --sum: the point set");
  fuzzy->add_flag("--sum", fz.sum, "sum of the fuzzy geodesics of all pairs (Figure 1)");
  AddSigma(fuzzy, &fz.sigma);
  AddDistance(fuzzy, &fz.distance);
  fuzzy->add_option("--out", fz.out, "output file: .ply, .csv or .npy")->required();
  fuzzy->callback([&] { code = Fuzzy(g, fz); });

  IcArgs ia;
  auto* ic = app.add_subcommand("ic", "intersection configuration of a point set (Def. 4.2)");
  ic->add_option("mesh", ia.mesh, "mesh file or id")->required();
  ic->add_option("--points", ia.points, "vertex ids, comma-separated")->required();
  AddSigma(ic, &ia.sigma);
  AddIcNorm(ic, &ia.p, &ia.weighting, &ia.normalize);
  AddDistance(ic, &ia.distance);
  ic->add_option("--out", ia.out, "write the P x P matrix (.csv or .npy)");
  ic->callback([&] { code = Ic(g, ia); });

  RankArgs ra;
  auto* rank = app.add_subcommand("rank", "rank the permutations between two point sets (Sec. 5.1)");
  rank->add_option("source", ra.source, "source mesh file or id")->required();
  rank->add_option("target", ra.target, "target mesh file or id")->required();
  rank->add_option("--src-points", ra.source_points, "source vertex ids")->required();
  rank->add_option("--dst-points", ra.target_points, "target vertex ids (same count)")->required();
  AddScoring(rank, &ra.scoring);
  rank->add_option("--top", ra.top, WithDefault("how many permutations", RankOptions().top_k));
  rank->add_option("--search", ra.search,
                   WithDefault("exhaustive or exact", fuzzygeo::RankMethodName(RankOptions().method)));
  rank->add_option("--rank-of", ra.rank_of, "report the rank of this map (repeatable)");
  rank->add_option("--picture", ra.picture, "write both meshes with matched points coloured (.ply)");
  rank->add_option("--html", ra.html,
                   "write a viewer page: both meshes side by side, the matched points numbered");
  rank->add_option("--picture-result", ra.picture_result,
                   "which result --picture and --html draw (1 = best)");
  rank->callback([&] { code = Rank(g, ra); });

  BeamArgs ba;
  auto* beam = app.add_subcommand("beam", "beam search: m source points into m' target points (Sec. 5.2)");
  beam->add_option("source", ba.source, "source mesh file or id")->required();
  beam->add_option("target", ba.target, "target mesh file or id")->required();
  beam->add_option("--src-points", ba.source_points, "m source vertex ids")->required();
  beam->add_option("--dst-points", ba.target_points, "m' >= m target vertex ids")->required();
  AddScoring(beam, &ba.scoring);
  beam->add_option("--top", ba.top, WithDefault("how many maps", BeamOptions().top_k));
  beam->add_option("--prune-from", ba.prune_from,
                   WithDefault("first level that is pruned", BeamOptions().prune_from_level));
  beam->add_option("--width", ba.width, "nodes kept per level (0: the paper's rule)");
  beam->add_option("--picture", ba.picture, "write both meshes with matched points coloured (.ply)");
  beam->add_option("--html", ba.html,
                   "write a viewer page: both meshes side by side, the matched points numbered");
  beam->add_option("--picture-result", ba.picture_result,
                   "which result --picture and --html draw (1 = best)");
  beam->callback([&] { code = Beam(g, ba); });

  EvalArgs ea;
  ea.scoring.gdd_normalize = true;
  auto* eval = app.add_subcommand(
      "eval", "run benchmark manifests through the server (Figure 5, Section 5.2)");
  eval->add_option("manifests", ea.manifests,
                   "manifest files, or names in DATA/shrec07/manifests (e.g. octopus-tips)")
      ->required();
  eval->add_option("--data", ea.data, "data root holding shrec07/ (default $FUZZYGEO_DATA or ../shared/data)");
  eval->add_option("--scorer", ea.scorers, "comma-separated scorers: icd,gdd")->capture_default_str();
  eval->add_option("--report", ea.report_dir, "write per-pair JSON, summary.md and SVG histograms here");
  eval->add_option("--jobs", ea.jobs, "requests in flight")->capture_default_str();
  std::string preset;
  eval->add_option("--preset", preset,
                   "paper: Dijkstra, sigma 10%, p = 1, area weights, no normalization (the "
                   "paper's settings); tuned: heat, sigma 5%, p = 4, area weights, cosine "
                   "normalization (the cross-validated defaults: the same as no preset). Flags "
                   "given explicitly override the preset.");
  CLI::Option* sigma_opt = eval->add_option("--sigma", ea.scoring.sigma.sigma,
                                            "absolute sigma of Eq. 1, in mesh units");
  CLI::Option* fraction_opt =
      eval->add_option("--sigma-fraction", ea.scoring.sigma.sigma_fraction,
                       "sigma as a fraction of the point set's geodesic diameter (default " +
                           SigmaDefault(ScoringOptions().ic) + ")");
  AddIcNorm(eval, &ea.scoring.p, &ea.scoring.weighting, &ea.scoring.normalize,
            ScoringOptions().ic);
  CLI::Option* p_opt = eval->get_option("--p");
  CLI::Option* normalize_opt = eval->get_option("--normalize");
  CLI::Option* weighting_opt = eval->get_option("--weighting");
  eval->add_flag("--gdd-normalize,!--gdd-raw", ea.scoring.gdd_normalize,
                 "GDD on distances divided by each mesh's point-set diameter (default on)");
  CLI::Option* method_opt =
      eval->add_option("--method", ea.scoring.distance.method,
                       WithDefault("distance: dijkstra, heat, diffusion or biharmonic",
                                   fuzzygeo::DistanceMethodName(ScoringOptions().distance.method)));
  AddMethodParameters(eval, &ea.scoring.distance);
  AddHks(eval, &ea.scoring);
  eval->add_option("--prune-from", ea.prune_from,
                   WithDefault("beam manifests: first pruned level", BeamOptions().prune_from_level));
  eval->add_option("--width", ea.beam_width, "beam manifests: nodes per level (0: the paper's rule)");
  eval->add_option("--max-pairs", ea.max_pairs, "only the first N pairs of each manifest (0: all)");
  eval->add_flag("--auto", ea.automatic,
                 "automatic mode: every pair matched without landmarks by MatchShapes (sparse + "
                 "dense map, the server's defaults), scored by the Blended Intrinsic Maps "
                 "benchmark protocol (failed pairs count as error 1); scoring flags do not apply");
  eval->callback([&] {
    if (!preset.empty()) {
      if (preset != "paper" && preset != "tuned") {
        std::fprintf(stderr, "fuzzygeo: INVALID_ARGUMENT: --preset: '%s' is not paper or tuned\n",
                     preset.c_str());
        code = 2;
        return;
      }
      const bool paper = preset == "paper";
      if (method_opt->count() == 0) ea.scoring.distance.method = paper ? "dijkstra" : "heat";
      if (fraction_opt->count() == 0 && sigma_opt->count() == 0) {
        ea.scoring.sigma.sigma_fraction = paper ? 0.1 : 0.05;
      }
      if (p_opt->count() == 0) ea.scoring.p = paper ? "1" : "4";
      if (normalize_opt->count() == 0) ea.scoring.normalize = paper ? "none" : "cosine";
      // Spelled out, so that a preset means the same whatever the defaults become.
      if (weighting_opt->count() == 0) ea.scoring.weighting = "area";
    }
    code = Eval(g, ea);
  });

  CLI11_PARSE(app, argc, argv);
  return code;
}
