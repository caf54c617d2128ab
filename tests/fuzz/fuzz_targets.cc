#include "tests/fuzz/fuzz_targets.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>

#include "absl/status/statusor.h"
#include "google/protobuf/stubs/logging.h"
#include "absl/strings/str_cat.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/util/stop_condition.h"
#include "server/derived_cache.h"
#include "server/mesh_store.h"
#include "server/request_handler.h"

namespace fuzzygeo::fuzz {
namespace {

namespace v1 = ::fuzzygeo::v1;
using server::DerivedCache;
using server::Emit;
using server::HandlerLimits;
using server::MemoryMeshStore;
using server::RequestHandler;

// A request may run this long (it bounds searches the limits below still allow, such as a
// beam search over 12 points without pruning); DEADLINE_EXCEEDED is an accepted outcome.
constexpr auto kRequestTime = std::chrono::milliseconds(500);
constexpr int kMaxRecords = 8;  // requests per input
constexpr int kSeedEigenpairs = 20;  // what the upload harness asks for, within FuzzLimits

// Smaller than the server's defaults so that one input runs in milliseconds; every check is
// the same code as in production, only the numbers differ.
HandlerLimits FuzzLimits() {
  HandlerLimits l;
  l.max_mesh_bytes = 1 << 20;
  l.max_mesh_vertices = 5000;
  l.max_distance_sources = 64;
  l.max_ic_points = 12;
  l.max_exhaustive_points = 6;
  l.max_exact_points = 8;
  l.max_beam_target_points = 12;
  l.max_beam_width = 1000;
  l.max_top_k = 50;
  l.max_feature_count = 20;
  l.max_eigenpairs = 24;
  l.max_name_bytes = 64;
  return l;
}

absl::Status Violation(absl::string_view what) {
  return absl::InternalError(absl::StrCat("property violated: ", what));
}

#define FUZZ_CHECK(cond, what)                                 \
  do {                                                         \
    if (!(cond)) return Violation(absl::StrCat(#cond, ": ", what)); \
  } while (0)

// FUZZYGEO_FUZZ_VERBOSE=1 prints every RPC's outcome (to see what a corpus reaches).
bool Verbose() {
  static const bool verbose = std::getenv("FUZZYGEO_FUZZ_VERBOSE") != nullptr;
  return verbose;
}

// The codes the service documents for requests it refuses or stops (service.proto).
absl::Status CheckRefusal(const absl::Status& s, absl::string_view rpc) {
  if (Verbose()) std::fprintf(stderr, "%s: %s\n", std::string(rpc).c_str(), s.ToString().c_str());
  switch (s.code()) {
    case absl::StatusCode::kOk:
      return absl::OkStatus();
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kResourceExhausted:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kDeadlineExceeded:
      if (s.message().empty()) return Violation(absl::StrCat(rpc, ": error without a message"));
      return absl::OkStatus();
    default:
      return Violation(absl::StrCat(rpc, " returned ", s.ToString()));
  }
}

bool AllFinite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// NaN anywhere is a defect; +inf is how distances say "another component".
bool NoNan(const std::vector<double>& v) {
  return std::none_of(v.begin(), v.end(), [](double x) { return std::isnan(x); });
}

// What a streaming handler emitted: every message, and each array reassembled from its chunks.
template <typename Response>
struct Streamed {
  std::vector<Response> messages;
  std::map<std::string, std::string> arrays;
  absl::Status property;  // the first violation of the wire's chunk rules
};

// The handler's emit for a Streamed: every message fits gRPC's default 4 MiB, and each array's
// chunks arrive in order of offset, at most 1 MiB each, never past the announced total.
template <typename Response>
Emit<Response> Into(Streamed<Response>* out) {
  return [out](const Response& message) {
    out->messages.push_back(message);
    const v1::ArrayChunk& c = message.chunk();
    std::string& bytes = out->arrays[c.array()];
    if (out->property.ok() &&
        (message.ByteSizeLong() > (size_t{4} << 20) || c.data().size() > (size_t{1} << 20) ||
         c.offset() != static_cast<int64_t>(bytes.size()) ||
         static_cast<int64_t>(bytes.size() + c.data().size()) > c.total_bytes())) {
      out->property = Violation(absl::StrCat("chunk ", out->messages.size() - 1, " of array '",
                                             c.array(), "' breaks the chunk rules"));
    }
    bytes += c.data();
    return absl::OkStatus();
  };
}

template <typename Response>
std::vector<double> Doubles(const Streamed<Response>& s, const std::string& name) {
  auto it = s.arrays.find(name);
  std::vector<double> v;
  if (it == s.arrays.end()) return v;
  v.resize(it->second.size() / 8);
  std::memcpy(v.data(), it->second.data(), 8 * v.size());
  return v;
}

// Scores of a ranking come best first, and a map sends the m source points to distinct
// targets in [0, targets).
absl::Status CheckScoredMaps(const google::protobuf::RepeatedPtrField<v1::ScoredPointMap>& maps,
                             int m, int targets, int top_k) {
  FUZZ_CHECK(maps.size() <= top_k, absl::StrCat(maps.size(), " results for top_k ", top_k));
  for (int r = 0; r < maps.size(); ++r) {
    const v1::ScoredPointMap& sm = maps[r];
    const auto& positions = sm.map().target_positions();
    FUZZ_CHECK(positions.size() == m,
               absl::StrCat("result ", r, " has ", positions.size(), " entries"));
    FUZZ_CHECK(!std::isnan(sm.score()), absl::StrCat("result ", r, " has a NaN score"));
    std::vector<int> sorted(positions.begin(), positions.end());
    std::sort(sorted.begin(), sorted.end());
    FUZZ_CHECK(sorted.empty() || (sorted.front() >= 0 && sorted.back() < targets),
               absl::StrCat("result ", r, " maps outside the targets"));
    FUZZ_CHECK(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end(),
               absl::StrCat("result ", r, " is not injective"));
    if (r > 0) {
      FUZZ_CHECK(maps[r - 1].score() <= sm.score(), absl::StrCat("results ", r - 1, " and ", r,
                                                                 " are out of order"));
    }
  }
  return absl::OkStatus();
}

// One handler over a memory store, as the server builds it (one compute slot).
struct Harness {
  explicit Harness(HandlerLimits limits = FuzzLimits())
      : cache(int64_t{64} << 20), handler(&store, &cache, 1, limits) {
    // Protobuf logs every string field with invalid UTF-8 (most fuzz inputs): silence it.
    static const bool quiet = [] {
      google::protobuf::SetLogHandler(nullptr);
      return true;
    }();
    (void)quiet;
  }

  absl::Status Seed(const std::vector<Mesh>& meshes) {
    for (const Mesh& m : meshes) {
      absl::StatusOr<v1::UploadMeshResponse> r = handler.UploadMesh(
          [] { v1::UploadHeader h; h.set_format(v1::MESH_FORMAT_OFF); return h; }(), EncodeMeshOff(m));
      if (!r.ok()) return r.status();
      ids.push_back(r->mesh().mesh_id());
      vertices[r->mesh().mesh_id()] = m.num_vertices();
    }
    return absl::OkStatus();
  }
  // "a", "b", "c" stand for the seeded meshes.
  void Alias(std::string* id) const {
    if (id->size() == 1 && (*id)[0] >= 'a' && (*id)[0] < 'a' + static_cast<int>(ids.size())) {
      *id = ids[(*id)[0] - 'a'];
    }
  }
  int VerticesOf(const std::string& id) const {
    auto it = vertices.find(id);
    return it == vertices.end() ? -1 : it->second;
  }
  static StopCondition Stop() { return StopCondition().set_timeout(kRequestTime); }

  // CheckRefusal of the RPC `kind`, counting the outcome in the trace.
  absl::Status Check(const absl::Status& s, RequestKind kind) {
    if (trace != nullptr) ++(s.ok() ? trace->ok : trace->refused)[static_cast<int>(kind)];
    return CheckRefusal(s, RequestKindName(kind));
  }
  // `parsed`, counting a payload that did not parse.
  bool Parsed(bool parsed) {
    if (!parsed && trace != nullptr) ++trace->unparsed;
    return parsed;
  }

  absl::Status Run(RequestKind kind, absl::string_view payload);
  // Uploads, and checks an accepted mesh reads back; `id` (if given) gets its id, or stays
  // empty when the upload is refused.
  absl::Status Upload(const v1::UploadHeader& header, absl::string_view bytes,
                      std::string* id = nullptr);
  // Runs records as FuzzRequests describes them.
  absl::Status RunRecords(absl::string_view bytes);

  MemoryMeshStore store;
  DerivedCache cache;
  RequestHandler handler;
  std::vector<std::string> ids;
  std::map<std::string, int> vertices;  // #V of every mesh stored (deleted ones stay: harmless)
  FuzzTrace* trace = nullptr;           // if set, counts what the calls reached
};

template <typename Message>
bool Parse(absl::string_view payload, Message* m) {
  return m->ParseFromArray(payload.data(), static_cast<int>(payload.size()));
}

absl::Status Harness::Upload(const v1::UploadHeader& header, absl::string_view bytes,
                             std::string* id) {
  absl::StatusOr<v1::UploadMeshResponse> r = handler.UploadMesh(header, bytes);
  if (absl::Status c = Check(r.status(), RequestKind::kUploadMesh); !c.ok() || !r.ok()) return c;
  const v1::MeshInfo& info = r->mesh();
  if (id != nullptr) *id = info.mesh_id();
  FUZZ_CHECK(IsMeshId(info.mesh_id()), info.mesh_id());
  FUZZ_CHECK(info.stats().num_vertices() > 0 && info.stats().num_faces() > 0, "empty mesh stored");
  vertices[info.mesh_id()] = info.stats().num_vertices();
  v1::GetMeshRequest get;
  get.set_mesh_id(info.mesh_id());
  absl::StatusOr<v1::GetMeshResponse> back = handler.GetMesh(get);
  FUZZ_CHECK(back.ok(), absl::StrCat("an accepted upload is not listed: ", back.status().ToString()));
  FUZZ_CHECK(back->mesh().mesh_id() == info.mesh_id(), "a different mesh came back");
  v1::GetMeshGeometryRequest geometry;
  geometry.set_mesh_id(info.mesh_id());
  Streamed<v1::GetMeshGeometryResponse> g;
  const absl::Status gs = handler.GetMeshGeometry(geometry, Stop(), Into(&g));
  FUZZ_CHECK(gs.ok(), absl::StrCat("an accepted upload is not readable: ", gs.ToString()));
  if (!g.property.ok()) return g.property;
  FUZZ_CHECK(static_cast<int64_t>(g.arrays["positions"].size()) ==
                 24 * int64_t{info.stats().num_vertices()},
             "geometry and stats disagree");
  return absl::OkStatus();
}

absl::Status Harness::Run(RequestKind kind, absl::string_view payload) {
  if (Verbose()) std::fprintf(stderr, "request kind %d, %zu bytes\n", static_cast<int>(kind), payload.size());
  switch (kind) {
    case RequestKind::kGetMesh: {
      v1::GetMeshRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_mesh_id());
      absl::StatusOr<v1::GetMeshResponse> out = handler.GetMesh(r);
      if (absl::Status c = Check(out.status(), RequestKind::kGetMesh); !c.ok() || !out.ok()) return c;
      const int nv = out->mesh().stats().num_vertices();
      const int nf = out->mesh().stats().num_faces();
      v1::GetMeshGeometryRequest geometry;
      geometry.set_mesh_id(r.mesh_id());
      Streamed<v1::GetMeshGeometryResponse> g;
      const absl::Status gs = handler.GetMeshGeometry(geometry, Stop(), Into(&g));
      if (absl::Status c = CheckRefusal(gs, "GetMeshGeometry"); !c.ok() || !gs.ok()) return c;
      if (!g.property.ok()) return g.property;
      FUZZ_CHECK(static_cast<int64_t>(g.arrays["positions"].size()) == 24 * int64_t{nv},
                 "geometry size");
      const std::string& faces = g.arrays["faces"];
      FUZZ_CHECK(static_cast<int64_t>(faces.size()) == 12 * int64_t{nf}, "faces");
      for (size_t i = 0; i + 4 <= faces.size(); i += 4) {
        int32_t v;
        std::memcpy(&v, faces.data() + i, 4);
        FUZZ_CHECK(v >= 0 && v < nv, "face index");
      }
      return absl::OkStatus();
    }
    case RequestKind::kListMeshes: {
      v1::ListMeshesRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      absl::StatusOr<v1::ListMeshesResponse> out = handler.ListMeshes(r);
      if (absl::Status c = Check(out.status(), RequestKind::kListMeshes); !c.ok() || !out.ok()) return c;
      FUZZ_CHECK(out->meshes_size() == store.num_meshes(), "list and store disagree");
      return absl::OkStatus();
    }
    case RequestKind::kDeleteMesh: {
      v1::DeleteMeshRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_mesh_id());
      absl::StatusOr<v1::DeleteMeshResponse> out = handler.DeleteMesh(r);
      if (absl::Status c = Check(out.status(), RequestKind::kDeleteMesh); !c.ok() || !out.ok()) return c;
      FUZZ_CHECK(!store.GetInfo(r.mesh_id()).ok(), "a deleted mesh is still stored");
      return absl::OkStatus();
    }
    case RequestKind::kDetectFeatures: {
      v1::DetectFeaturesRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_mesh_id());
      Streamed<v1::DetectFeaturesResponse> out;
      const absl::Status s = handler.DetectFeatures(r, Stop(), Into(&out));
      if (absl::Status c = Check(s, RequestKind::kDetectFeatures); !c.ok() || !s.ok()) return c;
      if (!out.property.ok()) return out.property;
      FUZZ_CHECK(!out.messages.empty(), "no response");
      const int nv = VerticesOf(r.mesh_id());
      const auto& features = out.messages.front().features();
      FUZZ_CHECK(features.size() <= (r.count() == 0 ? 8 : r.count()), "more features than asked for");
      int essential = 0;
      for (const v1::FeaturePoint& f : features) {
        FUZZ_CHECK(f.vertex_id() >= 0 && f.vertex_id() < nv, "feature vertex");
        FUZZ_CHECK(std::isfinite(f.hks()), "non-finite HKS");
        FUZZ_CHECK(std::isfinite(f.persistence()) && f.persistence() >= 0, "persistence");
        essential += f.essential();
      }
      FUZZ_CHECK(essential <= 1, "more than one global maximum");
      if (r.include_hks_field()) {
        FUZZ_CHECK(static_cast<int>(Doubles(out, "hks").size()) == nv, "hks field size");
      }
      return absl::OkStatus();
    }
    case RequestKind::kGetDistanceFields: {
      v1::GetDistanceFieldsRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_mesh_id());
      const int nv = VerticesOf(r.mesh_id());
      Streamed<v1::GetDistanceFieldsResponse> out;
      const absl::Status s = handler.GetDistanceFields(r, Stop(), Into(&out));
      if (absl::Status c = Check(s, RequestKind::kGetDistanceFields); !c.ok() || !s.ok()) return c;
      if (!out.property.ok()) return out.property;
      const std::vector<double> d = Doubles(out, "distances");
      const int k = r.source_vertex_ids_size();
      FUZZ_CHECK(static_cast<int64_t>(d.size()) == int64_t{k} * nv, "a field per source");
      FUZZ_CHECK(NoNan(d), "NaN distance");
      for (int j = 0; j < k; ++j) {
        FUZZ_CHECK(d[int64_t{j} * nv + r.source_vertex_ids(j)] == 0,
                   absl::StrCat("distance field ", j, " is not 0 at its source"));
      }
      return absl::OkStatus();
    }
    case RequestKind::kGetFuzzyGeodesic: {
      v1::GetFuzzyGeodesicRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_mesh_id());
      Streamed<v1::GetFuzzyGeodesicResponse> out;
      const absl::Status s = handler.GetFuzzyGeodesic(r, Stop(), Into(&out));
      if (absl::Status c = Check(s, RequestKind::kGetFuzzyGeodesic); !c.ok() || !s.ok()) return c;
      if (!out.property.ok()) return out.property;
      const std::vector<double> values = Doubles(out, "values");
      FUZZ_CHECK(static_cast<int>(values.size()) == VerticesOf(r.mesh_id()), "values size");
      const double sigma = out.messages.front().sigma();
      FUZZ_CHECK(sigma > 0 && std::isfinite(sigma), "sigma");
      const double m = r.vertex_ids_size();
      const double most = r.sum_all_pairs() ? m * (m - 1) / 2 : 1.0;
      for (double g : values) {
        FUZZ_CHECK(g >= 0 && g <= most * (1 + 1e-12), absl::StrCat("fuzzy geodesic value ", g));
      }
      return absl::OkStatus();
    }
    case RequestKind::kGetIntersectionConfiguration: {
      v1::GetIntersectionConfigurationRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_mesh_id());
      Streamed<v1::GetIntersectionConfigurationResponse> out;
      const absl::Status s = handler.GetIntersectionConfiguration(r, Stop(), Into(&out));
      if (absl::Status c = Check(s, RequestKind::kGetIntersectionConfiguration); !c.ok() || !s.ok()) {
        return c;
      }
      if (!out.property.ok()) return out.property;
      const int m = r.vertex_ids_size(), p = m * (m + 1) / 2;
      FUZZ_CHECK(out.messages.front().m() == m && out.messages.front().num_pairs() == p, "shape");
      const std::vector<double> matrix = Doubles(out, "matrix");
      FUZZ_CHECK(static_cast<int>(matrix.size()) == p * p, "matrix size");
      FUZZ_CHECK(AllFinite(matrix), "non-finite IC entry");
      return absl::OkStatus();
    }
    case RequestKind::kRankPermutations: {
      v1::RankPermutationsRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_source()->mutable_mesh_id());
      Alias(r.mutable_target()->mutable_mesh_id());
      absl::StatusOr<v1::RankPermutationsResponse> out = handler.RankPermutations(r, Stop());
      if (absl::Status c = Check(out.status(), RequestKind::kRankPermutations); !c.ok() || !out.ok()) return c;
      const int m = r.source().vertex_ids_size();
      if (absl::Status s = CheckScoredMaps(out->results(), m, m, r.top_k() == 0 ? 16 : r.top_k());
          !s.ok()) {
        return s;
      }
      FUZZ_CHECK(out->ranks_size() == r.rank_of_size(), "a rank per rank_of map");
      for (const v1::PermutationRank& rank : out->ranks()) {
        FUZZ_CHECK(rank.better() >= 0 && rank.tied() >= 0 && rank.rank() == rank.better() + 1,
                   "rank fields");
      }
      return absl::OkStatus();
    }
    case RequestKind::kBeamSearch: {
      v1::BeamSearchRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      Alias(r.mutable_source()->mutable_mesh_id());
      Alias(r.mutable_target()->mutable_mesh_id());
      absl::StatusOr<v1::BeamSearchResponse> out = handler.BeamSearch(r, Stop());
      if (absl::Status c = Check(out.status(), RequestKind::kBeamSearch); !c.ok() || !out.ok()) return c;
      return CheckScoredMaps(out->results(), r.source().vertex_ids_size(), r.target().vertex_ids_size(),
                             r.top_k() == 0 ? 16 : r.top_k());
    }
    case RequestKind::kGetServerStats: {
      v1::GetServerStatsRequest r;
      if (!Parsed(Parse(payload, &r))) return absl::OkStatus();
      absl::StatusOr<v1::GetServerStatsResponse> out = handler.GetServerStats(r);
      if (absl::Status c = Check(out.status(), RequestKind::kGetServerStats); !c.ok() || !out.ok()) return c;
      FUZZ_CHECK(out->cache_bytes() <= out->cache_budget_bytes(), "cache over budget");
      return absl::OkStatus();
    }
    case RequestKind::kUploadMesh: {
      if (payload.empty()) return absl::OkStatus();
      const size_t header_bytes = std::min<size_t>(static_cast<uint8_t>(payload[0]),
                                                   payload.size() - 1);
      v1::UploadHeader header;
      if (!Parsed(Parse(payload.substr(1, header_bytes), &header))) return absl::OkStatus();
      return Upload(header, payload.substr(1 + header_bytes));
    }
  }
  return absl::OkStatus();
}

// Three small meshes: a sphere, an 8-arm star, and two disjoint icosahedra (two components).
const std::vector<Mesh>& SeedMeshes() {
  static const std::vector<Mesh>* const meshes = [] {
    const auto dirs = IcosahedronDirections();
    const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
    Mesh far = MakeIcosphere(0);
    far.vertices.col(0).array() += 5;
    return new std::vector<Mesh>{
        MakeIcosphere(2),
        MakeStar(arms, {1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6}, 0.45, 2).mesh,
        ConcatenateMeshes({MakeIcosphere(0), far})};
  }();
  return *meshes;
}

}  // namespace

absl::string_view RequestKindName(RequestKind kind) {
  static constexpr absl::string_view kNames[kNumRequestKinds] = {  // in RequestKind order
      "GetMesh", "ListMeshes", "DeleteMesh", "DetectFeatures", "GetDistanceFields",
      "GetFuzzyGeodesic", "GetIntersectionConfiguration", "RankPermutations", "BeamSearch",
      "GetServerStats", "UploadMesh"};
  return kNames[static_cast<int>(kind)];
}

int FuzzTrace::calls() const {
  int n = meshes_accepted + meshes_refused;
  for (int k = 0; k < kNumRequestKinds; ++k) n += ok[k] + refused[k];
  return n;
}

std::string RequestRecord(RequestKind kind, const std::string& payload) {
  std::string out(3, '\0');
  out[0] = static_cast<char>(kind);
  out[1] = static_cast<char>(payload.size() & 0xff);
  out[2] = static_cast<char>((payload.size() >> 8) & 0xff);
  return out + payload;
}

absl::Status FuzzMeshBytes(MeshFormat format, absl::string_view bytes, FuzzTrace* trace) {
  absl::StatusOr<Mesh> mesh = ReadMeshFromBytes(bytes, format);
  if (trace != nullptr) ++(mesh.ok() ? trace->meshes_accepted : trace->meshes_refused);
  if (!mesh.ok()) {
    FUZZ_CHECK(mesh.status().code() == absl::StatusCode::kInvalidArgument,
               mesh.status().ToString());
    FUZZ_CHECK(!mesh.status().message().empty(), "a refusal without a message");
    return absl::OkStatus();
  }
  FUZZ_CHECK(ValidateMesh(*mesh).ok(), ValidateMesh(*mesh).ToString());
  const std::string id = MeshContentHash(*mesh);
  for (MeshFormat again : {MeshFormat::kOff, MeshFormat::kPly}) {
    const std::string text = again == MeshFormat::kOff ? EncodeMeshOff(*mesh) : EncodeMeshPly(*mesh);
    absl::StatusOr<Mesh> back = ReadMeshFromBytes(text, again);
    FUZZ_CHECK(back.ok(), absl::StrCat("an accepted mesh does not read back from ",
                                       MeshFormatName(again), ": ", back.status().ToString()));
    FUZZ_CHECK(back->vertices == mesh->vertices, "vertices changed in the round trip");
    FUZZ_CHECK(back->faces == mesh->faces, "faces changed in the round trip");
    FUZZ_CHECK(MeshContentHash(*back) == id, "the content hash changed in the round trip");
  }
  return absl::OkStatus();
}

absl::Status Harness::RunRecords(absl::string_view bytes) {
  for (int record = 0; record < kMaxRecords && bytes.size() >= 3; ++record) {
    const auto kind = static_cast<RequestKind>(static_cast<uint8_t>(bytes[0]) % kNumRequestKinds);
    const size_t length = static_cast<uint8_t>(bytes[1]) | (static_cast<uint8_t>(bytes[2]) << 8);
    bytes.remove_prefix(3);
    const absl::string_view payload = bytes.substr(0, std::min(length, bytes.size()));
    bytes.remove_prefix(payload.size());
    if (absl::Status s = Run(kind, payload); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status FuzzRequests(absl::string_view bytes, FuzzTrace* trace) {
  Harness h;
  if (absl::Status s = h.Seed(SeedMeshes()); !s.ok()) return Violation(s.ToString());
  h.trace = trace;  // after the seeding, which is not the input's doing
  return h.RunRecords(bytes);
}

absl::Status FuzzUpload(absl::string_view bytes, FuzzTrace* trace) {
  if (bytes.empty()) return absl::OkStatus();
  static constexpr v1::MeshFormat kFormats[] = {v1::MESH_FORMAT_OFF, v1::MESH_FORMAT_OBJ,
                                                 v1::MESH_FORMAT_PLY, v1::MESH_FORMAT_STL};
  v1::UploadHeader header;
  header.set_format(kFormats[static_cast<uint8_t>(bytes[0]) % 4]);
  header.set_name("fuzz");
  Harness h;
  h.trace = trace;
  std::string id;
  if (absl::Status s = h.Upload(header, bytes.substr(1), &id); !s.ok() || id.empty()) return s;
  absl::StatusOr<v1::UploadMeshResponse> again = h.handler.UploadMesh(header, bytes.substr(1));
  FUZZ_CHECK(again.ok() && again->already_stored() && again->mesh().mesh_id() == id,
             "uploading the same bytes twice is not idempotent");
  const int nv = h.VerticesOf(id);
  const std::vector<int32_t> three = {0, nv / 2, nv - 1};
  auto points = [](auto* repeated, const std::vector<int32_t>& p) {
    repeated->Add(p.begin(), p.end());
  };
  std::string requests;
  for (v1::DistanceMethod method : {v1::DISTANCE_METHOD_DIJKSTRA, v1::DISTANCE_METHOD_HEAT}) {
    v1::GetDistanceFieldsRequest d;
    d.set_mesh_id(id);
    points(d.mutable_source_vertex_ids(), {0, nv - 1});
    d.mutable_distance()->set_method(method);
    requests += RequestRecord(RequestKind::kGetDistanceFields, d.SerializeAsString());
  }
  v1::GetFuzzyGeodesicRequest f;
  f.set_mesh_id(id);
  points(f.mutable_vertex_ids(), {0, nv - 1});
  requests += RequestRecord(RequestKind::kGetFuzzyGeodesic, f.SerializeAsString());
  v1::GetIntersectionConfigurationRequest ic;
  ic.set_mesh_id(id);
  points(ic.mutable_vertex_ids(), three);
  requests += RequestRecord(RequestKind::kGetIntersectionConfiguration, ic.SerializeAsString());
  v1::RankPermutationsRequest rank;
  rank.mutable_source()->set_mesh_id(id);
  points(rank.mutable_source()->mutable_vertex_ids(), three);
  *rank.mutable_target() = rank.source();
  // The HKS term is off, but the handler checks its eigenpair count (default 100) against
  // --max-eigenpairs all the same (reported): within the limit, the ranking runs.
  rank.mutable_scoring()->mutable_hks()->set_num_eigenpairs(kSeedEigenpairs);
  requests += RequestRecord(RequestKind::kRankPermutations, rank.SerializeAsString());
  v1::DetectFeaturesRequest features;
  features.set_mesh_id(id);
  features.set_count(3);
  // k eigenpairs need k + 2 vertices with area (a tetrahedron: 2).
  features.set_num_eigenpairs(std::min(kSeedEigenpairs, std::max(2, nv - 2)));
  requests += RequestRecord(RequestKind::kDetectFeatures, features.SerializeAsString());
  return h.RunRecords(requests);
}

}  // namespace fuzzygeo::fuzz
