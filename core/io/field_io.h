// Per-vertex scalar fields (distances, fuzzy geodesics, HKS) written for people and tools:
//   .csv  one row per vertex, one column per field, optional header line of column names;
//         +inf (unreachable vertices) is written as "inf";
//   .npy  NumPy format 1.0, float64, C order, shape (#V, #fields);
//   .ply  binary little-endian PLY of the mesh with the first field as a vertex property
//         "value" (float64) and a colour map in red/green/blue, for viewers (f3d, MeshLab).
#ifndef FUZZYGEO_CORE_IO_FIELD_IO_H_
#define FUZZYGEO_CORE_IO_FIELD_IO_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo {

enum class FieldFormat { kCsv, kNpy, kPly };

absl::StatusOr<FieldFormat> FieldFormatFromPath(absl::string_view path);

// Colour for t in [0, 1] on a perceptually ordered map (viridis, 8 control points); values
// outside [0, 1] are clamped; non-finite t is mid grey.
Eigen::Matrix<uint8_t, 3, 1> ColorMap(double t);

// #V x 3 RGB colours of `field` mapped linearly from [lo, hi]; lo/hi default to the finite
// minimum and maximum of the field.
Eigen::Matrix<uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor> ColorizeField(
    const Eigen::Ref<const Eigen::VectorXd>& field);

std::string EncodeFieldsCsv(const Eigen::MatrixXd& fields,
                            const std::vector<std::string>& column_names);
std::string EncodeFieldsNpy(const Eigen::MatrixXd& fields);
// `colors` (#V x 3) overrides the colour map when non-empty.
std::string EncodeFieldPly(const Mesh& mesh, const Eigen::Ref<const Eigen::VectorXd>& field,
                           const Eigen::Matrix<uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor>&
                               colors = {});

// Writes fields (#V x k) in the format named by the path's extension, atomically. PLY needs the
// mesh and writes the first column only (InvalidArgument if k != 1 for .ply, or if the row
// count does not match the mesh).
absl::Status WriteFields(const std::string& path, const Eigen::MatrixXd& fields,
                         const std::vector<std::string>& column_names, const Mesh* mesh);

// Reads a .npy written by EncodeFieldsNpy (float64, 2-D, either order). For tests and tools.
absl::StatusOr<Eigen::MatrixXd> DecodeFieldsNpy(absl::string_view bytes);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IO_FIELD_IO_H_
