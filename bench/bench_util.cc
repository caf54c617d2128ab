#include "bench/bench_util.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace fuzzygeo::bench {

bool ParseFlags(int argc, char** argv, const std::vector<std::pair<std::string, FlagSetter>>& flags,
                const std::string& help) {
  for (int i = 1; i < argc; ++i) {
    const absl::string_view arg = argv[i];
    const size_t eq = arg.find('=');
    bool ok = false;
    for (const auto& [name, set] : flags) {
      if (eq != absl::string_view::npos && arg.substr(0, eq) == name) {
        ok = set(std::string(arg.substr(eq + 1)));
        break;
      }
    }
    if (!ok) {
      std::fprintf(stderr, "bad argument %s (%s)\n", argv[i], help.c_str());
      return false;
    }
  }
  return true;
}

FlagSetter IntFlag(int* out) {
  return [out](const std::string& v) { return absl::SimpleAtoi(v, out); };
}
FlagSetter Int64Flag(int64_t* out) {
  return [out](const std::string& v) { return absl::SimpleAtoi(v, out); };
}
FlagSetter BoolFlag(bool* out) {
  return [out](const std::string& v) { return absl::SimpleAtob(v, out); };
}
FlagSetter StringFlag(std::string* out) {
  return [out](const std::string& v) {
    *out = v;
    return true;
  };
}
FlagSetter IntListFlag(std::vector<int>* out) {
  return [out](const std::string& v) {
    out->clear();
    for (absl::string_view item : absl::StrSplit(v, ',')) {
      int x;
      if (!absl::SimpleAtoi(item, &x)) return false;
      out->push_back(x);
    }
    return true;
  };
}
FlagSetter IntPairFlag(std::pair<int, int>* out) {
  return [out](const std::string& v) {
    std::vector<int> p;
    if (!IntListFlag(&p)(v) || p.size() != 2) return false;
    *out = {p[0], p[1]};
    return true;
  };
}

Mesh SubdivideMidpoint(const Mesh& in) {
  absl::flat_hash_map<int64_t, int32_t> midpoint;
  std::vector<Eigen::RowVector3d> added;
  const int n = in.num_vertices();
  auto mid = [&](int32_t a, int32_t b) {
    const int64_t key = static_cast<int64_t>(std::min(a, b)) * n + std::max(a, b);
    auto [it, inserted] = midpoint.try_emplace(key, n + static_cast<int32_t>(added.size()));
    if (inserted) added.push_back(0.5 * (in.vertices.row(a) + in.vertices.row(b)));
    return it->second;
  };
  Mesh out;
  out.faces.resize(4 * in.num_faces(), 3);
  for (int f = 0; f < in.num_faces(); ++f) {
    const int32_t a = in.faces(f, 0), b = in.faces(f, 1), c = in.faces(f, 2);
    const int32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    out.faces.row(4 * f) << a, ab, ca;
    out.faces.row(4 * f + 1) << ab, b, bc;
    out.faces.row(4 * f + 2) << ca, bc, c;
    out.faces.row(4 * f + 3) << ab, bc, ca;
  }
  out.vertices.resize(n + static_cast<int>(added.size()), 3);
  out.vertices.topRows(n) = in.vertices;
  for (size_t i = 0; i < added.size(); ++i) out.vertices.row(n + static_cast<int>(i)) = added[i];
  return out;
}

namespace {
std::string ProcPath(pid_t pid, const char* file) {
  return pid == 0 ? absl::StrCat("/proc/self/", file) : absl::StrCat("/proc/", pid, "/", file);
}
}  // namespace

ProcessMemory ReadProcessMemory(pid_t pid) {
  ProcessMemory m;
  std::ifstream status(ProcPath(pid, "status"));
  for (std::string line; std::getline(status, line);) {
    // "VmHWM:     1234 kB"
    if (line.rfind("VmHWM:", 0) == 0) m.peak_mb = std::atof(line.c_str() + 6) / 1024.0;
    if (line.rfind("VmRSS:", 0) == 0) m.resident_mb = std::atof(line.c_str() + 6) / 1024.0;
  }
  return m;
}

bool ResetPeakMemory(pid_t pid) {
  std::ofstream clear(ProcPath(pid, "clear_refs"));
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

absl::StatusOr<std::unique_ptr<ChildServer>> ChildServer::Start(
    const std::string& binary, const std::vector<std::string>& args) {
  char dir[] = "/tmp/fuzzygeo-bench-serverXXXXXX";
  if (::mkdtemp(dir) == nullptr) return absl::InternalError("mkdtemp failed");
  std::unique_ptr<ChildServer> s(new ChildServer);
  s->log_path_ = std::string(dir) + "/stderr.log";
  int out[2];
  if (::pipe(out) != 0) return absl::InternalError("pipe failed");
  std::vector<std::string> all = {binary};
  all.insert(all.end(), args.begin(), args.end());
  all.insert(all.end(), {"--listen", "127.0.0.1:0"});
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return absl::InternalError("fork failed");
  if (pid == 0) {
    const int log = ::open(s->log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out[1], STDOUT_FILENO);
    if (log >= 0) ::dup2(log, STDERR_FILENO);
    ::close(out[0]);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  ::close(out[1]);
  s->pid_ = pid;
  s->stdout_fd_ = out[0];
  // Read stdout until the "listening on HOST:PORT" line (at most 60 s).
  std::string text;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < until) {
    const size_t at = text.find("listening on ");
    const size_t end = at == std::string::npos ? at : text.find('\n', at);
    if (end != std::string::npos) {
      s->address_ = text.substr(at + 13, end - at - 13);
      return s;
    }
    pollfd p{s->stdout_fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char buf[256];
    const ssize_t n = ::read(s->stdout_fd_, buf, sizeof buf);
    if (n <= 0) break;  // the server exited
    text.append(buf, static_cast<size_t>(n));
  }
  return absl::UnavailableError(
      absl::StrCat(binary, " printed no \"listening on\" line; its log: ", s->log_path_));
}

int ChildServer::Stop() {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
  if (stdout_fd_ >= 0) ::close(stdout_fd_);
  stdout_fd_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

ChildServer::~ChildServer() { Stop(); }

double MedianSeconds(const std::function<void()>& fn, int repeats, bool warmup) {
  if (warmup) fn();
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

std::string DataRoot() {
  const char* env = std::getenv("FUZZYGEO_DATA");
  return (env != nullptr && *env != '\0') ? env : FUZZYGEO_DEFAULT_DATA_DIR;
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

void Table::Print() const {
  std::vector<size_t> width(header_.size(), 0);
  for (size_t c = 0; c < header_.size(); ++c) width[c] = header_[c].size();
  for (const auto& r : rows_) {
    for (size_t c = 0; c < r.size() && c < width.size(); ++c) width[c] = std::max(width[c], r[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    std::printf("|");
    for (size_t c = 0; c < width.size(); ++c) {
      std::printf(" %-*s |", static_cast<int>(width[c]), c < cells.size() ? cells[c].c_str() : "");
    }
    std::printf("\n");
  };
  line(header_);
  std::printf("|");
  for (size_t c = 0; c < width.size(); ++c) std::printf("%s|", std::string(width[c] + 2, '-').c_str());
  std::printf("\n");
  for (const auto& r : rows_) line(r);
  std::fflush(stdout);
}

}  // namespace fuzzygeo::bench
