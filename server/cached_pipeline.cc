#include "server/cached_pipeline.h"

#include "absl/strings/str_cat.h"
#include "core/mesh/mesh_hash.h"

namespace fuzzygeo::server {

absl::Status CheckMeshId(const std::string& id, absl::string_view field) {
  if (!IsMeshId(id)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " = '", id.substr(0, 80), "' is not a mesh id (64 lower-case hex digits)"));
  }
  return absl::OkStatus();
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
      [&]() -> DerivedCache::Computed<MeshData> {
        absl::StatusOr<StoredMesh> stored = store_->Get(id);
        if (!stored.ok()) return stored.status();
        absl::StatusOr<std::shared_ptr<const MeshData>> data = PrepareMesh(std::move(stored->mesh));
        if (!data.ok()) return data.status();
        if ((*data)->id != id) {
          return absl::DataLossError(absl::StrCat("stored mesh ", id, " hashes to ", (*data)->id));
        }
        return std::make_pair(*data, static_cast<int64_t>((*data)->MemoryBytes()));
      },
      stop);
}

void CachedPipeline::SeedMesh(const std::shared_ptr<const MeshData>& mesh) {
  (void)cache_->GetOrCompute<MeshData>("mesh", mesh->id + "|mesh", [&] {
    return DerivedCache::Computed<MeshData>(
        std::make_pair(mesh, static_cast<int64_t>(mesh->MemoryBytes())));
  });
}

void CachedPipeline::Forget(const std::string& mesh_id) {
  cache_->EraseKeysWithPrefix(mesh_id + "|");
}

absl::StatusOr<std::shared_ptr<const void>> CachedPipeline::GetOrCompute(
    absl::string_view kind, const std::string& key, absl::FunctionRef<Computed()> compute,
    const StopCondition& stop) {
  return cache_->GetOrCompute<void>(
      std::string(kind), key,
      [&]() -> DerivedCache::Computed<void> {
        absl::StatusOr<ComputeGate::Slot> slot = gate_.Acquire(stop);
        if (!slot.ok()) return slot.status();
        return compute();
      },
      stop);
}

}  // namespace fuzzygeo::server
