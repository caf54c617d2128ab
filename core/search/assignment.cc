#include "core/search/assignment.h"

#include <limits>

namespace fuzzygeo::search_internal {

// The classic shortest-augmenting-path Hungarian algorithm, 1-based with a dummy column 0.
double AssignmentSolver::Solve(const double* cost, int rows, int cols, int stride) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  u1_.assign(rows + 1, 0.0);
  v1_.assign(cols + 1, 0.0);
  match_.assign(cols + 1, 0);  // row matched to each column (0 = none)
  way_.assign(cols + 1, 0);
  for (int i = 1; i <= rows; ++i) {
    match_[0] = i;
    int j0 = 0;
    minv_.assign(cols + 1, kInf);
    used_.assign(cols + 1, 0);
    do {
      used_[j0] = 1;
      const int i0 = match_[j0];
      const double* row = cost + static_cast<long>(i0 - 1) * stride;
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= cols; ++j) {
        if (used_[j]) continue;
        const double cur = row[j - 1] - u1_[i0] - v1_[j];
        if (cur < minv_[j]) {
          minv_[j] = cur;
          way_[j] = j0;
        }
        if (minv_[j] < delta) {
          delta = minv_[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= cols; ++j) {
        if (used_[j]) {
          u1_[match_[j]] += delta;
          v1_[j] -= delta;
        } else {
          minv_[j] -= delta;
        }
      }
      j0 = j1;
    } while (match_[j0] != 0);
    do {
      const int j1 = way_[j0];
      match_[j0] = match_[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  u_.assign(u1_.begin() + 1, u1_.end());
  v_.assign(v1_.begin() + 1, v1_.end());
  double total = 0.0;
  for (double x : u_) total += x;
  for (double x : v_) total += x;
  return total;
}

}  // namespace fuzzygeo::search_internal
