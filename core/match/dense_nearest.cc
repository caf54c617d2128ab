#include "core/match/dense_nearest.h"

#include <algorithm>
#include <limits>

namespace fuzzygeo {
namespace {

double SquaredDistance(const double* a, const double* b, int d) {
  double s = 0;
  for (int k = 0; k < d; ++k) {
    const double e = a[k] - b[k];
    s += e * e;
  }
  return s;
}

}  // namespace

std::vector<int32_t> NearestRows(const Embedding& queries, const Embedding& data,
                                 std::vector<double>* squared_distance) {
  const int nq = static_cast<int>(queries.rows());
  const int nx = static_cast<int>(data.rows());
  const int d = static_cast<int>(queries.cols());
  std::vector<int32_t> best(nq, -1);
  if (squared_distance != nullptr) squared_distance->assign(nq, std::numeric_limits<double>::infinity());
  if (nx == 0) return best;
  // |q - x|^2 = |q|^2 + |x|^2 - 2 q.x: the product is one GEMM per block; the winner is then
  // re-measured directly so that the returned distance has no cancellation error.
  const Eigen::VectorXd x_norm = data.rowwise().squaredNorm();
  constexpr int kBlock = 64;
  Eigen::MatrixXd dots;
  for (int q0 = 0; q0 < nq; q0 += kBlock) {
    const int nb = std::min(kBlock, nq - q0);
    dots.noalias() = data * queries.middleRows(q0, nb).transpose();  // n_x x nb
    for (int j = 0; j < nb; ++j) {
      Eigen::Index arg = 0;
      (x_norm - 2.0 * dots.col(j)).minCoeff(&arg);
      best[q0 + j] = static_cast<int32_t>(arg);
      if (squared_distance != nullptr) {
        (*squared_distance)[q0 + j] = SquaredDistance(queries.row(q0 + j).data(),
                                                      data.row(arg).data(), d);
      }
    }
  }
  return best;
}

int32_t DescendToNearest(const double* query, const Embedding& data, const MeshTopology& topology,
                         int32_t start, double* squared_distance, int* steps) {
  const int d = static_cast<int>(data.cols());
  int32_t at = start;
  double best = SquaredDistance(query, data.row(at).data(), d);
  int moves = 0;
  for (;;) {
    int32_t next = at;
    for (int k = topology.offsets[at]; k < topology.offsets[at + 1]; ++k) {
      const int32_t u = topology.neighbors[k];
      const double du = SquaredDistance(query, data.row(u).data(), d);
      if (du < best) {
        best = du;
        next = u;
      }
    }
    if (next == at) break;
    at = next;
    ++moves;
  }
  if (squared_distance != nullptr) *squared_distance = best;
  if (steps != nullptr) *steps = moves;
  return at;
}

}  // namespace fuzzygeo
