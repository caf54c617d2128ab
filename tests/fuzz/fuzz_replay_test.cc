// Replays the fuzzers' seed corpus (tests/fuzz/corpus/<harness>/) and every input that once
// made a harness fail (tests/fuzz/regressions/<harness>/) through the harness bodies, in the
// normal build and under ASan/UBSan, without libFuzzer. For each harness it checks that:
// - the seed corpus is not empty, and every seed and regression input passes;
// - the corpus exercises the harness (FuzzTrace): a mesh harness reads at least one seed into a
//   mesh; the request harness gets an OK from every RPC; the upload harness stores a mesh in
//   every format and gets an OK from every computation it asks for;
// - every regression input reaches the harness (at least one call, not an input skipped
//   whole, such as an empty file);
// and that every folder under corpus/ and regressions/ is a harness's, so that no input is
// left out of the replay by a misspelt folder.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/util/file_util.h"
#include "tests/fuzz/fuzz_targets.h"

namespace fuzzygeo::fuzz {
namespace {

// What the seed corpus of a harness must reach: the names of what it missed (empty: all).
using Coverage = std::function<std::vector<std::string>(const FuzzTrace&)>;

std::vector<std::string> MissingOk(const FuzzTrace& t, const std::vector<RequestKind>& kinds) {
  std::vector<std::string> missing;
  for (RequestKind k : kinds) {
    if (t.ok[static_cast<int>(k)] == 0) missing.push_back(absl::StrCat(RequestKindName(k), " OK"));
  }
  return missing;
}

Coverage ReadsAMesh() {
  return [](const FuzzTrace& t) {
    return t.meshes_accepted > 0 ? std::vector<std::string>{}
                                 : std::vector<std::string>{"a seed read into a mesh"};
  };
}

Coverage EveryRpc() {
  return [](const FuzzTrace& t) {
    std::vector<RequestKind> all;
    for (int k = 0; k < kNumRequestKinds; ++k) all.push_back(static_cast<RequestKind>(k));
    return MissingOk(t, all);
  };
}

struct Harness {
  std::string name;
  std::function<absl::Status(absl::string_view, FuzzTrace*)> run;
  Coverage coverage;
};

// For test names and messages: the harness's name, not its bytes.
void PrintTo(const Harness& h, std::ostream* os) { *os << h.name; }

std::vector<Harness> Harnesses() {
  auto mesh = [](MeshFormat format) {
    return [format](absl::string_view b, FuzzTrace* t) { return FuzzMeshBytes(format, b, t); };
  };
  return {
      {"mesh_off", mesh(MeshFormat::kOff), ReadsAMesh()},
      {"mesh_obj", mesh(MeshFormat::kObj), ReadsAMesh()},
      {"mesh_ply", mesh(MeshFormat::kPly), ReadsAMesh()},
      {"mesh_stl", mesh(MeshFormat::kStl), ReadsAMesh()},
      {"request", FuzzRequests, EveryRpc()},
      {"upload", FuzzUpload,
       [](const FuzzTrace& t) {
         return MissingOk(
             t, {RequestKind::kUploadMesh, RequestKind::kGetDistanceFields,
                 RequestKind::kGetFuzzyGeodesic, RequestKind::kGetIntersectionConfiguration,
                 RequestKind::kRankPermutations, RequestKind::kDetectFeatures});
       }},
  };
}

std::vector<std::string> Entries(const std::string& dir, bool folders) {
  std::vector<std::string> out;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return out;
  while (dirent* e = ::readdir(d)) {
    if (e->d_name[0] == '.') continue;
    struct stat st;
    const std::string path = dir + "/" + e->d_name;
    if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode) == folders) out.push_back(path);
  }
  ::closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> FilesIn(const std::string& dir) { return Entries(dir, false); }

std::string Dir(const std::string& kind, const std::string& harness) {
  return absl::StrCat(FUZZYGEO_FUZZ_DIR, "/", kind, "/", harness);
}

class FuzzReplayTest : public ::testing::TestWithParam<Harness> {};

TEST_P(FuzzReplayTest, SeedCorpusPassesAndExercisesTheHarness) {
  const Harness& h = GetParam();
  const std::vector<std::string> files = FilesIn(Dir("corpus", h.name));
  ASSERT_FALSE(files.empty()) << "no seed corpus for " << h.name << " in " << Dir("corpus", h.name);
  FuzzTrace trace;
  int replayed = 0;
  for (const std::string& f : files) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(f);
    ASSERT_TRUE(bytes.ok()) << bytes.status();
    const absl::Status s = h.run(*bytes, &trace);
    EXPECT_TRUE(s.ok()) << f << ": " << s;
    ++replayed;
  }
  EXPECT_EQ(replayed, static_cast<int>(files.size()));
  EXPECT_THAT(h.coverage(trace), ::testing::IsEmpty())
      << "the seed corpus of " << h.name << " does not reach these (" << trace.calls() << " calls, "
      << trace.unparsed << " records unparsed)";
  std::printf("%s: %d seed inputs, %d calls (%d meshes read, %d refused)\n", h.name.c_str(),
              replayed, trace.calls(), trace.meshes_accepted, trace.meshes_refused);
}

TEST_P(FuzzReplayTest, EverySavedRegressionPassesAndReachesTheHarness) {
  const Harness& h = GetParam();
  const std::vector<std::string> files = FilesIn(Dir("regressions", h.name));
  int replayed = 0;
  for (const std::string& f : files) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(f);
    ASSERT_TRUE(bytes.ok()) << bytes.status();
    FuzzTrace trace;
    const absl::Status s = h.run(*bytes, &trace);
    EXPECT_TRUE(s.ok()) << f << ": " << s;
    EXPECT_GT(trace.calls(), 0) << f << " does not reach the harness (skipped whole)";
    ++replayed;
  }
  EXPECT_EQ(replayed, static_cast<int>(files.size()));
  std::printf("%s: %d regression inputs\n", h.name.c_str(), replayed);
}

INSTANTIATE_TEST_SUITE_P(Harnesses, FuzzReplayTest, ::testing::ValuesIn(Harnesses()),
                         [](const auto& info) { return info.param.name; });

// An input in a folder no harness reads would never be replayed.
TEST(FuzzReplayFoldersTest, EveryInputFolderBelongsToAHarness) {
  std::vector<std::string> names;
  for (const Harness& h : Harnesses()) names.push_back(h.name);
  for (const std::string kind : {"corpus", "regressions"}) {
    const std::string root = absl::StrCat(FUZZYGEO_FUZZ_DIR, "/", kind);
    EXPECT_THAT(FilesIn(root), ::testing::IsEmpty()) << "inputs outside a harness folder";
    for (const std::string& folder : Entries(root, true)) {
      const std::string name = folder.substr(folder.rfind('/') + 1);
      EXPECT_THAT(names, ::testing::Contains(name))
          << folder << " is not a harness's folder (harnesses: " << absl::StrJoin(names, ", ")
          << ")";
    }
  }
}

}  // namespace
}  // namespace fuzzygeo::fuzz
