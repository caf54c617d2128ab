// Benchmark manifests (../shared/data/shrec07/manifests/*.json, described in its README.md):
// which meshes, which landmark rows form the point set S, and which maps are correct.
#ifndef FUZZYGEO_CORE_EVAL_MANIFEST_H_
#define FUZZYGEO_CORE_EVAL_MANIFEST_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace fuzzygeo {

enum class ManifestTask {
  kPermutation,  // Section 5.1: S and h(S) given, rank the m! permutations
  kBeam,         // Section 5.2: m points into m' target points, beam search
};

struct Manifest {
  std::string name;
  ManifestTask task = ManifestTask::kPermutation;
  std::string category;
  std::string mesh_template;      // relative to the data root's shrec07/ folder, "{id}" replaced
  std::string landmarks_template;
  std::vector<int> ids;
  std::vector<int> excluded;
  std::vector<int> points;         // landmark rows forming S (m of them)
  std::vector<int> target_points;  // beam only: landmark rows on B (m' >= m)
  // Every correct map: c[i] = position on B (in points, or target_points for beam) of
  // position i on A. The identity is one of them.
  std::vector<std::vector<int>> correct;
  std::string note;
  std::string path;  // where it was loaded from

  int m() const { return static_cast<int>(points.size()); }
  // Every unordered pair of ids (a < b), mapping A = a to B = b, in increasing order.
  std::vector<std::pair<int, int>> Pairs() const;
  // Paths under `shrec07_dir` (the folder holding meshes/, gt/, manifests/).
  std::string MeshPath(const std::string& shrec07_dir, int id) const;
  std::string LandmarksPath(const std::string& shrec07_dir, int id) const;
};

// Parses and validates a manifest: required fields and their types, points and target_points
// distinct and non-negative, every correct map a valid injective map of the right length, the
// identity among them. Errors name the file, the field and the value.
absl::StatusOr<Manifest> LoadManifest(const std::string& path);
absl::StatusOr<Manifest> ParseManifest(const std::string& json_text, const std::string& path);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_MANIFEST_H_
