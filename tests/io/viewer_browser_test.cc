// The viewer page in a real browser: Debian's headless Chromium (WebGL through SwiftShader, no
// GPU) opens the page from a file URL and takes a screenshot, which must show both meshes drawn
// (mesh pixels in both halves), the dense map's colours on both, and the sparse matches' marker
// colours; a proxy that Chromium must use for every request, loopback included, must see none.
// The page written by `fuzzygeo rank ... --html` through the real server is checked the same way.
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <png.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/io/correspondence_page.h"
#include "core/io/vertex_painting.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

constexpr int kWidth = 1000, kHeight = 500;
constexpr int kBackground = 0xf4;  // the page's clear colour, #f4f4f4

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, 3 bytes per pixel
  const uint8_t* at(int x, int y) const { return &rgb[3 * (static_cast<size_t>(y) * width + x)]; }
};

bool ReadPng(const std::string& path, Image* image) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return false;
  png.format = PNG_FORMAT_RGB;
  image->width = static_cast<int>(png.width);
  image->height = static_cast<int>(png.height);
  image->rgb.resize(PNG_IMAGE_SIZE(png));
  return png_image_finish_read(&png, nullptr, image->rgb.data(), 0, nullptr) != 0;
}

// A listening socket standing in for an HTTP proxy: it records each connection's first line.
class ProxyTrap {
 public:
  ProxyTrap() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(addr);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), len) != 0 || ::listen(fd_, 16) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      return;
    }
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] {
      while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 50) <= 0) continue;
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c < 0) continue;
        char buf[512] = {};
        pollfd q{c, POLLIN, 0};
        if (::poll(&q, 1, 1000) > 0) (void)::read(c, buf, sizeof(buf) - 1);
        std::string line(buf);
        requests_.push_back(line.substr(0, line.find('\r')));
        ::close(c);
      }
    });
  }
  ~ProxyTrap() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    ::close(fd_);
  }
  int port() const { return port_; }
  // Only read after the browser exited.
  const std::vector<std::string>& requests() const { return requests_; }

  // The requests that are not Chromium's own: even a blank page makes a headless Chromium
  // contact Google's update, time and account services (clients2.google.com,
  // update.googleapis.com, accounts.google.com, whatever --disable-* flags say), so those hosts
  // are left out. The page names no host at all (correspondence_page_test checks its text).
  std::vector<std::string> PageRequests() const {
    std::vector<std::string> page;
    for (const std::string& r : requests_) {
      // "CONNECT host:443 HTTP/1.1" or "GET http://host/path HTTP/1.1"
      std::string host = r.substr(r.find(' ') + 1);
      if (absl::StartsWith(host, "http://")) host = host.substr(7);
      host = host.substr(0, host.find_first_of(":/ "));
      const bool chromium = absl::EndsWith(host, ".google.com") ||
                            absl::EndsWith(host, ".googleapis.com") ||
                            absl::EndsWith(host, ".gvt1.com");
      if (!chromium) page.push_back(r);
    }
    return page;
  }

 private:
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::vector<std::string> requests_;
};

// Runs headless Chromium on the page; returns its exit status (-1: could not run or timed out).
// `log` receives what Chromium printed (with the page's console messages).
int Screenshot(const std::string& page, const std::string& png, const ProxyTrap& proxy,
               std::string* log_text) {
  const std::string profile = MakeTempDir("chromium-profile");
  const std::vector<std::string> args = {
      "chromium", "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
      "--enable-unsafe-swiftshader", "--hide-scrollbars", "--force-device-scale-factor=1",
      absl::StrCat("--window-size=", kWidth, ",", kHeight), "--virtual-time-budget=5000",
      "--no-first-run", "--disable-background-networking", "--disable-component-update",
      "--disable-sync", "--disable-default-apps", "--disable-extensions",
      "--enable-logging=stderr", "--v=0",  // the page's console messages, into the log
      absl::StrCat("--user-data-dir=", profile),
      absl::StrCat("--proxy-server=http://127.0.0.1:", proxy.port()),
      "--proxy-bypass-list=<-loopback>", absl::StrCat("--screenshot=", png),
      absl::StrCat("file://", page)};
  const std::string log = profile + "/chromium.log";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(out, 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(180);
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      ADD_FAILURE() << "chromium did not finish in 180 s; log: " << log;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  *log_text = ReadFileBytes(log).value_or("");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    ADD_FAILURE() << "chromium exit status " << status
                  << (WIFEXITED(status) && WEXITSTATUS(status) == 127
                          ? " (not found: Debian's chromium, scripts/install-deps.sh)"
                          : "")
                  << "; log: " << log << "\n"
                  << ReadFileBytes(log).value_or("");
    return -1;
  }
  return 0;
}

bool Near(const uint8_t* p, const std::array<uint8_t, 3>& c, int tolerance) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(int{p[k]} - int{c[k]}) > tolerance) return false;
  }
  return true;
}

// What one half of the screenshot (0 left, 1 right) shows, between the title bar and the names.
struct Half {
  int pixels = 0;     // considered
  int mesh = 0;       // differ from the background
  int saturated = 0;  // of those, coloured (max - min channel > 40)
  double mean[3] = {0, 0, 0};  // mean colour of the mesh pixels
};

Half Measure(const Image& image, int side) {
  Half h;
  const int half = image.width / 2;
  for (int y = 40; y < image.height - 40; ++y) {
    for (int x = side * half + 4; x < (side + 1) * half - 4; ++x) {
      const uint8_t* p = image.at(x, y);
      ++h.pixels;
      const int lo = std::min({p[0], p[1], p[2]}), hi = std::max({p[0], p[1], p[2]});
      if (std::abs(lo - kBackground) <= 6 && std::abs(hi - kBackground) <= 6) continue;
      ++h.mesh;
      if (hi - lo > 40) ++h.saturated;
      for (int k = 0; k < 3; ++k) h.mean[k] += p[k];
    }
  }
  for (double& m : h.mean) m /= std::max(1, h.mesh);
  return h;
}

int CountColor(const Image& image, int side, const std::array<uint8_t, 3>& color) {
  int n = 0;
  const int half = image.width / 2;
  for (int y = 0; y < image.height; ++y) {
    for (int x = side * half; x < (side + 1) * half; ++x) n += Near(image.at(x, y), color, 10);
  }
  return n;
}

// Two 8-arm stars with the same arm directions and different arm lengths, built from the same
// icosphere: vertex v of one corresponds to vertex v of the other.
struct Stars {
  StarShape a, b;
  std::vector<VertexId> front;  // tips of arms pointing towards the viewer (+z)
};

Stars MakeStars() {
  const auto dirs = IcosahedronDirections();
  const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
  Stars s{MakeStar(arms, {1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6}, 0.45, 3),
          MakeStar(arms, {1.3, 1.4, 1.7, 1.8, 1.9, 2.3, 2.4, 2.5}, 0.45, 3), {}};
  for (size_t i = 0; i < arms.size(); ++i) {
    if (arms[i].normalized().z() > 0.3) s.front.push_back(s.a.tips[i]);
  }
  return s;
}

class ViewerBrowserTest : public ::testing::Test {
 protected:
  // Writes the page, screenshots it and reads the picture; checks that no request was made.
  Image Render(const std::string& html) {
    const std::string dir = MakeTempDir("viewer");
    const std::string page = dir + "/page.html", png = dir + "/shot.png";
    last_png_ = png;
    EXPECT_TRUE(WriteFileAtomically(page, html).ok());
    ProxyTrap proxy;
    EXPECT_GT(proxy.port(), 0);
    Image image;
    std::string log;
    if (Screenshot(page, png, proxy, &log) != 0) return image;
    EXPECT_TRUE(ReadPng(png, &image)) << png;
    EXPECT_EQ(image.width, kWidth);
    EXPECT_EQ(image.height, kHeight);
    EXPECT_THAT(proxy.PageRequests(), ::testing::IsEmpty()) << "the page made requests";
    // No script error, and no request refused by the page's Content-Security-Policy.
    for (const char* bad : {"Uncaught", "Content Security Policy", "THREE.WebGLRenderer: Error"}) {
      EXPECT_EQ(log.find(bad), std::string::npos) << bad << " in the browser's log:\n" << log;
    }
    return image;
  }
  std::string last_png_;  // the last screenshot's file
};

TEST_F(ViewerBrowserTest, DrawsBothMeshesWithTheDenseMapsColoursAndTheMarkers) {
  const Stars s = MakeStars();
  ASSERT_GE(s.front.size(), 2u);
  ASSERT_EQ(s.a.mesh.num_vertices(), s.b.mesh.num_vertices());
  std::vector<VertexId> identity(s.a.mesh.num_vertices());
  for (size_t v = 0; v < identity.size(); ++v) identity[v] = static_cast<VertexId>(v);
  absl::StatusOr<std::string> html = EncodeCorrespondencePage(
      s.a.mesh, "star-a", s.b.mesh, "star-b", identity, NumberedMatches(s.front, s.front));
  ASSERT_TRUE(html.ok()) << html.status();
  const Image image = Render(*html);
  ASSERT_GT(image.width, 0);
  // The README's picture of the viewer is this screenshot.
  if (const char* keep = std::getenv("FUZZYGEO_VIEWER_SCREENSHOT"); keep != nullptr) {
    ASSERT_TRUE(WriteFileAtomically(keep, *ReadFileBytes(last_png_)).ok()) << keep;
  }
  for (int side = 0; side < 2; ++side) {
    const Half h = Measure(image, side);
    SCOPED_TRACE(side == 0 ? "left half (source)" : "right half (target)");
    EXPECT_GT(h.mesh, h.pixels / 20) << "mesh pixels";
    // Transferred colours: most of the mesh is coloured, not grey.
    EXPECT_GT(h.saturated, h.mesh / 2);
  }
  // The identity map between corresponding vertices: the source shows the target's colours.
  const Half left = Measure(image, 0), right = Measure(image, 1);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(left.mean[k], right.mean[k], 20) << "channel " << k;
}

TEST_F(ViewerBrowserTest, RankHtmlThroughTheServerShowsGreyMeshesAndNumberedMarkers) {
  const Stars s = MakeStars();
  const std::string dir = MakeTempDir("meshes");
  ASSERT_TRUE(WriteMeshFile(s.a.mesh, dir + "/a.off").ok());
  ASSERT_TRUE(WriteMeshFile(s.b.mesh, dir + "/b.off").ok());
  ServerProcess server({"--store", "memory"});
  ASSERT_TRUE(server.ok()) << "server did not start; log: " << server.log_path();
  std::vector<std::string> tips;
  for (VertexId v : s.front) tips.push_back(std::to_string(v));
  const std::string points = absl::StrJoin(tips, ",");
  const std::string page = dir + "/rank.html";
  // Global flags after the verb (--json) as well as before it (--server).
  CommandResult r = RunCli({"--server", server.address(), "rank", dir + "/a.off", dir + "/b.off",
                            "--src-points", points, "--dst-points", points, "--search",
                            "exhaustive", "--html", page, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::StartsWith("{\"results\":"));
  absl::StatusOr<std::string> html = ReadFileBytes(page);
  ASSERT_TRUE(html.ok());
  EXPECT_THAT(*html, ::testing::HasSubstr("score"));
  const Image image = Render(*html);
  ASSERT_GT(image.width, 0);
  for (int side = 0; side < 2; ++side) {
    SCOPED_TRACE(side == 0 ? "left half (source)" : "right half (target)");
    const Half h = Measure(image, side);
    EXPECT_GT(h.mesh, h.pixels / 20) << "mesh pixels";
    // Each match's marker, in its palette colour, on both meshes. (The best map of the two
    // stars is the identity, so marker i sits on the same arm on both.)
    for (size_t i = 0; i < s.front.size(); ++i) {
      const auto c = PaletteColor(static_cast<int>(i));
      EXPECT_GE(CountColor(image, side, {c(0), c(1), c(2)}), 20) << "marker " << i + 1;
    }
  }
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace fuzzygeo::testing
