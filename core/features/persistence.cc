#include "core/features/persistence.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

// Union-find over vertices; each root remembers the maximum (birth vertex) of its component.
class Components {
 public:
  explicit Components(int n) : parent_(n), rank_(n, 0), birth_(n, -1) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int Find(int v) {
    while (parent_[v] != v) {
      parent_[v] = parent_[parent_[v]];  // path halving
      v = parent_[v];
    }
    return v;
  }
  // Links two roots; the result keeps `birth` as its maximum.
  int Link(int a, int b, int birth) {
    if (rank_[a] < rank_[b]) std::swap(a, b);
    parent_[b] = a;
    if (rank_[a] == rank_[b]) ++rank_[a];
    birth_[a] = birth;
    return a;
  }
  int& birth(int root) { return birth_[root]; }

 private:
  std::vector<int> parent_, rank_, birth_;
};

}  // namespace

absl::StatusOr<std::vector<PersistentMaximum>> PersistentMaxima(
    const Eigen::Ref<const Eigen::VectorXd>& field, const MeshTopology& topology) {
  return PersistentMaxima(field, topology.offsets, topology.neighbors);
}

absl::StatusOr<std::vector<PersistentMaximum>> PersistentMaxima(
    const Eigen::Ref<const Eigen::VectorXd>& field, absl::Span<const int32_t> offsets,
    absl::Span<const int32_t> neighbors) {
  const int n = static_cast<int>(field.size());
  if (offsets.size() != static_cast<size_t>(n) + 1) {
    return absl::InvalidArgumentError(absl::StrCat("field has ", n, " values but the graph has ",
                                                   static_cast<int>(offsets.size()) - 1,
                                                   " vertices"));
  }
  if (offsets[0] != 0 || offsets[n] != static_cast<int32_t>(neighbors.size())) {
    return absl::InvalidArgumentError("graph offsets do not span the neighbour list");
  }
  for (int v = 0; v < n; ++v) {
    if (offsets[v + 1] < offsets[v]) {
      return absl::InvalidArgumentError(absl::StrCat("graph offsets decrease at vertex ", v));
    }
  }
  for (size_t e = 0; e < neighbors.size(); ++e) {
    if (neighbors[e] < 0 || neighbors[e] >= n) {
      return absl::InvalidArgumentError(
          absl::StrCat("neighbors[", e, "] = ", neighbors[e], " is not a vertex"));
    }
  }
  for (int v = 0; v < n; ++v) {
    if (std::isnan(field[v]) || field[v] == std::numeric_limits<double>::infinity()) {
      return absl::InvalidArgumentError(
          absl::StrCat("field[", v, "] = ", field[v], " is not a finite value or -inf"));
    }
  }
  // rank[v] = position in the filtration; a neighbour u is already in iff rank[u] < rank[v].
  std::vector<int> order;
  order.reserve(n);
  for (int v = 0; v < n; ++v) {
    if (field[v] != -std::numeric_limits<double>::infinity()) order.push_back(v);
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return field[a] != field[b] ? field[a] > field[b] : a < b; });
  std::vector<int> rank(n, n);
  for (int i = 0; i < static_cast<int>(order.size()); ++i) rank[order[i]] = i;

  Components components(n);
  std::vector<PersistentMaximum> maxima;
  std::vector<int> maximum_index(n, -1);  // birth vertex -> index into maxima
  for (int v : order) {
    int root = -1;
    for (int32_t e = offsets[v]; e < offsets[v + 1]; ++e) {
      const int u = neighbors[e];
      if (rank[u] >= rank[v]) continue;
      const int r = components.Find(u);
      if (root < 0) {
        root = r;
        continue;
      }
      if (r == root) continue;
      // Elder rule: the component whose maximum entered later dies at v.
      const int elder = rank[components.birth(root)] < rank[components.birth(r)]
                            ? components.birth(root)
                            : components.birth(r);
      const int younger =
          elder == components.birth(root) ? components.birth(r) : components.birth(root);
      PersistentMaximum& dead = maxima[maximum_index[younger]];
      dead.persistence = dead.value - field[v];
      dead.saddle = v;
      root = components.Link(root, r, elder);
    }
    if (root < 0) {
      // A new local maximum; persistence stays infinite unless it dies later.
      components.birth(v) = v;
      maximum_index[v] = static_cast<int>(maxima.size());
      maxima.push_back({v, field[v], std::numeric_limits<double>::infinity(), -1});
    } else {
      components.Link(root, v, components.birth(root));
    }
  }
  std::sort(maxima.begin(), maxima.end(),
            [](const PersistentMaximum& a, const PersistentMaximum& b) {
              if (a.persistence != b.persistence) return a.persistence > b.persistence;
              if (a.value != b.value) return a.value > b.value;
              return a.vertex < b.vertex;
            });
  return maxima;
}

}  // namespace fuzzygeo
