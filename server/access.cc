#include "server/access.h"

#include <spdlog/spdlog.h>

#include <grpcpp/security/auth_context.h>
#include <openssl/crypto.h>
#include <openssl/sha.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/util/file_util.h"

namespace fuzzygeo::server {
namespace {

// Probes need no token.
constexpr absl::string_view kOpenPrefix = "/grpc.health.v1.Health/";

std::array<unsigned char, 32> Sha256(absl::string_view text) {
  std::array<unsigned char, 32> d{};
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), d.data());
  return d;
}

absl::StatusOr<std::string> ReadFlagFile(const std::string& path, absl::string_view flag) {
  absl::StatusOr<std::string> text = ReadFileBytes(path);
  if (!text.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, " ", path, ": ", text.status().message()));
  }
  return text;
}

}  // namespace

absl::StatusOr<std::shared_ptr<TokenAuthenticator>> TokenAuthenticator::Load(
    const std::string& path) {
  std::shared_ptr<TokenAuthenticator> a(new TokenAuthenticator(path));
  absl::StatusOr<int> n = a->Reload();
  if (!n.ok()) return n.status();
  return a;
}

absl::StatusOr<int> TokenAuthenticator::Reload() {
  absl::StatusOr<std::string> text = ReadFlagFile(path_, "--auth-tokens");
  if (!text.ok()) return text.status();
  std::vector<Digest> digests;
  for (absl::string_view line : absl::StrSplit(*text, '\n')) {
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line[0] == '#') continue;
    digests.push_back(Sha256(line));
  }
  if (digests.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--auth-tokens ", path_, " holds no token (one per line; '#' starts a comment)"));
  }
  std::lock_guard<std::mutex> lock(mu_);
  digests_ = std::move(digests);
  return static_cast<int>(digests_.size());
}

bool TokenAuthenticator::Accepts(const std::string& token) const {
  const Digest d = Sha256(token);
  std::lock_guard<std::mutex> lock(mu_);
  bool found = false;
  for (const Digest& known : digests_) {
    // Every digest is compared (no early exit), each in constant time.
    found |= CRYPTO_memcmp(known.data(), d.data(), d.size()) == 0;
  }
  return found;
}

grpc::Status TokenAuthenticator::Process(const InputMetadata& auth_metadata,
                                         grpc::AuthContext* /*context*/,
                                         OutputMetadata* consumed_auth_metadata,
                                         OutputMetadata* /*response_metadata*/) {
  auto path = auth_metadata.find(":path");
  if (path != auth_metadata.end() &&
      absl::StartsWith(absl::string_view(path->second.data(), path->second.size()),
                       kOpenPrefix)) {
    return grpc::Status::OK;
  }
  auto auth = auth_metadata.find("authorization");
  const char* why = "no authorization metadata";
  if (auth != auth_metadata.end()) {
    absl::string_view value(auth->second.data(), auth->second.size());
    if (!absl::ConsumePrefix(&value, "Bearer ")) {
      why = "authorization is not 'Bearer <token>'";
    } else if (Accepts(std::string(value))) {
      // The handlers never see the token.
      consumed_auth_metadata->emplace("authorization",
                                      std::string(auth->second.data(), auth->second.size()));
      return grpc::Status::OK;
    } else {
      why = "an unknown or revoked token";
    }
  }
  LogRefusal(path == auth_metadata.end()
                 ? absl::string_view("?")
                 : absl::string_view(path->second.data(), path->second.size()),
             why);
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, kUnauthenticatedMessage);
}

void TokenAuthenticator::LogRefusal(absl::string_view method, absl::string_view why) {
  const auto now = std::chrono::steady_clock::now();
  int64_t refused = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++refused_unlogged_;
    if (now - last_refusal_log_ < std::chrono::seconds(1)) return;
    last_refusal_log_ = now;
    refused = refused_unlogged_;
    refused_unlogged_ = 0;
  }
  spdlog::warn("UNAUTHENTICATED {}: {} ({} call{} refused since the last such line)",
               std::string(method), std::string(why), refused, refused == 1 ? "" : "s");
}

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const AccessOptions& options, std::shared_ptr<TokenAuthenticator> authenticator) {
  const bool tls = !options.tls_cert_file.empty() || !options.tls_key_file.empty();
  if (!tls) {
    if (!options.tls_client_ca_file.empty()) {
      return absl::InvalidArgumentError("--tls-client-ca needs --tls-cert and --tls-key");
    }
    if (authenticator != nullptr) {
      return absl::InvalidArgumentError(
          "--auth-tokens needs TLS (--tls-cert and --tls-key): a bearer token sent in plaintext "
          "can be read off the network");
    }
    return grpc::InsecureServerCredentials();
  }
  if (options.tls_cert_file.empty() || options.tls_key_file.empty()) {
    return absl::InvalidArgumentError("TLS needs both --tls-cert and --tls-key");
  }
  absl::StatusOr<std::string> cert = ReadFlagFile(options.tls_cert_file, "--tls-cert");
  if (!cert.ok()) return cert.status();
  absl::StatusOr<std::string> key = ReadFlagFile(options.tls_key_file, "--tls-key");
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({*key, *cert});
  if (!options.tls_client_ca_file.empty()) {
    absl::StatusOr<std::string> ca = ReadFlagFile(options.tls_client_ca_file, "--tls-client-ca");
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *ca;
    ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  std::shared_ptr<grpc::ServerCredentials> creds = grpc::SslServerCredentials(ssl);
  if (authenticator != nullptr) creds->SetAuthMetadataProcessor(std::move(authenticator));
  return creds;
}

}  // namespace fuzzygeo::server
