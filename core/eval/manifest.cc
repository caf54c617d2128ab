#include "core/eval/manifest.h"

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "core/util/file_util.h"

namespace fuzzygeo {
namespace {

using nlohmann::json;

absl::Status Bad(const std::string& path, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": ", what));
}

absl::StatusOr<std::string> GetString(const json& j, const char* key, const std::string& path,
                                      bool required = true) {
  if (!j.contains(key)) {
    if (!required) return std::string();
    return Bad(path, absl::StrCat("missing field '", key, "'"));
  }
  if (!j[key].is_string()) return Bad(path, absl::StrCat("field '", key, "' must be a string"));
  return j[key].get<std::string>();
}

absl::StatusOr<std::vector<int>> GetInts(const json& j, const char* key, const std::string& path,
                                         bool required = true) {
  if (!j.contains(key)) {
    if (!required) return std::vector<int>();
    return Bad(path, absl::StrCat("missing field '", key, "'"));
  }
  if (!j[key].is_array()) return Bad(path, absl::StrCat("field '", key, "' must be an array"));
  std::vector<int> out;
  for (size_t i = 0; i < j[key].size(); ++i) {
    const json& v = j[key][i];
    if (!v.is_number_integer()) {
      return Bad(path, absl::StrCat(key, "[", i, "] = ", v.dump(), " is not an integer"));
    }
    out.push_back(v.get<int>());
  }
  return out;
}

absl::Status CheckDistinct(const std::vector<int>& v, const char* key, const std::string& path) {
  std::set<int> seen;
  for (size_t i = 0; i < v.size(); ++i) {
    if (v[i] < 0) return Bad(path, absl::StrCat(key, "[", i, "] = ", v[i], " is negative"));
    if (!seen.insert(v[i]).second) {
      return Bad(path, absl::StrCat(key, "[", i, "] = ", v[i], " appears twice"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<std::pair<int, int>> Manifest::Pairs() const {
  std::vector<int> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::pair<int, int>> out;
  for (size_t i = 0; i < sorted.size(); ++i) {
    for (size_t j = i + 1; j < sorted.size(); ++j) out.emplace_back(sorted[i], sorted[j]);
  }
  return out;
}

std::string Manifest::MeshPath(const std::string& shrec07_dir, int id) const {
  return absl::StrCat(shrec07_dir, "/",
                      absl::StrReplaceAll(mesh_template, {{"{id}", std::to_string(id)}}));
}

std::string Manifest::LandmarksPath(const std::string& shrec07_dir, int id) const {
  return absl::StrCat(shrec07_dir, "/",
                      absl::StrReplaceAll(landmarks_template, {{"{id}", std::to_string(id)}}));
}

absl::StatusOr<Manifest> LoadManifest(const std::string& path) {
  absl::StatusOr<std::string> text = ReadFileBytes(path);
  if (!text.ok()) return text.status();
  return ParseManifest(*text, path);
}

absl::StatusOr<Manifest> ParseManifest(const std::string& json_text, const std::string& path) {
  json j = json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Bad(path, "not valid JSON");
  if (!j.is_object()) return Bad(path, "the manifest must be a JSON object");
  Manifest m;
  m.path = path;
  absl::StatusOr<std::string> s;
  if (s = GetString(j, "name", path); !s.ok()) return s.status();
  m.name = *s;
  if (s = GetString(j, "task", path); !s.ok()) return s.status();
  if (*s == "permutation") {
    m.task = ManifestTask::kPermutation;
  } else if (*s == "beam") {
    m.task = ManifestTask::kBeam;
  } else {
    return Bad(path, absl::StrCat("task = '", *s, "': expected 'permutation' or 'beam'"));
  }
  if (s = GetString(j, "category", path, false); !s.ok()) return s.status();
  m.category = *s;
  if (s = GetString(j, "mesh", path); !s.ok()) return s.status();
  m.mesh_template = *s;
  if (s = GetString(j, "landmarks", path); !s.ok()) return s.status();
  m.landmarks_template = *s;
  if (s = GetString(j, "note", path, false); !s.ok()) return s.status();
  m.note = *s;
  if (s = GetString(j, "pairs", path, false); !s.ok()) return s.status();
  if (!s->empty() && *s != "all-unordered") {
    return Bad(path, absl::StrCat("pairs = '", *s, "': only 'all-unordered' is supported"));
  }
  absl::StatusOr<std::vector<int>> v;
  if (v = GetInts(j, "ids", path); !v.ok()) return v.status();
  m.ids = *v;
  if (v = GetInts(j, "excluded", path, false); !v.ok()) return v.status();
  m.excluded = *v;
  if (v = GetInts(j, "points", path); !v.ok()) return v.status();
  m.points = *v;
  if (v = GetInts(j, "target_points", path, m.task == ManifestTask::kBeam); !v.ok()) {
    return v.status();
  }
  m.target_points = *v;
  if (absl::Status st = CheckDistinct(m.ids, "ids", path); !st.ok()) return st;
  if (m.ids.size() < 2) return Bad(path, "ids: at least two meshes are needed for a pair");
  if (absl::Status st = CheckDistinct(m.points, "points", path); !st.ok()) return st;
  if (m.points.size() < 2) return Bad(path, "points: at least two points are needed");
  if (m.task == ManifestTask::kBeam) {
    if (absl::Status st = CheckDistinct(m.target_points, "target_points", path); !st.ok()) return st;
    if (m.target_points.size() < m.points.size()) {
      return Bad(path, absl::StrCat("target_points has ", m.target_points.size(),
                                    " rows, fewer than points (", m.points.size(), ")"));
    }
  }
  const size_t range = m.task == ManifestTask::kBeam ? m.target_points.size() : m.points.size();
  if (!j.contains("correct") || !j["correct"].is_array() || j["correct"].empty()) {
    return Bad(path, "missing field 'correct' (a non-empty array of maps)");
  }
  bool has_identity = false;
  for (size_t k = 0; k < j["correct"].size(); ++k) {
    const json& c = j["correct"][k];
    if (!c.is_array() || c.size() != m.points.size()) {
      return Bad(path, absl::StrCat("correct[", k, "] must be an array of ", m.points.size(),
                                    " positions"));
    }
    std::vector<int> map;
    std::set<int> used;
    for (size_t i = 0; i < c.size(); ++i) {
      if (!c[i].is_number_integer() || c[i].get<int>() < 0 ||
          c[i].get<int>() >= static_cast<int>(range)) {
        return Bad(path, absl::StrCat("correct[", k, "][", i, "] = ", c[i].dump(),
                                      " is not a position in 0..", range - 1));
      }
      if (!used.insert(c[i].get<int>()).second) {
        return Bad(path, absl::StrCat("correct[", k, "] maps two points to position ",
                                      c[i].get<int>()));
      }
      map.push_back(c[i].get<int>());
    }
    bool identity = true;
    for (size_t i = 0; i < map.size(); ++i) identity = identity && map[i] == static_cast<int>(i);
    has_identity = has_identity || identity;
    if (std::find(m.correct.begin(), m.correct.end(), map) != m.correct.end()) {
      return Bad(path, absl::StrCat("correct[", k, "] repeats an earlier map"));
    }
    m.correct.push_back(std::move(map));
  }
  if (!has_identity) return Bad(path, "correct: the identity map must be one of the correct maps");
  return m;
}

}  // namespace fuzzygeo
