// `fuzzygeo eval`: runs benchmark manifests through the server and reports the paper's
// Figure 5 statistics (permutation manifests) or the Section 5.2 beam results.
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
  // Automatic mode (the paper's pipeline): HKS feature points instead of landmarks, m on A into
  // m' on B by beam search, scored by the correspondence benchmark's geodesic error.
  bool automatic = false;
  int auto_m = 0;         // 0: the manifest's m
  int auto_m_target = 0;  // 0: the manifest's m' (beam manifests) or m + 2
};

int Eval(const GlobalArgs& g, const EvalArgs& a);

}  // namespace fuzzygeo::client

#endif  // FUZZYGEO_CLIENT_EVAL_H_
