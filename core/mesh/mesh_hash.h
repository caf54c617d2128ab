// Content hash of a mesh: the identity under which the server stores it.
#ifndef FUZZYGEO_CORE_MESH_MESH_HASH_H_
#define FUZZYGEO_CORE_MESH_MESH_HASH_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo {

// Lower-case hex SHA-256 (64 characters) of the canonical encoding of the arrays:
//   "fuzzygeo.mesh.v1\n", uint64 #V, uint64 #F, #V*3 float64 (row-major), #F*3 int32,
// all little-endian, with -0.0 written as +0.0. The file format a mesh came from does not
// matter; vertex and face order do (landmark ids refer to vertex order).
std::string MeshContentHash(const Mesh& mesh);

// The canonical encoding itself (the hash input), used by the server's store as the object
// payload so that a stored object verifies against its id.
std::string EncodeCanonicalMesh(const Mesh& mesh);
// Parses EncodeCanonicalMesh output. DataLoss when the bytes are not a complete encoding.
absl::StatusOr<Mesh> DecodeCanonicalMesh(absl::string_view bytes);

// Lower-case hex SHA-256 of arbitrary bytes.
std::string Sha256Hex(absl::string_view bytes);

// A SHA-256 computed over pieces.
class Sha256Stream {
 public:
  Sha256Stream();
  ~Sha256Stream();
  Sha256Stream(const Sha256Stream&) = delete;
  void Update(const void* data, size_t size);
  std::string HexDigest();  // once, at the end

 private:
  struct Context;
  std::unique_ptr<Context> ctx_;
};

// The canonical encoding in pieces, for stores that write or read an object in chunks without
// one whole copy of it (server/postgres_mesh_store.cc).
size_t CanonicalMeshSize(const Mesh& mesh);
// Bytes [offset, offset + n) of EncodeCanonicalMesh(mesh), written to `out` from the arrays.
void CanonicalMeshChunk(const Mesh& mesh, size_t offset, size_t n, char* out);

// Receives a canonical encoding in pieces, hashing them and copying them straight into the
// mesh's arrays once the header has given their sizes. Errors are DataLoss "stored mesh <id>
// is corrupt: <why>".
class CanonicalMeshReader {
 public:
  CanonicalMeshReader(std::string id, int64_t expected_bytes);
  absl::Status Append(const char* data, size_t n);
  // The mesh, once every byte arrived and the content hashes to the id.
  absl::StatusOr<Mesh> Finish();
  // DataLoss "stored mesh <id> is corrupt: <why>", for the caller's own checks.
  absl::Status Corrupt(absl::string_view why) const;

 private:
  absl::Status Allocate();

  std::string id_;
  int64_t expected_;
  Sha256Stream sha_;
  char header_[33];  // the magic (17 bytes), uint64 #V, uint64 #F
  size_t received_ = 0;
  Mesh mesh_;
};

// Whether `id` has the shape of a content hash (64 lower-case hex digits).
bool IsMeshId(absl::string_view id);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_MESH_HASH_H_
