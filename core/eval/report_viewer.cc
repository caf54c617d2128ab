#include "core/eval/report_viewer.h"

#include <sys/stat.h>

#include <cerrno>
#include <map>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "core/eval/landmarks.h"
#include "core/io/correspondence_page.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo {
namespace {

std::string Escape(const std::string& s) {
  return absl::StrReplaceAll(s, {{"&", "&amp;"}, {"<", "&lt;"}, {">", "&gt;"}, {"\"", "&quot;"}});
}

absl::Status MakeFolder(const std::string& path) {
  if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
    return absl::InternalError(absl::StrCat("cannot create folder '", path, "'"));
  }
  return absl::OkStatus();
}

// One manifest's meshes and landmarks, read from the benchmark folder.
struct ManifestMeshes {
  std::vector<Mesh> meshes;
  std::vector<PageMesh> page;
  std::map<int, int> index;  // benchmark id -> position in meshes
  std::map<int, std::vector<VertexId>> landmarks;
};

absl::StatusOr<ManifestMeshes> LoadMeshes(const Manifest& m, const std::set<int>& ids,
                                          const std::string& shrec07_dir) {
  ManifestMeshes out;
  out.meshes.reserve(ids.size());
  for (int id : ids) {
    absl::StatusOr<Mesh> mesh = ReadMeshFromFile(m.MeshPath(shrec07_dir, id));
    if (!mesh.ok()) return mesh.status();
    absl::StatusOr<std::vector<VertexId>> landmarks =
        ReadLandmarkVertexIds(m.LandmarksPath(shrec07_dir, id));
    if (!landmarks.ok()) return landmarks.status();
    out.index[id] = static_cast<int>(out.meshes.size());
    out.meshes.push_back(*std::move(mesh));
    out.landmarks[id] = *std::move(landmarks);
  }
  for (size_t k = 0; k < out.meshes.size(); ++k) out.page.push_back({"", &out.meshes[k]});
  for (const auto& [id, k] : out.index) out.page[k].name = absl::StrCat(id);
  return out;
}

struct IndexRow {
  std::string manifest, scorer, pair, caption, href;
};

}  // namespace

absl::Status WriteReportViewer(const std::string& dir, const std::vector<ManifestResult>& results,
                               const std::string& shrec07_dir, const std::string& three_js_dir) {
  if (absl::Status s = MakeFolder(dir + "/viewer"); !s.ok()) return s;
  std::vector<IndexRow> rows;
  std::vector<std::string> without_views;
  for (const ManifestResult& mr : results) {
    const Manifest& m = mr.manifest;
    if (mr.permutation.empty() && mr.beam.empty() && !mr.automatic.has_value()) {
      without_views.push_back(m.name);
      continue;
    }
    std::set<int> ids;
    for (const auto& r : mr.permutation) {
      for (const PairStatistics& p : r.pairs) ids.insert({p.a, p.b});
    }
    for (const auto& r : mr.beam) {
      for (const BeamPairResult& p : r.pairs) ids.insert({p.a, p.b});
    }
    if (mr.automatic.has_value()) {
      for (const AutoPairResult& p : mr.automatic->pairs) ids.insert({p.a, p.b});
    }
    absl::StatusOr<ManifestMeshes> meshes = LoadMeshes(m, ids, shrec07_dir);
    if (!meshes.ok()) return meshes.status();
    const auto points = [&](int id, const std::vector<int>& rows_of) {
      return SelectLandmarks(meshes->landmarks.at(id), rows_of);
    };
    std::vector<PageView> views;
    const std::string href = absl::StrCat("viewer/", m.name, ".html");
    const auto add = [&](const std::string& scorer, int a, int b, std::vector<PageMatch> matches,
                         const std::string& caption) {
      PageView v;
      v.name = absl::StrCat(absl::AsciiStrToUpper(scorer), ": ", a, " -> ", b);
      v.caption = caption;
      v.source = meshes->index.at(a);
      v.target = meshes->index.at(b);
      v.matches = std::move(matches);
      rows.push_back({m.name, absl::AsciiStrToUpper(scorer), absl::StrCat(a, " -> ", b), caption,
                      absl::StrCat(href, "#view=", views.size())});
      views.push_back(std::move(v));
    };
    for (const PermutationManifestResult& r : mr.permutation) {
      for (const PairStatistics& p : r.pairs) {
        absl::StatusOr<std::vector<VertexId>> pa = points(p.a, m.points);
        if (!pa.ok()) return pa.status();
        absl::StatusOr<std::vector<VertexId>> pb = points(p.b, m.points);
        if (!pb.ok()) return pb.status();
        add(r.scorer, p.a, p.b, NumberedMatches(*pa, *pb),
            absl::StrFormat("ground-truth points; the first correct map ranks %d, all %d correct "
                            "by rank %d",
                            p.first_correct, m.correct.size(), p.all_correct));
      }
    }
    for (const BeamManifestResult& r : mr.beam) {
      for (const BeamPairResult& p : r.pairs) {
        absl::StatusOr<std::vector<VertexId>> pa = points(p.a, m.points);
        if (!pa.ok()) return pa.status();
        absl::StatusOr<std::vector<VertexId>> tb = points(p.b, m.target_points);
        if (!tb.ok()) return tb.status();
        std::vector<VertexId> images;
        for (int32_t position : p.best_map) {
          if (position < 0 || position >= static_cast<int>(tb->size())) {
            return absl::InternalError(absl::StrCat(m.name, " ", p.a, " -> ", p.b,
                                                    ": best map position ", position,
                                                    " is not a target point"));
          }
          images.push_back((*tb)[position]);
        }
        pa->resize(std::min(pa->size(), images.size()));
        add(r.scorer, p.a, p.b, NumberedMatches(*pa, images),
            absl::StrFormat("best leaf: score %.6g, %d of %d points correct%s", p.best_score,
                            p.points_correct, m.m(), p.best_is_correct ? " (correct)" : ""));
      }
    }
    if (mr.automatic.has_value()) {
      for (const AutoPairResult& p : mr.automatic->pairs) {
        if (p.sparse_source.size() != p.sparse_target.size()) {
          return absl::InternalError(absl::StrCat(m.name, " ", p.a, " -> ", p.b,
                                                  ": sparse lists of different lengths"));
        }
        const std::string caption =
            !p.failure.empty()
                ? absl::StrCat("failed: ", p.failure)
                : absl::StrFormat(
                      "MatchShapes: %d sparse matches; the dense map's mean error on the "
                      "manifest's points %.3f with the group, %.3f plain (sqrt(area))",
                      p.sparse_matches, MeanError(p.score.dense_symmetric),
                      MeanError(p.score.dense_plain));
        add("auto", p.a, p.b, NumberedMatches(p.sparse_source, p.sparse_target), caption);
      }
    }
    CorrespondencePageOptions options;
    options.title = absl::StrCat("fuzzygeo eval: ", m.name);
    options.three_js_dir = three_js_dir;
    absl::StatusOr<std::string> page = EncodeCorrespondencePage(meshes->page, views, options);
    if (!page.ok()) return page.status();
    if (absl::Status s = WriteFileAtomically(absl::StrCat(dir, "/", href), *page); !s.ok()) {
      return s;
    }
  }

  std::string html = R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy"
  content="default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'">
<title>fuzzygeo eval report</title>
<style>
body { font: 14px sans-serif; margin: 20px; color: #222; }
table { border-collapse: collapse; }
th, td { padding: 3px 10px; border-bottom: 1px solid #ddd; text-align: left; }
tbody tr { cursor: pointer; }
tbody tr:hover { background: #eef4ff; }
</style>
</head>
<body>
<h1>fuzzygeo eval report</h1>
<p>Figures: <code>summary.md</code>. Each row opens that pair in the viewer (both meshes side by
side, matched points numbered in the same colour on both).</p>
)html";
  for (const std::string& name : without_views) {
    absl::StrAppend(&html, "<p>", Escape(name),
                    ": no pairs to view.</p>\n");
  }
  absl::StrAppend(&html, "<table>\n<thead><tr><th>manifest</th><th>scorer</th><th>pair</th>"
                         "<th>result</th></tr></thead>\n<tbody>\n");
  for (const IndexRow& r : rows) {
    absl::StrAppend(&html, "<tr data-href=\"", Escape(r.href), "\"><td><a href=\"",
                    Escape(r.href), "\">", Escape(r.manifest), "</a></td><td>", Escape(r.scorer),
                    "</td><td>", Escape(r.pair), "</td><td>", Escape(r.caption), "</td></tr>\n");
  }
  absl::StrAppend(&html, R"html(</tbody>
</table>
<script>
document.querySelectorAll('tbody tr').forEach(function (row) {
  row.addEventListener('click', function () { window.location.href = row.dataset.href; });
});
</script>
</body>
</html>
)html");
  return WriteFileAtomically(dir + "/index.html", html);
}

}  // namespace fuzzygeo
