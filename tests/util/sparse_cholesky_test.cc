#include "core/util/sparse_cholesky.h"

#include <gtest/gtest.h>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/operators.h"

namespace fuzzygeo {
namespace {

// M + L on a sphere: symmetric positive definite, with the pattern of the mesh's edges.
Eigen::SparseMatrix<double> SphereMatrix(double t) {
  auto data = PrepareMesh(MakeIcosphere(3));
  EXPECT_TRUE(data.ok());
  const Eigen::SparseMatrix<double> L = CotanLaplacian((*data)->mesh, (*data)->topology);
  Eigen::SparseMatrix<double> M(L.rows(), L.cols());
  M.setIdentity();
  return M + t * L;
}

// Regression (fuzzers, UBSan): a factor copied from a shared analysis sized itself from
// cholmod_common::lnz, which is -1 there; the cache then saw a nonsense size.
TEST(SparseCholeskyTest, FactorsSharingAnAnalysisReportTheirRealSize) {
  const Eigen::SparseMatrix<double> a = SphereMatrix(0.5), b = SphereMatrix(2.0);
  auto alone = SparseCholesky::Factor(a, CholeskyBackend::kCholmod);
  ASSERT_TRUE(alone.ok()) << alone.status();
  auto shared = SparseCholesky::FactorSamePattern(a, b, CholeskyBackend::kCholmod);
  ASSERT_TRUE(shared.ok()) << shared.status();
  const size_t bytes = (*alone)->MemoryBytes();
  // L has at least the lower triangle of A, and (with a fill-reducing ordering on a 642-vertex
  // sphere) far less than a dense triangle.
  EXPECT_GE(bytes, static_cast<size_t>(a.nonZeros() / 2) * sizeof(double));
  EXPECT_LT(bytes, static_cast<size_t>(a.rows()) * a.rows() * sizeof(double) / 2);
  for (const auto* f : {shared->first.get(), shared->second.get()}) {
    EXPECT_GE(f->MemoryBytes(), bytes / 2);
    EXPECT_LE(f->MemoryBytes(), bytes * 2);
  }
}

}  // namespace
}  // namespace fuzzygeo
