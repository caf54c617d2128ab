// Starts the real fuzzygeo-server binary on 127.0.0.1 port 0 for integration tests, and runs
// the real fuzzygeo CLI against it.
//
// Every server a test starts has its exit checked: Stop() (and the destructor, which stops a
// server still running) records a gtest failure, with the tail of the server's log, unless the
// server exited with the expected code (0 by default: a clean shutdown after SIGTERM). A
// sanitizer or leak report ends the server with a non-zero code, so it fails the test that
// started the server. A server that exits by itself before it is stopped (e.g. during startup)
// is checked the same way when the object is destroyed. The only unchecked exit is Kill(): the
// test asked for SIGKILL.
#ifndef FUZZYGEO_TESTS_SERVER_SERVER_PROCESS_H_
#define FUZZYGEO_TESTS_SERVER_SERVER_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace fuzzygeo::testing {

class ServerProcess {
 public:
  // Starts the server with `args` (e.g. {"--store", dir}) plus --listen 127.0.0.1:0, and waits
  // for its "listening on" line. Check ok() before use.
  explicit ServerProcess(std::vector<std::string> args);
  // Stops a server still running (as Stop()) and checks an exit not yet checked.
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  bool ok() const { return port_ > 0 && pid_ > 0; }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }

  // The exit code the test expects instead of 0 (e.g. a server refusing its flags).
  void ExpectExitCode(int code) { expected_exit_code_ = code; }

  // Sends SIGTERM, waits up to 20 s (then SIGKILL), and checks the exit: a gtest failure with
  // the log's tail unless the server exited with the expected code. Returns the status as from
  // waitpid, or -1 when it had to be killed or was not running.
  int Stop();
  // SIGKILL on purpose, no grace (crash tests): the exit status is not checked.
  void Kill();

  // The server's stderr (its log).
  const std::string& log_path() const { return log_path_; }
  std::string Log() const;
  // The last `lines` lines of the log, for failure messages.
  std::string LogTail(int lines = 40) const;
  // Waits until the log contains `text` (a line logged by the event the test waits for);
  // false if it did not appear within `limit` or the server exited without logging it. The
  // limit only bounds a hang: it is far above the event's normal latency.
  bool WaitForLog(const std::string& text,
                  std::chrono::milliseconds limit = std::chrono::seconds(120));

 private:
  // Records a failure unless `status` (from waitpid) is an exit with the expected code.
  void CheckExit(int status, const char* when);

  pid_t pid_ = -1;
  int port_ = 0;
  int expected_exit_code_ = 0;
  // The status of a server that exited by itself before it was stopped (during startup, or
  // seen by WaitForLog), checked by the destructor; -1: none.
  int early_exit_status_ = -1;
  std::string log_path_;
};

// "exit code 0", "killed by signal 9 (Killed)", ...: a waitpid status for messages.
std::string DescribeExitStatus(int status);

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
