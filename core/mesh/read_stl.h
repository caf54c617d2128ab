// Reads STL meshes, binary (84 + 50 * facets bytes, little-endian floats) or ASCII ("solid",
// then "facet normal ..", "outer loop", three "vertex x y z" lines, "endloop", "endfacet").
// STL stores each facet's corners on their own: the reader merges corners at the same position
// into one vertex, numbered in order of first appearance.
#ifndef FUZZYGEO_CORE_MESH_READ_STL_H_
#define FUZZYGEO_CORE_MESH_READ_STL_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo {

// The mesh of STL data, in single precision (STL's own; ASCII decimals are rounded to the
// nearest float, as every STL reader stores them). Corners merge when their floats are equal,
// -0 and +0 being one position, as are all values within FLT_MIN of 0 (as OpenMesh's reader,
// which read every upload before this one, merged them); each vertex keeps the coordinates of
// the first corner that made it. A facet with two corners at one position (a degenerate facet)
// is refused, and so is data whose corners near 0 (below 2^-100 in some coordinate) OpenMesh's
// tolerance of FLT_MIN per coordinate would have merged otherwise. Errors and limits as
// ReadMeshFromBytes documents; max_vertices bounds the merged vertices. Thread-safe.
absl::StatusOr<Mesh> ReadStl(absl::string_view bytes, const MeshReadLimits& limits = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_READ_STL_H_
