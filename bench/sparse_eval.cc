#include "bench/sparse_eval.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/eval/benchmark_error.h"
#include "core/eval/landmarks.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo::bench {
namespace {

constexpr char kMagic[8] = {'F', 'G', 'S', 'F', '0', '0', '0', '4'};

uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <typename T>
  void PutArray(const T* p, size_t n) {
    Put<uint64_t>(n);
    out_.append(reinterpret_cast<const char*>(p), n * sizeof(T));
  }
  void PutMatrix(const Eigen::MatrixXd& m) {
    Put<int64_t>(m.rows());
    Put<int64_t>(m.cols());
    out_.append(reinterpret_cast<const char*>(m.data()), m.size() * sizeof(double));
  }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(const std::string& in) : in_(in) {}
  template <typename T>
  bool Get(T* v) {
    if (pos_ + sizeof(T) > in_.size()) return false;
    std::memcpy(v, in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  template <typename T>
  bool GetArray(std::vector<T>* v) {
    uint64_t n;
    if (!Get(&n) || pos_ + n * sizeof(T) > in_.size()) return false;
    v->resize(n);
    std::memcpy(v->data(), in_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return true;
  }
  bool GetMatrix(Eigen::MatrixXd* m) {
    int64_t r, c;
    if (!Get(&r) || !Get(&c) || r < 0 || c < 0) return false;
    const size_t bytes = static_cast<size_t>(r * c) * sizeof(double);
    if (pos_ + bytes > in_.size()) return false;
    m->resize(r, c);
    std::memcpy(m->data(), in_.data() + pos_, bytes);
    pos_ += bytes;
    return true;
  }
  bool done() const { return pos_ == in_.size(); }

 private:
  const std::string& in_;
  size_t pos_ = 0;
};

int CategoryNumber(int mesh_id) { return (mesh_id - 1) / 20 + 1; }

}  // namespace

std::string EncodeSparseFeatures(const SparseFeatures& f) {
  Writer w;
  for (char c : kMagic) w.Put(c);
  w.PutArray(f.vertices.data(), f.vertices.size());
  w.PutArray(f.persistence.data(), f.persistence.size());
  w.PutArray(f.hks.data(), f.hks.size());
  w.Put<int32_t>(f.num_maxima);
  w.Put(f.hks_time);
  w.Put(f.surface_area);
  w.PutMatrix(f.descriptors);
  w.PutArray(f.distances.points.data(), f.distances.points.size());
  w.PutMatrix(f.distances.fields);
  w.PutMatrix(f.distances.pairwise);
  Eigen::MatrixXd weights = f.samples.weights;
  w.PutMatrix(weights);
  w.PutMatrix(f.samples.profiles);
  w.PutMatrix(f.distance_quantiles);
  return w.Take();
}

absl::StatusOr<SparseFeatures> DecodeSparseFeatures(const std::string& bytes) {
  Reader r(bytes);
  char magic[8];
  for (char& c : magic) {
    if (!r.Get(&c)) return absl::DataLossError("truncated header");
  }
  if (std::memcmp(magic, kMagic, 8) != 0) return absl::DataLossError("not a features file");
  SparseFeatures f;
  int32_t num_maxima;
  if (!r.GetArray(&f.vertices) || !r.GetArray(&f.persistence) || !r.GetArray(&f.hks) ||
      !r.Get(&num_maxima) || !r.Get(&f.hks_time) || !r.Get(&f.surface_area) ||
      !r.GetMatrix(&f.descriptors) || !r.GetArray(&f.distances.points) ||
      !r.GetMatrix(&f.distances.fields) || !r.GetMatrix(&f.distances.pairwise)) {
    return absl::DataLossError("truncated or malformed features file");
  }
  Eigen::MatrixXd weights;
  if (!r.GetMatrix(&weights) || !r.GetMatrix(&f.samples.profiles) ||
      !r.GetMatrix(&f.distance_quantiles) || !r.done()) {
    return absl::DataLossError("truncated or malformed features file");
  }
  f.num_maxima = num_maxima;
  if (weights.cols() > 0) f.samples.weights = weights.col(0);
  return f;
}

absl::StatusOr<EvalManifest> LoadEvalManifest(const std::string& shrec07_dir,
                                              const std::string& name) {
  EvalManifest em;
  absl::StatusOr<Manifest> m =
      LoadManifest(absl::StrCat(shrec07_dir, "/manifests/", name, ".json"));
  if (!m.ok()) return m.status();
  em.manifest = *std::move(m);
  const Manifest& mf = em.manifest;
  const std::vector<int>& target_rows =
      mf.task == ManifestTask::kBeam ? mf.target_points : mf.points;
  for (const std::vector<int>& c : mf.correct) {
    std::vector<int> rows;
    for (int pos : c) rows.push_back(target_rows[pos]);
    em.rows_b.push_back(std::move(rows));
  }
  return em;
}

absl::StatusOr<EvalMesh> PrepareEvalMesh(const std::string& shrec07_dir, const EvalManifest& m,
                                         int id, const PrepareOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  EvalMesh em;
  em.id = id;
  absl::StatusOr<Mesh> mesh = ReadMeshFromFile(m.manifest.MeshPath(shrec07_dir, id));
  if (!mesh.ok()) return mesh.status();
  absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(*std::move(mesh));
  if (!data.ok()) return data.status();
  em.data = *data;
  absl::StatusOr<std::vector<VertexId>> all =
      ReadLandmarkVertexIds(m.manifest.LandmarksPath(shrec07_dir, id));
  if (!all.ok()) return all.status();
  em.landmarks = *all;

  const std::string key = absl::StrCat("v1|", options.shape.CacheKey(), "|", em.data->id);
  const std::string path =
      options.cache_dir.empty()
          ? ""
          : absl::StrFormat("%s/%d-%016x.sf", options.cache_dir, id, Fnv1a(key));
  bool loaded = false;
  if (!path.empty() && FileExists(path)) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(path);
    if (bytes.ok()) {
      absl::StatusOr<SparseFeatures> f = DecodeSparseFeatures(*bytes);
      if (f.ok() && f->distances.fields.rows() == em.data->num_vertices()) {
        em.features = *std::move(f);
        loaded = true;
      }
    }
  }
  if (!loaded) {
    SparseShape shape;
    shape.mesh = em.data;
    if (absl::Status s = PrepareSparseShape(options.shape, StopCondition(), &shape); !s.ok()) {
      return s;
    }
    em.features = *shape.features;
    if (!path.empty()) {
      if (absl::Status s = WriteFileAtomically(path, EncodeSparseFeatures(em.features)); !s.ok()) {
        return s;
      }
    }
  }
  em.from_cache = loaded;
  const int n = em.features.size(), k = static_cast<int>(em.landmarks.size());
  em.candidate_to_landmarks.resize(n, k);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      em.candidate_to_landmarks(i, j) = em.features.distances.fields(em.landmarks[j], i);
    }
  }
  em.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return em;
}

PairErrors SparseErrors(const EvalMesh& a, const EvalMesh& b, const EvalManifest& m,
                        const std::vector<std::pair<int, int>>& matches, int target_count) {
  PairErrors out;
  const double scale = 1.0 / std::sqrt(b.features.surface_area);
  const std::vector<int>& points = m.manifest.points;
  std::vector<int> nearest;  // position in `points`
  for (const auto& [i, j] : matches) {
    int best = 0;
    for (size_t k = 1; k < points.size(); ++k) {
      if (a.candidate_to_landmarks(i, points[k]) < a.candidate_to_landmarks(i, points[best])) {
        best = static_cast<int>(k);
      }
    }
    nearest.push_back(best);
    out.plain.push_back(b.candidate_to_landmarks(j, points[best]) * scale);
  }
  double best_sum = std::numeric_limits<double>::infinity();
  for (size_t g = 0; g < m.rows_b.size(); ++g) {
    std::vector<double> e;
    double sum = 0;
    for (size_t k = 0; k < matches.size(); ++k) {
      const double err =
          b.candidate_to_landmarks(matches[k].second, m.rows_b[g][nearest[k]]) * scale;
      e.push_back(err);
      sum += err;
    }
    if (sum < best_sum) {
      best_sum = sum;
      out.symmetric = e;
      out.group_element = static_cast<int>(g);
    }
  }
  const std::vector<int>& rows = m.rows_b[out.group_element];
  for (size_t k = 0; k < matches.size(); ++k) {
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < target_count; ++j) {
      best = std::min(best, b.candidate_to_landmarks(j, rows[nearest[k]]) * scale);
    }
    out.oracle.push_back(best);
  }
  return out;
}

}  // namespace fuzzygeo::bench
