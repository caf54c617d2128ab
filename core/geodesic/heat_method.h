// The heat method for geodesic distance (Crane, Weischedel, Wardetzky, "Geodesics in Heat",
// ACM TOG 2013):
//   1. integrate heat flow for time t from the source:  (M + t L) u = delta_s
//   2. normalise its gradient:                          X = -grad u / |grad u|   (per face)
//   3. recover the distance by a Poisson equation:       L phi = div X ,  phi(s) = 0
// with L the cotangent Laplacian and M the lumped (barycentric) mass matrix. Both matrices are
// factored once per mesh; a query solves all its sources as one block of right-hand sides.
//
// Time step. t = c * h^2 with h the mean edge length and c = DistanceOptions::heat_time_factor.
// Crane et al. show the distance converges as h -> 0 for t ~ h^2 and recommend c = 1: smaller
// t brings the normalised gradient closer to the true distance gradient, but below about h^2 the
// discrete heat kernel no longer reaches across a triangle and the normalisation amplifies
// discretisation noise; larger t smooths distances (rounded near the source and across the cut
// locus, which adds error). bench/geodesic_bench measures the mean error for several c.
//
// Boundary. On a mesh with boundary the heat flow step's natural (Neumann) condition makes
// heat reflect off the boundary, which bends the gradient's direction near it: isolines meet
// the boundary at right angles, and distances along a boundary come out too long. With
// HeatBoundary::kAveraged (the default) u is the mean of that solution and the Dirichlet one
// (u = 0 on boundary vertices, which bends isolines the other way), as Crane et al. (Sec. 3.2)
// recommend; the Poisson step keeps its Neumann condition. This costs a second factorisation
// (of M + t L restricted to interior vertices) and a second solve per batch, and nothing on a
// closed mesh. tests/geodesic measures the gain on a plane.
//
// Poisson system. L is singular (constants), so the solver factors L + eps M with
// eps = 1e-6 / area: the right-hand side is orthogonal to constants, the shift moves every
// other mode by less than 1e-7 relative, and phi is then shifted so that phi(s) = 0.
#ifndef FUZZYGEO_CORE_GEODESIC_HEAT_METHOD_H_
#define FUZZYGEO_CORE_GEODESIC_HEAT_METHOD_H_

#include <memory>
#include <vector>

#include "core/geodesic/distance_solver.h"
#include "core/mesh/operators.h"
#include "core/util/sparse_cholesky.h"

namespace fuzzygeo {

class HeatDistanceSolver final : public DistanceSolver {
 public:
  // Factors both systems (the expensive part: ~0.1 s at 10k vertices). Uses
  // options.heat_time_factor, heat_backend and heat_batch. `stop` is checked between the
  // assembly, the shared analysis and each numeric factorisation.
  static absl::StatusOr<std::shared_ptr<const HeatDistanceSolver>> Create(
      std::shared_ptr<const MeshData> data, const DistanceOptions& options,
      const StopCondition& stop = {});

  DistanceMethod method() const override { return DistanceMethod::kHeat; }
  size_t MemoryBytes() const override;
  double time_step() const { return time_step_; }
  // Whether the heat flow averages Neumann and Dirichlet solutions (a mesh with boundary and
  // HeatBoundary::kAveraged).
  bool averages_boundary_conditions() const { return heat_dirichlet_ != nullptr; }

 private:
  HeatDistanceSolver(std::shared_ptr<const MeshData> data, const DistanceOptions& options);
  // `stop` is checked between batches and, within a batch, after each solve and every
  // kFacesPerCheck faces of the gradient pass.
  absl::StatusOr<Eigen::MatrixXd> ComputeDistances(absl::Span<const VertexId> sources,
                                                   const StopCondition& stop) const override;
  // `progress` ("32 of 64 sources done") goes into the message when `stop` fires.
  absl::StatusOr<Eigen::MatrixXd> SolveBatch(absl::Span<const VertexId> sources,
                                             const StopCondition& stop,
                                             absl::string_view progress) const;

  DistanceOptions options_;
  double time_step_ = 0;
  // Per non-degenerate face: its vertices, the gradients of its three hat functions
  // (columns, constant on the face) and its area. Steps 2 and 3's right-hand side are one
  // pass over these, without materialising a 3#F x k gradient matrix.
  struct FaceBasis {
    int32_t v[3];
    Eigen::Matrix3d grad;  // column c = grad phi_{v[c]}
    double area;
  };
  std::vector<FaceBasis> faces_;
  std::unique_ptr<const SparseCholesky> heat_;     // M + t L
  std::unique_ptr<const SparseCholesky> poisson_;  // L + eps M
  // HeatBoundary::kAveraged on a mesh with boundary: M + t L on the interior vertices
  // (Dirichlet: u = 0 on the boundary), and the vertex of each interior row.
  std::unique_ptr<const SparseCholesky> heat_dirichlet_;
  std::vector<VertexId> interior_vertices_;
  // Vertices touched only by degenerate faces have no area and get no heat-method value; they
  // take the smallest neighbour distance plus the edge length instead.
  std::vector<VertexId> massless_vertices_;
  std::vector<double> neighbor_length_;  // aligned with topology.neighbors (massless only)
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_HEAT_METHOD_H_
