// The bodies of the libFuzzer harnesses, as plain functions so that the normal test suite can
// replay the seed corpus and every input that once crashed (fuzz_replay_test.cc) without
// libFuzzer. Each returns OkStatus, or an error describing a violated property (the fuzzer
// entry point aborts on it, so libFuzzer saves the input). Sanitizer reports and crashes are
// findings by themselves.
//
// Harnesses (the names of the corpus folders under tests/fuzz/corpus/):
//   mesh_off, mesh_obj, mesh_ply, mesh_stl   ReadMeshFromBytes on the input in one format
//   request                                  up to 8 serialized RPC requests against one
//                                            RequestHandler (see FuzzRequests)
//   upload                                   the input as an uploaded mesh, then computations
//                                            on it (see FuzzUpload)
#ifndef FUZZYGEO_TESTS_FUZZ_FUZZ_TARGETS_H_
#define FUZZYGEO_TESTS_FUZZ_FUZZ_TARGETS_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::fuzz {

enum class RequestKind {
  kGetMesh,
  kListMeshes,
  kDeleteMesh,
  kDetectFeatures,
  kGetDistanceFields,
  kGetFuzzyGeodesic,
  kGetIntersectionConfiguration,
  kRankPermutations,
  kBeamSearch,
  kGetServerStats,
  kUploadMesh,  // payload: [header length: 1 byte][UploadHeader][mesh bytes]
};
inline constexpr int kNumRequestKinds = 11;

absl::string_view RequestKindName(RequestKind kind);  // the RPC's name: "GetMesh", ...

// What a harness reached on its inputs, so that fuzz_replay_test can check that a corpus
// exercises the harness (a corpus whose every input is skipped or refused at the first check
// tests only that check). Counts add up over the calls given the same trace.
struct FuzzTrace {
  int meshes_accepted = 0;  // FuzzMeshBytes: inputs read into a mesh (then round-tripped)
  int meshes_refused = 0;   // FuzzMeshBytes: inputs refused with INVALID_ARGUMENT
  std::array<int, kNumRequestKinds> ok{};       // per RequestKind: calls that returned OK
  std::array<int, kNumRequestKinds> refused{};  // per RequestKind: calls refused or stopped
  int unparsed = 0;  // request records whose payload did not parse (skipped)

  int calls() const;  // every call counted above, unparsed records excluded
};

// Parses `bytes` as a mesh in `format`. Properties: a refusal is INVALID_ARGUMENT with a
// message; an accepted mesh is valid (ValidateMesh) and survives a round trip through OFF and
// PLY exactly (same vertices bit for bit, same faces, same content hash).
absl::Status FuzzMeshBytes(MeshFormat format, absl::string_view bytes, FuzzTrace* trace = nullptr);

// The request harness's input is a sequence of up to 8 records, each
//   [selector: 1 byte][length: 2 bytes, little-endian][payload: length bytes]
// (a short last record takes what is left). selector % 11 picks the RPC (RequestKind order);
// the payload is that RPC's serialized request message (ParseFromArray; unparseable payloads
// are skipped). All records run against one handler with a memory store seeded with three
// small generated meshes; a mesh_id of "a", "b" or "c" stands for their ids, so that short
// inputs reach the computations. Properties: every status is one of the codes the service
// documents for bad input (OK, INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED,
// FAILED_PRECONDITION, DEADLINE_EXCEEDED) with a message, and successful responses are
// well-formed (sizes match the mesh and the request, maps are permutations, scores sorted).
absl::Status FuzzRequests(absl::string_view bytes, FuzzTrace* trace = nullptr);

// The upload harness's input is [format selector: 1 byte][mesh bytes]. It uploads the mesh
// through RequestHandler::UploadMesh and, when accepted, asks for distances (Dijkstra and
// heat), a fuzzy geodesic, an intersection configuration, a ranking and feature points on it.
// Same status property as FuzzRequests; additionally an accepted upload must be readable back
// (GetMesh) with the vertex count it reported.
absl::Status FuzzUpload(absl::string_view bytes, FuzzTrace* trace = nullptr);

// Builds one record of the request harness's input (for the seed corpus and tests).
std::string RequestRecord(RequestKind kind, const std::string& payload);

}  // namespace fuzzygeo::fuzz

#endif  // FUZZYGEO_TESTS_FUZZ_FUZZ_TARGETS_H_
