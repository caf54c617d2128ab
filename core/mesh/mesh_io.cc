#include "core/mesh/mesh_io.h"

#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/mesh/read_obj.h"
#include "core/mesh/read_off.h"
#include "core/mesh/read_ply.h"
#include "core/mesh/read_stl.h"
#include "core/util/file_util.h"

namespace fuzzygeo {

absl::StatusOr<MeshFormat> ParseMeshFormat(absl::string_view name) {
  std::string n = absl::AsciiStrToLower(name);
  if (!n.empty() && n[0] == '.') n.erase(0, 1);
  if (n == "off") return MeshFormat::kOff;
  if (n == "obj") return MeshFormat::kObj;
  if (n == "ply") return MeshFormat::kPly;
  if (n == "stl") return MeshFormat::kStl;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown mesh format '", name, "': expected one of off, obj, ply, stl"));
}

absl::StatusOr<MeshFormat> MeshFormatFromPath(absl::string_view path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == absl::string_view::npos || (slash != absl::string_view::npos && dot < slash)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot tell the mesh format of '", path,
                     "': it has no extension (expected .off, .obj, .ply or .stl)"));
  }
  return ParseMeshFormat(path.substr(dot + 1));
}

absl::string_view MeshFormatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::kOff: return "off";
    case MeshFormat::kObj: return "obj";
    case MeshFormat::kPly: return "ply";
    case MeshFormat::kStl: return "stl";
  }
  return "?";
}

absl::StatusOr<Mesh> ReadMeshFromBytes(absl::string_view bytes, MeshFormat format,
                                       const MeshReadLimits& limits) {
  switch (format) {
    case MeshFormat::kOff: return ReadOff(bytes, limits);
    case MeshFormat::kObj: return ReadObj(bytes, limits);
    case MeshFormat::kPly: return ReadPly(bytes, limits);
    case MeshFormat::kStl: return ReadStl(bytes, limits);
  }
  return absl::InvalidArgumentError("unknown mesh format");
}

absl::StatusOr<Mesh> ReadMeshFromFile(const std::string& path) {
  absl::StatusOr<MeshFormat> format = MeshFormatFromPath(path);
  if (!format.ok()) return format.status();
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  absl::StatusOr<Mesh> mesh = ReadMeshFromBytes(*bytes, *format);
  if (!mesh.ok()) {
    return absl::Status(mesh.status().code(),
                        absl::StrCat(path, ": ", mesh.status().message()));
  }
  return mesh;
}

std::string EncodeMeshOff(const Mesh& mesh) {
  std::string out = absl::StrCat("OFF\n", mesh.num_vertices(), " ", mesh.num_faces(), " 0\n");
  out.reserve(out.size() + 60 * static_cast<size_t>(mesh.num_vertices()) +
              24 * static_cast<size_t>(mesh.num_faces()));
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    absl::StrAppendFormat(&out, "%.17g %.17g %.17g\n", mesh.vertices(v, 0), mesh.vertices(v, 1),
                          mesh.vertices(v, 2));
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    absl::StrAppend(&out, "3 ", mesh.faces(f, 0), " ", mesh.faces(f, 1), " ", mesh.faces(f, 2),
                    "\n");
  }
  return out;
}

std::string EncodeMeshPly(const Mesh& mesh) {
  std::string out = absl::StrCat(
      "ply\nformat ascii 1.0\ncomment written by fuzzygeo\nelement vertex ", mesh.num_vertices(),
      "\nproperty double x\nproperty double y\nproperty double z\nelement face ",
      mesh.num_faces(), "\nproperty list uchar int vertex_indices\nend_header\n");
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    absl::StrAppendFormat(&out, "%.17g %.17g %.17g\n", mesh.vertices(v, 0), mesh.vertices(v, 1),
                          mesh.vertices(v, 2));
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    absl::StrAppend(&out, "3 ", mesh.faces(f, 0), " ", mesh.faces(f, 1), " ", mesh.faces(f, 2),
                    "\n");
  }
  return out;
}

absl::Status WriteMeshFile(const Mesh& mesh, const std::string& path) {
  absl::StatusOr<MeshFormat> format = MeshFormatFromPath(path);
  if (!format.ok()) return format.status();
  switch (*format) {
    case MeshFormat::kOff: return WriteFileAtomically(path, EncodeMeshOff(mesh));
    case MeshFormat::kPly: return WriteFileAtomically(path, EncodeMeshPly(mesh));
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("writing ", MeshFormatName(*format), " is not supported (use .off or .ply)"));
  }
}

}  // namespace fuzzygeo
