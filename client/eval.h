// `fuzzygeo eval`: runs benchmark manifests through the server and reports the paper's
// Figure 5 statistics (permutation manifests) or the Section 5.2 beam results, or with --auto
// the MatchShapes pipeline's correspondences scored by the benchmark protocol.
#ifndef FUZZYGEO_CLIENT_EVAL_H_
#define FUZZYGEO_CLIENT_EVAL_H_

#include <string>
#include <vector>

#include "client/commands.h"

namespace fuzzygeo::client {

struct EvalArgs {
  std::vector<std::string> manifests;  // paths, or names looked up in DATA/shrec07/manifests/
  std::string data;                    // data root holding shrec07/ (default $FUZZYGEO_DATA
                                       // or ../shared/data)
  std::string scorers = "icd,gdd";
  std::string report_dir;              // per-pair JSON, summary.md, histograms (SVG)
  int jobs = 4;                        // requests in flight (the server runs 1 per core)
  ScoringArgs scoring;                 // distance method, sigma, p, weighting, gdd_normalize
  int prune_from = 0;                  // beam manifests; 0 = the paper's 5
  long beam_width = 0;                 // beam manifests; 0 = the paper's rule
  int max_pairs = 0;                   // 0 = every pair (a smaller number for quick runs)
  // Automatic mode (issue 13): every pair matched by MatchShapes (sparse + dense map, the
  // server's defaults; scoring flags do not apply), scored by the benchmark protocol of Blended
  // Intrinsic Maps (core/eval/dense_benchmark.h).
  bool automatic = false;
};

int Eval(const GlobalArgs& g, const EvalArgs& a);

}  // namespace fuzzygeo::client

#endif  // FUZZYGEO_CLIENT_EVAL_H_
