// The CLI's verbs, one function each, with their arguments already parsed (main.cc owns the
// command-line parsing, so CLI11 stays in one file). Each returns the process exit code and
// prints results on stdout (human-readable, or JSON with --json) and errors on stderr, all
// through one path (RunVerb in commands.cc).
//
// Options left empty or 0 are unset: the request leaves them unset and the server applies
// core's defaults (core/pipeline/scoring_options.h and the options structs it holds); names of
// choices (methods, weightings, ...) are core's (ParseDistanceMethod, ...).
#ifndef FUZZYGEO_CLIENT_COMMANDS_H_
#define FUZZYGEO_CLIENT_COMMANDS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/client.h"
#include "core/geodesic/distance_solver.h"
#include "fuzzygeo/v1/service.pb.h"

namespace fuzzygeo::client {

struct GlobalArgs {
  std::string server;   // HOST:PORT
  bool json = false;
  double timeout_seconds = 0;  // 0: no client deadline
  AccessFiles access;          // --tls, --tls-ca, --tls-cert, --tls-key, --token-file, ...
  int retries = 2;  // calls repeated after UNAVAILABLE (backoff 0.1 s, doubling)
};

struct DistanceArgs {
  std::string method;             // dijkstra | heat | diffusion | biharmonic; "": default
  double heat_time_factor = 0;    // 0: default
  int spectral_eigenpairs = 0;    // diffusion, biharmonic; 0: default
  double diffusion_time_factor = 0;  // diffusion: t = factor / lambda_2; 0: default
  std::string heat_boundary;      // heat: averaged | neumann; "": default
};

struct SigmaArgs {
  double sigma = 0;           // absolute; 0 = unset
  double sigma_fraction = 0;  // of the point-set diameter; 0 = unset
};

int Upload(const GlobalArgs& g, const std::vector<std::string>& files);
int Info(const GlobalArgs& g, const std::string& mesh);
int List(const GlobalArgs& g);
int Delete(const GlobalArgs& g, const std::vector<std::string>& meshes);
int Stats(const GlobalArgs& g);
int Health(const GlobalArgs& g);

struct FeaturesArgs {
  std::string mesh;
  int count = 0;  // 0: core's FeatureOptions().count
  double time_scale = 0;
  double min_separation = 0;
  int num_eigenpairs = 0;
  std::string out;  // optional: HKS field as .ply/.csv/.npy
};
int Features(const GlobalArgs& g, const FeaturesArgs& a);

struct MatchArgs {
  std::string source, target;  // mesh files or ids
  int min_features = 0, max_features = 0;  // 0: core's defaults
  double min_relative_persistence = 0;     // 0: core's default
  int extra_target_features = -1;          // -1: unset (core's default)
  double alternative_margin = 0;           // 0: core's default
  int max_alternatives = -1;               // -1: unset
  int sparse_proxy_above = -1;             // -1: unset (the server's 60000; 0: never)
  int sparse_proxy_vertices = -1;          // -1: unset (the server's 25000)
  std::string dense;  // optional: the dense map as .npy / .csv (columns target, confidence)
  std::string html;   // optional: the viewer page (matches numbered, dense map as colours)
  std::string picture;  // optional: both meshes in one PLY, coloured by the dense map
};
int Match(const GlobalArgs& g, const MatchArgs& a);

struct DistancesArgs {
  std::string mesh;
  std::string from;  // comma-separated vertex ids
  DistanceArgs distance;
  std::string out;   // .csv | .npy | .ply
};
int Distances(const GlobalArgs& g, const DistancesArgs& a);

struct FuzzyArgs {
  std::string mesh;
  std::string pair;    // "P,Q"
  std::string points;  // with sum: "a,b,c,..."
  bool sum = false;
  SigmaArgs sigma;
  DistanceArgs distance;
  std::string out;
};
int Fuzzy(const GlobalArgs& g, const FuzzyArgs& a);

struct IcArgs {
  std::string mesh;
  std::string points;
  SigmaArgs sigma;
  std::string p;          // a number >= 1 or "inf"; "": default
  std::string weighting;  // area | vertex; "": default
  std::string normalize;  // none | cosine; "": default
  DistanceArgs distance;
  std::string out;  // optional .csv/.npy of the P x P matrix
};
int Ic(const GlobalArgs& g, const IcArgs& a);

struct ScoringArgs {
  std::string scorer;  // icd | gdd; "": default
  SigmaArgs sigma;
  std::string p;
  std::string weighting;
  std::string normalize;  // IC normalization: none | cosine
  bool gdd_normalize = false;
  DistanceArgs distance;
  // ICD + lambda * HKS descriptor distance (0: plain ICD); the others 0 = server defaults.
  double hks_weight = 0;
  int hks_times = 0;
  double hks_min_time = 0, hks_max_time = 0;
  int hks_eigenpairs = 0;
};

struct RankArgs {
  std::string source, target;
  std::string source_points, target_points;
  ScoringArgs scoring;
  int top = 0;         // 0: default
  std::string search;  // exhaustive | exact; "": default
  std::vector<std::string> rank_of;  // maps "a,b,c"
  std::string picture;  // optional: both meshes with the matched points coloured (.ply)
  std::string html;     // optional: the viewer page (core/io/correspondence_page.h)
  int picture_result = 1;  // which result --picture and --html draw (1 = the best)
};
int Rank(const GlobalArgs& g, const RankArgs& a);

struct BeamArgs {
  std::string source, target;
  std::string source_points, target_points;
  ScoringArgs scoring;
  int top = 0;  // 0: default
  int prune_from = 0;
  long width = 0;
  std::string picture;
  std::string html;
  int picture_result = 1;
};
int Beam(const GlobalArgs& g, const BeamArgs& a);

// The scoring flags as the request message (shared by rank, beam and eval).
absl::StatusOr<fuzzygeo::v1::ScoringOptions> ScoringToProto(const ScoringArgs& a);

// The distance method a request with these flags uses (`defaults.method` when unset): for
// messages.
std::string EffectiveMethodName(const DistanceArgs& a,
                                const fuzzygeo::DistanceOptions& defaults = {});

}  // namespace fuzzygeo::client

#endif  // FUZZYGEO_CLIENT_COMMANDS_H_
