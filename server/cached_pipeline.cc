#include "server/cached_pipeline.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/geodesic/distance_solver.h"
#include "core/mesh/mesh_hash.h"
#include "core/util/thread_cpu_time.h"

namespace fuzzygeo::server {
namespace {

// A slot's work is nearly done when its kind's history says it ends within
// kNearlyDoneSeconds.
std::function<bool()> NearlyDone(const absl::StatusOr<ComputeGate::Slot>& slot) {
  return [&slot] {
    const double left = slot->ExpectedRemainingSeconds();
    return left >= 0 && left <= kNearlyDoneSeconds;
  };
}

// OK when the slot's work could end before the deadline of some request waiting for it.
absl::Status StartsInTime(absl::string_view kind, const ComputeGate::Slot& slot,
                          const StopCondition& stop) {
  const double expected = slot.PredictedRemainingSeconds();
  if (expected <= 0) return absl::OkStatus();
  const auto finish = std::chrono::steady_clock::now() +
                      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(kStartCountedShare * expected));
  if (absl::Status s = stop.CheckAhead(finish); !s.ok()) {
    return StoppedIn(absl::StrFormat("the %s's start, about %.2f s of work expected", kind,
                                     expected),
                     s);
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckMeshId(const std::string& id, absl::string_view field) {
  if (!IsMeshId(id)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " = '", id.substr(0, 80), "' is not a mesh id (64 lower-case hex digits)"));
  }
  return absl::OkStatus();
}

CachedPipeline::CachedPipeline(MeshStore* store, DerivedCache* cache, int compute_threads,
                               int heavy_nice)
    : store_(store), cache_(cache), gate_(compute_threads, heavy_nice) {
  // A heat solver grows when a request first needs its intrinsic-Delaunay operators.
  cache_->SetMeasure(std::string(kSolver), [](const void* v) {
    return static_cast<int64_t>(static_cast<const DistanceSolver*>(v)->MemoryBytes());
  });
}

absl::StatusOr<std::shared_ptr<const MeshData>> CachedPipeline::LoadMesh(
    const std::string& id, const StopCondition& stop) {
  if (absl::Status s = CheckMeshId(id, "mesh_id"); !s.ok()) return s;
  // Coherence across replicas: with a shared store the mesh may have been deleted through
  // another replica; then its derived data must not answer. While the store is unreachable
  // (no delete can commit then), cached meshes are served as they are.
  if (absl::StatusOr<bool> stored = store_->Contains(id); stored.ok() && !*stored) {
    Forget(id);
    return absl::NotFoundError(absl::StrCat("no mesh with id ", id));
  }
  return cache_->GetOrCompute<MeshData>(
      "mesh", id + "|mesh",
      std::function<DerivedCache::Computed<MeshData>(DerivedCache::Flight&)>(
          [&](DerivedCache::Flight& flight) -> DerivedCache::Computed<MeshData> {
            absl::StatusOr<ComputeGate::Slot> slot =
                gate_.Acquire(flight.stop(), Work{"mesh", 1}, &stop);
            if (!slot.ok()) return slot.status();
            flight.set_nearly_done(NearlyDone(slot));
            absl::StatusOr<StoredMesh> stored = store_->Get(id);
            if (!stored.ok()) return stored.status();
            absl::StatusOr<std::shared_ptr<const MeshData>> data =
                PrepareMesh(std::move(stored->mesh), flight.stop());
            if (!data.ok()) return data.status();
            if ((*data)->id != id) {
              return absl::DataLossError(
                  absl::StrCat("stored mesh ", id, " hashes to ", (*data)->id));
            }
            // Read from the store after any delete that did not reach this flight: the mesh
            // exists again (re-uploaded, perhaps through another replica).
            cache_->Revive(id + "|", &flight);
            slot->MarkCompleted();
            return std::make_pair(*data, static_cast<int64_t>((*data)->MemoryBytes()));
          }),
      stop);
}

void CachedPipeline::SeedMesh(const std::shared_ptr<const MeshData>& mesh) {
  cache_->Revive(mesh->id + "|");
  (void)cache_->GetOrCompute<MeshData>("mesh", mesh->id + "|mesh", [&] {
    return DerivedCache::Computed<MeshData>(
        std::make_pair(mesh, static_cast<int64_t>(mesh->MemoryBytes())));
  });
}

int64_t CachedPipeline::Forget(const std::string& mesh_id) {
  return cache_->EraseKeysWithPrefix(mesh_id + "|");
}

absl::StatusOr<std::shared_ptr<const void>> CachedPipeline::GetOrCompute(
    absl::string_view kind, const std::string& key, const MeshData& mesh, double units,
    Compute compute, const StopCondition& stop) {
  return cache_->GetOrCompute<void>(
      std::string(kind), key,
      std::function<DerivedCache::Computed<void>(DerivedCache::Flight&)>(
          [&](DerivedCache::Flight& flight) -> DerivedCache::Computed<void> {
            // Waits while any request still wants the value; admitted against the deadline of
            // the one that started it.
            absl::StatusOr<ComputeGate::Slot> slot =
                gate_.Acquire(flight.stop(), Work{std::string(kind), units}, &stop);
            if (!slot.ok()) return slot.status();
            flight.set_nearly_done(NearlyDone(slot));
            const auto start = std::chrono::steady_clock::now();
            absl::Status in_time = StartsInTime(kind, *slot, flight.stop());
            Computed c = in_time.ok() ? compute(flight.stop()) : Computed(in_time);
            if (c.ok()) {
              slot->MarkCompleted();
            } else if (IsStopStatus(c.status())) {
              spdlog::info("{} of mesh {}: stopped after {:.0f} ms in its slot: {}", std::string(kind),
                           mesh.id.substr(0, 12),
                           std::chrono::duration<double, std::milli>(
                               std::chrono::steady_clock::now() - start)
                               .count(),
                           std::string(c.status().message()));
            }
            return c;
          }),
      stop);
}

CheapLane::CheapLane(ComputeGate* gate, const StopCondition& request, Work work)
    : gate_(gate), request_(request), work_(std::move(work)), cpu_start_(ThreadCpuSeconds()),
      stop_(request) {
  stop_.set_checkpoint([this] { return Checkpoint(); });
}

absl::Status CheapLane::Checkpoint() {
  if (slot_.held() || ThreadCpuSeconds() - cpu_start_ < kCheapLaneCpuSeconds) {
    return absl::OkStatus();
  }
  absl::StatusOr<ComputeGate::Slot> slot = gate_->Acquire(request_, work_);
  if (!slot.ok()) return slot.status();
  slot_ = *std::move(slot);
  return absl::OkStatus();
}

}  // namespace fuzzygeo::server
