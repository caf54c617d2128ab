#include "tests/server/server_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

namespace fuzzygeo::testing {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

pid_t Spawn(const std::string& binary, const std::vector<std::string>& args,
            const std::string& out_path, const std::string& err_path) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(binary.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(binary.c_str(), argv.data());
    std::_Exit(127);
  }
  return pid;
}

}  // namespace

std::string MakeTempDir(const std::string& prefix) {
  std::string tmpl = ::testing::TempDir() + "/" + prefix + "XXXXXX";
  char* dir = ::mkdtemp(tmpl.data());
  return dir == nullptr ? std::string() : std::string(dir);
}

std::string DescribeExitStatus(int status) {
  if (status < 0) return "no exit status (not running, or killed after the shutdown timeout)";
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return "killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
           ::strsignal(WTERMSIG(status)) + ")";
  }
  return "wait status " + std::to_string(status);
}

ServerProcess::ServerProcess(std::vector<std::string> args) {
  const std::string dir = MakeTempDir("server");
  const std::string out = dir + "/stdout";
  log_path_ = dir + "/stderr";
  args.push_back("--listen");
  args.push_back("127.0.0.1:0");
  pid_ = Spawn(FUZZYGEO_SERVER_BINARY, args, out, log_path_);
  // Up to 60 s: a bound on a hang only (the server listens within a second, slower under
  // sanitizers).
  for (int i = 0; i < 2400 && port_ == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    const std::string text = ReadAll(out);
    const size_t at = text.find("listening on ");
    const size_t nl = text.find('\n', at);
    if (at != std::string::npos && nl != std::string::npos) {
      const std::string addr = text.substr(at + 13, nl - at - 13);
      port_ = std::atoi(addr.substr(addr.rfind(':') + 1).c_str());
    }
    int status;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      early_exit_status_ = status;
      break;
    }
  }
}

std::string ServerProcess::Log() const { return ReadAll(log_path_); }

std::string ServerProcess::LogTail(int lines) const {
  const std::string log = Log();
  size_t start = log.size();
  if (start > 0 && log[start - 1] == '\n') --start;  // the last line's newline
  for (int n = 0; n < lines && start > 0; ++n) {
    const size_t nl = log.rfind('\n', start - 1);
    start = nl == std::string::npos ? 0 : nl;
  }
  return log.substr(start == 0 ? 0 : start + 1);
}

bool ServerProcess::WaitForLog(const std::string& text, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (Log().find(text) == std::string::npos) {
    int status;
    if (pid_ <= 0) return false;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {  // exited by itself: checked at the end
      pid_ = -1;
      early_exit_status_ = status;
      return Log().find(text) != std::string::npos;
    }
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

void ServerProcess::CheckExit(int status, const char* when) {
  if (status >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == expected_exit_code_) return;
  ADD_FAILURE() << "fuzzygeo-server (" << when << "): " << DescribeExitStatus(status)
                << ", expected exit code " << expected_exit_code_ << "; the last lines of its log "
                << log_path_ << ":\n"
                << LogTail();
}

int ServerProcess::Stop() {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  int status = -1;
  for (int i = 0; i < 800; ++i) {
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      CheckExit(status, "after SIGTERM");
      return status;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
  CheckExit(-1, "did not exit within 20 s of SIGTERM, killed");
  return -1;
}

void ServerProcess::Kill() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

ServerProcess::~ServerProcess() {
  if (early_exit_status_ >= 0) CheckExit(early_exit_status_, "exited before it was stopped");
  Stop();
}

CommandResult RunCli(const std::vector<std::string>& args) {
  const std::string dir = MakeTempDir("cli");
  const pid_t pid = Spawn(FUZZYGEO_CLI_BINARY, args, dir + "/out", dir + "/err");
  int status = 0;
  ::waitpid(pid, &status, 0);
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadAll(dir + "/out");
  r.err = ReadAll(dir + "/err");
  return r;
}

}  // namespace fuzzygeo::testing
