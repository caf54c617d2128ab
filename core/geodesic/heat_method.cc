#include "core/geodesic/heat_method.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/geodesic/intrinsic_delaunay.h"
#include "core/util/workspace_pool.h"

namespace fuzzygeo {
namespace {

// Faces between two checks of the stop condition in a batch's gradient pass: ~10 ms for a
// batch of 32 sources.
constexpr size_t kFacesPerCheck = 16384;

}  // namespace

HeatDistanceSolver::HeatDistanceSolver(std::shared_ptr<const MeshData> data,
                                       const DistanceOptions& options)
    : DistanceSolver(std::move(data)), options_(options) {}

absl::StatusOr<std::shared_ptr<const HeatDistanceSolver>> HeatDistanceSolver::Create(
    std::shared_ptr<const MeshData> data, const DistanceOptions& options,
    const StopCondition& stop) {
  if (!(options.heat_time_factor > 0) || !std::isfinite(options.heat_time_factor)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "heat_time_factor = ", options.heat_time_factor, " must be a positive finite number"));
  }
  if (options.heat_batch < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("heat_batch = ", options.heat_batch, " must be at least 1"));
  }
  std::shared_ptr<HeatDistanceSolver> solver(new HeatDistanceSolver(data, options));
  const Mesh& mesh = data->mesh;
  const MeshTopology& topology = data->topology;
  const int nv = mesh.num_vertices();
  const double h = data->stats.mean_edge_length;
  const double area = data->vertex_areas.sum();
  if (!(h > 0) || !(area > 0)) {
    return absl::InvalidArgumentError(
        "the heat method needs a mesh with positive edge lengths and area (all faces are "
        "degenerate)");
  }
  solver->time_step_ = options.heat_time_factor * h * h;

  solver->area_ = area;

  const SparseMatrix L = CotanLaplacian(mesh, topology);
  for (int col = 0; col < L.outerSize() && !solver->has_negative_weights_; ++col) {
    for (SparseMatrix::InnerIterator it(L, col); it; ++it) {
      if (it.row() != col && it.value() > 0) {
        solver->has_negative_weights_ = true;
        break;
      }
    }
  }
  // Massless vertices get a tiny mass so both systems stay positive definite; their values
  // are replaced afterwards.
  const double mass_floor = 1e-12 * area / nv;
  Eigen::VectorXd mass = data->vertex_areas;
  for (int v = 0; v < nv; ++v) {
    if (!(mass[v] > 0)) {
      mass[v] = mass_floor;
      solver->massless_vertices_.push_back(v);
    }
  }

  if (options.heat_boundary == HeatBoundary::kAveraged && topology.num_boundary_edges > 0) {
    // Boundary vertices: endpoints of edges with exactly one incident face.
    std::vector<int> faces_per_edge(topology.edges.size(), 0);
    for (int f = 0; f < mesh.num_faces(); ++f) {
      for (int c = 0; c < 3; ++c) {
        const int32_t a = mesh.faces(f, c), b = mesh.faces(f, (c + 1) % 3);
        for (int32_t e = topology.offsets[a]; e < topology.offsets[a + 1]; ++e) {
          if (topology.neighbors[e] == b) {
            ++faces_per_edge[topology.neighbor_edge[e]];
            break;
          }
        }
      }
    }
    std::vector<uint8_t> on_boundary(nv, 0);
    for (size_t e = 0; e < topology.edges.size(); ++e) {
      if (faces_per_edge[e] != 1) continue;
      on_boundary[topology.edges[e][0]] = 1;
      on_boundary[topology.edges[e][1]] = 1;
    }
    std::vector<int> row(nv, -1);
    for (int v = 0; v < nv; ++v) {
      if (!on_boundary[v]) {
        row[v] = static_cast<int>(solver->interior_vertices_.size());
        solver->interior_vertices_.push_back(v);
      }
    }
    if (!solver->interior_vertices_.empty()) solver->interior_row_ = std::move(row);
  }
  if (absl::Status s = solver->Factor(L, mass, stop, &solver->plain_); !s.ok()) return s;

  const Eigen::VectorXd face_areas = FaceAreas(mesh);
  solver->plain_.faces.reserve(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (topology.face_degenerate[f]) continue;
    FaceBasis b;
    for (int c = 0; c < 3; ++c) b.v[c] = mesh.faces(f, c);
    b.grad = HatGradients(mesh.vertices.row(b.v[0]), mesh.vertices.row(b.v[1]),
                          mesh.vertices.row(b.v[2]));
    b.area = face_areas[f];
    solver->plain_.faces.push_back(b);
  }

  if (!solver->massless_vertices_.empty()) {
    const Eigen::VectorXd lengths = EdgeLengths(mesh, topology);
    solver->neighbor_length_.resize(topology.neighbors.size());
    for (size_t k = 0; k < topology.neighbors.size(); ++k) {
      solver->neighbor_length_[k] = lengths[topology.neighbor_edge[k]];
    }
  }
  return std::shared_ptr<const HeatDistanceSolver>(std::move(solver));
}

absl::Status HeatDistanceSolver::Factor(const SparseMatrix& L, const Eigen::VectorXd& mass,
                                       const StopCondition& stop, Operators* ops) const {
  const int nv = static_cast<int>(mass.size());
  SparseMatrix M(nv, nv);
  {
    std::vector<Eigen::Triplet<double>> diag;
    diag.reserve(nv);
    for (int v = 0; v < nv; ++v) diag.emplace_back(v, v, mass[v]);
    M.setFromTriplets(diag.begin(), diag.end());
  }
  const SparseMatrix heat_matrix = M + time_step_ * L;
  const SparseMatrix poisson_matrix = L + (1e-6 / area_) * M;

  if (absl::Status s = stop.Check(); !s.ok()) {
    return StoppedIn("the heat method's precomputation, before its factorisations", s);
  }
  // Same sparsity pattern: one fill-reducing analysis serves both factorisations.
  auto factors = SparseCholesky::FactorSamePattern(heat_matrix, poisson_matrix,
                                                   options_.heat_backend, stop);
  if (!factors.ok()) return factors.status();
  ops->heat = std::move(factors->first);
  ops->poisson = std::move(factors->second);

  if (!interior_row_.empty()) {
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(heat_matrix.nonZeros());
    for (int col = 0; col < heat_matrix.outerSize(); ++col) {
      if (interior_row_[col] < 0) continue;
      for (SparseMatrix::InnerIterator it(heat_matrix, col); it; ++it) {
        if (interior_row_[it.row()] >= 0) {
          entries.emplace_back(interior_row_[it.row()], interior_row_[col], it.value());
        }
      }
    }
    const int ni = static_cast<int>(interior_vertices_.size());
    SparseMatrix dirichlet(ni, ni);
    dirichlet.setFromTriplets(entries.begin(), entries.end());
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn("the heat method's precomputation, before its Dirichlet factorisation",
                       s);
    }
    auto factor = SparseCholesky::Factor(dirichlet, options_.heat_backend, stop);
    if (!factor.ok()) return factor.status();
    ops->heat_dirichlet = *std::move(factor);
  }
  return absl::OkStatus();
}

absl::StatusOr<const HeatDistanceSolver::Operators*> HeatDistanceSolver::DelaunayOperators(
    const StopCondition& stop) const {
  if (const Operators* ready = delaunay_ready_.load(std::memory_order_acquire)) return ready;
  // One caller builds; the others wait for it, each checking its own stop condition.
  std::unique_lock<std::timed_mutex> lock(delaunay_build_, std::defer_lock);
  while (!lock.try_lock_for(std::chrono::milliseconds(10))) {
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn("the heat method, waiting for the intrinsic Delaunay operators", s);
    }
  }
  if (const Operators* ready = delaunay_ready_.load(std::memory_order_acquire)) return ready;
  const MeshData& data = mesh_data();
  const int nv = data.num_vertices();
  const IntrinsicTriangulation idt = IntrinsicDelaunay(data.mesh, data.topology);
  if (absl::Status s = stop.Check(); !s.ok()) {
    return StoppedIn("the heat method, after the intrinsic Delaunay flips", s);
  }
  auto ops = std::make_unique<Operators>();
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(12 * idt.faces.size());
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(nv);
  ops->faces.reserve(idt.faces.size());
  for (size_t f = 0; f < idt.faces.size(); ++f) {
    const std::array<double, 3>& l = idt.lengths[f];
    const std::array<Eigen::Vector3d, 3> p = LayoutTriangle(l[0], l[1], l[2]);
    const double face_area = 0.5 * p[1].x() * p[2].y();  // base on the x axis
    if (!(face_area > 0)) continue;
    FaceBasis b;
    for (int c = 0; c < 3; ++c) b.v[c] = idt.faces[f][c];
    b.grad = HatGradients(p[0], p[1], p[2]);
    b.area = face_area;
    ops->faces.push_back(b);
    for (int c = 0; c < 3; ++c) {
      // The angle at corner c is opposite the edge (c+1, c+2), of length l[(c+1) % 3].
      const int i = b.v[(c + 1) % 3], j = b.v[(c + 2) % 3];
      mass[b.v[c]] += face_area / 3;
      if (i == j) continue;
      const double w = 0.5 * OppositeCotangent(l[(c + 1) % 3], l[c], l[(c + 2) % 3]);
      triplets.emplace_back(i, j, -w);
      triplets.emplace_back(j, i, -w);
      triplets.emplace_back(i, i, w);
      triplets.emplace_back(j, j, w);
    }
  }
  SparseMatrix L(nv, nv);
  L.setFromTriplets(triplets.begin(), triplets.end());
  const double mass_floor = 1e-12 * area_ / nv;
  for (int v = 0; v < nv; ++v) mass[v] = mass[v] > 0 ? mass[v] : mass_floor;
  if (absl::Status s = Factor(L, mass, stop, ops.get()); !s.ok()) return s;
  delaunay_ = std::move(ops);
  delaunay_ready_.store(delaunay_.get(), std::memory_order_release);
  return delaunay_.get();
}

size_t HeatDistanceSolver::Operators::MemoryBytes() const {
  return heat->MemoryBytes() + poisson->MemoryBytes() +
         (heat_dirichlet ? heat_dirichlet->MemoryBytes() : 0) + faces.size() * sizeof(FaceBasis);
}

size_t HeatDistanceSolver::MemoryBytes() const {
  const Operators* built = delaunay_ready_.load(std::memory_order_acquire);
  const size_t delaunay = built != nullptr ? built->MemoryBytes() : 0;
  return sizeof(*this) + plain_.MemoryBytes() + delaunay +
         interior_vertices_.size() * sizeof(VertexId) + interior_row_.size() * sizeof(int) +
         neighbor_length_.size() * sizeof(double) +
         massless_vertices_.size() * sizeof(VertexId);
}

long HeatDistanceSolver::delaunay_sources() const { return delaunay_sources_.load(); }

absl::StatusOr<Eigen::MatrixXd> HeatDistanceSolver::ComputeDistances(
    absl::Span<const VertexId> sources, const StopCondition& stop) const {
  const int nv = mesh_data().num_vertices();
  Eigen::MatrixXd out(nv, static_cast<int>(sources.size()));
  for (size_t start = 0; start < sources.size(); start += options_.heat_batch) {
    const size_t count = std::min<size_t>(options_.heat_batch, sources.size() - start);
    absl::StatusOr<Eigen::MatrixXd> batch = SolveBatch(
        sources.subspan(start, count), stop,
        absl::StrCat(start, " of ", sources.size(), " sources done"));
    if (!batch.ok()) return batch.status();
    out.middleCols(start, count) = *batch;
  }
  return out;
}

absl::StatusOr<Eigen::MatrixXd> HeatDistanceSolver::SolveBatch(
    absl::Span<const VertexId> sources, const StopCondition& stop,
    absl::string_view progress) const {
  auto stopped = [&](const char* step) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s : StoppedIn(absl::StrCat("the heat method ", step, ", ", progress), s);
  };
  if (absl::Status s = stopped("before a batch"); !s.ok()) return s;
  const MeshData& data = mesh_data();
  const int nv = data.num_vertices();
  const int k = static_cast<int>(sources.size());
  // A massless source (touching only degenerate faces) emits heat from its nearest neighbour
  // with area instead; the edge length is added back below.
  std::vector<VertexId> emitter(sources.begin(), sources.end());
  std::vector<double> emitter_offset(k, 0.0);
  if (!massless_vertices_.empty()) {
    const MeshTopology& t = data.topology;
    for (int j = 0; j < k; ++j) {
      if (data.vertex_areas[sources[j]] > 0) continue;
      double best = std::numeric_limits<double>::infinity();
      for (int32_t e = t.offsets[sources[j]]; e < t.offsets[sources[j] + 1]; ++e) {
        if (data.vertex_areas[t.neighbors[e]] > 0 && neighbor_length_[e] < best) {
          best = neighbor_length_[e];
          emitter[j] = t.neighbors[e];
          emitter_offset[j] = best;
        }
      }
    }
  }
  Eigen::MatrixXd phi;
  std::vector<uint8_t> negative;
  if (absl::Status s = HeatSolve(plain_, emitter, stop, progress, &phi,
                                  has_negative_weights_ ? &negative : nullptr); !s.ok()) {
    return s;
  }
  // Sources whose heat flow broke the maximum principle: again on the intrinsic Delaunay
  // triangulation (see heat_method.h).
  std::vector<VertexId> redo;
  std::vector<int> redo_column;
  for (int j = 0; j < static_cast<int>(negative.size()); ++j) {
      if (negative[j]) {
        redo.push_back(emitter[j]);
        redo_column.push_back(j);
      }
  }
  if (!redo.empty()) {
    absl::StatusOr<const Operators*> built = DelaunayOperators(stop);
    if (!built.ok()) return built.status();
    const Operators* ops = *built;  // never replaced once built
    Eigen::MatrixXd again;
    if (absl::Status s = HeatSolve(*ops, redo, stop, progress, &again, nullptr); !s.ok()) {
      return s;
    }
    for (size_t r = 0; r < redo.size(); ++r) phi.col(redo_column[r]) = again.col(r);
    delaunay_sources_ += static_cast<long>(redo.size());
  }

  const auto& component = data.topology.component;
  const double inf = std::numeric_limits<double>::infinity();
  for (int j = 0; j < k; ++j) {
    const double offset = phi(emitter[j], j) - emitter_offset[j];
    const int source_component = component[sources[j]];
    for (int v = 0; v < nv; ++v) {
      phi(v, j) = component[v] != source_component ? inf : std::max(0.0, phi(v, j) - offset);
    }
    phi(sources[j], j) = 0.0;
    if (!massless_vertices_.empty()) {
      // Bellman-Ford sweeps restricted to the massless vertices, which usually touch a
      // vertex with area directly.
      const MeshTopology& t = data.topology;
      for (VertexId v : massless_vertices_) {
        if (v != sources[j] && component[v] == source_component) phi(v, j) = inf;
      }
      for (int sweep = 0; sweep < 8; ++sweep) {
        bool changed = false;
        for (VertexId v : massless_vertices_) {
          for (int32_t e = t.offsets[v]; e < t.offsets[v + 1]; ++e) {
            const double candidate = phi(t.neighbors[e], j) + neighbor_length_[e];
            if (candidate < phi(v, j)) {
              phi(v, j) = candidate;
              changed = true;
            }
          }
        }
        if (!changed) break;
      }
    }
  }
  return phi;
}

absl::Status HeatDistanceSolver::HeatSolve(const Operators& ops,
                                           absl::Span<const VertexId> emitters,
                                           const StopCondition& stop, absl::string_view progress,
                                           Eigen::MatrixXd* phi,
                                           std::vector<uint8_t>* negative) const {
  auto stopped = [&](const char* step) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s : StoppedIn(absl::StrCat("the heat method ", step, ", ", progress), s);
  };
  const int nv = mesh_data().num_vertices();
  const int k = static_cast<int>(emitters.size());
  // Buffers kept between queries: a batch of 32 sources on a 10k-vertex mesh needs ~10 MB of
  // temporaries, and fresh allocations of that size cost more in page faults than the solves
  // themselves. Pooled, not per thread (core/util/workspace_pool.h).
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  struct Workspace {
    Eigen::MatrixXd rhs, u, divergence, phi, rhs_interior, u_interior;
    RowMajor u_rows, divergence_rows;
    Eigen::ArrayXd gx, gy, gz, scale;
  };
  static auto* const pool = new WorkspacePool<Workspace>();  // never destroyed: leases may
                                                             // outlive static destruction
  WorkspacePool<Workspace>::Lease lease = pool->Acquire();
  if (sizeof(double) * 6 * static_cast<size_t>(nv) * k > kMaxKeptWorkspaceBytes) lease.Discard();
  Workspace& w = *lease;
  w.rhs.setZero(nv, k);
  for (int j = 0; j < k; ++j) w.rhs(emitters[j], j) = 1.0;

  // 1. Heat flow (with boundary: the mean of the Neumann and Dirichlet solutions, the latter
  // zero on the boundary; a source on the boundary emits nothing under Dirichlet).
  ops.heat->Solve(w.rhs, &w.u);
  if (absl::Status s = stopped("after the heat flow solve"); !s.ok()) return s;
  if (ops.heat_dirichlet != nullptr) {
    const int ni = static_cast<int>(interior_vertices_.size());
    w.rhs_interior.resize(ni, k);
    for (int i = 0; i < ni; ++i) w.rhs_interior.row(i) = w.rhs.row(interior_vertices_[i]);
    ops.heat_dirichlet->Solve(w.rhs_interior, &w.u_interior);
    if (absl::Status s = stopped("after the Dirichlet heat flow solve"); !s.ok()) return s;
    w.u *= 0.5;
    for (int i = 0; i < ni; ++i) w.u.row(interior_vertices_[i]) += 0.5 * w.u_interior.row(i);
  }
  if (negative != nullptr) {
    negative->assign(k, 0);
    for (int j = 0; j < k; ++j) (*negative)[j] = (w.u.col(j).array() < 0).any();
  }
  // 2 + 3. Per face: X = -grad u / |grad u|, accumulated straight into the integrated
  // divergence sum_f area_f * grad phi_i . X_f at its three vertices. Row-major so that the k
  // values of one vertex are contiguous.
  w.u_rows = w.u;
  w.divergence_rows.setZero(nv, k);
  w.gx.resize(k);
  w.gy.resize(k);
  w.gz.resize(k);
  w.scale.resize(k);
  for (size_t f = 0; f < ops.faces.size(); ++f) {
    if (f % kFacesPerCheck == kFacesPerCheck - 1) {
      if (absl::Status s = stopped("in the gradient pass"); !s.ok()) return s;
    }
    const FaceBasis& b = ops.faces[f];
    const auto u0 = w.u_rows.row(b.v[0]).array(), u1 = w.u_rows.row(b.v[1]).array(),
               u2 = w.u_rows.row(b.v[2]).array();
    w.gx = u0 * b.grad(0, 0) + u1 * b.grad(0, 1) + u2 * b.grad(0, 2);
    w.gy = u0 * b.grad(1, 0) + u1 * b.grad(1, 1) + u2 * b.grad(1, 2);
    w.gz = u0 * b.grad(2, 0) + u1 * b.grad(2, 1) + u2 * b.grad(2, 2);
    w.scale = (w.gx.square() + w.gy.square() + w.gz.square()).sqrt();
    // -area / |grad u|, or 0 where the gradient vanished (or underflowed).
    w.scale = (w.scale > 0 && w.scale < std::numeric_limits<double>::infinity())
                  .select(-b.area / w.scale, 0.0);
    for (int c = 0; c < 3; ++c) {
      w.divergence_rows.row(b.v[c]).array() +=
          w.scale * (w.gx * b.grad(0, c) + w.gy * b.grad(1, c) + w.gz * b.grad(2, c));
    }
  }
  w.divergence = w.divergence_rows;
  if (absl::Status s = stopped("before the Poisson solve"); !s.ok()) return s;
  ops.poisson->Solve(w.divergence, &w.phi);
  if (absl::Status s = stopped("after the Poisson solve"); !s.ok()) return s;
  *phi = w.phi;  // a copy: the workspace stays with the thread
  return absl::OkStatus();
}

}  // namespace fuzzygeo
