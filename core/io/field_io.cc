#include "core/io/field_io.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/util/file_util.h"

namespace fuzzygeo {
namespace {

template <typename T>
void AppendRaw(std::string* out, const T& value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace

absl::StatusOr<FieldFormat> FieldFormatFromPath(absl::string_view path) {
  const size_t dot = path.find_last_of('.');
  const std::string ext =
      dot == absl::string_view::npos ? "" : absl::AsciiStrToLower(path.substr(dot + 1));
  if (ext == "csv") return FieldFormat::kCsv;
  if (ext == "npy") return FieldFormat::kNpy;
  if (ext == "ply") return FieldFormat::kPly;
  return absl::InvalidArgumentError(absl::StrCat(
      "cannot tell the field format of '", path, "': expected a .csv, .npy or .ply file"));
}

Eigen::Matrix<uint8_t, 3, 1> ColorMap(double t) {
  // Viridis sampled at 8 points.
  static constexpr double kStops[8][3] = {
      {68, 1, 84},    {70, 50, 127},  {54, 92, 141},  {39, 127, 142},
      {31, 161, 135}, {74, 194, 109}, {159, 218, 58}, {253, 231, 37}};
  Eigen::Matrix<uint8_t, 3, 1> rgb;
  if (!std::isfinite(t)) {
    rgb << 128, 128, 128;
    return rgb;
  }
  t = std::clamp(t, 0.0, 1.0) * 7.0;
  const int i = std::min(6, static_cast<int>(t));
  const double w = t - i;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = static_cast<uint8_t>(std::lround((1 - w) * kStops[i][c] + w * kStops[i + 1][c]));
  }
  return rgb;
}

Eigen::Matrix<uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor> ColorizeField(
    const Eigen::Ref<const Eigen::VectorXd>& field) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int v = 0; v < field.size(); ++v) {
    if (std::isfinite(field[v])) {
      lo = std::min(lo, field[v]);
      hi = std::max(hi, field[v]);
    }
  }
  const double span = hi > lo ? hi - lo : 1.0;
  Eigen::Matrix<uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor> colors(field.size(), 3);
  for (int v = 0; v < field.size(); ++v) {
    colors.row(v) = ColorMap(std::isfinite(field[v]) ? (field[v] - lo) / span : NAN).transpose();
  }
  return colors;
}

std::string EncodeFieldsCsv(const Eigen::MatrixXd& fields,
                            const std::vector<std::string>& column_names) {
  std::string out;
  if (!column_names.empty()) absl::StrAppend(&out, absl::StrJoin(column_names, ","), "\n");
  out.reserve(out.size() + static_cast<size_t>(fields.size()) * 20);
  for (int r = 0; r < fields.rows(); ++r) {
    for (int c = 0; c < fields.cols(); ++c) {
      const double x = fields(r, c);
      if (c) out.push_back(',');
      if (std::isinf(x)) {
        out.append(x > 0 ? "inf" : "-inf");
      } else {
        absl::StrAppendFormat(&out, "%.17g", x);
      }
    }
    out.push_back('\n');
  }
  return out;
}

std::string EncodeFieldsNpy(const Eigen::MatrixXd& fields) {
  std::string header = absl::StrFormat("{'descr': '<f8', 'fortran_order': False, 'shape': (%d, %d), }",
                                       fields.rows(), fields.cols());
  // Magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of
  // 64 and ended by a newline.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string out("\x93NUMPY\x01\x00", 8);
  AppendRaw(&out, static_cast<uint16_t>(header.size()));
  out += header;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = fields;
  out.append(reinterpret_cast<const char*>(row_major.data()), row_major.size() * sizeof(double));
  return out;
}

absl::StatusOr<Eigen::MatrixXd> DecodeFieldsNpy(absl::string_view bytes) {
  if (bytes.size() < 10 || bytes.substr(0, 6) != absl::string_view("\x93NUMPY", 6)) {
    return absl::InvalidArgumentError("not a .npy file (bad magic)");
  }
  uint16_t header_len = 0;
  std::memcpy(&header_len, bytes.data() + 8, 2);
  if (bytes.size() < 10u + header_len) return absl::InvalidArgumentError("truncated .npy header");
  const absl::string_view header = bytes.substr(10, header_len);
  if (header.find("'<f8'") == absl::string_view::npos) {
    return absl::InvalidArgumentError(".npy data is not little-endian float64");
  }
  const bool fortran = header.find("'fortran_order': True") != absl::string_view::npos;
  const size_t open = header.find("'shape': (");
  const size_t close = header.find(')', open);
  if (open == absl::string_view::npos || close == absl::string_view::npos) {
    return absl::InvalidArgumentError(".npy header has no shape");
  }
  std::vector<absl::string_view> dims = absl::StrSplit(
      header.substr(open + 10, close - open - 10), ',', absl::SkipWhitespace());
  int64_t rows = 0, cols = 1;
  if (dims.empty() || dims.size() > 2 ||
      !absl::SimpleAtoi(absl::StripAsciiWhitespace(dims[0]), &rows) ||
      (dims.size() == 2 && !absl::SimpleAtoi(absl::StripAsciiWhitespace(dims[1]), &cols))) {
    return absl::InvalidArgumentError(".npy shape is not 1-D or 2-D");
  }
  const size_t need = static_cast<size_t>(rows * cols) * sizeof(double);
  if (bytes.size() != 10u + header_len + need) {
    return absl::InvalidArgumentError(".npy data size does not match its shape");
  }
  const double* data = reinterpret_cast<const double*>(bytes.data() + 10 + header_len);
  Eigen::MatrixXd out(rows, cols);
  if (fortran) {
    std::memcpy(out.data(), data, need);
  } else {
    out = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                         Eigen::RowMajor>>(data, rows, cols);
  }
  return out;
}

std::string EncodeFieldPly(const Mesh& mesh, const Eigen::Ref<const Eigen::VectorXd>& field,
                           const Eigen::Matrix<uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor>&
                               colors_in) {
  const auto colors = colors_in.rows() == mesh.num_vertices() ? colors_in : ColorizeField(field);
  std::string out = absl::StrCat(
      "ply\nformat binary_little_endian 1.0\ncomment written by fuzzygeo\nelement vertex ",
      mesh.num_vertices(),
      "\nproperty float x\nproperty float y\nproperty float z\nproperty double value\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face ",
      mesh.num_faces(), "\nproperty list uchar int vertex_indices\nend_header\n");
  out.reserve(out.size() + static_cast<size_t>(mesh.num_vertices()) * 23 +
              static_cast<size_t>(mesh.num_faces()) * 13);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) AppendRaw(&out, static_cast<float>(mesh.vertices(v, c)));
    AppendRaw(&out, field[v]);
    for (int c = 0; c < 3; ++c) AppendRaw(&out, colors(v, c));
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    AppendRaw(&out, static_cast<uint8_t>(3));
    for (int c = 0; c < 3; ++c) AppendRaw(&out, static_cast<int32_t>(mesh.faces(f, c)));
  }
  return out;
}

absl::Status WriteFields(const std::string& path, const Eigen::MatrixXd& fields,
                         const std::vector<std::string>& column_names, const Mesh* mesh) {
  absl::StatusOr<FieldFormat> format = FieldFormatFromPath(path);
  if (!format.ok()) return format.status();
  switch (*format) {
    case FieldFormat::kCsv: return WriteFileAtomically(path, EncodeFieldsCsv(fields, column_names));
    case FieldFormat::kNpy: return WriteFileAtomically(path, EncodeFieldsNpy(fields));
    case FieldFormat::kPly:
      if (mesh == nullptr) {
        return absl::InvalidArgumentError("writing a .ply field needs the mesh geometry");
      }
      if (fields.cols() != 1) {
        return absl::InvalidArgumentError(absl::StrCat(
            "a .ply file holds one field, but ", fields.cols(),
            " were computed: use .csv or .npy for several sources"));
      }
      if (fields.rows() != mesh->num_vertices()) {
        return absl::InvalidArgumentError(absl::StrCat("the field has ", fields.rows(),
                                                       " values but the mesh has ",
                                                       mesh->num_vertices(), " vertices"));
      }
      return WriteFileAtomically(path, EncodeFieldPly(*mesh, fields.col(0)));
  }
  return absl::InvalidArgumentError("unknown field format");
}

}  // namespace fuzzygeo
