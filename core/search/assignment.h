// Internal to core/search: the linear assignment problem (Hungarian algorithm with potentials,
// O(rows^2 cols)), used as the lookahead bound of the exact permutation search.
#ifndef FUZZYGEO_CORE_SEARCH_ASSIGNMENT_H_
#define FUZZYGEO_CORE_SEARCH_ASSIGNMENT_H_

#include <vector>

namespace fuzzygeo::search_internal {

// Minimum-cost assignment of every row to a distinct column (rows <= cols) for a row-major cost
// matrix (entry (r, c) at cost[r * stride + c]) with finite entries. Returns the optimal value
// and dual potentials u (rows) and v (cols): v <= 0, u[r] + v[c] <= cost(r, c) up to rounding,
// sum(u) + sum(v) = the optimum. Hence any assignment of the rows other than r to columns other
// than c costs at least (sum(u) - u[r]) + (sum(v) - v[c]).
class AssignmentSolver {
 public:
  double Solve(const double* cost, int rows, int cols, int stride);
  const std::vector<double>& u() const { return u_; }  // rows
  const std::vector<double>& v() const { return v_; }  // cols

 private:
  std::vector<double> u_, v_, minv_, u1_, v1_;
  std::vector<int> match_, way_;
  std::vector<char> used_;
};

}  // namespace fuzzygeo::search_internal

#endif  // FUZZYGEO_CORE_SEARCH_ASSIGNMENT_H_
