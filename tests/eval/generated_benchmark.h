// Generated shapes whose correspondence is known exactly, and a SHREC'07-shaped data folder
// built from them, for testing the matching pipeline and `eval --auto` end to end without the
// licensed data.
#ifndef FUZZYGEO_TESTS_EVAL_GENERATED_BENCHMARK_H_
#define FUZZYGEO_TESTS_EVAL_GENERATED_BENCHMARK_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo::testing {

// A six-arm star (arms along six icosahedron directions, lengths 0.8 .. 1.8, so that no two
// arms are alike): MatchShapes' features are its six tips.
StarShape MakeTestStar();

// `mesh` rotated, translated and re-indexed: vertex v becomes vertex perm[v].
Mesh MovedAndReindexed(const Mesh& mesh, std::vector<VertexId>* perm);

// A data root (the folder holding shrec07/) written under `parent`:
//   shrec07/meshes/1.off  the test star; 2.off  it moved and re-indexed (vertex v of 1 is
//                         perm[v] of 2); 3.off  an ellipsoid, with too few features for
//                         MatchShapes (FAILED_PRECONDITION);
//   shrec07/gt/<id>.vts   six landmarks: the star's tips (on 2 their images; on 3 vertices
//                         0..5); gt/1.sym.info swaps landmarks 0 and 1;
//   shrec07/manifests/stars.json  a permutation manifest over ids 1, 2, 3 with points 0..5 and
//                         two correct maps (the identity and the swap of positions 0 and 1).
// Pair 1-2 has a known answer (error 0 everywhere); pairs 1-3 and 2-3 fail.
struct GeneratedBenchmark {
  std::string root;                // data root (pass as --data)
  std::string manifest;            // path of shrec07/manifests/stars.json
  StarShape star;                  // mesh 1
  std::vector<VertexId> perm;      // mesh 1 vertex v = mesh 2 vertex perm[v]
};
absl::StatusOr<GeneratedBenchmark> WriteGeneratedBenchmark(const std::string& parent);

}  // namespace fuzzygeo::testing

#endif  // FUZZYGEO_TESTS_EVAL_GENERATED_BENCHMARK_H_
