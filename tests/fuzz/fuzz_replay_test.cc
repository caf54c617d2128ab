// Replays the fuzzers' seed corpus (tests/fuzz/corpus/<harness>/) and every input that once
// made a harness fail (tests/fuzz/regressions/<harness>/) through the harness bodies, in the
// normal build and under ASan/UBSan, without libFuzzer.
#include <dirent.h>

#include <algorithm>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/util/file_util.h"
#include "tests/fuzz/fuzz_targets.h"

namespace fuzzygeo::fuzz {
namespace {

struct Harness {
  std::string name;
  std::function<absl::Status(absl::string_view)> run;
};

// For test names and messages: the harness's name, not its bytes.
void PrintTo(const Harness& h, std::ostream* os) { *os << h.name; }

std::vector<Harness> Harnesses() {
  return {
      {"mesh_off", [](absl::string_view b) { return FuzzMeshBytes(MeshFormat::kOff, b); }},
      {"mesh_obj", [](absl::string_view b) { return FuzzMeshBytes(MeshFormat::kObj, b); }},
      {"mesh_ply", [](absl::string_view b) { return FuzzMeshBytes(MeshFormat::kPly, b); }},
      {"mesh_stl", [](absl::string_view b) { return FuzzMeshBytes(MeshFormat::kStl, b); }},
      {"request", FuzzRequests},
      {"upload", FuzzUpload},
  };
}

std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> out;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return out;
  while (dirent* e = ::readdir(d)) {
    if (e->d_name[0] != '.') out.push_back(dir + "/" + e->d_name);
  }
  ::closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

class FuzzReplayTest : public ::testing::TestWithParam<Harness> {};

TEST_P(FuzzReplayTest, SeedCorpusPasses) {
  const std::vector<std::string> files =
      FilesIn(std::string(FUZZYGEO_FUZZ_DIR) + "/corpus/" + GetParam().name);
  ASSERT_FALSE(files.empty()) << "no seed corpus for " << GetParam().name;
  for (const std::string& f : files) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(f);
    ASSERT_TRUE(bytes.ok()) << bytes.status();
    EXPECT_TRUE(GetParam().run(*bytes).ok()) << f << ": " << GetParam().run(*bytes);
  }
}

TEST_P(FuzzReplayTest, SavedRegressionsPass) {
  for (const std::string& f :
       FilesIn(std::string(FUZZYGEO_FUZZ_DIR) + "/regressions/" + GetParam().name)) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(f);
    ASSERT_TRUE(bytes.ok()) << bytes.status();
    EXPECT_TRUE(GetParam().run(*bytes).ok()) << f << ": " << GetParam().run(*bytes);
  }
}

INSTANTIATE_TEST_SUITE_P(Harnesses, FuzzReplayTest, ::testing::ValuesIn(Harnesses()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace fuzzygeo::fuzz
