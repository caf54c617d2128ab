#include "core/search/beam_search.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "core/search/leaf_collector.h"

namespace fuzzygeo {
namespace {

using search_internal::LeafCollector;

constexpr int kMaxTopK = 100000;

absl::Status ValidateOptions(const BeamOptions& options) {
  if (options.prune_from_level < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "prune_from_level = ", options.prune_from_level, " must be >= 1 (the paper: 5)"));
  }
  if (options.beam_width < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "beam_width = ", options.beam_width, " must be >= 0 (0 = the paper's 1/m' rule)"));
  }
  if (options.min_beam_width < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_beam_width = ", options.min_beam_width, " must be >= 0"));
  }
  if (options.top_k < 1 || options.top_k > kMaxTopK) {
    return absl::InvalidArgumentError(
        absl::StrCat("top_k = ", options.top_k, " must be in 1..", kMaxTopK));
  }
  if (options.max_nodes_per_level < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_nodes_per_level = ", options.max_nodes_per_level, " must be >= 1"));
  }
  return absl::OkStatus();
}

// Moves the evaluator to `prefix`, popping only what differs from its current state.
void SetPrefix(PartialMapEvaluator& eval, absl::Span<const int> prefix) {
  absl::Span<const int> now = eval.targets();
  size_t common = 0;
  while (common < now.size() && common < prefix.size() && now[common] == prefix[common]) {
    ++common;
  }
  while (eval.targets().size() > common) eval.Pop();
  for (size_t i = common; i < prefix.size(); ++i) eval.Push(prefix[i]);
}

}  // namespace

absl::StatusOr<BeamResult> BeamSearch(const CorrespondenceScorer& scorer,
                                      const BeamOptions& options) {
  if (absl::Status s = ValidateOptions(options); !s.ok()) return s;
  const int m = scorer.source_size(), mt = scorer.target_size();
  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);  // level i + 1 adds source point i
  std::unique_ptr<PartialMapEvaluator> eval = scorer.NewEvaluator(order);
  LeafCollector leaves(scorer, options.top_k, {}, 0.0);
  BeamResult result;
  result.beam_width = options.beam_width > 0 ? options.beam_width : kUnboundedBeam;
  bool width_resolved = options.beam_width > 0;

  // The nodes of the current level: prefixes (level entries each, flat) and partial scores.
  std::vector<int> prefixes, next_prefixes;
  std::vector<double> scores = {0.0}, next_scores;
  std::vector<char> used(mt);
  std::vector<int> leaf(m);
  std::vector<int64_t> keep;
  auto stopped = [&](const absl::Status& s) {
    return absl::Status(s.code(), absl::StrCat(options.label, " stopped after ", result.nodes,
                                               " nodes: ", s.message()));
  };
  for (int level = 0; level < m; ++level) {
    const int64_t n = static_cast<int64_t>(scores.size());
    const bool leaves_next = level + 1 == m;
    if (!leaves_next && n * (mt - level) > options.max_nodes_per_level) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "beam search level ", level + 1, " would hold ", n * (mt - level),
          " nodes, more than max_nodes_per_level = ", options.max_nodes_per_level,
          "; lower beam_width or prune_from_level"));
    }
    next_prefixes.clear();
    next_scores.clear();
    for (int64_t i = 0; i < n; ++i) {
      absl::Span<const int> prefix(prefixes.data() + i * level, level);
      SetPrefix(*eval, prefix);
      std::fill(used.begin(), used.end(), 0);
      for (int t : prefix) used[t] = 1;
      for (int t = 0; t < mt; ++t) {
        if (used[t]) continue;
        const double score = scores[i] + eval->ExtensionCost(level, t);
        if ((++result.nodes & 4095) == 1 && options.stop.active()) {
          if (absl::Status s = options.stop.Check(); !s.ok()) return stopped(s);
        }
        if (leaves_next) {
          std::copy(prefix.begin(), prefix.end(), leaf.begin());
          leaf[level] = t;
          leaves.OnLeaf(score, leaf);
        } else {
          next_prefixes.insert(next_prefixes.end(), prefix.begin(), prefix.end());
          next_prefixes.push_back(t);
          next_scores.push_back(score);
        }
      }
    }
    if (leaves_next) break;
    const int next_level = level + 1;
    const int64_t count = static_cast<int64_t>(next_scores.size());
    if (next_level >= options.prune_from_level) {
      if (!width_resolved) {  // the paper: keep 1/m' of the first pruned level, then as many
        result.beam_width = std::max((count + mt - 1) / mt, options.min_beam_width);
        width_resolved = true;
      }
      if (count > result.beam_width) {
        // The beam_width best by (partial score, prefix): a total order, so the kept set does not
        // depend on how nodes were generated. Kept nodes stay in generation order (shared
        // prefixes make SetPrefix cheap).
        keep.resize(count);
        std::iota(keep.begin(), keep.end(), 0);
        auto before = [&](int64_t a, int64_t b) {
          if (next_scores[a] != next_scores[b]) return next_scores[a] < next_scores[b];
          return std::lexicographical_compare(
              next_prefixes.begin() + a * next_level, next_prefixes.begin() + (a + 1) * next_level,
              next_prefixes.begin() + b * next_level, next_prefixes.begin() + (b + 1) * next_level);
        };
        std::nth_element(keep.begin(), keep.begin() + result.beam_width, keep.end(), before);
        keep.resize(result.beam_width);
        std::sort(keep.begin(), keep.end());
        for (size_t i = 0; i < keep.size(); ++i) {
          std::copy_n(next_prefixes.begin() + keep[i] * next_level, next_level,
                      next_prefixes.begin() + i * next_level);
          next_scores[i] = next_scores[keep[i]];
        }
        next_prefixes.resize(keep.size() * next_level);
        next_scores.resize(keep.size());
      }
    }
    prefixes.swap(next_prefixes);
    scores.swap(next_scores);
  }
  result.top = leaves.TakeTop();
  return result;
}

}  // namespace fuzzygeo
