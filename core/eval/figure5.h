// The three statistics of the paper's Figure 5 for one pair of meshes, and their summaries:
//   (1) first_correct     the rank of the first correct permutation,
//   (2) correct_in_top_k  how many correct permutations are among the first k
//                         (k = the number of correct maps),
//   (3) all_correct       the rank at which all correct permutations have appeared.
// Ties are ranked pessimistically: a correct map tied with wrong ones counts after them.
// Ranks are 1-based positions in the full order of all m! permutations by increasing score.
#ifndef FUZZYGEO_CORE_EVAL_FIGURE5_H_
#define FUZZYGEO_CORE_EVAL_FIGURE5_H_

#include <cstdint>
#include <vector>

namespace fuzzygeo {

// Where one correct map stands among all permutations.
struct CorrectMapRank {
  double score = 0;
  int64_t better = 0;  // permutations with a strictly lower score (beyond the tie tolerance)
  int64_t tied = 0;    // other permutations tied with it (correct ones included)
};

struct PairStatistics {
  int a = 0, b = 0;              // mesh ids, A -> B
  int64_t first_correct = 0;
  int correct_in_top_k = 0;
  int64_t all_correct = 0;
  std::vector<int64_t> positions;  // pessimistic position of each correct map, input order
};

// `tie_relative` is the relative tolerance under which two scores are tied (the rank search's
// tolerance, 1e-9 by default).
PairStatistics Figure5Statistics(const std::vector<CorrectMapRank>& correct,
                                 double tie_relative = 1e-9);

struct Figure5Summary {
  int pairs = 0;
  int k = 0;                            // number of correct maps
  double first_correct_is_1 = 0;        // fraction of pairs whose first permutation is correct
  double first_correct_within_2 = 0;    // ... whose first correct permutation is 1st or 2nd
  double all_k_in_first_k = 0;          // ... whose first k permutations are all correct
  double none_in_first_k = 0;           // ... with no correct permutation among the first k
  double mean_correct_in_top_k = 0;
  int64_t median_all_correct = 0;       // rank at which the last correct map appears
  int64_t max_all_correct = 0;
};

Figure5Summary Summarize(const std::vector<PairStatistics>& pairs, int k);

// Histogram bins of the paper's Figure 5 style: 1, 2, 3-4, 5-8, ... (powers of two) for
// ranks; counts per bin.
struct RankHistogram {
  std::vector<int64_t> upper;  // inclusive upper rank of each bin: 1, 2, 4, 8, ...
  std::vector<int> counts;
};
RankHistogram HistogramOfRanks(const std::vector<int64_t>& ranks);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_FIGURE5_H_
