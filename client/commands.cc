#include "client/commands.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <iostream>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/client.h"
#include "client/json_writer.h"
#include "core/io/correspondence_picture.h"
#include "core/io/field_io.h"
#include "core/mesh/mesh_data.h"
#include "core/util/file_util.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::client {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "fuzzygeo: %s: %s\n", absl::StatusCodeToString(status.code()).c_str(),
               std::string(status.message()).c_str());
  return status.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

FuzzyGeoClient MakeClient(const GlobalArgs& g) {
  ClientOptions o;
  o.timeout = std::chrono::milliseconds(static_cast<int64_t>(g.timeout_seconds * 1000));
  return FuzzyGeoClient(g.server, o);
}

// A progress line on stderr, only when stderr is a terminal.
ProgressCallback Progress(const std::string& label) {
  if (!::isatty(STDERR_FILENO)) return {};
  return [label](int64_t done, int64_t total) {
    std::fprintf(stderr, "\r%s: %3d%% (%.1f / %.1f MB)%s", label.c_str(),
                 total > 0 ? static_cast<int>(100 * done / total) : 100, done / 1e6, total / 1e6,
                 done >= total ? "\n" : "");
    std::fflush(stderr);
  };
}

absl::StatusOr<std::vector<int32_t>> ParseIds(const std::string& text, const char* flag) {
  std::vector<int32_t> ids;
  for (absl::string_view token : absl::StrSplit(text, ',', absl::SkipWhitespace())) {
    int32_t v;
    if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(token), &v)) {
      return absl::InvalidArgumentError(absl::StrCat(
          flag, ": '", token, "' is not a vertex id (expected comma-separated integers)"));
    }
    ids.push_back(v);
  }
  if (ids.empty()) return absl::InvalidArgumentError(absl::StrCat(flag, ": no ids given"));
  return ids;
}

// The value of a flag that names one of a few choices (case-insensitive). InvalidArgument
// names the flag, the value and every choice.
template <typename E>
absl::StatusOr<E> ParseChoice(absl::string_view flag, const std::string& text,
                              std::initializer_list<std::pair<absl::string_view, E>> choices) {
  const std::string lower = absl::AsciiStrToLower(text);
  std::vector<absl::string_view> names;
  for (const auto& [name, value] : choices) {
    if (lower == name) return value;
    names.push_back(name);
  }
  const absl::string_view last = names.back();
  names.pop_back();
  return absl::InvalidArgumentError(absl::StrCat(flag, ": '", text, "' is not ",
                                                 absl::StrJoin(names, ", "), " or ", last));
}

absl::StatusOr<v1::DistanceOptions> ToProto(const DistanceArgs& a) {
  v1::DistanceOptions p;
  absl::StatusOr<v1::DistanceMethod> method = ParseChoice<v1::DistanceMethod>(
      "--method", a.method,
      {{"dijkstra", v1::DISTANCE_METHOD_DIJKSTRA},
       {"heat", v1::DISTANCE_METHOD_HEAT},
       {"diffusion", v1::DISTANCE_METHOD_DIFFUSION},
       {"biharmonic", v1::DISTANCE_METHOD_BIHARMONIC}});
  if (!method.ok()) return method.status();
  p.set_method(*method);
  absl::StatusOr<v1::HeatBoundary> boundary = ParseChoice<v1::HeatBoundary>(
      "--heat-boundary", a.heat_boundary,
      {{"averaged", v1::HEAT_BOUNDARY_AVERAGED}, {"neumann", v1::HEAT_BOUNDARY_NEUMANN}});
  if (!boundary.ok()) return boundary.status();
  p.set_heat_boundary(*boundary);
  p.set_heat_time_factor(a.heat_time_factor);
  p.set_spectral_eigenpairs(a.spectral_eigenpairs);
  p.set_diffusion_time_factor(a.diffusion_time_factor);
  return p;
}

absl::StatusOr<v1::Sigma> ToProto(const SigmaArgs& a) {
  v1::Sigma p;
  if (a.sigma != 0 && a.sigma_fraction != 0) {
    return absl::InvalidArgumentError("give --sigma or --sigma-fraction, not both");
  }
  if (a.sigma != 0) p.set_absolute(a.sigma);
  if (a.sigma_fraction != 0) p.set_fraction_of_diameter(a.sigma_fraction);
  return p;
}

absl::StatusOr<v1::IcOptions> IcToProto(const SigmaArgs& sigma, const std::string& p_text,
                                        const std::string& weighting,
                                        const std::string& normalize) {
  v1::IcOptions ic;
  absl::StatusOr<v1::Sigma> s = ToProto(sigma);
  if (!s.ok()) return s.status();
  *ic.mutable_sigma() = *s;
  if (absl::AsciiStrToLower(p_text) == "inf") {
    ic.set_p_norm_infinity(true);
  } else {
    double p;
    if (!absl::SimpleAtod(p_text, &p)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--p: '", p_text, "' is not a number >= 1 or 'inf'"));
    }
    ic.set_p_norm(p);
  }
  absl::StatusOr<v1::IcWeighting> w = ParseChoice<v1::IcWeighting>(
      "--weighting", weighting,
      {{"area", v1::IC_WEIGHTING_AREA_NORMALIZED}, {"vertex", v1::IC_WEIGHTING_VERTEX_SUM}});
  if (!w.ok()) return w.status();
  ic.set_weighting(*w);
  absl::StatusOr<v1::IcNormalization> n = ParseChoice<v1::IcNormalization>(
      "--normalize", normalize,
      {{"none", v1::IC_NORMALIZATION_NONE}, {"cosine", v1::IC_NORMALIZATION_COSINE}});
  if (!n.ok()) return n.status();
  ic.set_normalization(*n);
  return ic;
}

}  // namespace

absl::StatusOr<v1::ScoringOptions> ScoringToProto(const ScoringArgs& a) {
  v1::ScoringOptions p;
  absl::StatusOr<v1::Scorer> scorer = ParseChoice<v1::Scorer>(
      "--scorer", a.scorer, {{"icd", v1::SCORER_ICD}, {"gdd", v1::SCORER_GDD}});
  if (!scorer.ok()) return scorer.status();
  p.set_scorer(*scorer);
  absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
  if (!d.ok()) return d.status();
  *p.mutable_distance() = *d;
  absl::StatusOr<v1::IcOptions> ic = IcToProto(a.sigma, a.p, a.weighting, a.normalize);
  if (!ic.ok()) return ic.status();
  *p.mutable_ic() = *ic;
  p.set_gdd_normalize(a.gdd_normalize);
  p.set_hks_weight(a.hks_weight);
  p.mutable_hks()->set_num_times(a.hks_times);
  p.mutable_hks()->set_min_time_factor(a.hks_min_time);
  p.mutable_hks()->set_max_time_factor(a.hks_max_time);
  p.mutable_hks()->set_num_eigenpairs(a.hks_eigenpairs);
  return p;
}

namespace {

// The geometry of a MESH argument, for writing .ply files: read locally when it is a file,
// else downloaded.
absl::StatusOr<Mesh> GeometryOf(FuzzyGeoClient& client, const std::string& arg,
                                const std::string& id) {
  if (!IsMeshId(arg)) return ReadMeshFromFile(arg);
  absl::StatusOr<v1::GetMeshResponse> r = client.GetMesh(id, /*include_geometry=*/true);
  if (!r.ok()) return r.status();
  Mesh m;
  const auto& g = r->geometry();
  m.vertices.resize(g.vertices_size() / 3, 3);
  std::copy(g.vertices().begin(), g.vertices().end(), m.vertices.data());
  m.faces.resize(g.faces_size() / 3, 3);
  std::copy(g.faces().begin(), g.faces().end(), m.faces.data());
  return m;
}

absl::Status WriteFieldFile(FuzzyGeoClient& client, const std::string& mesh_arg,
                            const std::string& id, const std::string& path,
                            const Eigen::MatrixXd& fields, const std::vector<std::string>& names) {
  absl::StatusOr<FieldFormat> format = FieldFormatFromPath(path);
  if (!format.ok()) return format.status();
  std::optional<Mesh> mesh;
  if (*format == FieldFormat::kPly) {
    absl::StatusOr<Mesh> m = GeometryOf(client, mesh_arg, id);
    if (!m.ok()) return m.status();
    mesh = *std::move(m);
  }
  return WriteFields(path, fields, names, mesh ? &*mesh : nullptr);
}

void PrintStats(const v1::MeshInfo& m) {
  const v1::MeshStats& s = m.stats();
  std::printf("id               %s\nname             %s\nvertices         %d\nfaces            %d\n"
              "edges            %d\nsurface area     %.6g\nmean edge length %.6g\n"
              "bounding box     [%.6g %.6g %.6g] - [%.6g %.6g %.6g]\ncomponents       %d\n"
              "genus            %d\ndegenerate faces %d\nboundary loops   %d\n"
              "non-manifold     %d edges\nisolated         %d vertices\nstored           %lld bytes\n",
              m.mesh_id().c_str(), m.name().c_str(), s.num_vertices(), s.num_faces(),
              s.num_edges(), s.surface_area(), s.mean_edge_length(),
              s.bbox_min_size() == 3 ? s.bbox_min(0) : 0.0, s.bbox_min_size() == 3 ? s.bbox_min(1) : 0.0,
              s.bbox_min_size() == 3 ? s.bbox_min(2) : 0.0, s.bbox_max_size() == 3 ? s.bbox_max(0) : 0.0,
              s.bbox_max_size() == 3 ? s.bbox_max(1) : 0.0, s.bbox_max_size() == 3 ? s.bbox_max(2) : 0.0,
              s.num_components(), s.genus(), s.num_degenerate_faces(), s.num_boundary_loops(),
              s.num_nonmanifold_edges(), s.num_isolated_vertices(),
              static_cast<long long>(m.stored_bytes()));
}

void JsonMeshInfo(JsonWriter& j, const v1::MeshInfo& m) {
  const v1::MeshStats& s = m.stats();
  j.BeginObject().Key("id").String(m.mesh_id()).Key("name").String(m.name());
  j.Key("vertices").Int(s.num_vertices()).Key("faces").Int(s.num_faces());
  j.Key("edges").Int(s.num_edges()).Key("surface_area").Double(s.surface_area());
  j.Key("mean_edge_length").Double(s.mean_edge_length());
  j.Key("bbox_min").DoubleArray(s.bbox_min()).Key("bbox_max").DoubleArray(s.bbox_max());
  j.Key("components").Int(s.num_components()).Key("genus").Int(s.genus());
  j.Key("degenerate_faces").Int(s.num_degenerate_faces());
  j.Key("boundary_loops").Int(s.num_boundary_loops());
  j.Key("nonmanifold_edges").Int(s.num_nonmanifold_edges());
  j.Key("isolated_vertices").Int(s.num_isolated_vertices());
  j.Key("stored_bytes").Int(m.stored_bytes()).EndObject();
}

// Writes both meshes side by side with result `which` (1-based) drawn in matching colours.
absl::Status WritePicture(FuzzyGeoClient& client, const std::string& source_arg,
                          const std::string& source_id, const std::string& target_arg,
                          const std::string& target_id, const std::vector<int32_t>& source_points,
                          const std::vector<int32_t>& target_points,
                          const google::protobuf::RepeatedPtrField<v1::ScoredMap>& results,
                          int which, const std::string& path) {
  if (which < 1 || which > results.size()) {
    return absl::InvalidArgumentError(absl::StrCat("--picture-result = ", which, ": there are ",
                                                   results.size(), " results"));
  }
  absl::StatusOr<Mesh> a = GeometryOf(client, source_arg, source_id);
  if (!a.ok()) return a.status();
  absl::StatusOr<Mesh> b = GeometryOf(client, target_arg, target_id);
  if (!b.ok()) return b.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> da = PrepareMesh(*std::move(a));
  if (!da.ok()) return da.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> db = PrepareMesh(*std::move(b));
  if (!db.ok()) return db.status();
  const auto& map = results[which - 1].map();
  absl::StatusOr<std::string> ply = EncodeCorrespondencePly(
      **da, **db, source_points, target_points, std::vector<int>(map.begin(), map.end()));
  if (!ply.ok()) return ply.status();
  return WriteFileAtomically(path, *ply);
}

void PrintJson(const JsonWriter& j) { std::printf("%s\n", j.str().c_str()); }

void PrintScoredMaps(const GlobalArgs& g, const google::protobuf::RepeatedPtrField<v1::ScoredMap>& results,
                     int64_t nodes, const v1::RankPermutationsResponse* ranks) {
  if (g.json) {
    JsonWriter j;
    j.BeginObject().Key("results").BeginArray();
    for (const auto& r : results) {
      j.BeginObject().Key("map").IntArray(r.map()).Key("score").Double(r.score()).EndObject();
    }
    j.EndArray().Key("nodes").Int(nodes);
    if (ranks != nullptr && ranks->ranks_size() > 0) {
      j.Key("ranks").BeginArray();
      for (const auto& r : ranks->ranks()) {
        j.BeginObject().Key("rank").Int(r.rank()).Key("better").Int(r.better());
        j.Key("tied").Int(r.tied()).EndObject();
      }
      j.EndArray();
    }
    PrintJson(j.EndObject());
    return;
  }
  std::printf("%-5s %-14s %s\n", "#", "score", "map (source point i -> target position)");
  int i = 0;
  for (const auto& r : results) {
    std::printf("%-5d %-14.8g %s\n", ++i, r.score(), absl::StrJoin(r.map(), ",").c_str());
  }
  if (ranks != nullptr) {
    for (int k = 0; k < ranks->ranks_size(); ++k) {
      const auto& r = ranks->ranks(k);
      std::printf("rank of --rank-of %d: %lld (%lld better, %lld tied)\n", k + 1,
                  static_cast<long long>(r.rank()), static_cast<long long>(r.better()),
                  static_cast<long long>(r.tied()));
    }
  }
  std::printf("%lld search nodes\n", static_cast<long long>(nodes));
}

}  // namespace

int Upload(const GlobalArgs& g, const std::vector<std::string>& files) {
  FuzzyGeoClient client = MakeClient(g);
  JsonWriter j;
  j.BeginObject().Key("meshes").BeginArray();
  for (const std::string& f : files) {
    absl::StatusOr<v1::UploadMeshResponse> r = client.UploadFile(f, Progress("upload " + f));
    if (!r.ok()) {
      return Fail(absl::Status(r.status().code(), absl::StrCat(f, ": ", r.status().message())));
    }
    if (g.json) {
      j.BeginObject().Key("file").String(f).Key("id").String(r->mesh().mesh_id());
      j.Key("already_stored").Bool(r->already_stored()).Key("mesh");
      JsonMeshInfo(j, r->mesh());
      j.EndObject();
    } else {
      std::printf("%s  %s  %d vertices, %d faces%s\n", r->mesh().mesh_id().c_str(), f.c_str(),
                  r->mesh().stats().num_vertices(), r->mesh().stats().num_faces(),
                  r->already_stored() ? "  (already stored)" : "");
    }
  }
  if (g.json) PrintJson(j.EndArray().EndObject());
  return 0;
}

int Info(const GlobalArgs& g, const std::string& mesh) {
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> id = client.ResolveMesh(mesh, Progress("upload " + mesh));
  if (!id.ok()) return Fail(id.status());
  absl::StatusOr<v1::GetMeshResponse> r = client.GetMesh(*id, false);
  if (!r.ok()) return Fail(r.status());
  if (g.json) {
    JsonWriter j;
    JsonMeshInfo(j, r->mesh());
    PrintJson(j);
  } else {
    PrintStats(r->mesh());
  }
  return 0;
}

int List(const GlobalArgs& g) {
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<v1::ListMeshesResponse> r = client.ListMeshes();
  if (!r.ok()) return Fail(r.status());
  if (g.json) {
    JsonWriter j;
    j.BeginObject().Key("meshes").BeginArray();
    for (const auto& m : r->meshes()) JsonMeshInfo(j, m);
    PrintJson(j.EndArray().EndObject());
    return 0;
  }
  for (const auto& m : r->meshes()) {
    std::printf("%s  %8d vertices  %8d faces  %s\n", m.mesh_id().c_str(),
                m.stats().num_vertices(), m.stats().num_faces(), m.name().c_str());
  }
  std::printf("%d meshes\n", r->meshes_size());
  return 0;
}

int Delete(const GlobalArgs& g, const std::vector<std::string>& meshes) {
  FuzzyGeoClient client = MakeClient(g);
  for (const std::string& m : meshes) {
    if (!IsMeshId(m)) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("delete: '", m, "' is not a mesh id (64 hex digits)")));
    }
    if (absl::Status s = client.DeleteMesh(m); !s.ok()) return Fail(s);
    if (!g.json) std::printf("deleted %s\n", m.c_str());
  }
  if (g.json) std::printf("{\"deleted\": %zu}\n", meshes.size());
  return 0;
}

int Stats(const GlobalArgs& g) {
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<v1::GetServerStatsResponse> r = client.GetServerStats();
  if (!r.ok()) return Fail(r.status());
  if (g.json) {
    JsonWriter j;
    j.BeginObject().Key("version").String(r->version()).Key("uptime_seconds").Double(r->uptime_seconds());
    j.Key("requests").Int(r->requests()).Key("store_meshes").Int(r->store_meshes());
    j.Key("store_bytes").Int(r->store_bytes()).Key("cache_bytes").Int(r->cache_bytes());
    j.Key("cache_budget_bytes").Int(r->cache_budget_bytes()).Key("cache").BeginArray();
    for (const auto& k : r->cache()) {
      j.BeginObject().Key("kind").String(k.kind()).Key("entries").Int(k.entries());
      j.Key("bytes").Int(k.bytes()).Key("hits").Int(k.hits()).Key("misses").Int(k.misses());
      j.Key("waits").Int(k.waits()).Key("evictions").Int(k.evictions()).EndObject();
    }
    PrintJson(j.EndArray().EndObject());
    return 0;
  }
  std::printf("%s, up %.0f s, %lld requests\nstore: %lld meshes, %lld bytes\n"
              "cache: %lld of %lld bytes\n",
              r->version().c_str(), r->uptime_seconds(), static_cast<long long>(r->requests()),
              static_cast<long long>(r->store_meshes()), static_cast<long long>(r->store_bytes()),
              static_cast<long long>(r->cache_bytes()),
              static_cast<long long>(r->cache_budget_bytes()));
  std::printf("%-16s %8s %12s %8s %8s %8s %9s\n", "kind", "entries", "bytes", "hits", "misses",
              "waits", "evictions");
  for (const auto& k : r->cache()) {
    std::printf("%-16s %8lld %12lld %8lld %8lld %8lld %9lld\n", k.kind().c_str(),
                static_cast<long long>(k.entries()), static_cast<long long>(k.bytes()),
                static_cast<long long>(k.hits()), static_cast<long long>(k.misses()),
                static_cast<long long>(k.waits()), static_cast<long long>(k.evictions()));
  }
  return 0;
}

int Health(const GlobalArgs& g) {
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<bool> serving = client.CheckHealth();
  if (!serving.ok()) return Fail(serving.status());
  if (g.json) {
    std::printf("{\"serving\": %s}\n", *serving ? "true" : "false");
  } else {
    std::printf("%s\n", *serving ? "SERVING" : "NOT_SERVING");
  }
  return *serving ? 0 : 1;
}

int Features(const GlobalArgs& g, const FeaturesArgs& a) {
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> id = client.ResolveMesh(a.mesh, Progress("upload " + a.mesh));
  if (!id.ok()) return Fail(id.status());
  v1::DetectFeaturesRequest request;
  request.set_mesh_id(*id);
  request.set_count(a.count);
  request.set_time_scale(a.time_scale);
  request.set_min_separation(a.min_separation);
  request.set_num_eigenpairs(a.num_eigenpairs);
  request.set_include_hks_field(!a.out.empty());
  absl::StatusOr<v1::DetectFeaturesResponse> r = client.DetectFeatures(request);
  if (!r.ok()) return Fail(r.status());
  if (!a.out.empty()) {
    const Eigen::VectorXd field =
        Eigen::Map<const Eigen::VectorXd>(r->hks_field().data(), r->hks_field_size());
    if (absl::Status s = WriteFieldFile(client, a.mesh, *id, a.out, field, {"hks"}); !s.ok()) {
      return Fail(s);
    }
  }
  if (g.json) {
    JsonWriter j;
    j.BeginObject().Key("mesh").String(*id).Key("time_scale").Double(r->time_scale());
    j.Key("vertices").IntArray(r->vertices()).Key("hks").DoubleArray(r->hks());
    j.Key("persistence").DoubleArray(r->persistence()).EndObject();
    PrintJson(j);
    return 0;
  }
  std::printf("HKS time scale %.6g (unit-area mesh)\n%-4s %-8s %-14s %s\n", r->time_scale(), "#",
              "vertex", "hks", "persistence");
  for (int i = 0; i < r->vertices_size(); ++i) {
    std::printf("%-4d %-8d %-14.8g %.6g\n", i + 1, r->vertices(i), r->hks(i), r->persistence(i));
  }
  if (!a.out.empty()) std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

int Distances(const GlobalArgs& g, const DistancesArgs& a) {
  absl::StatusOr<std::vector<int32_t>> sources = ParseIds(a.from, "--from");
  if (!sources.ok()) return Fail(sources.status());
  absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
  if (!d.ok()) return Fail(d.status());
  if (absl::StatusOr<FieldFormat> f = FieldFormatFromPath(a.out); !f.ok()) return Fail(f.status());
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> id = client.ResolveMesh(a.mesh, Progress("upload " + a.mesh));
  if (!id.ok()) return Fail(id.status());
  v1::GetDistanceFieldsRequest request;
  request.set_mesh_id(*id);
  request.mutable_sources()->Add(sources->begin(), sources->end());
  *request.mutable_distance() = *d;
  absl::StatusOr<std::vector<v1::DistanceField>> fields = client.GetDistanceFields(request);
  if (!fields.ok()) return Fail(fields.status());
  const int nv = fields->empty() ? 0 : fields->front().values_size();
  Eigen::MatrixXd m(nv, static_cast<int>(fields->size()));
  std::vector<std::string> names;
  for (size_t j = 0; j < fields->size(); ++j) {
    m.col(j) = Eigen::Map<const Eigen::VectorXd>((*fields)[j].values().data(), nv);
    names.push_back(absl::StrCat("d_", (*fields)[j].source()));
  }
  if (absl::Status s = WriteFieldFile(client, a.mesh, *id, a.out, m, names); !s.ok()) {
    return Fail(s);
  }
  if (g.json) {
    std::printf("{\"mesh\": \"%s\", \"out\": \"%s\", \"vertices\": %d, \"sources\": %zu}\n",
                id->c_str(), a.out.c_str(), nv, fields->size());
  } else {
    std::printf("wrote %s: %d vertices x %zu sources (%s)\n", a.out.c_str(), nv, fields->size(),
                a.distance.method.c_str());
  }
  return 0;
}

int Fuzzy(const GlobalArgs& g, const FuzzyArgs& a) {
  const bool one_pair = !a.sum && !a.pair.empty() && a.points.empty();
  const bool all_pairs = a.sum && a.pair.empty() && !a.points.empty();
  if (!one_pair && !all_pairs) {
    return Fail(absl::InvalidArgumentError(
        "fuzzy: give --pair P,Q for one fuzzy geodesic, or --sum --points a,b,c,... for the "
        "sum over all pairs"));
  }
  absl::StatusOr<std::vector<int32_t>> points =
      a.sum ? ParseIds(a.points, "--points") : ParseIds(a.pair, "--pair");
  if (!points.ok()) return Fail(points.status());
  absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
  if (!d.ok()) return Fail(d.status());
  absl::StatusOr<v1::Sigma> sigma = ToProto(a.sigma);
  if (!sigma.ok()) return Fail(sigma.status());
  if (absl::StatusOr<FieldFormat> f = FieldFormatFromPath(a.out); !f.ok()) return Fail(f.status());
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> id = client.ResolveMesh(a.mesh, Progress("upload " + a.mesh));
  if (!id.ok()) return Fail(id.status());
  v1::GetFuzzyGeodesicRequest request;
  request.set_mesh_id(*id);
  request.mutable_points()->Add(points->begin(), points->end());
  request.set_sum_all_pairs(a.sum);
  *request.mutable_sigma() = *sigma;
  *request.mutable_distance() = *d;
  absl::StatusOr<v1::GetFuzzyGeodesicResponse> r = client.GetFuzzyGeodesic(request);
  if (!r.ok()) return Fail(r.status());
  const Eigen::VectorXd field = Eigen::Map<const Eigen::VectorXd>(r->values().data(), r->values_size());
  if (absl::Status s = WriteFieldFile(client, a.mesh, *id, a.out, field, {"fuzzy_geodesic"});
      !s.ok()) {
    return Fail(s);
  }
  if (g.json) {
    std::printf("{\"mesh\": \"%s\", \"out\": \"%s\", \"sigma\": %.17g}\n", id->c_str(),
                a.out.c_str(), r->sigma());
  } else {
    std::printf("wrote %s (sigma = %.6g)\n", a.out.c_str(), r->sigma());
  }
  return 0;
}

int Ic(const GlobalArgs& g, const IcArgs& a) {
  absl::StatusOr<std::vector<int32_t>> points = ParseIds(a.points, "--points");
  if (!points.ok()) return Fail(points.status());
  absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
  if (!d.ok()) return Fail(d.status());
  absl::StatusOr<v1::IcOptions> ic = IcToProto(a.sigma, a.p, a.weighting, a.normalize);
  if (!ic.ok()) return Fail(ic.status());
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> id = client.ResolveMesh(a.mesh, Progress("upload " + a.mesh));
  if (!id.ok()) return Fail(id.status());
  v1::GetIntersectionConfigurationRequest request;
  request.set_mesh_id(*id);
  request.mutable_points()->Add(points->begin(), points->end());
  *request.mutable_ic() = *ic;
  *request.mutable_distance() = *d;
  absl::StatusOr<v1::GetIntersectionConfigurationResponse> r =
      client.GetIntersectionConfiguration(request);
  if (!r.ok()) return Fail(r.status());
  const int P = r->num_pairs();
  if (!a.out.empty()) {
    Eigen::MatrixXd m(P, P);
    for (int i = 0; i < P; ++i) {
      for (int j = 0; j < P; ++j) m(i, j) = r->matrix(i * P + j);
    }
    if (absl::Status s = WriteFields(a.out, m, {}, nullptr); !s.ok()) return Fail(s);
  }
  if (g.json) {
    JsonWriter j;
    j.BeginObject().Key("mesh").String(*id).Key("m").Int(r->m()).Key("num_pairs").Int(P);
    j.Key("sigma").Double(r->sigma()).Key("matrix").DoubleArray(r->matrix()).EndObject();
    PrintJson(j);
    return 0;
  }
  std::printf("intersection configuration: m = %d points, %d x %d over pairs i <= j, sigma = %.6g\n",
              r->m(), P, P, r->sigma());
  if (P <= 10) {
    for (int i = 0; i < P; ++i) {
      for (int j = 0; j < P; ++j) std::printf(" %10.4g", r->matrix(i * P + j));
      std::printf("\n");
    }
  } else if (a.out.empty()) {
    std::printf("(matrix not shown: use --out F.csv or --json)\n");
  }
  if (!a.out.empty()) std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

int Rank(const GlobalArgs& g, const RankArgs& a) {
  absl::StatusOr<std::vector<int32_t>> sp = ParseIds(a.source_points, "--src-points");
  if (!sp.ok()) return Fail(sp.status());
  absl::StatusOr<std::vector<int32_t>> tp = ParseIds(a.target_points, "--dst-points");
  if (!tp.ok()) return Fail(tp.status());
  absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(a.scoring);
  if (!scoring.ok()) return Fail(scoring.status());
  v1::RankPermutationsRequest request;
  absl::StatusOr<v1::SearchMethod> search = ParseChoice<v1::SearchMethod>(
      "--search", a.search,
      {{"exhaustive", v1::SEARCH_METHOD_EXHAUSTIVE}, {"exact", v1::SEARCH_METHOD_EXACT}});
  if (!search.ok()) return Fail(search.status());
  request.set_search(*search);
  for (const std::string& map : a.rank_of) {
    absl::StatusOr<std::vector<int32_t>> m = ParseIds(map, "--rank-of");
    if (!m.ok()) return Fail(m.status());
    request.add_rank_of()->mutable_map()->Add(m->begin(), m->end());
  }
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> src = client.ResolveMesh(a.source, Progress("upload " + a.source));
  if (!src.ok()) return Fail(src.status());
  absl::StatusOr<std::string> dst = client.ResolveMesh(a.target, Progress("upload " + a.target));
  if (!dst.ok()) return Fail(dst.status());
  request.mutable_source()->set_mesh_id(*src);
  request.mutable_source()->mutable_points()->Add(sp->begin(), sp->end());
  request.mutable_target()->set_mesh_id(*dst);
  request.mutable_target()->mutable_points()->Add(tp->begin(), tp->end());
  *request.mutable_scoring() = *scoring;
  request.set_top_k(a.top);
  absl::StatusOr<v1::RankPermutationsResponse> r = client.RankPermutations(request);
  if (!r.ok()) return Fail(r.status());
  if (!a.picture.empty()) {
    if (absl::Status s = WritePicture(client, a.source, *src, a.target, *dst, *sp, *tp,
                                      r->results(), a.picture_result, a.picture);
        !s.ok()) {
      return Fail(s);
    }
  }
  PrintScoredMaps(g, r->results(), r->nodes(), &*r);
  return 0;
}

int Beam(const GlobalArgs& g, const BeamArgs& a) {
  absl::StatusOr<std::vector<int32_t>> sp = ParseIds(a.source_points, "--src-points");
  if (!sp.ok()) return Fail(sp.status());
  absl::StatusOr<std::vector<int32_t>> tp = ParseIds(a.target_points, "--dst-points");
  if (!tp.ok()) return Fail(tp.status());
  absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(a.scoring);
  if (!scoring.ok()) return Fail(scoring.status());
  FuzzyGeoClient client = MakeClient(g);
  absl::StatusOr<std::string> src = client.ResolveMesh(a.source, Progress("upload " + a.source));
  if (!src.ok()) return Fail(src.status());
  absl::StatusOr<std::string> dst = client.ResolveMesh(a.target, Progress("upload " + a.target));
  if (!dst.ok()) return Fail(dst.status());
  v1::BeamSearchRequest request;
  request.mutable_source()->set_mesh_id(*src);
  request.mutable_source()->mutable_points()->Add(sp->begin(), sp->end());
  request.mutable_target()->set_mesh_id(*dst);
  request.mutable_target()->mutable_points()->Add(tp->begin(), tp->end());
  *request.mutable_scoring() = *scoring;
  request.set_top_k(a.top);
  request.set_prune_from_level(a.prune_from);
  request.set_beam_width(a.width);
  absl::StatusOr<v1::BeamSearchResponse> r = client.BeamSearch(request);
  if (!r.ok()) return Fail(r.status());
  if (!a.picture.empty()) {
    if (absl::Status s = WritePicture(client, a.source, *src, a.target, *dst, *sp, *tp,
                                      r->results(), a.picture_result, a.picture);
        !s.ok()) {
      return Fail(s);
    }
  }
  PrintScoredMaps(g, r->results(), r->nodes(), nullptr);
  return 0;
}

}  // namespace fuzzygeo::client
