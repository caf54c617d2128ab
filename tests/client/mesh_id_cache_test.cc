// The CLI's path -> mesh id cache (client/mesh_id_cache.h), on its own and through the real CLI
// and server: global flags after the verb, a file hashed once and then found by its stamp, a
// changed stamp hashed again, a racy file not remembered.
#include "client/mesh_id_cache.h"

#include <fcntl.h>
#include <sys/stat.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::client {
namespace {

using ::fuzzygeo::testing::CommandResult;
using ::fuzzygeo::testing::MakeTempDir;
using ::fuzzygeo::testing::RunCli;
using ::fuzzygeo::testing::ServerProcess;
using ::testing::HasSubstr;

const std::string kIdA(64, 'a'), kIdB(64, 'b');

// Sets the file's mtime to `seconds_ago` seconds before now.
void Age(const std::string& path, int seconds_ago) {
  timespec times[2];
  times[0].tv_sec = times[1].tv_sec = std::time(nullptr) - seconds_ago;
  times[0].tv_nsec = times[1].tv_nsec = 0;
  ASSERT_EQ(::utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
}

std::string WriteFile(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(MeshIdCacheTest, FindsAnIdOnlyForTheSameStamp) {
  const std::string dir = MakeTempDir("idcache");
  const MeshIdCache cache(dir + "/sub/mesh-ids.tsv");  // the folder is created on first write
  const std::string file = WriteFile(dir, "m.off", "0123456789");
  Age(file, 60);
  const FileStamp stamp = *StampOf(file);
  EXPECT_EQ(stamp.size, 10);
  EXPECT_EQ(stamp.path, std::filesystem::absolute(file).lexically_normal().string());
  EXPECT_FALSE(cache.Lookup(stamp).has_value());
  cache.Remember(stamp, kIdA, std::time(nullptr));
  EXPECT_EQ(cache.Lookup(stamp), kIdA);
  FileStamp other = stamp;
  other.size += 1;
  EXPECT_FALSE(cache.Lookup(other).has_value());
  other = stamp;
  other.mtime_ns += 1;
  EXPECT_FALSE(cache.Lookup(other).has_value());
  other = stamp;
  other.inode += 1;
  EXPECT_FALSE(cache.Lookup(other).has_value());
  // A new id for the same path replaces the old entry.
  cache.Remember(stamp, kIdB, std::time(nullptr));
  EXPECT_EQ(cache.Lookup(stamp), kIdB);
  const std::vector<std::string> lines =
      absl::StrSplit(*ReadFileBytes(cache.path()), '\n', absl::SkipEmpty());
  EXPECT_EQ(lines.size(), 1u);
}

TEST(MeshIdCacheTest, DoesNotRememberAFileChangedWithinTheRacyWindow) {
  const std::string dir = MakeTempDir("idcache");
  const MeshIdCache cache(dir + "/mesh-ids.tsv");
  const std::string file = WriteFile(dir, "m.off", "x");
  const FileStamp stamp = *StampOf(file);  // mtime: now
  cache.Remember(stamp, kIdA, std::time(nullptr));
  EXPECT_FALSE(cache.Lookup(stamp).has_value());
  // Read long enough after its last change: remembered.
  cache.Remember(stamp, kIdA, std::time(nullptr) + MeshIdCache::kRacySeconds + 1);
  EXPECT_EQ(cache.Lookup(stamp), kIdA);
}

TEST(MeshIdCacheTest, KeepsTheMostRecentEntriesAndSkipsDamagedLines) {
  const std::string dir = MakeTempDir("idcache");
  const MeshIdCache cache(dir + "/mesh-ids.tsv");
  std::ofstream(cache.path()) << "garbage\n" << kIdA << "\tnot-a-size\t1\t2\t/x\n";
  const std::time_t later = std::time(nullptr) + 3600;
  FileStamp s{"/", 1, 0, 1};
  for (int i = 0; i < MeshIdCache::kMaxEntries + 5; ++i) {
    s.path = absl::StrCat("/nonexistent/mesh", i, ".off");
    cache.Remember(s, i % 2 ? kIdA : kIdB, later);
  }
  const std::vector<std::string> lines =
      absl::StrSplit(*ReadFileBytes(cache.path()), '\n', absl::SkipEmpty());
  EXPECT_EQ(lines.size(), static_cast<size_t>(MeshIdCache::kMaxEntries));
  s.path = "/nonexistent/mesh0.off";
  EXPECT_FALSE(cache.Lookup(s).has_value());  // the oldest went
  s.path = absl::StrCat("/nonexistent/mesh", MeshIdCache::kMaxEntries + 4, ".off");
  EXPECT_EQ(cache.Lookup(s), kIdB);
  // A path with a newline is never written (it would break the line format).
  s.path = "/a\nb";
  cache.Remember(s, kIdA, later);
  EXPECT_FALSE(cache.Lookup(s).has_value());
}

TEST(MeshIdCacheTest, DefaultPathFollowsTheEnvironment) {
  ASSERT_EQ(::setenv("FUZZYGEO_CACHE_DIR", "/tmp/fg", 1), 0);
  EXPECT_EQ(MeshIdCache::DefaultPath(), "/tmp/fg/mesh-ids.tsv");
  ASSERT_EQ(::setenv("FUZZYGEO_CACHE_DIR", "", 1), 0);
  EXPECT_EQ(MeshIdCache::DefaultPath(), "");  // off
  ASSERT_EQ(::unsetenv("FUZZYGEO_CACHE_DIR"), 0);
  ASSERT_EQ(::setenv("XDG_CACHE_HOME", "/tmp/xdg", 1), 0);
  EXPECT_EQ(MeshIdCache::DefaultPath(), "/tmp/xdg/fuzzygeo/mesh-ids.tsv");
  ASSERT_EQ(::unsetenv("XDG_CACHE_HOME"), 0);
  ASSERT_EQ(::setenv("HOME", "/home/u", 1), 0);
  EXPECT_EQ(MeshIdCache::DefaultPath(), "/home/u/.cache/fuzzygeo/mesh-ids.tsv");
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cache_dir_ = MakeTempDir("cli-cache");
    ASSERT_EQ(::setenv("FUZZYGEO_CACHE_DIR", cache_dir_.c_str(), 1), 0);  // the CLI inherits it
    server_ = std::make_unique<ServerProcess>(std::vector<std::string>{"--store", "memory"});
    ASSERT_TRUE(server_->ok()) << "server did not start; log: " << server_->log_path();
  }
  void TearDown() override {
    if (server_) {
      EXPECT_EQ(server_->Stop(), 0);
    }
    ::unsetenv("FUZZYGEO_CACHE_DIR");
  }
  std::string cache_dir_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(CliTest, GlobalFlagsAfterTheVerb) {
  const std::string path = MakeTempDir("m") + "/s.off";
  ASSERT_TRUE(WriteMeshFile(MakeIcosphere(1), path).ok());
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--server", server_->address(), "--json", "info", path},
        std::vector<std::string>{"info", path, "--json", "--server", server_->address()},
        std::vector<std::string>{"--server", server_->address(), "info", "--timeout", "30", path,
                                 "--json"}}) {
    CommandResult r = RunCli(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("\"vertices\":42")) << args[0];
  }
  // An unknown flag after the verb is still refused.
  CommandResult bad = RunCli({"--server", server_->address(), "info", path, "--jsn"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.err, HasSubstr("--jsn"));
}

TEST_F(CliTest, AFileIsHashedOnceAndAgainOnlyWhenItsStampChanges) {
  const std::string dir = MakeTempDir("m");
  const std::string path = dir + "/s.off";
  // Two tetrahedra whose files have the same length ("2 0 0" where a has "1 0 0").
  const std::string text_a =
      "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  std::string text_b = text_a;
  text_b.replace(text_b.find("1 0 0"), 1, "2");
  const std::string id_a = MeshContentHash(*ReadMeshFromBytes(text_a, MeshFormat::kOff));
  const std::string id_b = MeshContentHash(*ReadMeshFromBytes(text_b, MeshFormat::kOff));
  ASSERT_NE(id_a, id_b);
  std::ofstream(path) << text_a;
  Age(path, 60);
  const auto info = [&] {
    CommandResult r = RunCli({"--server", server_->address(), "--json", "info", path});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out;
  };
  EXPECT_THAT(info(), HasSubstr(id_a));
  const std::string table = *ReadFileBytes(cache_dir_ + "/mesh-ids.tsv");
  EXPECT_THAT(table, HasSubstr(absl::StrCat(id_a, "\t", text_a.size(), "\t")));
  // Same size, same mtime, same inode (rewritten in place): the cache answers, like git's index
  // (the file is not read: the server is asked about the remembered id).
  const FileStamp before = *StampOf(path);
  { std::fstream(path, std::ios::in | std::ios::out) << text_b; }
  timespec times[2] = {{before.mtime_ns / 1000000000, before.mtime_ns % 1000000000},
                       {before.mtime_ns / 1000000000, before.mtime_ns % 1000000000}};
  ASSERT_EQ(::utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
  ASSERT_EQ(StampOf(path)->inode, before.inode);
  EXPECT_THAT(info(), HasSubstr(id_a));
  // A new mtime: read, hashed and uploaded again.
  Age(path, 30);
  EXPECT_THAT(info(), HasSubstr(id_b));
  // Just written (racy): used, but not remembered.
  std::ofstream(path) << text_a;
  EXPECT_THAT(info(), HasSubstr(id_a));
  EXPECT_THAT(*ReadFileBytes(cache_dir_ + "/mesh-ids.tsv"), HasSubstr(id_b));
  EXPECT_THAT(*ReadFileBytes(cache_dir_ + "/mesh-ids.tsv"), ::testing::Not(HasSubstr(id_a)));
}

}  // namespace
}  // namespace fuzzygeo::client
