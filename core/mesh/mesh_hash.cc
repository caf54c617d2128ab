#include "core/mesh/mesh_hash.h"

#include <openssl/evp.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <memory>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the canonical mesh encoding is written for little-endian hosts");

}  // namespace

constexpr char kMagic[] = "fuzzygeo.mesh.v1\n";
constexpr size_t kMagicSize = sizeof(kMagic) - 1;
constexpr size_t kHeaderSize = kMagicSize + 16;  // magic, uint64 #V, uint64 #F

struct Sha256Stream::Context {
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx{EVP_MD_CTX_new(), EVP_MD_CTX_free};
};

Sha256Stream::Sha256Stream() : ctx_(std::make_unique<Context>()) {
  EVP_DigestInit_ex(ctx_->ctx.get(), EVP_sha256(), nullptr);
}

Sha256Stream::~Sha256Stream() = default;

void Sha256Stream::Update(const void* data, size_t size) {
  EVP_DigestUpdate(ctx_->ctx.get(), data, size);
}

std::string Sha256Stream::HexDigest() {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  EVP_DigestFinal_ex(ctx_->ctx.get(), digest, &size);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(2 * size, '0');
  for (unsigned int i = 0; i < size; ++i) {
    out[2 * i] = kHex[digest[i] >> 4];
    out[2 * i + 1] = kHex[digest[i] & 15];
  }
  return out;
}

std::string MeshContentHash(const Mesh& mesh) { return Sha256Hex(EncodeCanonicalMesh(mesh)); }

std::string Sha256Hex(absl::string_view bytes) {
  Sha256Stream sha;
  sha.Update(bytes.data(), bytes.size());
  return sha.HexDigest();
}

size_t CanonicalMeshSize(const Mesh& mesh) {
  return kHeaderSize + static_cast<size_t>(mesh.num_vertices()) * 3 * sizeof(double) +
         static_cast<size_t>(mesh.num_faces()) * 3 * sizeof(int32_t);
}

// The encoding writes -0.0 as +0.0; the two differ only in the sign bit, the last byte of a
// little-endian double, which is cleared for zeros.
void CanonicalMeshChunk(const Mesh& mesh, size_t offset, size_t n, char* out) {
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  char header[kHeaderSize];
  std::memcpy(header, kMagic, kMagicSize);
  const uint64_t counts[2] = {nv, nf};
  std::memcpy(header + kMagicSize, counts, sizeof(counts));
  const size_t vbytes = nv * 3 * sizeof(double);
  const char* vdata = reinterpret_cast<const char*>(mesh.vertices.data());
  const char* fdata = reinterpret_cast<const char*>(mesh.faces.data());
  const double* v = mesh.vertices.data();
  for (size_t done = 0; done < n;) {
    const size_t at = offset + done;
    size_t take;
    if (at < kHeaderSize) {
      take = std::min(n - done, kHeaderSize - at);
      std::memcpy(out + done, header + at, take);
    } else if (at < kHeaderSize + vbytes) {
      const size_t rel = at - kHeaderSize;
      take = std::min(n - done, vbytes - rel);
      std::memcpy(out + done, vdata + rel, take);
      // Sign bytes inside [rel, rel + take): byte 7 of each double k.
      for (size_t k = rel / 8; k * 8 < rel + take; ++k) {
        const size_t sign = k * 8 + 7;
        if (sign >= rel && sign < rel + take && v[k] == 0.0) out[done + sign - rel] = 0;
      }
    } else {
      const size_t rel = at - kHeaderSize - vbytes;
      take = n - done;
      std::memcpy(out + done, fdata + rel, take);
    }
    done += take;
  }
}

CanonicalMeshReader::CanonicalMeshReader(std::string id, int64_t expected_bytes)
    : id_(std::move(id)), expected_(expected_bytes) {
  static_assert(sizeof(header_) == kHeaderSize);
}

absl::Status CanonicalMeshReader::Append(const char* data, size_t n) {
  sha_.Update(data, n);
  size_t used = 0;
  if (received_ < kHeaderSize) {
    used = std::min(n, kHeaderSize - received_);
    std::memcpy(header_ + received_, data, used);
    received_ += used;
    if (received_ == kHeaderSize) {
      if (absl::Status s = Allocate(); !s.ok()) return s;
    }
  }
  if (used == n) return absl::OkStatus();
  const size_t rest = n - used;
  if (received_ + rest > static_cast<size_t>(expected_)) {
    return Corrupt("more bytes than its recorded size");
  }
  size_t rel = received_ - kHeaderSize;
  const char* src = data + used;
  size_t left = rest;
  const size_t vbytes = static_cast<size_t>(mesh_.vertices.size()) * sizeof(double);
  if (rel < vbytes) {
    const size_t take = std::min(left, vbytes - rel);
    std::memcpy(reinterpret_cast<char*>(mesh_.vertices.data()) + rel, src, take);
    src += take;
    left -= take;
    rel += take;
  }
  if (left > 0) {
    std::memcpy(reinterpret_cast<char*>(mesh_.faces.data()) + (rel - vbytes), src, left);
  }
  received_ += rest;
  return absl::OkStatus();
}

absl::StatusOr<Mesh> CanonicalMeshReader::Finish() {
  if (received_ != static_cast<size_t>(expected_)) {
    return Corrupt(absl::StrCat("its chunks hold ", received_, " bytes, not the recorded ",
                                expected_));
  }
  if (sha_.HexDigest() != id_) return Corrupt("its content does not match its id (SHA-256)");
  return std::move(mesh_);
}

absl::Status CanonicalMeshReader::Corrupt(absl::string_view why) const {
  return absl::DataLossError(absl::StrCat("stored mesh ", id_, " is corrupt: ", why));
}

absl::Status CanonicalMeshReader::Allocate() {
  if (std::memcmp(header_, kMagic, kMagicSize) != 0) return Corrupt("bad magic");
  uint64_t counts[2];
  std::memcpy(counts, header_ + kMagicSize, sizeof(counts));
  if (counts[0] > (1u << 30) || counts[1] > (1u << 30) ||
      kHeaderSize + counts[0] * 3 * sizeof(double) + counts[1] * 3 * sizeof(int32_t) !=
          static_cast<uint64_t>(expected_)) {
    return Corrupt("its vertex and face counts do not match its recorded size");
  }
  mesh_.vertices.resize(static_cast<Eigen::Index>(counts[0]), 3);
  mesh_.faces.resize(static_cast<Eigen::Index>(counts[1]), 3);
  return absl::OkStatus();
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
