// Who may call the server: TLS (a server certificate; with a client CA, mutual TLS) and bearer
// tokens. Without any of the flags the server listens in plaintext as before (meant for
// loopback); the README's "Deploying it exposed" says how to run it elsewhere.
//
// Tokens. --auth-tokens FILE lists the accepted tokens, one per line (blank lines and lines
// starting with '#' are ignored). A call must carry "authorization: Bearer <token>"; the
// check is made once per call, here, before any handler runs (a gRPC AuthMetadataProcessor):
// a missing or unknown token is UNAUTHENTICATED with one fixed message whatever the reason.
// The health service stays open for probes. Tokens are kept as SHA-256 digests and compared in
// constant time; the file is read again on SIGHUP (Reload), a failed reload keeping the
// previous set. Tokens need TLS: a bearer token sent in plaintext can be read off the network,
// so the server refuses to start with --auth-tokens and no certificate.
#ifndef FUZZYGEO_SERVER_ACCESS_H_
#define FUZZYGEO_SERVER_ACCESS_H_

#include <grpcpp/security/auth_metadata_processor.h>
#include <grpcpp/security/server_credentials.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace fuzzygeo::server {

struct AccessOptions {
  std::string tls_cert_file;       // --tls-cert: PEM certificate chain
  std::string tls_key_file;        // --tls-key: PEM private key
  std::string tls_client_ca_file;  // --tls-client-ca: PEM roots; clients must present a cert
  std::string auth_tokens_file;    // --auth-tokens
};

// The message of every refused token (no hint of why).
inline constexpr char kUnauthenticatedMessage[] = "missing or invalid bearer token";

class TokenAuthenticator final : public grpc::AuthMetadataProcessor {
 public:
  // InvalidArgument when the file cannot be read or holds no token.
  static absl::StatusOr<std::shared_ptr<TokenAuthenticator>> Load(const std::string& path);
  // Reads the file again; on failure keeps the tokens it had. Returns the number of tokens.
  absl::StatusOr<int> Reload();

  bool IsBlocking() const override { return false; }  // a digest and a lookup
  grpc::Status Process(const InputMetadata& auth_metadata, grpc::AuthContext* context,
                       OutputMetadata* consumed_auth_metadata,
                       OutputMetadata* response_metadata) override;

 private:
  explicit TokenAuthenticator(std::string path) : path_(std::move(path)) {}
  bool Accepts(const std::string& token) const;
  // Logs a refused call (its method and why, never the token), at most once a second with
  // the number refused since the last line.
  void LogRefusal(absl::string_view method, absl::string_view why);

  using Digest = std::array<unsigned char, 32>;
  const std::string path_;
  mutable std::mutex mu_;
  std::vector<Digest> digests_;  // guarded by mu_
  std::chrono::steady_clock::time_point last_refusal_log_;  // guarded by mu_
  int64_t refused_unlogged_ = 0;                             // guarded by mu_
};

// The listening credentials: plaintext without TLS files; TLS (mutual with a client CA) with
// them, and the token check when `authenticator` is given. InvalidArgument naming the flag for
// a missing or unreadable file, a key without a certificate, or tokens without TLS.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const AccessOptions& options, std::shared_ptr<TokenAuthenticator> authenticator);

}  // namespace fuzzygeo::server

#endif  // FUZZYGEO_SERVER_ACCESS_H_
