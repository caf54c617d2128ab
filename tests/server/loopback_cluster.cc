#include "tests/server/loopback_cluster.h"

#include <libpq-fe.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool OnPath(const std::string& command) {
  return std::system(("command -v " + command + " >/dev/null 2>&1").c_str()) == 0;
}

}  // namespace

LoopbackCluster::LoopbackCluster() : dir_(MakeTempDir("cluster")) {}

LoopbackCluster::LoopbackCluster(const std::string& dir) : dir_(dir), owned_(false) {
  ReadEnv();
}

LoopbackCluster* LoopbackCluster::SharedPostgres(std::string* why) {
  static LoopbackCluster* cluster = nullptr;
  static std::string error;
  static bool tried = false;
  if (!tried) {
    tried = true;
    const char* fixture = std::getenv("FUZZYGEO_TEST_POSTGRES");
    if (!PostgresInstalled()) {
      error = "PostgreSQL is not installed (scripts/install-deps.sh installs it)";
    } else if (fixture != nullptr && *fixture != '\0') {
      static LoopbackCluster attached{std::string(fixture)};
      if (attached.store().empty()) {
        error = std::string("ctest's postgres fixture did not start PostgreSQL in ") + fixture +
                " (see the postgres_start test's output)";
      } else {
        cluster = &attached;
      }
    } else {
      static LoopbackCluster own;
      const ScriptResult r = own.PostgresUp();
      if (r.exit_code == 0) {
        cluster = &own;
      } else {
        error = "scripts/cluster.sh postgres-up failed: " + r.output;
      }
    }
  }
  *why = error;
  return cluster;
}

LoopbackCluster::~LoopbackCluster() {
  if (started_) Down();
  if (owned_ && clean_down_ && !dir_.empty()) {
    (void)std::system(("rm -rf " + ShellQuote(dir_)).c_str());
  }
}

bool LoopbackCluster::PostgresInstalled() {
  return std::system("ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1") == 0;
}

bool LoopbackCluster::NginxInstalled() { return OnPath("nginx"); }

ScriptResult LoopbackCluster::Run(const std::vector<std::string>& args) {
  std::string cmd = "FUZZYGEO_SERVER_BIN=" + ShellQuote(FUZZYGEO_SERVER_BINARY) + " bash " +
                    ShellQuote(std::string(FUZZYGEO_SOURCE_DIR) + "/scripts/cluster.sh");
  cmd += " " + ShellQuote(args.at(0)) + " " + ShellQuote(dir_);
  for (size_t i = 1; i < args.size(); ++i) cmd += " " + ShellQuote(args[i]);
  cmd += " 2>&1 </dev/null";
  ScriptResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  ReadEnv();
  return r;
}

ScriptResult LoopbackCluster::PostgresUp() {
  started_ = true;
  return Run({"postgres-up"});
}

ScriptResult LoopbackCluster::Up(int replicas, const std::vector<std::string>& server_args,
                                 const std::string& balance) {
  started_ = true;
  std::vector<std::string> args = {"up", "--replicas", std::to_string(replicas), "--balance",
                                   balance, "--"};
  args.insert(args.end(), server_args.begin(), server_args.end());
  return Run(args);
}

ScriptResult LoopbackCluster::Down() {
  started_ = false;
  ScriptResult r = Run({"down"});
  clean_down_ = r.exit_code == 0;
  return r;
}

void LoopbackCluster::ReadEnv() {
  std::ifstream in(dir_ + "/cluster.env");
  std::string line;
  while (std::getline(in, line)) {
    const size_t eq = line.find('=');
    if (eq != std::string::npos) env_[line.substr(0, eq)] = line.substr(eq + 1);
  }
}

std::string LoopbackCluster::Env(const std::string& key) const {
  auto it = env_.find(key);
  return it == env_.end() ? std::string() : it->second;
}

int LoopbackCluster::ReplicaPid(int i) const {
  std::ifstream in(dir_ + "/replica-" + std::to_string(i) + ".pid");
  int pid = -1;
  in >> pid;
  return pid;
}

std::string QuerySql(const std::string& uri, const std::string& sql) {
  PGconn* conn = PQconnectdb(uri.c_str());
  std::string out;
  if (PQstatus(conn) != CONNECTION_OK) {
    out = std::string("ERROR: ") + PQerrorMessage(conn);
  } else {
    PGresult* r = PQexec(conn, sql.c_str());
    if (PQresultStatus(r) == PGRES_TUPLES_OK) {
      if (PQntuples(r) > 0) out = PQgetvalue(r, 0, 0);
    } else if (PQresultStatus(r) != PGRES_COMMAND_OK) {
      out = std::string("ERROR: ") + PQresultErrorMessage(r);
    }
    PQclear(r);
  }
  PQfinish(conn);
  return out;
}

std::string CreateDatabase(const LoopbackCluster& cluster, const std::string& name) {
  const std::string store = cluster.store();  // postgresql://fuzzygeo@127.0.0.1:PORT/fuzzygeo
  const std::string result = QuerySql(store, "CREATE DATABASE " + name);
  if (result.rfind("ERROR", 0) == 0) return std::string();
  return store.substr(0, store.rfind('/') + 1) + name;
}

}  // namespace fuzzygeo::testing
