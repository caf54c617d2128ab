// Who may call (server/access.h), end to end: the real fuzzygeo-server with TLS and bearer
// tokens, certificates made here with Debian's openssl. A plaintext client cannot talk to a
// TLS server; a call with no, a wrong or a revoked token (the file reloaded on SIGHUP) is
// UNAUTHENTICATED with the one fixed message and changes nothing in the store; a valid token
// works; health answers without one; mutual TLS wants a client certificate. Every server's exit
// status is checked; event order comes from the server's log, never from sleeps.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/client.h"
#include "core/mesh/generators.h"
#include "fuzzygeo/health/v1/health.grpc.pb.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

using ::testing::HasSubstr;
using client::ClientOptions;
using client::FuzzyGeoClient;

// The server's fixed message for every refused token (server/access.h).
constexpr char kRefused[] = "missing or invalid bearer token";

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
}

// Waits (up to 60 s, a backstop for a broken server) until `text` appears `count` times in
// the server's log.
bool WaitForLog(const ServerProcess& s, const std::string& text, int count = 1) {
  for (int i = 0; i < 6000; ++i) {
    const std::string log = ReadText(s.log_path());
    int n = 0;
    for (size_t at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
    if (n >= count) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// A throwaway CA, a server certificate for localhost / 127.0.0.1 and a client certificate,
// all signed by the CA (EC P-256: quick to make).
struct Certificates {
  std::string dir;
  bool ok = false;
  std::string ca() const { return dir + "/ca.pem"; }
  std::string server_cert() const { return dir + "/server.pem"; }
  std::string server_key() const { return dir + "/server.key"; }
  std::string client_cert() const { return dir + "/client.pem"; }
  std::string client_key() const { return dir + "/client.key"; }

  static Certificates Make() {
    Certificates c;
    c.dir = MakeTempDir("certs");
    WriteText(c.dir + "/server.ext", "subjectAltName=DNS:localhost,IP:127.0.0.1\n");
    WriteText(c.dir + "/client.ext", "extendedKeyUsage=clientAuth\n");
    const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string script =
        "set -e; cd '" + c.dir + "'; exec >openssl.log 2>&1; "
        "openssl req -x509" + key + " -keyout ca.key -out ca.pem -days 2 -subj /CN=fuzzygeo-test-ca; "
        "for who in server client; do "
        "  openssl req" + key + " -keyout $who.key -out $who.csr -subj /CN=localhost; "
        "  openssl x509 -req -in $who.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 "
        "    -extfile $who.ext -out $who.pem; "
        "done";
    WriteText(c.dir + "/make.sh", script);
    c.ok = std::system(("bash '" + c.dir + "/make.sh'").c_str()) == 0;
    return c;
  }
};

// TLS options verifying the server against the test CA, with `token` (none when empty).
ClientOptions Tls(const Certificates& certs, const std::string& token = "") {
  ClientOptions o;
  o.tls = true;
  o.tls_root_certs = ReadText(certs.ca());
  o.bearer_token = token;
  o.timeout = std::chrono::seconds(60);  // a hanging call fails the test, not hangs it
  return o;
}

std::string Address(const ServerProcess& s) { return "localhost:" + std::to_string(s.port()); }

int64_t MeshCount(const ServerProcess& s, const Certificates& certs, const std::string& token) {
  FuzzyGeoClient c(Address(s), Tls(certs, token));
  absl::StatusOr<client::v1::ListMeshesResponse> list = c.ListMeshes();
  EXPECT_TRUE(list.ok()) << list.status();
  return list.ok() ? list->meshes_size() : -1;
}

class AccessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    certs_ = Certificates::Make();
    ASSERT_TRUE(certs_.ok) << ReadText(certs_.dir + "/openssl.log");
    tokens_ = certs_.dir + "/tokens";
    WriteText(tokens_, "# test tokens\nalpha-token-0123456789\n\nbeta-token-9876543210\n");
  }
  std::vector<std::string> TlsArgs() const {
    return {"--store", "memory", "--tls-cert", certs_.server_cert(), "--tls-key",
            certs_.server_key(), "--auth-tokens", tokens_};
  }

  Certificates certs_;
  std::string tokens_;
};

TEST_F(AccessTest, OnlyCallsWithAValidTokenGetIn) {
  ServerProcess server(TlsArgs());
  ASSERT_TRUE(server.ok()) << ReadText(server.log_path());
  ASSERT_TRUE(WaitForLog(server, "(TLS, bearer tokens)")) << ReadText(server.log_path());
  const Mesh mesh = MakeIcosphere(2);

  // A plaintext client does not get through the TLS port at all.
  {
    ClientOptions o;
    o.timeout = std::chrono::seconds(20);
    FuzzyGeoClient plain("127.0.0.1:" + std::to_string(server.port()), o);
    absl::StatusOr<client::v1::UploadMeshResponse> r = plain.UploadMesh(mesh, "plain");
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kUnavailable) << r.status();
  }
  // No token, or a wrong one: UNAUTHENTICATED, the fixed message, nothing stored.
  for (const std::string token : {"", "alpha-token-012345678", "wrong"}) {
    FuzzyGeoClient c(Address(server), Tls(certs_, token));
    absl::StatusOr<client::v1::UploadMeshResponse> r = c.UploadMesh(mesh, "intruder");
    EXPECT_EQ(r.status().code(), absl::StatusCode::kUnauthenticated) << "'" << token << "'";
    EXPECT_EQ(r.status().message(), kRefused) << "'" << token << "'";
    EXPECT_EQ(c.ListMeshes().status().code(), absl::StatusCode::kUnauthenticated);
    EXPECT_EQ(c.GetServerStats().status().code(), absl::StatusCode::kUnauthenticated);
  }
  EXPECT_EQ(MeshCount(server, certs_, "beta-token-9876543210"), 0);
  // The refusals are logged by method and reason (at most a line a second), never the token.
  EXPECT_TRUE(WaitForLog(server,
                         "UNAUTHENTICATED /fuzzygeo.v1.FuzzyGeo/UploadMesh: no authorization "
                         "metadata (1 call refused"))
      << ReadText(server.log_path());

  // A valid token works; health answers without any.
  FuzzyGeoClient alpha(Address(server), Tls(certs_, "alpha-token-0123456789"));
  absl::StatusOr<client::v1::UploadMeshResponse> up = alpha.UploadMesh(mesh, "mine");
  ASSERT_TRUE(up.ok()) << up.status();
  const std::string id = up->mesh().mesh_id();
  FuzzyGeoClient anonymous(Address(server), Tls(certs_));
  absl::StatusOr<bool> healthy = anonymous.CheckHealth();
  ASSERT_TRUE(healthy.ok()) << healthy.status();
  EXPECT_TRUE(*healthy);
  EXPECT_EQ(anonymous.DeleteMesh(id).code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(MeshCount(server, certs_, "alpha-token-0123456789"), 1);

  // Revoked: alpha leaves the file; after SIGHUP it is refused, and its delete changes nothing.
  WriteText(tokens_, "beta-token-9876543210\n");
  ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
  ASSERT_TRUE(WaitForLog(server, "SIGHUP: reloaded 1 bearer tokens")) << ReadText(server.log_path());
  EXPECT_EQ(alpha.DeleteMesh(id).code(), absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(MeshCount(server, certs_, "beta-token-9876543210"), 1);
  // A reload that fails (no token left) keeps the previous set.
  WriteText(tokens_, "# nothing\n");
  ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
  ASSERT_TRUE(WaitForLog(server, "SIGHUP: kept the previous bearer tokens"));
  FuzzyGeoClient beta(Address(server), Tls(certs_, "beta-token-9876543210"));
  EXPECT_TRUE(beta.DeleteMesh(id).ok());
  EXPECT_EQ(MeshCount(server, certs_, "beta-token-9876543210"), 0);
  EXPECT_EQ(server.Stop(), 0);
  // The server never logs a token.
  const std::string log = ReadText(server.log_path());
  EXPECT_THAT(log, ::testing::Not(HasSubstr("token-0123456789")));
  EXPECT_THAT(log, ::testing::Not(HasSubstr("token-9876543210")));
}

TEST_F(AccessTest, MutualTlsWantsAClientCertificate) {
  ServerProcess server({"--store", "memory", "--tls-cert", certs_.server_cert(), "--tls-key",
                        certs_.server_key(), "--tls-client-ca", certs_.ca()});
  ASSERT_TRUE(server.ok()) << ReadText(server.log_path());
  FuzzyGeoClient without(Address(server), Tls(certs_));
  EXPECT_FALSE(without.ListMeshes().ok());
  ClientOptions o = Tls(certs_);
  o.tls_cert_chain = ReadText(certs_.client_cert());
  o.tls_private_key = ReadText(certs_.client_key());
  FuzzyGeoClient with(Address(server), o);
  absl::StatusOr<client::v1::ListMeshesResponse> list = with.ListMeshes();
  EXPECT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(AccessTest, TheCliTakesTheCaAndTheTokenFile) {
  ServerProcess server(TlsArgs());
  ASSERT_TRUE(server.ok()) << ReadText(server.log_path());
  const std::string token_file = certs_.dir + "/my-token";
  WriteText(token_file, "beta-token-9876543210\n");
  const std::vector<std::string> common = {"--server", Address(server), "--tls-ca", certs_.ca()};
  auto cli = [&](std::vector<std::string> args) {
    std::vector<std::string> all = common;
    all.insert(all.end(), args.begin(), args.end());
    return RunCli(all);
  };
  const CommandResult ok = cli({"--token-file", token_file, "list"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  const CommandResult refused = cli({"list"});
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_THAT(refused.err, HasSubstr(std::string("UNAUTHENTICATED: ") + kRefused));
  const CommandResult health = cli({"health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  // A token without TLS would travel in plaintext: refused before any call, naming the flag.
  const CommandResult plain = RunCli({"--server", "127.0.0.1:" + std::to_string(server.port()),
                                      "--token-file", token_file, "list"});
  EXPECT_EQ(plain.exit_code, 2);
  EXPECT_THAT(plain.err, HasSubstr("--token-file needs TLS"));
  EXPECT_EQ(server.Stop(), 0);
}

// The server's exit status and stderr when it refuses its flags (it never listens).
struct Refusal {
  int status = -1;
  std::string err;
};
Refusal StartAndFail(std::vector<std::string> args) {
  const std::string dir = MakeTempDir("refused");
  args.insert(args.begin(), FUZZYGEO_SERVER_BINARY);
  args.push_back("--listen");
  args.push_back("127.0.0.1:0");
  std::string command;
  for (const std::string& a : args) command += "'" + a + "' ";
  command += ">'" + dir + "/out' 2>'" + dir + "/err'";
  Refusal r;
  r.status = std::system(command.c_str());
  r.err = ReadText(dir + "/err");
  return r;
}

TEST_F(AccessTest, TheServerRefusesTokensWithoutTlsAndUnreadableFiles) {
  const Refusal plain = StartAndFail({"--store", "memory", "--auth-tokens", tokens_});
  EXPECT_TRUE(WIFEXITED(plain.status) && WEXITSTATUS(plain.status) != 0) << plain.status;
  EXPECT_THAT(plain.err, HasSubstr("--auth-tokens needs TLS"));
  const Refusal missing = StartAndFail({"--store", "memory", "--tls-cert", certs_.dir + "/none.pem",
                                        "--tls-key", certs_.server_key()});
  EXPECT_TRUE(WIFEXITED(missing.status) && WEXITSTATUS(missing.status) != 0) << missing.status;
  EXPECT_THAT(missing.err, HasSubstr("--tls-cert " + certs_.dir + "/none.pem"));
}

}  // namespace
}  // namespace fuzzygeo::testing
