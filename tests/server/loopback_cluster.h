// Drives scripts/cluster.sh for the tests: PostgreSQL on loopback (initdb into a temporary
// folder, as the postgres user when the tests run as root), and the whole cluster (replicas of
// the build's fuzzygeo-server behind nginx). The script records each replica's exit status;
// Down() fails unless every replica still running exited 0 after SIGTERM.
#ifndef FUZZYGEO_TESTS_SERVER_LOOPBACK_CLUSTER_H_
#define FUZZYGEO_TESTS_SERVER_LOOPBACK_CLUSTER_H_

#include <map>
#include <string>
#include <vector>

namespace fuzzygeo::testing {

struct ScriptResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

class LoopbackCluster {
 public:
  // A fresh folder under the test temporary directory; nothing is started yet.
  LoopbackCluster();
  // The cluster another process started in `dir` (ctest's postgres fixture): not stopped here.
  explicit LoopbackCluster(const std::string& dir);
  // Down() if Up() or PostgresUp() ran and Down() did not; then removes the folder (about
  // 40 MB of database) if this object made it and everything stopped cleanly, else keeps it
  // for the logs.
  ~LoopbackCluster();

  // The PostgreSQL of ctest's "postgres" fixture ($FUZZYGEO_TEST_POSTGRES, see
  // tests/CMakeLists.txt) if there is one, else one started for this process, stopped at exit.
  // nullptr when PostgreSQL cannot run here, with the reason in `why`. Tests that stop the
  // database must start their own instead.
  static LoopbackCluster* SharedPostgres(std::string* why);

  // Whether PostgreSQL and nginx are installed (tests skip with a message, or fail in CI).
  static bool PostgresInstalled();
  static bool NginxInstalled();

  // PostgreSQL only; returns its exit status (0 = up) and fills env().
  ScriptResult PostgresUp();
  // PostgreSQL, `replicas` servers (with `server_args`) and the router.
  ScriptResult Up(int replicas, const std::vector<std::string>& server_args,
                  const std::string& balance = "hash");
  // Stops everything; exit code 0 only if every running replica exited 0 after SIGTERM.
  ScriptResult Down();

  ScriptResult Run(const std::vector<std::string>& args);  // cluster.sh CMD DIR ARGS...
  ScriptResult KillReplica(int i) { return Run({"replica-kill", std::to_string(i)}); }
  ScriptResult StartReplica(int i) { return Run({"replica-start", std::to_string(i)}); }
  ScriptResult StopReplica(int i) { return Run({"replica-stop", std::to_string(i)}); }
  ScriptResult StopPostgres() { return Run({"postgres-stop"}); }
  ScriptResult StartPostgres() { return Run({"postgres-start"}); }
  ScriptResult AddRouter(const std::string& name, const std::string& balance) {
    return Run({"router", name, balance});
  }

  // DIR/cluster.env, re-read after every command.
  std::string Env(const std::string& key) const;
  std::string store() const { return Env("STORE"); }
  std::string router() const { return Env("ROUTER"); }
  std::string replica(int i) const { return Env("REPLICA_" + std::to_string(i)); }
  int ReplicaPid(int i) const;
  const std::string& dir() const { return dir_; }

 private:
  void ReadEnv();
  std::string dir_;
  std::map<std::string, std::string> env_;
  bool started_ = false;
  bool owned_ = true;       // the folder was made here (not ctest's fixture)
  bool clean_down_ = false;  // the last Down() exited 0
};

// A database of its own on the cluster's PostgreSQL (CREATE DATABASE name), as a URI.
std::string CreateDatabase(const LoopbackCluster& cluster, const std::string& name);
// Runs one SQL statement on `uri`; returns the first column of the first row ("" if none), or
// "ERROR: ..." on failure.
std::string QuerySql(const std::string& uri, const std::string& sql);

}  // namespace fuzzygeo::testing

#endif  // FUZZYGEO_TESTS_SERVER_LOOPBACK_CLUSTER_H_
