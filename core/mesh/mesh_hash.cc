#include "core/mesh/mesh_hash.h"

#include <openssl/evp.h>

#include <bit>
#include <cstring>
#include <memory>
#include <vector>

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

std::string MeshContentHash(const Mesh& mesh) {
  Sha256 sha;
  static constexpr char kMagic[] = "fuzzygeo.mesh.v1\n";
  sha.Update(kMagic, sizeof(kMagic) - 1);
  const uint64_t counts[2] = {static_cast<uint64_t>(mesh.num_vertices()),
                              static_cast<uint64_t>(mesh.num_faces())};
  sha.Update(counts, sizeof(counts));
  // Stream in blocks so the hash of a large mesh needs no full copy.
  std::vector<double> block;
  block.reserve(3 * 4096);
  const double* v = mesh.vertices.data();
  const size_t nv = 3 * static_cast<size_t>(mesh.num_vertices());
  for (size_t i = 0; i < nv;) {
    block.clear();
    for (; i < nv && block.size() < 3 * 4096; ++i) block.push_back(v[i] == 0.0 ? 0.0 : v[i]);
    sha.Update(block.data(), block.size() * sizeof(double));
  }
  sha.Update(mesh.faces.data(), 3 * static_cast<size_t>(mesh.num_faces()) * sizeof(int32_t));
  return sha.HexDigest();
}

bool IsMeshId(std::string_view id) {
  if (id.size() != 64) return false;
  for (char c : id) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

}  // namespace fuzzygeo
