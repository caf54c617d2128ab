#include "core/io/correspondence_page.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "core/io/vertex_painting.h"
#include "core/util/file_util.h"
#include "core/util/json_writer.h"

namespace fuzzygeo {
namespace {

// The page around the data and the scripts. Text from the data (names, captions) is set with
// textContent, never parsed as HTML. The Content-Security-Policy lets the page run its inline
// scripts and styles and nothing else: the browser refuses any request it would make.
constexpr char kHead[] = R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta http-equiv="Content-Security-Policy"
  content="default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data: blob:">
<title>)html";

constexpr char kBody[] = R"html(</title>
<style>
html, body { margin: 0; height: 100%; overflow: hidden; background: #f4f4f4;
  font: 14px sans-serif; color: #222; }
#bar { position: absolute; top: 0; left: 0; right: 0; padding: 6px 10px; z-index: 2;
  background: rgba(255, 255, 255, 0.85); }
#bar select { margin: 0 8px; }
#caption { color: #555; }
#names { position: absolute; bottom: 8px; left: 0; right: 0; display: flex; z-index: 2;
  pointer-events: none; }
#names div { flex: 1; text-align: center; }
#divider { position: absolute; top: 0; bottom: 0; left: 50%; width: 1px; background: #ccc;
  z-index: 1; }
#help { float: right; color: #888; font-size: 12px; }
canvas { display: block; }
</style>
</head>
<body>
<div id="bar"><span id="help">drag: rotate, wheel: zoom, right drag: pan (both meshes)</span>
  <b id="title"></b> <select id="views"></select> <span id="caption"></span></div>
<div id="divider"></div>
<div id="names"><div id="sourcename"></div><div id="targetname"></div></div>
<script id="fuzzygeo-data" type="application/json">)html";

// Draws view k of the data: both meshes centred on their bounding boxes and scaled to unit
// diagonal, seen by one camera in two viewports (so orbiting turns both alike).
constexpr char kViewer[] = R"js(
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('fuzzygeo-data').textContent);
  var BACKGROUND = 0xf4f4f4, GREY = 0.8, UNMAPPED = 0.45, MARKER_RADIUS = 0.014;

  function bytes(b64) {
    var s = atob(b64), out = new Uint8Array(s.length);
    for (var i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out;
  }

  // Per mesh, decoded once: unit-diagonal positions, faces, normals, bounding box.
  var meshes = [];
  function meshAt(k) {
    if (meshes[k]) return meshes[k];
    var m = data.meshes[k];
    var p = new Float32Array(bytes(m.positions).buffer);
    var f = new Uint32Array(bytes(m.faces).buffer);
    var n = p.length / 3, lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (var v = 0; v < n; ++v) {
      for (var j = 0; j < 3; ++j) {
        lo[j] = Math.min(lo[j], p[3 * v + j]);
        hi[j] = Math.max(hi[j], p[3 * v + j]);
      }
    }
    var d = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) || 1;
    var q = new Float32Array(p.length);
    for (var i = 0; i < p.length; ++i) q[i] = (p[i] - 0.5 * (lo[i % 3] + hi[i % 3])) / d;
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(q, 3));
    g.setIndex(new THREE.BufferAttribute(f, 1));
    g.computeVertexNormals();
    meshes[k] = {name: m.name, n: n, positions: q, lo: lo, hi: hi, geometry: g};
    return meshes[k];
  }

  // The target's colours: its position in its bounding box as RGB, kept in [0.15, 0.95].
  function positionColors(m) {
    var c = new Float32Array(3 * m.n), q = m.positions, d = Math.hypot(
        m.hi[0] - m.lo[0], m.hi[1] - m.lo[1], m.hi[2] - m.lo[2]) || 1;
    for (var v = 0; v < m.n; ++v) {
      for (var j = 0; j < 3; ++j) {
        var extent = (m.hi[j] - m.lo[j]) / d;
        c[3 * v + j] = 0.15 + 0.8 * (extent > 0 ? q[3 * v + j] / extent + 0.5 : 0.5);
      }
    }
    return c;
  }

  function shaded(m, colors) {
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', m.geometry.getAttribute('position'));
    g.setAttribute('normal', m.geometry.getAttribute('normal'));
    g.setIndex(m.geometry.getIndex());
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    return new THREE.Mesh(g, new THREE.MeshLambertMaterial({vertexColors: THREE.VertexColors}));
  }

  function label(text, color) {
    var canvas = document.createElement('canvas');
    canvas.width = 64; canvas.height = 64;
    var ctx = canvas.getContext('2d');
    ctx.fillStyle = 'rgba(255,255,255,0.9)';
    ctx.beginPath(); ctx.arc(32, 32, 30, 0, 2 * Math.PI); ctx.fill();
    ctx.lineWidth = 4; ctx.strokeStyle = color; ctx.stroke();
    ctx.fillStyle = '#111'; ctx.font = 'bold 30px sans-serif';
    ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
    ctx.fillText(text, 32, 34);
    var sprite = new THREE.Sprite(new THREE.SpriteMaterial({map: new THREE.CanvasTexture(canvas)}));
    sprite.scale.set(0.045, 0.045, 1);
    return sprite;
  }

  // A marker: an unlit sphere in the match's colour, its label a little off the surface.
  function addMarker(scene, m, v, match) {
    var q = m.positions, nrm = m.geometry.getAttribute('normal').array;
    var at = new THREE.Vector3(q[3 * v], q[3 * v + 1], q[3 * v + 2]);
    var out = new THREE.Vector3(nrm[3 * v], nrm[3 * v + 1], nrm[3 * v + 2]).normalize();
    var color = new THREE.Color(match.color[0] / 255, match.color[1] / 255, match.color[2] / 255);
    var ball = new THREE.Mesh(new THREE.SphereBufferGeometry(MARKER_RADIUS, 16, 12),
                              new THREE.MeshBasicMaterial({color: color}));
    ball.position.copy(at);
    scene.add(ball);
    var tag = label(match.label, '#' + color.getHexString());
    tag.position.copy(at).addScaledVector(out, 0.045);
    scene.add(tag);
  }

  var renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(BACKGROUND);
  renderer.setScissorTest(true);
  document.body.appendChild(renderer.domElement);
  var camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
  camera.position.set(0, 0, 1.7);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  var scenes = [], lights = [];

  function sceneWith(mesh) {
    var scene = new THREE.Scene(), light = new THREE.DirectionalLight(0xffffff, 0.55);
    scene.add(new THREE.AmbientLight(0xffffff, 0.6));
    scene.add(light);
    scene.add(mesh);
    lights.push(light);
    return scene;
  }

  function show(k) {
    var view = data.views[k], a = meshAt(view.source), b = meshAt(view.target), ca, cb;
    if (view.dense) {
      var map = new Int32Array(bytes(view.dense).buffer);
      cb = positionColors(b);
      ca = new Float32Array(3 * a.n);
      for (var v = 0; v < a.n; ++v) {
        var w = map[v];
        for (var j = 0; j < 3; ++j) ca[3 * v + j] = w >= 0 ? cb[3 * w + j] : UNMAPPED;
      }
    } else {
      ca = new Float32Array(3 * a.n).fill(GREY);
      cb = new Float32Array(3 * b.n).fill(GREY);
    }
    lights = [];
    scenes = [sceneWith(shaded(a, ca)), sceneWith(shaded(b, cb))];
    view.matches.forEach(function (match) {
      addMarker(scenes[0], a, match.source, match);
      addMarker(scenes[1], b, match.target, match);
    });
    document.getElementById('caption').textContent = view.caption;
    document.getElementById('sourcename').textContent = a.name;
    document.getElementById('targetname').textContent = b.name;
    document.getElementById('views').value = String(k);
    render();
  }

  function render() {
    var w = window.innerWidth, h = window.innerHeight, half = Math.floor(w / 2);
    renderer.setSize(w, h);
    camera.aspect = half / h;
    camera.updateProjectionMatrix();
    for (var side = 0; side < 2; ++side) {
      lights[side].position.copy(camera.position);
      renderer.setViewport(side * half, 0, half, h);
      renderer.setScissor(side * half, 0, half, h);
      renderer.render(scenes[side], camera);
    }
  }

  function viewFromHash() {
    var m = /view=(\d+)/.exec(window.location.hash);
    var k = m ? parseInt(m[1], 10) : 0;
    return k < data.views.length ? k : 0;
  }

  document.title = data.title;
  document.getElementById('title').textContent = data.title;
  var select = document.getElementById('views');
  if (data.views.length > 1) {
    data.views.forEach(function (view, k) {
      var option = document.createElement('option');
      option.value = String(k);
      option.textContent = view.name;
      select.appendChild(option);
    });
    select.addEventListener('change', function () {
      window.location.hash = 'view=' + select.value;
    });
  } else {
    select.style.display = 'none';
  }
  controls.addEventListener('change', render);
  window.addEventListener('resize', render);
  window.addEventListener('hashchange', function () { show(viewFromHash()); });
  show(viewFromHash());
})();
)js";

std::string HtmlEscape(const std::string& s) {
  return absl::StrReplaceAll(s, {{"&", "&amp;"}, {"<", "&lt;"}, {">", "&gt;"}, {"\"", "&quot;"}});
}

// Little-endian bytes of the values, base64.
template <typename Out, typename In>
std::string PackedBase64(const In* values, size_t count) {
  std::string raw(count * sizeof(Out), '\0');
  for (size_t i = 0; i < count; ++i) {
    const Out v = static_cast<Out>(values[i]);
    unsigned char b[sizeof(Out)];
    std::memcpy(b, &v, sizeof(Out));
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(Out));
    std::memcpy(&raw[i * sizeof(Out)], b, sizeof(Out));
  }
  return absl::Base64Escape(raw);
}

absl::Status CheckView(const PageView& view, int k, absl::Span<const PageMesh> meshes) {
  const auto bad = [&](const std::string& what) {
    return absl::InvalidArgumentError(absl::StrCat("view ", k, " (", view.name, "): ", what));
  };
  const int n = static_cast<int>(meshes.size());
  if (view.source < 0 || view.source >= n || view.target < 0 || view.target >= n) {
    return bad(absl::StrCat("mesh indices ", view.source, ", ", view.target, " are not in [0, ",
                            n, ")"));
  }
  const Mesh& a = *meshes[view.source].mesh;
  const Mesh& b = *meshes[view.target].mesh;
  for (size_t i = 0; i < view.matches.size(); ++i) {
    const PageMatch& m = view.matches[i];
    if (m.source < 0 || m.source >= a.num_vertices()) {
      return bad(absl::StrCat("matches[", i, "].source = ", m.source, " is not a vertex of ",
                              meshes[view.source].name, " (", a.num_vertices(), " vertices)"));
    }
    if (m.target < 0 || m.target >= b.num_vertices()) {
      return bad(absl::StrCat("matches[", i, "].target = ", m.target, " is not a vertex of ",
                              meshes[view.target].name, " (", b.num_vertices(), " vertices)"));
    }
  }
  if (view.dense_map.empty()) return absl::OkStatus();
  if (static_cast<int>(view.dense_map.size()) != a.num_vertices()) {
    return bad(absl::StrCat("the dense map has ", view.dense_map.size(), " entries for ",
                            a.num_vertices(), " source vertices"));
  }
  for (size_t v = 0; v < view.dense_map.size(); ++v) {
    if (view.dense_map[v] < -1 || view.dense_map[v] >= b.num_vertices()) {
      return bad(absl::StrCat("dense_map[", v, "] = ", view.dense_map[v],
                              " is neither -1 nor a vertex of ", meshes[view.target].name, " (",
                              b.num_vertices(), " vertices)"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> ReadThreeJs(const std::string& dir, const char* file) {
  const std::string path = absl::StrCat(dir, "/", file);
  absl::StatusOr<std::string> js = ReadFileBytes(path);
  if (!js.ok()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "the viewer inlines three.js from Debian's libjs-three package: cannot read ", path,
        " (", js.status().message(), "; apt-get install libjs-three)"));
  }
  // Inside <script>, only "</script" could end the element early; three.js r111 has none.
  if (absl::StrContains(absl::AsciiStrToLower(*js), "</script")) {
    return absl::FailedPreconditionError(absl::StrCat(path, " contains '</script' and cannot "
                                                      "be inlined"));
  }
  return js;
}

}  // namespace

std::vector<PageMatch> NumberedMatches(absl::Span<const VertexId> source,
                                       absl::Span<const VertexId> target) {
  std::vector<PageMatch> matches;
  for (size_t i = 0; i < std::min(source.size(), target.size()); ++i) {
    const auto c = PaletteColor(static_cast<int>(i));
    matches.push_back({source[i], target[i], absl::StrCat(i + 1), {c(0), c(1), c(2)}});
  }
  return matches;
}

absl::StatusOr<std::string> EncodeCorrespondencePage(absl::Span<const PageMesh> meshes,
                                                     absl::Span<const PageView> views,
                                                     const CorrespondencePageOptions& options) {
  if (views.empty()) return absl::InvalidArgumentError("a correspondence page needs a view");
  for (size_t k = 0; k < meshes.size(); ++k) {
    if (meshes[k].mesh == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("meshes[", k, "] (", meshes[k].name,
                                                     ") has no mesh"));
    }
  }
  for (size_t k = 0; k < views.size(); ++k) {
    if (absl::Status s = CheckView(views[k], static_cast<int>(k), meshes); !s.ok()) return s;
  }
  absl::StatusOr<std::string> three = ReadThreeJs(options.three_js_dir, "three.min.js");
  if (!three.ok()) return three.status();
  absl::StatusOr<std::string> orbit =
      ReadThreeJs(options.three_js_dir, "examples/js/controls/OrbitControls.js");
  if (!orbit.ok()) return orbit.status();

  JsonWriter j;
  j.BeginObject().Key("title").String(options.title).Key("meshes").BeginArray();
  for (const PageMesh& m : meshes) {
    const Mesh& mesh = *m.mesh;
    j.BeginObject().Key("name").String(m.name);
    // float32 x, y, z per vertex and uint32 corners per triangle (row-major #V x 3, #F x 3).
    j.Key("positions").String(PackedBase64<float>(mesh.vertices.data(), mesh.vertices.size()));
    j.Key("faces").String(PackedBase64<uint32_t>(mesh.faces.data(), mesh.faces.size()));
    j.EndObject();
  }
  j.EndArray().Key("views").BeginArray();
  for (const PageView& view : views) {
    j.BeginObject().Key("name").String(view.name).Key("caption").String(view.caption);
    j.Key("source").Int(view.source).Key("target").Int(view.target);
    j.Key("matches").BeginArray();
    for (size_t i = 0; i < view.matches.size(); ++i) {
      const PageMatch& m = view.matches[i];
      j.BeginObject().Key("source").Int(m.source).Key("target").Int(m.target);
      j.Key("label").String(m.label.empty() ? absl::StrCat(i + 1) : m.label);
      j.Key("color").IntArray(m.color).EndObject();
    }
    j.EndArray();
    if (!view.dense_map.empty()) {
      // int32 per source vertex.
      j.Key("dense").String(PackedBase64<int32_t>(view.dense_map.data(), view.dense_map.size()));
    }
    j.EndObject();
  }
  j.EndArray().EndObject();
  // "<" occurs in JSON only inside strings, where \u003c means the same: no name can close the
  // script element.
  const std::string json = absl::StrReplaceAll(j.str(), {{"<", "\\u003c"}});

  std::string page;
  page.reserve(json.size() + three->size() + orbit->size() + 16384);
  absl::StrAppend(&page, kHead, HtmlEscape(options.title), kBody, json, "</script>\n");
  absl::StrAppend(&page, "<script>\n", *three, "\n</script>\n");
  absl::StrAppend(&page, "<script>\n", *orbit, "\n</script>\n");
  absl::StrAppend(&page, "<script>", kViewer, "</script>\n</body>\n</html>\n");
  return page;
}

absl::StatusOr<std::string> EncodeCorrespondencePage(
    const Mesh& a, const std::string& a_name, const Mesh& b, const std::string& b_name,
    absl::Span<const VertexId> dense_map, absl::Span<const PageMatch> matches,
    const std::string& caption, const CorrespondencePageOptions& options) {
  const PageMesh meshes[2] = {{a_name, &a}, {b_name, &b}};
  PageView view;
  view.name = absl::StrCat(a_name, " -> ", b_name);
  view.caption = caption;
  view.matches.assign(matches.begin(), matches.end());
  view.dense_map.assign(dense_map.begin(), dense_map.end());
  CorrespondencePageOptions o = options;
  if (o.title == CorrespondencePageOptions().title) o.title = "fuzzygeo: " + view.name;
  return EncodeCorrespondencePage(meshes, {&view, 1}, o);
}

}  // namespace fuzzygeo
