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
// Obtuse triangles. On triangles with obtuse angles the cotan Laplacian can have negative
// edge weights (an edge whose two opposite angles sum to more than pi); M + t L is then no
// M-matrix and the heat flow loses the maximum principle: u oscillates and turns negative a few
// rings from the source, its gradient points back towards the source, and phi comes out
// below phi(s) over whole regions (clamped to d = 0). Generated stars (MakeStar's long thin
// arms: u < 0 on 90% of the vertices; tests/geodesic/stretched_star_test.cc) and decimated
// meshes show it; on the SHREC'07 meshes 50 of the 2820 landmarks do (Armadillo 282, 287, 290,
// Fourleg 393, 394), with a small effect (those meshes' mean relative difference from Dijkstra
// changes by at most 0.0005).
// The fix acts only on those sources: a batch is solved as above, and each source whose u is
// negative anywhere is solved again, all three steps, on the mesh's intrinsic Delaunay
// triangulation (intrinsic_delaunay.h; Crane et al. Sec. 3.3; Sharp, Soliman and Crane 2019), whose
// Laplacian has no negative weights, so u > 0 there. Every other source's distances are those of
// the plain method, bit for bit. The intrinsic operators are built and factored on first use
// (once per solver; concurrent callers wait for that build, checking their own stop), and never
// on a mesh whose cotan weights are all non-negative. MemoryBytes counts them once they exist,
// so a solver can grow after the server's cache stored it (on SHREC'07, with the landmarks as
// sources: 5 of the 120 meshes); the cache measures solvers again at each hit and before each
// eviction (server/derived_cache.h, growing values).
// Counting them up front instead was tried and reverted: most real meshes have a non-Delaunay
// edge, so most solvers were counted at twice their size for operators few of them build.
//
// Poisson system. L is singular (constants), so the solver factors L + eps M with
// eps = 1e-6 / area: the right-hand side is orthogonal to constants, the shift moves every
// other mode by less than 1e-7 relative, and phi is then shifted so that phi(s) = 0.
#ifndef FUZZYGEO_CORE_GEODESIC_HEAT_METHOD_H_
#define FUZZYGEO_CORE_GEODESIC_HEAT_METHOD_H_

#include <atomic>
#include <memory>
#include <mutex>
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
  bool averages_boundary_conditions() const { return plain_.heat_dirichlet != nullptr; }

  // Whether some edge of the mesh has a negative cotan weight (the only case in which a source
  // may be solved on the intrinsic Delaunay triangulation).
  bool has_negative_weights() const { return has_negative_weights_; }
  // Sources solved on the intrinsic Delaunay triangulation so far (their plain heat flow had
  // u < 0 somewhere), over the solver's lifetime.
  long delaunay_sources() const;

 private:
  // Per non-degenerate face: its vertices, the gradients of its three hat functions
  // (columns, constant on the face; in any frame of the face's plane) and its area. Steps 2
  // and 3's right-hand side are one pass over these, without materialising a 3#F x k gradient
  // matrix.
  struct FaceBasis {
    int32_t v[3];
    Eigen::Matrix3d grad;  // column c = grad phi_{v[c]}
    double area;
  };
  // The discrete operators of one triangulation (the mesh's own, or its intrinsic Delaunay
  // triangulation) and their factors.
  struct Operators {
    std::vector<FaceBasis> faces;
    std::unique_ptr<const SparseCholesky> heat;     // M + t L
    std::unique_ptr<const SparseCholesky> poisson;  // L + eps M
    // HeatBoundary::kAveraged on a mesh with boundary: M + t L on the interior vertices
    // (Dirichlet: u = 0 on the boundary).
    std::unique_ptr<const SparseCholesky> heat_dirichlet;
    size_t MemoryBytes() const;
  };

  HeatDistanceSolver(std::shared_ptr<const MeshData> data, const DistanceOptions& options);
  // Assembles M + t L, L + eps M (and the Dirichlet system when interior_vertices_ is set) from
  // L and the vertex masses, and factors them into `ops`.
  absl::Status Factor(const SparseMatrix& L, const Eigen::VectorXd& mass,
                      const StopCondition& stop, Operators* ops) const;
  // The operators of the intrinsic Delaunay triangulation, built on first use.
  absl::StatusOr<const Operators*> DelaunayOperators(const StopCondition& stop) const;
  // `stop` is checked between batches and, within a batch, after each solve and every
  // kFacesPerCheck faces of the gradient pass.
  absl::StatusOr<Eigen::MatrixXd> ComputeDistances(absl::Span<const VertexId> sources,
                                                   const StopCondition& stop) const override;
  // `progress` ("32 of 64 sources done") goes into the message when `stop` fires.
  absl::StatusOr<Eigen::MatrixXd> SolveBatch(absl::Span<const VertexId> sources,
                                             const StopCondition& stop,
                                             absl::string_view progress) const;
  // Steps 1-3 on `ops` with unit heat at each emitter: the Poisson solution phi (#V x k,
  // before its shift) and, per column, whether the heat flow u was negative at some vertex.
  absl::Status HeatSolve(const Operators& ops, absl::Span<const VertexId> emitters,
                         const StopCondition& stop, absl::string_view progress,
                         Eigen::MatrixXd* phi, std::vector<uint8_t>* negative) const;

  DistanceOptions options_;
  double time_step_ = 0;
  double area_ = 0;
  Operators plain_;
  bool has_negative_weights_ = false;
  // HeatBoundary::kAveraged on a mesh with boundary: the interior vertices, and the row of
  // each vertex in the Dirichlet system (-1 on the boundary).
  std::vector<VertexId> interior_vertices_;
  std::vector<int> interior_row_;
  // Vertices touched only by degenerate faces have no area and get no heat-method value; they
  // take the smallest neighbour distance plus the edge length instead.
  std::vector<VertexId> massless_vertices_;
  std::vector<double> neighbor_length_;  // aligned with topology.neighbors (massless only)

  // Held by the one caller that builds the intrinsic Delaunay operators; delaunay_ is set
  // under it, then published through delaunay_ready_ and never replaced.
  mutable std::timed_mutex delaunay_build_;
  mutable std::unique_ptr<const Operators> delaunay_;
  mutable std::atomic<const Operators*> delaunay_ready_{nullptr};
  mutable std::atomic<long> delaunay_sources_{0};
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_HEAT_METHOD_H_
