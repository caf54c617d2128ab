// Starts the real fuzzygeo-server binary on 127.0.0.1 port 0 for integration tests, and runs
// the real fuzzygeo CLI against it.
#ifndef FUZZYGEO_TESTS_SERVER_SERVER_PROCESS_H_
#define FUZZYGEO_TESTS_SERVER_SERVER_PROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace fuzzygeo::testing {

class ServerProcess {
 public:
  // Starts the server with `args` (e.g. {"--store", dir}) plus --listen 127.0.0.1:0, and waits
  // for its "listening on" line. Check ok() before use.
  explicit ServerProcess(std::vector<std::string> args);
  ~ServerProcess();  // SIGTERM, then wait (SIGKILL after 20 s)

  bool ok() const { return port_ > 0; }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }
  // Sends SIGTERM and waits; returns the exit status (as from waitpid) or -1.
  int Stop();
  void Kill();  // SIGKILL, no grace
  const std::string& log_path() const { return log_path_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string log_path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs the fuzzygeo CLI with `args`, capturing stdout and stderr.
CommandResult RunCli(const std::vector<std::string>& args);

// A fresh empty folder under the test temporary directory.
std::string MakeTempDir(const std::string& prefix);

}  // namespace fuzzygeo::testing

#endif  // FUZZYGEO_TESTS_SERVER_SERVER_PROCESS_H_
