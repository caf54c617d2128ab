#include "core/mesh/mesh_hash.h"

#include <openssl/evp.h>

#include <bit>
#include <cstring>
#include <memory>

namespace fuzzygeo {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the canonical mesh encoding is written for little-endian hosts");

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) {
    EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr);
  }
  void Update(const void* data, size_t size) { EVP_DigestUpdate(ctx_.get(), data, size); }
  std::string HexDigest() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    EVP_DigestFinal_ex(ctx_.get(), digest, &size);
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out(2 * size, '0');
    for (unsigned int i = 0; i < size; ++i) {
      out[2 * i] = kHex[digest[i] >> 4];
      out[2 * i + 1] = kHex[digest[i] & 15];
    }
    return out;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};

}  // namespace

constexpr char kMagic[] = "fuzzygeo.mesh.v1\n";
constexpr size_t kMagicSize = sizeof(kMagic) - 1;

std::string MeshContentHash(const Mesh& mesh) { return Sha256Hex(EncodeCanonicalMesh(mesh)); }

std::string Sha256Hex(absl::string_view bytes) {
  Sha256 sha;
  sha.Update(bytes.data(), bytes.size());
  return sha.HexDigest();
}

std::string EncodeCanonicalMesh(const Mesh& mesh) {
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  std::string out;
  out.resize(kMagicSize + 16 + nv * 3 * sizeof(double) + nf * 3 * sizeof(int32_t));
  char* p = out.data();
  std::memcpy(p, kMagic, kMagicSize);
  p += kMagicSize;
  const uint64_t counts[2] = {nv, nf};
  std::memcpy(p, counts, sizeof(counts));
  p += sizeof(counts);
  const double* v = mesh.vertices.data();  // row-major: x0 y0 z0 x1 ...
  for (size_t i = 0; i < 3 * nv; ++i, p += sizeof(double)) {
    const double x = v[i] == 0.0 ? 0.0 : v[i];  // -0.0 and +0.0 are one coordinate
    std::memcpy(p, &x, sizeof(double));
  }
  std::memcpy(p, mesh.faces.data(), nf * 3 * sizeof(int32_t));
  return out;
}

absl::StatusOr<Mesh> DecodeCanonicalMesh(absl::string_view bytes) {
  if (bytes.size() < kMagicSize + 16 || bytes.substr(0, kMagicSize) != kMagic) {
    return absl::DataLossError("not a canonical fuzzygeo mesh encoding (bad magic)");
  }
  uint64_t counts[2];
  std::memcpy(counts, bytes.data() + kMagicSize, sizeof(counts));
  const uint64_t nv = counts[0], nf = counts[1];
  if (nv > (1u << 30) || nf > (1u << 30) ||
      bytes.size() != kMagicSize + 16 + nv * 3 * sizeof(double) + nf * 3 * sizeof(int32_t)) {
    return absl::DataLossError("canonical mesh encoding has the wrong size for its counts");
  }
  Mesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(nv), 3);
  mesh.faces.resize(static_cast<Eigen::Index>(nf), 3);
  const char* p = bytes.data() + kMagicSize + 16;
  std::memcpy(mesh.vertices.data(), p, nv * 3 * sizeof(double));
  std::memcpy(mesh.faces.data(), p + nv * 3 * sizeof(double), nf * 3 * sizeof(int32_t));
  return mesh;
}

bool IsMeshId(absl::string_view id) {
  if (id.size() != 64) return false;
  for (char c : id) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

}  // namespace fuzzygeo
