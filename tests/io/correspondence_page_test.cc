// The viewer page's contents: the embedded arrays decode to the meshes, maps and matches given,
// nothing in the page's own markup or script names a network address, and bad input is refused
// with the view and entry named. (tests/io/viewer_browser_test.cc renders it in Chromium.)
#include "core/io/correspondence_page.h"

#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/escaping.h"
#include "core/io/vertex_painting.h"
#include "core/mesh/generators.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

// The JSON in <script id="fuzzygeo-data">.
nlohmann::json PageData(const std::string& page) {
  const std::string open = "<script id=\"fuzzygeo-data\" type=\"application/json\">";
  const size_t begin = page.find(open);
  EXPECT_NE(begin, std::string::npos);
  const size_t end = page.find("</script>", begin);
  return nlohmann::json::parse(page.substr(begin + open.size(), end - begin - open.size()));
}

template <typename T>
std::vector<T> Unpack(const std::string& base64) {
  std::string raw;
  EXPECT_TRUE(absl::Base64Unescape(base64, &raw));
  EXPECT_EQ(raw.size() % sizeof(T), 0u);
  std::vector<T> values(raw.size() / sizeof(T));
  std::memcpy(values.data(), raw.data(), raw.size());  // little-endian on the test machines
  return values;
}

// The page without the inlined three.js scripts: what this project wrote.
std::string OwnParts(const std::string& page) {
  std::string own = page;
  for (const char* start : {"<script>\n(function(global,factory)", "<script>\n/**\n"}) {
    const size_t begin = own.find(start);
    EXPECT_NE(begin, std::string::npos) << start;
    const size_t end = own.find("</script>", begin);
    own.erase(begin, end - begin);
  }
  return own;
}

TEST(CorrespondencePageTest, EmbedsBothMeshesTheDenseMapAndTheNumberedMatches) {
  const Mesh a = MakeIcosphere(2);
  const Mesh b = MakeEllipsoid(1, 1.0, 2.0, 0.5);
  std::vector<VertexId> dense(a.num_vertices());
  for (int v = 0; v < a.num_vertices(); ++v) dense[v] = v % b.num_vertices();
  dense[7] = -1;  // unmapped
  const std::vector<VertexId> src = {0, 5, 11}, dst = {3, 1, 41};
  absl::StatusOr<std::string> page = EncodeCorrespondencePage(
      a, "sphere.off", b, "ellipsoid.off", dense, NumberedMatches(src, dst), "score 1.5");
  ASSERT_TRUE(page.ok()) << page.status();
  const nlohmann::json data = PageData(*page);
  ASSERT_EQ(data["meshes"].size(), 2u);
  const std::vector<float> pa = Unpack<float>(data["meshes"][0]["positions"]);
  ASSERT_EQ(pa.size(), 3u * a.num_vertices());
  for (int v = 0; v < a.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(pa[3 * v + k], static_cast<float>(a.vertices(v, k)));
  }
  const std::vector<uint32_t> fb = Unpack<uint32_t>(data["meshes"][1]["faces"]);
  ASSERT_EQ(fb.size(), 3u * b.num_faces());
  for (int f = 0; f < b.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(fb[3 * f + k], static_cast<uint32_t>(b.faces(f, k)));
  }
  ASSERT_EQ(data["views"].size(), 1u);
  const nlohmann::json& view = data["views"][0];
  EXPECT_EQ(view["name"], "sphere.off -> ellipsoid.off");
  EXPECT_EQ(view["caption"], "score 1.5");
  EXPECT_EQ(Unpack<int32_t>(view["dense"]), dense);
  ASSERT_EQ(view["matches"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const nlohmann::json& m = view["matches"][i];
    EXPECT_EQ(m["source"], src[i]);
    EXPECT_EQ(m["target"], dst[i]);
    EXPECT_EQ(m["label"], std::to_string(i + 1));
    const auto c = PaletteColor(i);
    EXPECT_EQ(m["color"], nlohmann::json({c(0), c(1), c(2)}));
  }
  // Both scripts of Debian's libjs-three are inlined; the page loads nothing.
  EXPECT_THAT(*page, HasSubstr("REVISION=\"111\""));
  EXPECT_THAT(*page, HasSubstr("exports.OrbitControls = OrbitControls"));
  const std::string own = OwnParts(*page);
  EXPECT_EQ(own.find("http://"), std::string::npos);
  EXPECT_EQ(own.find("https://"), std::string::npos);
  EXPECT_EQ(own.find(" src="), std::string::npos);
  EXPECT_EQ(own.find(" href="), std::string::npos);
}

TEST(CorrespondencePageTest, WithoutADenseMapThereIsNoDenseArray) {
  const Mesh a = MakeIcosphere(1);
  absl::StatusOr<std::string> page = EncodeCorrespondencePage(a, "a", a, "b", {}, {});
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_FALSE(PageData(*page)["views"][0].contains("dense"));
}

TEST(CorrespondencePageTest, NamesCannotCloseTheScriptOrInjectMarkup) {
  const Mesh a = MakeIcosphere(1);
  CorrespondencePageOptions options;
  options.title = "</script><b>x</b>";
  absl::StatusOr<std::string> page =
      EncodeCorrespondencePage(a, "</script>", a, "b&c", {}, {}, "<i>", options);
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->find("</script><b>"), std::string::npos);
  EXPECT_THAT(*page, HasSubstr("<title>&lt;/script&gt;&lt;b&gt;x&lt;/b&gt;</title>"));
  const nlohmann::json data = PageData(*page);  // parses: the data block was not cut short
  EXPECT_EQ(data["title"], options.title);
  EXPECT_EQ(data["meshes"][0]["name"], "</script>");
  EXPECT_EQ(data["views"][0]["caption"], "<i>");
}

TEST(CorrespondencePageTest, SeveralViewsShareTheirMeshes) {
  const Mesh a = MakeIcosphere(1), b = MakeIcosphere(2), c = MakeEllipsoid(1, 1, 2, 3);
  const PageMesh meshes[] = {{"a", &a}, {"b", &b}, {"c", &c}};
  std::vector<PageView> views(2);
  views[0] = {"a -> b", "", 0, 1, NumberedMatches(std::vector<VertexId>{1},
                                                  std::vector<VertexId>{2}), {}};
  views[1] = {"c -> a", "", 2, 0, {}, {}};
  absl::StatusOr<std::string> page = EncodeCorrespondencePage(meshes, views);
  ASSERT_TRUE(page.ok()) << page.status();
  const nlohmann::json data = PageData(*page);
  EXPECT_EQ(data["meshes"].size(), 3u);
  EXPECT_EQ(data["views"][1]["source"], 2);
  EXPECT_EQ(data["views"][1]["target"], 0);
}

TEST(CorrespondencePageTest, RefusesMapsAndMatchesThatDoNotFitTheMeshes) {
  const Mesh a = MakeIcosphere(1);  // 42 vertices
  const Mesh b = MakeIcosphere(0);  // 12 vertices
  std::vector<VertexId> short_map(10, 0);
  absl::StatusOr<std::string> r = EncodeCorrespondencePage(a, "a", b, "b", short_map, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("the dense map has 10 entries for 42 source"));
  std::vector<VertexId> far_map(42, 0);
  far_map[30] = 12;
  r = EncodeCorrespondencePage(a, "a", b, "b", far_map, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("dense_map[30] = 12 is neither -1 nor a vertex of b"));
  const std::vector<PageMatch> bad = NumberedMatches(std::vector<VertexId>{0, 1},
                                                     std::vector<VertexId>{0, 12});
  r = EncodeCorrespondencePage(a, "a", b, "b", {}, bad);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("view 0 (a -> b): matches[1].target = 12"));
  const PageMesh meshes[] = {{"a", &a}};
  const PageView view{"x", "", 0, 1, {}, {}};
  r = EncodeCorrespondencePage(meshes, {&view, 1});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("mesh indices 0, 1 are not in [0, 1)"));
}

TEST(CorrespondencePageTest, SaysWhichPackageIsMissing) {
  const Mesh a = MakeIcosphere(1);
  CorrespondencePageOptions options;
  options.three_js_dir = "/nonexistent/three";
  absl::StatusOr<std::string> r = EncodeCorrespondencePage(a, "a", a, "b", {}, {}, "", options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r.status().message(), HasSubstr("/nonexistent/three/three.min.js"));
  EXPECT_THAT(r.status().message(), HasSubstr("libjs-three"));
}

}  // namespace
}  // namespace fuzzygeo
