// The browsable part of an evaluation report (`fuzzygeo eval ... --report DIR`): DIR/index.html,
// a table of every evaluated pair, whose rows open that pair in the correspondence viewer
// (core/io/correspondence_page.h), one self-contained page per manifest in DIR/viewer/ holding
// the manifest's meshes once and one view per (scorer, pair).
//
// What a view shows: for permutation manifests, the manifest's points matched by the ground
// truth (the identity), captioned with where the scorer ranked the correct maps; for beam
// manifests, the best leaf (source point i -> target point best_map[i]), captioned with its
// score and how many of its points are correct; for automatic results (`eval --auto`),
// MatchShapes' sparse matches, captioned with the dense map's mean error on the manifest's
// points (or the failure). The dense map itself is not shown (190 pairs of 25k-vertex maps
// would make the page tens of MB; `fuzzygeo match --html` shows one pair's).
#ifndef FUZZYGEO_CORE_EVAL_REPORT_VIEWER_H_
#define FUZZYGEO_CORE_EVAL_REPORT_VIEWER_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/eval/manifest_eval.h"

namespace fuzzygeo {

// Reads each manifest's meshes and landmarks again from `shrec07_dir` (the folder holding
// meshes/, gt/, manifests/) and writes DIR/index.html and DIR/viewer/<manifest>.html.
// `three_js_dir`: where Debian's libjs-three is (CorrespondencePageOptions).
absl::Status WriteReportViewer(const std::string& dir, const std::vector<ManifestResult>& results,
                               const std::string& shrec07_dir,
                               const std::string& three_js_dir = "/usr/share/javascript/three");

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_REPORT_VIEWER_H_
