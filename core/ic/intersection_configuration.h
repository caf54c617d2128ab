// Intersection configuration of a point set (Sun, Chen, Funkhouser 2010, Section 4).
//
//   Definition 4.1  I^{uv}_{pq}(x) = G_pq(x) * G_uv(x)        (Eq. 6, G from Eq. 1)
//   Definition 4.2  IC_S(i, j, k, l) = || I^{s_k s_l}_{s_i s_j} ||_p
//
// The tensor is stored over unordered pairs {i, j}, i <= j (the diagonal pairs i = j are part of
// the paper's sum over all (i, j, k, l)), as a symmetric P x P matrix, P = m (m + 1) / 2. The
// three symmetries of Definition 4.2 then hold by construction.
//
// The p-norm is an integral over the surface, ||f||_p^p = sum_x w_x |f(x)|^p. With
// kAreaNormalized, w_x is the vertex's barycentric area (one third of its incident triangles)
// divided by the total area, so IC does not depend on the mesh's resolution or scale; kVertexSum
// (w_x = 1) is the naive reading of the paper. For finite p the whole tensor is one weighted Gram
// matrix, IC^p = (G^p)^T W (G^p) with G the #V x P matrix of fuzzy geodesics, computed as a
// BLAS-3 product over blocks of vertices; p = infinity is max_x G_ij(x) G_kl(x) (weights do not
// matter for a maximum).
#ifndef FUZZYGEO_CORE_IC_INTERSECTION_CONFIGURATION_H_
#define FUZZYGEO_CORE_IC_INTERSECTION_CONFIGURATION_H_

#include <cstddef>
#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

enum class IcWeighting {
  kAreaNormalized,  // w_x = vertex area / total area: a resolution- and scale-free integral
  kVertexSum,       // w_x = 1: grows with the vertex count
};

// Beyond the paper: the paper's entries grow with the length of the two fuzzy geodesics, so
// arms of different length (octopus) or proportions (hands) change every entry they touch.
// kCosine divides each entry by the geometric mean of the two pairs' own norms,
// IC(ij, kl) / sqrt(IC(ij, ij) IC(kl, kl)), keeping how much two fuzzy geodesics cross
// relative to their size. With p > 1 this ranks the SHREC'07 manifests much better (README).
enum class IcNormalization {
  kNone,    // the paper's Definition 4.2
  kCosine,  // entries divided by sqrt of the two diagonal entries: a unit diagonal
};

struct IcOptions {
  double p = 1.0;  // the norm of Definition 4.2, >= 1 or +infinity (the paper: 1)
  IcWeighting weighting = IcWeighting::kAreaNormalized;
  Sigma sigma = Sigma::FractionOfDiameter(0.1);  // Eq. 1's fuzziness (the paper: 10%)
  IcNormalization normalization = IcNormalization::kNone;
  // Vertices per block of the Gram product: bounds the scratch memory to
  // 8 * block_vertices * P bytes (P = 210 for m = 20: 6.9 MB at the default).
  int block_vertices = 4096;

  // A short stable key for caches: every field that changes a value (the block size changes
  // the order of the sums, hence the last bits), e.g. "p=1:w=area:n=none:s=frac0.1..:b=4096".
  std::string CacheKey() const;
};

absl::string_view IcWeightingName(IcWeighting weighting);            // "area", "vertex"
absl::StatusOr<IcWeighting> ParseIcWeighting(absl::string_view name);
absl::string_view IcNormalizationName(IcNormalization normalization);  // "none", "cosine"
absl::StatusOr<IcNormalization> ParseIcNormalization(absl::string_view name);

// Definition 4.1 (Eq. 6): the intersection of two fuzzy geodesics, their point-wise product
// I^{uv}_{pq}(x) = G_pq(x) * G_uv(x) (#V each). Definition 4.2's entry is its p-norm; the
// tensor is computed without forming it, as the Gram matrix of FuzzyGeodesicBlock's columns.
Eigen::VectorXd FuzzyGeodesicIntersection(const Eigen::Ref<const Eigen::VectorXd>& g_pq,
                                          const Eigen::Ref<const Eigen::VectorXd>& g_uv);

struct IntersectionConfiguration {
  int m = 0;           // points in S
  double sigma = 0.0;  // the absolute sigma used (mesh length unit)
  double p = 1.0;
  IcWeighting weighting = IcWeighting::kAreaNormalized;
  IcNormalization normalization = IcNormalization::kNone;
  // P x P, symmetric: matrix(PairIndex(i, j, m), PairIndex(k, l, m)) = IC_S(i, j, k, l).
  Eigen::MatrixXd matrix;

  int num_pairs() const { return m * (m + 1) / 2; }
  // Row of the unordered pair {i, j} (either order): pairs (0,0), (0,1), .., (0,m-1), (1,1), ..
  static int PairIndex(int i, int j, int m) {
    if (i > j) {
      const int t = i;
      i = j;
      j = t;
    }
    return i * m - i * (i - 1) / 2 + (j - i);
  }
  double operator()(int i, int j, int k, int l) const {
    return matrix(PairIndex(i, j, m), PairIndex(k, l, m));
  }
  size_t MemoryBytes() const { return sizeof(*this) + matrix.size() * sizeof(double); }
};

// IC_S for the point set whose distance fields are `distances` on `data`'s mesh. sigma is
// resolved against the point set (ResolveSigma). Vertices on another connected component than S
// contribute nothing (their G is 0).
// InvalidArgument when p is not >= 1 (or is NaN), when sigma is invalid, when block_vertices < 1,
// or when `distances` does not belong to the mesh (field rows != #V, or a malformed matrix).
// `stop` is checked before every block of block_vertices vertices; one block (its fuzzy
// geodesics and its rank update, ~ block_vertices * P^2 flops) is not interrupted: ~20 ms at
// m = 20, ~2 s at m = 64 (P = 2080), the server's --max-ic-points.
absl::StatusOr<IntersectionConfiguration> ComputeIntersectionConfiguration(
    const MeshData& data, const PointSetDistances& distances, const IcOptions& options = {},
    const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IC_INTERSECTION_CONFIGURATION_H_
