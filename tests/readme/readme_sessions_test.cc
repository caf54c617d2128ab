// Runs the console sessions of README.md against a real server and compares their output, so
// that the README cannot go stale.
//
// The rules (a comment next to the README's first session repeats them):
// - Every ```console block of README.md is a session. A line starting with "$ " is a command
//   (one ending in a backslash continues on the next line); the lines after it, up to the next
//   command or the end of the block, are its expected output: stdout and stderr together.
// - In the expected output a line "..." matches any number of lines, none included; every
//   other line must equal the actual line exactly. Exit statuses are not compared: a command
//   that fails says why in its output.
// - A session runs as one bash process (--noprofile --norc, stdin /dev/null, LC_ALL=C) from the
//   repository root, its commands in order, so variables and `cd` carry over between them.
//   FUZZYGEO_SERVER points at a fuzzygeo-server of this build started for the session alone
//   (127.0.0.1 port 0, --store memory; its exit is checked like every test server's), and the
//   build's client folder comes first on PATH, so `fuzzygeo` is the CLI under test.
// - A session whose commands mention ../shared/data needs the SHREC'07 data: it is skipped,
//   saying so, when ../shared/data/shrec07 is absent, and fails when CI=true.
// - A block opts out of the test with the line `<!-- readme-test: skip REASON -->` as the last
//   non-blank line before its opening fence (an HTML comment, so the rendered README does not
//   show it); it is then listed as skipped, with the reason.
// Each session is one test case, named after the heading above it (ReadmeSessions/A_session, a
// suffix _2, _3 for further blocks under one heading), read from README.md when the test runs.
// README.md is a build dependency of this test (tests/CMakeLists.txt), so the build after an
// edit lists the sessions again for ctest: a new block is covered without changing this file.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

constexpr char kReadme[] = FUZZYGEO_SOURCE_DIR "/README.md";
constexpr absl::string_view kSkipMarker = "readme-test: skip";  // in an HTML comment
constexpr absl::string_view kAnyLines = "...";
// Bounds a hung session (the README's take seconds); ctest's own timeout is longer.
constexpr auto kSessionLimit = std::chrono::seconds(540);

struct Command {
  std::string text;                   // without the "$ ", continuation lines joined by "\n"
  std::vector<std::string> expected;  // expected output lines, "..." included
};

struct Session {
  std::string name;  // test name, from the heading above the block
  int line = 0;      // README line of the opening fence (1-based)
  std::vector<Command> commands;
  std::string skip_reason;  // non-empty: opted out
};

// For test names and messages: the session's name, not its bytes (nor its line, which moves).
void PrintTo(const Session& s, std::ostream* os) { *os << s.name; }

std::string Slug(absl::string_view heading) {
  std::string out;
  for (char c : heading) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      out += c;
    } else if (!out.empty() && out.back() != '_') {
      out += '_';
    }
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out.empty() ? "top" : out;
}

// A fence that closes a block: backticks only (CommonMark: no info string on a closing fence).
bool IsClosingFence(absl::string_view line) {
  line = absl::StripTrailingAsciiWhitespace(line);
  return line.size() >= 3 && line.find_first_not_of('`') == absl::string_view::npos;
}

std::vector<Session> ParseSessions(const std::string& text) {
  const std::vector<std::string> lines = absl::StrSplit(text, '\n');
  std::vector<Session> sessions;
  std::string heading = "top";
  std::map<std::string, int> per_heading;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (absl::StartsWith(l, "#")) {
      heading = Slug(absl::StripLeadingAsciiWhitespace(absl::StripPrefix(l, "#")));
      continue;
    }
    if (absl::StartsWith(l, "```") && !absl::StartsWith(l, "```console")) {
      // Another fenced block: skip to its end, so nothing inside it counts.
      for (++i; i < lines.size() && !IsClosingFence(lines[i]); ++i) {
      }
      continue;
    }
    if (!absl::StartsWith(l, "```console")) continue;
    Session s;
    s.line = static_cast<int>(i) + 1;
    const int n = ++per_heading[heading];
    s.name = n == 1 ? heading : absl::StrCat(heading, "_", n);
    for (size_t j = i; j-- > 0;) {
      absl::string_view before = absl::StripAsciiWhitespace(lines[j]);
      if (before.empty()) continue;
      if (absl::ConsumePrefix(&before, "<!--") && absl::ConsumeSuffix(&before, "-->")) {
        before = absl::StripAsciiWhitespace(before);
        if (absl::ConsumePrefix(&before, kSkipMarker)) {
          s.skip_reason = std::string(absl::StripAsciiWhitespace(before));
          if (s.skip_reason.empty()) s.skip_reason = "(no reason given)";
        }
      }
      break;
    }
    for (++i; i < lines.size() && !IsClosingFence(lines[i]); ++i) {
      if (absl::StartsWith(lines[i], "$ ")) {
        Command c{lines[i].substr(2), {}};
        while (absl::EndsWith(c.text, "\\") && i + 1 < lines.size()) c.text += "\n" + lines[++i];
        s.commands.push_back(std::move(c));
      } else if (!s.commands.empty()) {
        s.commands.back().expected.push_back(lines[i]);
      } else {
        s.commands.push_back({"", {lines[i]}});  // output before any command: reported below
      }
    }
    sessions.push_back(std::move(s));
  }
  return sessions;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<Session> ReadmeSessions() { return ParseSessions(ReadAll(kReadme)); }

// Whether `actual` matches `expected`, where a line "..." in `expected` stands for any number
// of lines.
bool LinesMatch(const std::vector<std::string>& expected, const std::vector<std::string>& actual) {
  // reach[j]: expected[0, i) can match actual[0, j).
  std::vector<bool> reach(actual.size() + 1, false);
  reach[0] = true;
  for (const std::string& e : expected) {
    std::vector<bool> next(actual.size() + 1, false);
    for (size_t j = 0; j <= actual.size(); ++j) {
      if (e == kAnyLines) {
        next[j] = reach[j] || (j > 0 && next[j - 1]);
      } else {
        next[j] = j > 0 && reach[j - 1] && actual[j - 1] == e;
      }
    }
    reach = std::move(next);
  }
  return reach[actual.size()];
}

std::vector<std::string> OutputLines(const std::string& out) {
  std::vector<std::string> lines = absl::StrSplit(out, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();  // the final newline
  return lines;
}

bool IsDir(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && (std::string(ci) == "true" || std::string(ci) == "1");
}

std::string Dirname(const std::string& path) { return path.substr(0, path.rfind('/')); }

struct SessionRun {
  std::vector<std::optional<std::string>> outputs;  // per command; nullopt: not run
  std::string shell_errors;                         // bash's own stderr (e.g. a syntax error)
  bool timed_out = false;
};

// Runs the session's commands in one bash process, each command's stdout and stderr to a file
// of its own.
SessionRun RunSession(const Session& s, const std::string& server_address) {
  const std::string dir = MakeTempDir("readme");
  std::string script;
  for (size_t k = 0; k < s.commands.size(); ++k) {
    absl::StrAppend(&script, "{ ", s.commands[k].text, "\n} >'", dir, "/", k, ".out' 2>&1\n");
  }
  std::ofstream(dir + "/session.sh") << script;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    const int in = ::open("/dev/null", O_RDONLY);
    const int err = ::open((dir + "/shell.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(in, 0);
    ::dup2(err, 1);
    ::dup2(err, 2);
    if (::chdir(FUZZYGEO_SOURCE_DIR) != 0) std::_Exit(126);
    const char* path = std::getenv("PATH");
    ::setenv("PATH", (Dirname(FUZZYGEO_CLI_BINARY) + ":" + (path ? path : "/usr/bin:/bin")).c_str(),
             1);
    ::setenv("FUZZYGEO_SERVER", server_address.c_str(), 1);
    ::setenv("LC_ALL", "C", 1);
    ::unsetenv("BASH_ENV");
    ::unsetenv("ENV");
    ::execl("/bin/bash", "bash", "--noprofile", "--norc", (dir + "/session.sh").c_str(),
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  SessionRun run;
  const auto until = std::chrono::steady_clock::now() + kSessionLimit;
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) != pid) {
    if (std::chrono::steady_clock::now() > until) {
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      run.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(-pid, SIGKILL);  // anything the session left running in the background
  for (size_t k = 0; k < s.commands.size(); ++k) {
    const std::string out = absl::StrCat(dir, "/", k, ".out");
    if (::access(out.c_str(), F_OK) == 0) {
      run.outputs.push_back(ReadAll(out));
    } else {
      run.outputs.push_back(std::nullopt);
    }
  }
  run.shell_errors = ReadAll(dir + "/shell.err");
  return run;
}

std::string Indent(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) absl::StrAppend(&out, "    ", l, "\n");
  return out.empty() ? "    (nothing)\n" : out;
}

class ReadmeSessionTest : public ::testing::TestWithParam<Session> {};

TEST_P(ReadmeSessionTest, OutputMatchesTheReadme) {
  const Session& s = GetParam();
  if (!s.skip_reason.empty()) {
    GTEST_SKIP() << "README.md:" << s.line << " opts out: " << s.skip_reason;
  }
  ASSERT_FALSE(s.commands.empty())
      << "README.md:" << s.line << ": a console block without commands";
  ASSERT_FALSE(s.commands.front().text.empty())
      << "README.md:" << s.line << ": output lines before the first \"$ \" command";
  bool needs_data = false;
  for (const Command& c : s.commands) needs_data |= absl::StrContains(c.text, "../shared/data");
  const std::string data = std::string(FUZZYGEO_SOURCE_DIR) + "/../shared/data/shrec07";
  if (needs_data && !IsDir(data + "/meshes")) {
    if (InCi()) FAIL() << "README.md:" << s.line << " needs " << data << " (CI=true)";
    GTEST_SKIP() << "README.md:" << s.line << " needs the SHREC'07 data at " << data;
  }
  ServerProcess server({"--store", "memory", "--log-level", "warn"});
  ASSERT_TRUE(server.ok()) << "server did not start; log:\n" << server.LogTail();
  const SessionRun run = RunSession(s, server.address());
  EXPECT_FALSE(run.timed_out) << "the session ran longer than " << kSessionLimit.count() << " s";
  EXPECT_EQ(run.shell_errors, "") << "bash itself complained";
  for (size_t k = 0; k < s.commands.size(); ++k) {
    const Command& c = s.commands[k];
    if (!run.outputs[k].has_value()) {
      ADD_FAILURE() << "README.md:" << s.line << ": not run: $ " << c.text;
      continue;
    }
    const std::vector<std::string> actual = OutputLines(*run.outputs[k]);
    EXPECT_TRUE(LinesMatch(c.expected, actual))
        << "README.md:" << s.line << ": the output of\n  $ " << c.text << "\nis\n"
        << Indent(actual) << "where the README says\n"
        << Indent(c.expected);
  }
}

INSTANTIATE_TEST_SUITE_P(ReadmeSessions, ReadmeSessionTest, ::testing::ValuesIn(ReadmeSessions()),
                         [](const auto& info) { return info.param.name; });

// The parser and the matcher, on their own (so that a broken one cannot pass every session).
TEST(ReadmeSessionRulesTest, TheReadmeHasASession) {
  EXPECT_THAT(ReadmeSessions(), ::testing::Not(::testing::IsEmpty()))
      << kReadme << " has no ```console block";
}

TEST(ReadmeSessionRulesTest, ParsesCommandsOutputsHeadingsAndOptOuts) {
  const std::vector<Session> s = ParseSessions(
      "# Title\n## A session\n```console\n$ echo a \\\n  b\na b\n$ x=1\n$ true\n```\n"
      "```sh\n```console\n$ not a session\n```\n"
      "<!-- readme-test: skip needs a GPU -->\n\n```console\n$ echo c\nc\n```\n"
      "<!-- readme-test: run this -->\n```console\n$ echo d\n```\n");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].name, "A_session");
  EXPECT_EQ(s[0].line, 3);
  ASSERT_EQ(s[0].commands.size(), 3u);
  EXPECT_EQ(s[0].commands[0].text, "echo a \\\n  b");
  EXPECT_THAT(s[0].commands[0].expected, ::testing::ElementsAre("a b"));
  EXPECT_THAT(s[0].commands[1].expected, ::testing::IsEmpty());
  EXPECT_EQ(s[0].skip_reason, "");
  EXPECT_EQ(s[1].name, "A_session_2");
  EXPECT_EQ(s[1].skip_reason, "needs a GPU");
  EXPECT_EQ(s[2].skip_reason, "") << "only \"skip\" opts out";
}

TEST(ReadmeSessionRulesTest, DotsMatchAnyNumberOfLinesAndNothingElseIsLoose) {
  using V = std::vector<std::string>;
  EXPECT_TRUE(LinesMatch(V{"a", "...", "d"}, V{"a", "b", "c", "d"}));
  EXPECT_TRUE(LinesMatch(V{"a", "...", "d"}, V{"a", "d"}));
  EXPECT_TRUE(LinesMatch(V{"..."}, V{}));
  EXPECT_TRUE(LinesMatch(V{}, V{}));
  EXPECT_TRUE(LinesMatch(V{"...", "x", "..."}, V{"a", "x", "b"}));
  EXPECT_FALSE(LinesMatch(V{"a", "...", "d"}, V{"a", "b", "c"}));
  EXPECT_FALSE(LinesMatch(V{"a"}, V{"a", "b"}));
  EXPECT_FALSE(LinesMatch(V{"a", "b"}, V{"a"}));
  EXPECT_FALSE(LinesMatch(V{}, V{"a"}));
  EXPECT_FALSE(LinesMatch(V{"a b"}, V{"a  b"}));
  EXPECT_FALSE(LinesMatch(V{"1401 search nodes"}, V{"1401 search nodes "}));
}

}  // namespace
}  // namespace fuzzygeo::testing
