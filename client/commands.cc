#include "client/commands.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <utility>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/client.h"
#include "client/mesh_id_cache.h"
#include "core/util/json_writer.h"
#include "server/proto_options.h"
#include "core/io/correspondence_page.h"
#include "core/io/correspondence_picture.h"
#include "core/io/field_io.h"
#include "core/features/feature_points.h"
#include "core/match/dense_picture.h"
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

absl::StatusOr<std::unique_ptr<FuzzyGeoClient>> MakeClient(const GlobalArgs& g) {
  ClientOptions o;
  o.timeout = std::chrono::milliseconds(static_cast<int64_t>(g.timeout_seconds * 1000));
  o.mesh_id_cache_path = MeshIdCache::DefaultPath();
  if (absl::Status s = LoadAccessFiles(g.access, &o); !s.ok()) return s;
  o.max_attempts = 1 + std::max(0, g.retries);
  return std::make_unique<FuzzyGeoClient>(g.server, o);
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

// A flag naming one of core's choices, parsed by core's parser (so the names are core's) and
// converted to the wire's enum; empty leaves the field unset (the server's default, which is
// core's). InvalidArgument names the flag and the value.
template <typename Core, typename Proto>
absl::StatusOr<Proto> Choice(absl::string_view flag, const std::string& text,
                             absl::StatusOr<Core> (*parse)(absl::string_view)) {
  if (text.empty()) return static_cast<Proto>(0);
  absl::StatusOr<Core> value = parse(text);
  if (!value.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(flag, ": ", value.status().message()));
  }
  return server::ToProto(*value);
}

absl::StatusOr<v1::DistanceOptions> ToProto(const DistanceArgs& a) {
  v1::DistanceOptions p;
  absl::StatusOr<v1::DistanceMethod> method =
      Choice<DistanceMethod, v1::DistanceMethod>("--method", a.method, ParseDistanceMethod);
  if (!method.ok()) return method.status();
  p.set_method(*method);
  absl::StatusOr<v1::HeatBoundary> boundary =
      Choice<HeatBoundary, v1::HeatBoundary>("--heat-boundary", a.heat_boundary,
                                             ParseHeatBoundary);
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
  } else if (!p_text.empty()) {
    double p;
    if (!absl::SimpleAtod(p_text, &p)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--p: '", p_text, "' is not a number >= 1 or 'inf'"));
    }
    ic.set_p_norm(p);
  }
  absl::StatusOr<v1::IcWeighting> w =
      Choice<IcWeighting, v1::IcWeighting>("--weighting", weighting, ParseIcWeighting);
  if (!w.ok()) return w.status();
  ic.set_weighting(*w);
  absl::StatusOr<v1::IcNormalization> n =
      Choice<IcNormalization, v1::IcNormalization>("--normalize", normalize, ParseIcNormalization);
  if (!n.ok()) return n.status();
  ic.set_normalization(*n);
  return ic;
}

}  // namespace

std::string EffectiveMethodName(const DistanceArgs& a, const DistanceOptions& defaults) {
  return a.method.empty() ? std::string(DistanceMethodName(defaults.method)) : a.method;
}

absl::StatusOr<v1::ScoringOptions> ScoringToProto(const ScoringArgs& a) {
  v1::ScoringOptions p;
  absl::StatusOr<v1::Scorer> scorer =
      Choice<ScorerKind, v1::Scorer>("--scorer", a.scorer, ParseScorerKind);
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
  return client.GetMeshGeometry(id);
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

std::string StatsText(const v1::MeshInfo& m) {
  const v1::MeshStats& s = m.stats();
  return absl::StrFormat("id               %s\nname             %s\nvertices         %d\nfaces            %d\n"
              "edges            %d\nsurface area     %.6g\nmean edge length %.6g\n"
              "bounding box     [%.6g %.6g %.6g] - [%.6g %.6g %.6g]\ncomponents       %d\n"
              "genus            %d\ndegenerate faces %d\nboundary loops   %d\n"
              "non-manifold     %d edges\nisolated         %d vertices\nstored           %lld bytes\n",
              m.mesh_id(), m.name(), s.num_vertices(), s.num_faces(),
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

// A mesh's name on the viewer page: the file's name, or the start of its id.
std::string DisplayName(const std::string& arg) {
  if (IsMeshId(arg)) return arg.substr(0, 12);
  return arg.substr(arg.find_last_of('/') + 1);
}

// Draws result `which` (1-based) of a ranking or beam search: both meshes side by side with the
// matched points in matching colours, as a coloured PLY (`ply_path`) and/or as the viewer page
// (`html_path`); either path may be empty.
absl::Status WriteDrawings(FuzzyGeoClient& client, const std::string& source_arg,
                           const std::string& source_id, const std::string& target_arg,
                           const std::string& target_id, const std::vector<int32_t>& source_points,
                           const std::vector<int32_t>& target_points,
                           const google::protobuf::RepeatedPtrField<v1::ScoredPointMap>& results,
                           int which, const std::string& ply_path, const std::string& html_path) {
  if (ply_path.empty() && html_path.empty()) return absl::OkStatus();
  if (which < 1 || which > results.size()) {
    return absl::InvalidArgumentError(absl::StrCat("--picture-result = ", which, ": there are ",
                                                   results.size(), " results"));
  }
  absl::StatusOr<Mesh> a = GeometryOf(client, source_arg, source_id);
  if (!a.ok()) return a.status();
  absl::StatusOr<Mesh> b = GeometryOf(client, target_arg, target_id);
  if (!b.ok()) return b.status();
  const auto& map = results[which - 1].map().target_positions();
  if (!html_path.empty()) {
    std::vector<VertexId> images;
    for (int position : map) {
      if (position < 0 || position >= static_cast<int>(target_points.size())) {
        return absl::InternalError(absl::StrCat("the server's map names target position ",
                                                position, " of ", target_points.size()));
      }
      images.push_back(target_points[position]);
    }
    const std::string caption = absl::StrFormat("result %d of %d, score %.8g", which,
                                                results.size(), results[which - 1].score());
    absl::StatusOr<std::string> page =
        EncodeCorrespondencePage(*a, DisplayName(source_arg), *b, DisplayName(target_arg), {},
                                 NumberedMatches(source_points, images), caption);
    if (!page.ok()) return page.status();
    if (absl::Status s = WriteFileAtomically(html_path, *page); !s.ok()) return s;
  }
  if (ply_path.empty()) return absl::OkStatus();
  absl::StatusOr<std::shared_ptr<const MeshData>> da = PrepareMesh(*std::move(a));
  if (!da.ok()) return da.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> db = PrepareMesh(*std::move(b));
  if (!db.ok()) return db.status();
  absl::StatusOr<std::string> ply = EncodeCorrespondencePly(
      **da, **db, source_points, target_points, std::vector<int>(map.begin(), map.end()));
  if (!ply.ok()) return ply.status();
  return WriteFileAtomically(ply_path, *ply);
}

// What a verb prints: `json` with --json, else `text`; `exit_code` on success (0 unless the
// verb reports a negative answer, as `health` does for NOT_SERVING).
struct Output {
  JsonWriter json;
  std::string text;
  int exit_code = 0;
};

// The one path of every verb: a client for the global flags, the verb's body (resolve meshes,
// build and send the request, write files, fill the output), then either the output in the
// chosen form on stdout or the error on stderr.
int RunVerb(const GlobalArgs& g, absl::FunctionRef<absl::Status(FuzzyGeoClient&, Output&)> body) {
  absl::StatusOr<std::unique_ptr<FuzzyGeoClient>> client = MakeClient(g);
  if (!client.ok()) return Fail(client.status());
  Output out;
  if (absl::Status s = body(**client, out); !s.ok()) return Fail(s);
  if (g.json) {
    std::printf("%s\n", out.json.str().c_str());
  } else {
    std::fputs(out.text.c_str(), stdout);
  }
  return out.exit_code;
}

// A MESH argument as an id, uploading the file (with progress) if the server lacks it.
absl::StatusOr<std::string> Resolve(FuzzyGeoClient& client, const std::string& arg) {
  return client.ResolveMesh(arg, Progress("upload " + arg));
}

absl::StatusOr<std::vector<int32_t>> ParsePointSets(const std::string& source,
                                                    const std::string& target,
                                                    std::vector<int32_t>* target_ids) {
  absl::StatusOr<std::vector<int32_t>> sp = ParseIds(source, "--src-points");
  if (!sp.ok()) return sp.status();
  absl::StatusOr<std::vector<int32_t>> tp = ParseIds(target, "--dst-points");
  if (!tp.ok()) return tp.status();
  *target_ids = *std::move(tp);
  return sp;
}

void ScoredMapsOutput(const google::protobuf::RepeatedPtrField<v1::ScoredPointMap>& results,
                      int64_t nodes, const v1::RankPermutationsResponse* ranks, Output& out) {
  JsonWriter& j = out.json;
  j.BeginObject().Key("results").BeginArray();
  for (const auto& r : results) {
    j.BeginObject().Key("map").IntArray(r.map().target_positions()).Key("score").Double(r.score());
    j.EndObject();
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
  j.EndObject();
  std::string& t = out.text;
  absl::StrAppendFormat(&t, "%-5s %-14s %s\n", "#", "score",
                        "map (source point i -> target position)");
  int i = 0;
  for (const auto& r : results) {
    absl::StrAppendFormat(&t, "%-5d %-14.8g %s\n", ++i, r.score(),
                          absl::StrJoin(r.map().target_positions(), ","));
  }
  if (ranks != nullptr) {
    for (int k = 0; k < ranks->ranks_size(); ++k) {
      const auto& r = ranks->ranks(k);
      absl::StrAppendFormat(&t, "rank of --rank-of %d: %d (%d better, %d tied)\n", k + 1,
                            r.rank(), r.better(), r.tied());
    }
  }
  absl::StrAppendFormat(&t, "%d search nodes\n", nodes);
}

}  // namespace

int Upload(const GlobalArgs& g, const std::vector<std::string>& files) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    out.json.BeginObject().Key("meshes").BeginArray();
    for (const std::string& f : files) {
      absl::StatusOr<v1::UploadMeshResponse> r = client.UploadFile(f, Progress("upload " + f));
      if (!r.ok()) return absl::Status(r.status().code(), absl::StrCat(f, ": ", r.status().message()));
      JsonWriter& j = out.json;
      j.BeginObject().Key("file").String(f).Key("id").String(r->mesh().mesh_id());
      j.Key("already_stored").Bool(r->already_stored()).Key("mesh");
      JsonMeshInfo(j, r->mesh());
      j.EndObject();
      absl::StrAppendFormat(&out.text, "%s  %s  %d vertices, %d faces%s\n", r->mesh().mesh_id(), f,
                            r->mesh().stats().num_vertices(), r->mesh().stats().num_faces(),
                            r->already_stored() ? "  (already stored)" : "");
    }
    out.json.EndArray().EndObject();
    return absl::OkStatus();
  });
}

int Info(const GlobalArgs& g, const std::string& mesh) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<std::string> id = Resolve(client, mesh);
    if (!id.ok()) return id.status();
    absl::StatusOr<v1::GetMeshResponse> r = client.GetMesh(*id);
    if (!r.ok()) return r.status();
    JsonMeshInfo(out.json, r->mesh());
    out.text = StatsText(r->mesh());
    return absl::OkStatus();
  });
}

int List(const GlobalArgs& g) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<v1::ListMeshesResponse> r = client.ListMeshes();
    if (!r.ok()) return r.status();
    out.json.BeginObject().Key("meshes").BeginArray();
    for (const auto& m : r->meshes()) {
      JsonMeshInfo(out.json, m);
      absl::StrAppendFormat(&out.text, "%s  %8d vertices  %8d faces  %s\n", m.mesh_id(),
                            m.stats().num_vertices(), m.stats().num_faces(), m.name());
    }
    out.json.EndArray().EndObject();
    absl::StrAppendFormat(&out.text, "%d meshes\n", r->meshes_size());
    return absl::OkStatus();
  });
}

int Delete(const GlobalArgs& g, const std::vector<std::string>& meshes) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    for (const std::string& m : meshes) {
      if (!IsMeshId(m)) {
        return absl::InvalidArgumentError(
            absl::StrCat("delete: '", m, "' is not a mesh id (64 hex digits)"));
      }
      if (absl::Status s = client.DeleteMesh(m); !s.ok()) return s;
      // Printed as it goes: an error on a later id must not hide what was deleted.
      if (!g.json) std::printf("deleted %s\n", m.c_str());
    }
    out.json.BeginObject().Key("deleted").Int(static_cast<int64_t>(meshes.size())).EndObject();
    return absl::OkStatus();
  });
}

int Stats(const GlobalArgs& g) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<v1::GetServerStatsResponse> r = client.GetServerStats();
    if (!r.ok()) return r.status();
    JsonWriter& j = out.json;
    j.BeginObject().Key("version").String(r->version()).Key("uptime_seconds").Double(r->uptime_seconds());
    j.Key("requests").Int(r->requests()).Key("store_meshes").Int(r->store_meshes());
    j.Key("store_bytes").Int(r->store_bytes()).Key("cache_bytes").Int(r->cache_bytes());
    j.Key("cache_budget_bytes").Int(r->cache_budget_bytes()).Key("cache").BeginArray();
    for (const auto& k : r->cache()) {
      j.BeginObject().Key("kind").String(k.kind()).Key("entries").Int(k.entries());
      j.Key("bytes").Int(k.bytes()).Key("hits").Int(k.hits()).Key("misses").Int(k.misses());
      j.Key("waits").Int(k.waits()).Key("evictions").Int(k.evictions());
      j.Key("reclaimed").Int(k.reclaimed()).Key("evicted_in_use").Int(k.evicted_in_use());
      j.Key("evicted_in_use_bytes").Int(k.evicted_in_use_bytes()).EndObject();
    }
    j.EndArray().EndObject();
    std::string& t = out.text;
    absl::StrAppendFormat(&t, "%s, up %.0f s, %d requests\nstore: %d meshes, %d bytes\n"
                              "cache: %d of %d bytes\n",
                          r->version(), r->uptime_seconds(), r->requests(), r->store_meshes(),
                          r->store_bytes(), r->cache_bytes(), r->cache_budget_bytes());
    absl::StrAppendFormat(&t, "%-16s %8s %12s %8s %8s %8s %9s\n", "kind", "entries", "bytes",
                          "hits", "misses", "waits", "evictions");
    for (const auto& k : r->cache()) {
      absl::StrAppendFormat(&t, "%-16s %8d %12d %8d %8d %8d %9d\n", k.kind(), k.entries(),
                            k.bytes(), k.hits(), k.misses(), k.waits(), k.evictions());
    }
    return absl::OkStatus();
  });
}

int Health(const GlobalArgs& g) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<bool> serving = client.CheckHealth();
    if (!serving.ok()) return serving.status();
    out.json.BeginObject().Key("serving").Bool(*serving).EndObject();
    out.text = *serving ? "SERVING\n" : "NOT_SERVING\n";
    out.exit_code = *serving ? 0 : 1;
    return absl::OkStatus();
  });
}

int Features(const GlobalArgs& g, const FeaturesArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<std::string> id = Resolve(client, a.mesh);
    if (!id.ok()) return id.status();
    v1::DetectFeaturesRequest request;
    request.set_mesh_id(*id);
    request.set_count(a.count != 0 ? a.count : FeatureOptions().count);
    request.set_time_scale(a.time_scale);
    request.set_min_separation(a.min_separation);
    request.set_num_eigenpairs(a.num_eigenpairs);
    request.set_include_hks_field(!a.out.empty());
    absl::StatusOr<DetectedFeatures> detected = client.DetectFeatures(request);
    if (!detected.ok()) return detected.status();
    if (!a.out.empty()) {
      if (absl::Status s = WriteFieldFile(client, a.mesh, *id, a.out, detected->hks_field, {"hks"});
          !s.ok()) {
        return s;
      }
    }
    const v1::DetectFeaturesResponse& r = detected->response;
    JsonWriter& j = out.json;
    j.BeginObject().Key("mesh").String(*id).Key("time_scale").Double(r.time_scale());
    j.Key("num_maxima").Int(r.num_maxima()).Key("features").BeginArray();
    for (const v1::FeaturePoint& f : r.features()) {
      j.BeginObject().Key("vertex").Int(f.vertex_id()).Key("hks").Double(f.hks());
      j.Key("persistence").Double(f.persistence()).Key("essential").Bool(f.essential());
      j.EndObject();
    }
    j.EndArray().EndObject();
    std::string& t = out.text;
    absl::StrAppendFormat(&t, "HKS time scale %.6g (unit-area mesh)\n%-4s %-8s %-14s %s\n",
                          r.time_scale(), "#", "vertex", "hks", "persistence");
    int i = 0;
    for (const v1::FeaturePoint& f : r.features()) {
      // The global maximum's class never dies: its persistence is infinite by convention.
      absl::StrAppendFormat(&t, "%-4d %-8d %-14.8g %s\n", ++i, f.vertex_id(), f.hks(),
                            f.essential() ? "inf" : absl::StrFormat("%.6g", f.persistence()));
    }
    if (!a.out.empty()) absl::StrAppend(&t, "wrote ", a.out, "\n");
    return absl::OkStatus();
  });
}

int Distances(const GlobalArgs& g, const DistancesArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<std::vector<int32_t>> sources = ParseIds(a.from, "--from");
    if (!sources.ok()) return sources.status();
    absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
    if (!d.ok()) return d.status();
    if (absl::StatusOr<FieldFormat> f = FieldFormatFromPath(a.out); !f.ok()) return f.status();
    absl::StatusOr<std::string> id = Resolve(client, a.mesh);
    if (!id.ok()) return id.status();
    v1::GetDistanceFieldsRequest request;
    request.set_mesh_id(*id);
    request.mutable_source_vertex_ids()->Add(sources->begin(), sources->end());
    *request.mutable_distance() = *d;
    absl::StatusOr<Eigen::MatrixXd> fields = client.GetDistanceFields(request);
    if (!fields.ok()) return fields.status();
    std::vector<std::string> names;
    for (int32_t source : *sources) names.push_back(absl::StrCat("d_", source));
    if (absl::Status s = WriteFieldFile(client, a.mesh, *id, a.out, *fields, names); !s.ok()) {
      return s;
    }
    const int64_t nv = fields->rows();
    out.json.BeginObject().Key("mesh").String(*id).Key("out").String(a.out);
    out.json.Key("vertices").Int(nv).Key("sources").Int(fields->cols());
    out.json.EndObject();
    out.text = absl::StrFormat("wrote %s: %d vertices x %d sources (%s)\n", a.out, nv,
                               fields->cols(), EffectiveMethodName(a.distance));
    return absl::OkStatus();
  });
}

int Fuzzy(const GlobalArgs& g, const FuzzyArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    const bool one_pair = !a.sum && !a.pair.empty() && a.points.empty();
    const bool all_pairs = a.sum && a.pair.empty() && !a.points.empty();
    if (!one_pair && !all_pairs) {
      return absl::InvalidArgumentError(
          "fuzzy: give --pair P,Q for one fuzzy geodesic, or --sum --points a,b,c,... for the "
          "sum over all pairs");
    }
    absl::StatusOr<std::vector<int32_t>> points =
        a.sum ? ParseIds(a.points, "--points") : ParseIds(a.pair, "--pair");
    if (!points.ok()) return points.status();
    absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
    if (!d.ok()) return d.status();
    absl::StatusOr<v1::Sigma> sigma = ToProto(a.sigma);
    if (!sigma.ok()) return sigma.status();
    if (absl::StatusOr<FieldFormat> f = FieldFormatFromPath(a.out); !f.ok()) return f.status();
    absl::StatusOr<std::string> id = Resolve(client, a.mesh);
    if (!id.ok()) return id.status();
    v1::GetFuzzyGeodesicRequest request;
    request.set_mesh_id(*id);
    request.mutable_vertex_ids()->Add(points->begin(), points->end());
    request.set_sum_all_pairs(a.sum);
    *request.mutable_sigma() = *sigma;
    *request.mutable_distance() = *d;
    absl::StatusOr<FuzzyGeodesicField> r = client.GetFuzzyGeodesic(request);
    if (!r.ok()) return r.status();
    if (absl::Status s = WriteFieldFile(client, a.mesh, *id, a.out, r->values, {"fuzzy_geodesic"});
        !s.ok()) {
      return s;
    }
    out.json.BeginObject().Key("mesh").String(*id).Key("out").String(a.out);
    out.json.Key("sigma").Double(r->sigma).EndObject();
    out.text = absl::StrFormat("wrote %s (sigma = %.6g)\n", a.out, r->sigma);
    return absl::OkStatus();
  });
}

int Ic(const GlobalArgs& g, const IcArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    absl::StatusOr<std::vector<int32_t>> points = ParseIds(a.points, "--points");
    if (!points.ok()) return points.status();
    absl::StatusOr<v1::DistanceOptions> d = ToProto(a.distance);
    if (!d.ok()) return d.status();
    absl::StatusOr<v1::IcOptions> ic = IcToProto(a.sigma, a.p, a.weighting, a.normalize);
    if (!ic.ok()) return ic.status();
    absl::StatusOr<std::string> id = Resolve(client, a.mesh);
    if (!id.ok()) return id.status();
    v1::GetIntersectionConfigurationRequest request;
    request.set_mesh_id(*id);
    request.mutable_vertex_ids()->Add(points->begin(), points->end());
    *request.mutable_ic() = *ic;
    *request.mutable_distance() = *d;
    absl::StatusOr<IntersectionConfigurationMatrix> r = client.GetIntersectionConfiguration(request);
    if (!r.ok()) return r.status();
    const int P = static_cast<int>(r->matrix.rows());
    if (!a.out.empty()) {
      if (absl::Status s = WriteFields(a.out, r->matrix, {}, nullptr); !s.ok()) return s;
    }
    JsonWriter& j = out.json;
    j.BeginObject().Key("mesh").String(*id).Key("m").Int(r->m).Key("num_pairs").Int(P);
    const std::vector<double> entries(r->matrix.data(), r->matrix.data() + r->matrix.size());
    j.Key("sigma").Double(r->sigma).Key("matrix").DoubleArray(entries).EndObject();
    std::string& t = out.text;
    absl::StrAppendFormat(
        &t, "intersection configuration: m = %d points, %d x %d over pairs i <= j, sigma = %.6g\n",
        r->m, P, P, r->sigma);
    if (P <= 10) {
      for (int i = 0; i < P; ++i) {
        for (int k = 0; k < P; ++k) absl::StrAppendFormat(&t, " %10.4g", r->matrix(i, k));
        t += "\n";
      }
    } else if (a.out.empty()) {
      t += "(matrix not shown: use --out F.csv or --json)\n";
    }
    if (!a.out.empty()) absl::StrAppend(&t, "wrote ", a.out, "\n");
    return absl::OkStatus();
  });
}

int Rank(const GlobalArgs& g, const RankArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    std::vector<int32_t> tp;
    absl::StatusOr<std::vector<int32_t>> sp = ParsePointSets(a.source_points, a.target_points, &tp);
    if (!sp.ok()) return sp.status();
    absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(a.scoring);
    if (!scoring.ok()) return scoring.status();
    v1::RankPermutationsRequest request;
    absl::StatusOr<v1::SearchMethod> search =
        Choice<RankMethod, v1::SearchMethod>("--search", a.search, ParseRankMethod);
    if (!search.ok()) return search.status();
    request.set_search(*search);
    for (const std::string& map : a.rank_of) {
      absl::StatusOr<std::vector<int32_t>> m = ParseIds(map, "--rank-of");
      if (!m.ok()) return m.status();
      request.add_rank_of()->mutable_target_positions()->Add(m->begin(), m->end());
    }
    absl::StatusOr<std::string> src = Resolve(client, a.source);
    if (!src.ok()) return src.status();
    absl::StatusOr<std::string> dst = Resolve(client, a.target);
    if (!dst.ok()) return dst.status();
    request.mutable_source()->set_mesh_id(*src);
    request.mutable_source()->mutable_vertex_ids()->Add(sp->begin(), sp->end());
    request.mutable_target()->set_mesh_id(*dst);
    request.mutable_target()->mutable_vertex_ids()->Add(tp.begin(), tp.end());
    *request.mutable_scoring() = *scoring;
    request.set_top_k(a.top);
    absl::StatusOr<v1::RankPermutationsResponse> r = client.RankPermutations(request);
    if (!r.ok()) return r.status();
    if (absl::Status s = WriteDrawings(client, a.source, *src, a.target, *dst, *sp, tp,
                                       r->results(), a.picture_result, a.picture, a.html);
        !s.ok()) {
      return s;
    }
    ScoredMapsOutput(r->results(), r->nodes(), &*r, out);
    return absl::OkStatus();
  });
}

int Beam(const GlobalArgs& g, const BeamArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    std::vector<int32_t> tp;
    absl::StatusOr<std::vector<int32_t>> sp = ParsePointSets(a.source_points, a.target_points, &tp);
    if (!sp.ok()) return sp.status();
    absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(a.scoring);
    if (!scoring.ok()) return scoring.status();
    absl::StatusOr<std::string> src = Resolve(client, a.source);
    if (!src.ok()) return src.status();
    absl::StatusOr<std::string> dst = Resolve(client, a.target);
    if (!dst.ok()) return dst.status();
    v1::BeamSearchRequest request;
    request.mutable_source()->set_mesh_id(*src);
    request.mutable_source()->mutable_vertex_ids()->Add(sp->begin(), sp->end());
    request.mutable_target()->set_mesh_id(*dst);
    request.mutable_target()->mutable_vertex_ids()->Add(tp.begin(), tp.end());
    *request.mutable_scoring() = *scoring;
    request.set_top_k(a.top);
    request.set_prune_from_level(a.prune_from);
    request.set_beam_width(a.width);
    absl::StatusOr<v1::BeamSearchResponse> r = client.BeamSearch(request);
    if (!r.ok()) return r.status();
    if (absl::Status s = WriteDrawings(client, a.source, *src, a.target, *dst, *sp, tp,
                                       r->results(), a.picture_result, a.picture, a.html);
        !s.ok()) {
      return s;
    }
    ScoredMapsOutput(r->results(), r->nodes(), nullptr, out);
    return absl::OkStatus();
  });
}

namespace {

void MatchesJson(const v1::SparseCorrespondence& c, JsonWriter& j) {
  j.Key("matches").BeginArray();
  for (const v1::VertexMatch& m : c.matches()) {
    j.BeginObject().Key("source").Int(m.source_vertex_id()).Key("target").Int(m.target_vertex_id());
    j.Key("confidence").Double(m.confidence()).EndObject();
  }
  j.EndArray().Key("score").Double(c.score());
}

std::string MatchesText(const v1::SparseCorrespondence& c) {
  std::string t;
  for (const v1::VertexMatch& m : c.matches()) {
    absl::StrAppend(&t, t.empty() ? "" : " ", m.source_vertex_id(), "->", m.target_vertex_id());
  }
  return t;
}

}  // namespace

int Match(const GlobalArgs& g, const MatchArgs& a) {
  return RunVerb(g, [&](FuzzyGeoClient& client, Output& out) -> absl::Status {
    if (!a.dense.empty()) {
      absl::StatusOr<FieldFormat> f = FieldFormatFromPath(a.dense);
      if (!f.ok()) return f.status();
      if (*f == FieldFormat::kPly) {
        return absl::InvalidArgumentError("--dense: write the map as .npy or .csv");
      }
    }
    absl::StatusOr<std::string> source = Resolve(client, a.source);
    if (!source.ok()) return source.status();
    absl::StatusOr<std::string> target = Resolve(client, a.target);
    if (!target.ok()) return target.status();
    v1::MatchShapesRequest request;
    request.set_source_mesh_id(*source);
    request.set_target_mesh_id(*target);
    request.set_min_features(a.min_features);
    request.set_max_features(a.max_features);
    request.set_min_relative_persistence(a.min_relative_persistence);
    if (a.extra_target_features >= 0) request.set_extra_target_features(a.extra_target_features);
    request.set_alternative_margin(a.alternative_margin);
    if (a.max_alternatives >= 0) request.set_max_alternatives(a.max_alternatives);
    if (a.sparse_proxy_above >= 0) request.set_sparse_proxy_above_vertices(a.sparse_proxy_above);
    if (a.sparse_proxy_vertices >= 0) request.set_sparse_proxy_vertices(a.sparse_proxy_vertices);
    request.set_dense(!a.dense.empty() || !a.html.empty() || !a.picture.empty());
    absl::StatusOr<ShapeMatch> match = client.MatchShapes(request);
    if (!match.ok()) return match.status();
    const v1::MatchShapesResponse& r = match->response;
    if (!a.dense.empty()) {
      Eigen::MatrixXd columns(match->dense_map.size(), 2);
      for (size_t v = 0; v < match->dense_map.size(); ++v) {
        columns(v, 0) = match->dense_map[v];
        columns(v, 1) = match->dense_confidence[v];
      }
      if (absl::Status s =
              WriteFieldFile(client, a.source, *source, a.dense, columns, {"target", "confidence"});
          !s.ok()) {
        return s;
      }
    }
    if (!a.html.empty() || !a.picture.empty()) {
      absl::StatusOr<Mesh> ma = GeometryOf(client, a.source, *source);
      if (!ma.ok()) return ma.status();
      absl::StatusOr<Mesh> mb = GeometryOf(client, a.target, *target);
      if (!mb.ok()) return mb.status();
      std::vector<VertexId> sources, images;
      for (const v1::VertexMatch& m : r.best().matches()) {
        sources.push_back(m.source_vertex_id());
        images.push_back(m.target_vertex_id());
      }
      const std::vector<VertexId> dense_map(match->dense_map.begin(), match->dense_map.end());
      if (!a.html.empty()) {
        absl::StatusOr<std::string> page = EncodeCorrespondencePage(
            *ma, DisplayName(a.source), *mb, DisplayName(a.target), dense_map,
            NumberedMatches(sources, images), absl::StrFormat("score %.8g", r.best().score()));
        if (!page.ok()) return page.status();
        if (absl::Status s = WriteFileAtomically(a.html, *page); !s.ok()) return s;
      }
      if (!a.picture.empty()) {
        // The dense-map picture of core/match/dense_picture.h: the source coloured by its
        // coordinates, the target by the colours the map carries over, the matches marked.
        absl::StatusOr<std::shared_ptr<const MeshData>> da = PrepareMesh(*std::move(ma));
        if (!da.ok()) return da.status();
        absl::StatusOr<std::shared_ptr<const MeshData>> db = PrepareMesh(*std::move(mb));
        if (!db.ok()) return db.status();
        absl::StatusOr<std::string> ply = EncodeDenseMapPly(**da, **db, dense_map, sources, images);
        if (!ply.ok()) return ply.status();
        if (absl::Status s = WriteFileAtomically(a.picture, *ply); !s.ok()) return s;
      }
    }
    const v1::MatchStageSeconds& sec = r.seconds();
    JsonWriter& j = out.json;
    j.BeginObject();
    MatchesJson(r.best(), j);
    j.Key("alternatives").BeginArray();
    for (const v1::SparseCorrespondence& alt : r.alternatives()) {
      j.BeginObject();
      MatchesJson(alt, j);
      j.EndObject();
    }
    j.EndArray();
    j.Key("source_features").Int(r.source_features()).Key("target_features").Int(
        r.target_features());
    j.Key("timings").BeginObject().Key("spectrum").Double(sec.spectrum());
    j.Key("solver").Double(sec.solver()).Key("features").Double(sec.features());
    j.Key("search").Double(sec.search()).Key("dense").Double(sec.dense());
    j.Key("proxy").Double(sec.proxy()).Key("total").Double(sec.total()).EndObject();
    j.Key("cache").BeginObject().Key("hits").Int(r.cache_hits()).Key("misses").Int(
        r.cache_misses()).EndObject();
    if (!a.dense.empty()) j.Key("dense").String(a.dense);
    if (!a.html.empty()) j.Key("html").String(a.html);
    if (!a.picture.empty()) j.Key("picture").String(a.picture);
    j.EndObject();

    std::string& t = out.text;
    absl::StrAppendFormat(&t, "%d source features -> %d target features; score %.6g\n",
                          r.source_features(), r.target_features(), r.best().score());
    absl::StrAppendFormat(&t, "%-8s %-8s %s\n", "source", "target", "confidence");
    for (const v1::VertexMatch& m : r.best().matches()) {
      absl::StrAppendFormat(&t, "%-8d %-8d %.3f\n", m.source_vertex_id(), m.target_vertex_id(),
                            m.confidence());
    }
    if (r.alternatives_size() > 0) {
      absl::StrAppendFormat(&t, "alternatives (the score cannot tell them apart):\n");
      for (const v1::SparseCorrespondence& alt : r.alternatives()) {
        absl::StrAppendFormat(&t, "  score %.6g: %s\n", alt.score(), MatchesText(alt));
      }
    }
    absl::StrAppendFormat(&t,
                          "seconds: spectrum %.3f, solver %.3f, features %.3f, search %.3f, "
                          "dense %.3f, proxy %.3f, total %.3f; cache hits %d, misses %d\n",
                          sec.spectrum(), sec.solver(), sec.features(), sec.search(), sec.dense(),
                          sec.proxy(), sec.total(), r.cache_hits(), r.cache_misses());
    if (!a.dense.empty()) absl::StrAppend(&t, "wrote ", a.dense, "\n");
    if (!a.html.empty()) absl::StrAppend(&t, "wrote ", a.html, "\n");
    if (!a.picture.empty()) absl::StrAppend(&t, "wrote ", a.picture, "\n");
    return absl::OkStatus();
  });
}

}  // namespace fuzzygeo::client
