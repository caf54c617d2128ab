#include "core/mesh/mesh_io.h"

// OpenMesh wants MeshIO.hh before the mesh type.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <cstring>
#include <iostream>
#include <limits>
#include <mutex>
#include <sstream>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "core/mesh/mesh_scan.h"
#include "core/util/file_util.h"

namespace fuzzygeo {
namespace {

struct DoubleTraits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
};
using OmPolyMesh = OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits>;

// Importer that keeps vertices in OpenMesh's kernel but records every face exactly as the
// reader declares it, instead of inserting it into the half-edge structure. OpenMesh would
// silently drop (or re-wire with new vertices) faces on non-manifold edges; we want every
// face, in order, with the original vertex ids. Per-face attributes are ignored.
// At most `max_corners` face corners are kept (what the scan counted): a reader out of step
// with the data must not grow them without bound.
class RecordingImporter : public OpenMesh::IO::ImporterT<OmPolyMesh> {
 public:
  RecordingImporter(OmPolyMesh& mesh, long max_corners)
      : ImporterT<OmPolyMesh>(mesh), max_corners_(max_corners) {}

  OpenMesh::FaceHandle add_face(const VHandles& indices) override {
    if (static_cast<long>(face_vertices_.size() + indices.size()) > max_corners_) {
      too_many_corners_ = true;
      return OpenMesh::FaceHandle();
    }
    const int face = static_cast<int>(face_sizes_.size());
    face_sizes_.push_back(static_cast<int32_t>(indices.size()));
    for (const auto& vh : indices) face_vertices_.push_back(vh.idx());
    return OpenMesh::FaceHandle(face);
  }
  OpenMesh::FaceHandle add_face(OpenMesh::HalfedgeHandle) override {
    unsupported_ = true;
    return OpenMesh::FaceHandle();
  }
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(OpenMesh::FaceHandle, OpenMesh::VertexHandle,
                          const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(OpenMesh::FaceHandle, int) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(OpenMesh::FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::FaceHandle, const OpenMesh::Vec4f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  size_t n_faces() const override { return face_sizes_.size(); }
  void reserve(unsigned int nv, unsigned int, unsigned int) override {
    // Counts are validated by ScanMeshBytes before any read; faces are not kept in the kernel.
    ImporterT<OmPolyMesh>::reserve(nv, 0, 0);
  }

  const std::vector<int32_t>& face_sizes() const { return face_sizes_; }
  const std::vector<int32_t>& face_vertices() const { return face_vertices_; }
  bool unsupported() const { return unsupported_; }
  bool too_many_corners() const { return too_many_corners_; }

 private:
  const long max_corners_;
  bool too_many_corners_ = false;
  std::vector<int32_t> face_sizes_;
  std::vector<int32_t> face_vertices_;
  bool unsupported_ = false;
};

// OpenMesh's reader modules keep per-read state in singletons and log through a global
// stream: one read at a time, with the log captured for the error message.
std::mutex& OpenMeshMutex() {
  static std::mutex mu;
  return mu;
}

std::string FirstLines(const std::string& log, int max_lines) {
  std::vector<absl::string_view> lines =
      absl::StrSplit(log, '\n', absl::SkipWhitespace());
  std::string out;
  for (int i = 0; i < static_cast<int>(lines.size()) && i < max_lines; ++i) {
    absl::StrAppend(&out, i ? "; " : "", absl::StripAsciiWhitespace(lines[i]));
  }
  return out;
}

// Where the reader's faces first differ from the scan's, e.g. "face 3 is 0 1 2 in the data,
// 1 2 3 as read" (only called when the digests differ).
std::string FirstFaceDifference(absl::string_view bytes, MeshFormat format,
                                const std::vector<int32_t>& sizes,
                                const std::vector<int32_t>& ids) {
  std::vector<long> listed;
  if (!ScanMeshBytes(bytes, format, &listed).ok()) return "the data no longer scans";
  auto text = [](auto begin, auto end) {
    std::string out;
    for (auto it = begin; it != end && out.size() < 60; ++it) {
      absl::StrAppend(&out, out.empty() ? "" : " ", *it);
    }
    return out;
  };
  size_t at = 0, k = 0;
  for (size_t f = 0; at < listed.size(); ++f) {
    const long n = listed[at];
    const auto data = listed.begin() + static_cast<long>(at) + 1;
    const bool same = f < sizes.size() && sizes[f] == n &&
                      std::equal(data, data + n, ids.begin() + static_cast<long>(k));
    if (!same) {
      return absl::StrCat("face ", f, " is ", text(data, data + n), " in the data, ",
                          f < sizes.size() ? text(ids.begin() + static_cast<long>(k),
                                                  ids.begin() + static_cast<long>(k) + sizes[f])
                                           : std::string("missing"),
                          " as read");
    }
    at += static_cast<size_t>(n) + 1;
    k += static_cast<size_t>(sizes[f]);
  }
  return "the reader returned extra faces";
}

}  // namespace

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
  const std::string fmt = absl::AsciiStrToUpper(MeshFormatName(format));
  if (absl::StripAsciiWhitespace(bytes).empty()) {
    return absl::InvalidArgumentError(absl::StrCat("empty ", fmt, " data: nothing to parse"));
  }
  absl::StatusOr<DeclaredMesh> declared = ScanMeshBytes(bytes, format, nullptr, limits);
  if (!declared.ok()) {
    if (absl::IsResourceExhausted(declared.status())) return declared.status();  // a limit
    return absl::InvalidArgumentError(absl::StrCat(fmt, " data: ", declared.status().message()));
  }
  // STL's vertices are its corners merged by position (counted by the scan, like the reader).
  const bool merges_vertices = format == MeshFormat::kStl;
  if (declared->vertices > limits.max_vertices) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "the ", fmt, " data ", merges_vertices ? "has " : "declares ", declared->vertices,
        merges_vertices ? " distinct" : "", " vertices, more than the limit of ",
        limits.max_vertices));
  }
  // Fan triangulation makes n - 2 triangles of an n-gon.
  const long declared_triangles = declared->corners - 2 * declared->faces;
  if (declared_triangles > limits.max_faces) {
    return absl::ResourceExhaustedError(absl::StrCat("the ", fmt, " data has ",
                                                     declared_triangles, " triangle faces, more ",
                                                     "than the limit of ", limits.max_faces));
  }
  OpenMesh::IO::Options options;
  if (format == MeshFormat::kStl && declared->binary) options += OpenMesh::IO::Options::Binary;

  OmPolyMesh om;
  RecordingImporter importer(om, declared->corners);
  std::string log;
  bool ok = false;
  {
    std::lock_guard<std::mutex> lock(OpenMeshMutex());
    // One capture stream for the process, connected once: OpenMesh's mostream::connect
    // allocates a target wrapper that disconnect does not free, so connecting per read leaked.
    static std::ostringstream* const captured = [] {
      auto* stream = new std::ostringstream;
      for (OpenMesh::mostream* s : {&omerr(), &omlog(), &omout()}) {
        // OpenMesh logs to the standard streams by default; a server must not spam stderr.
        s->disconnect(std::cerr);
        s->disconnect(std::clog);
        s->disconnect(std::cout);
      }
      omerr().connect(*stream);
      omlog().connect(*stream);
      return stream;
    }();
    captured->str("");
    captured->clear();
    std::istringstream in{declared->reader_input.empty() ? std::string(bytes)
                                                         : std::move(declared->reader_input)};
    try {
      ok = OpenMesh::IO::IOManager().read(in, std::string(MeshFormatName(format)), importer,
                                          options);
    } catch (const std::exception& e) {
      ok = false;
      *captured << "exception: " << e.what() << "\n";
    }
    omerr() << std::flush;
    omlog() << std::flush;
    log = captured->str();
  }
  const std::string reader_says =
      log.empty() ? std::string() : absl::StrCat(" (reader: ", FirstLines(log, 3), ")");
  if (!ok) {
    return absl::InvalidArgumentError(
        absl::StrCat("could not parse the data as ", fmt, reader_says));
  }
  if (importer.unsupported()) {
    return absl::InvalidArgumentError(absl::StrCat("unsupported ", fmt, " variant"));
  }
  if (importer.too_many_corners()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the ", fmt, " reader returned more face corners than the data's ", declared->corners,
        ": it misreads this data", reader_says));
  }

  Mesh mesh;
  const int nv = static_cast<int>(om.n_vertices());
  mesh.vertices.resize(nv, 3);
  for (int v = 0; v < nv; ++v) {
    const auto& p = om.point(OpenMesh::VertexHandle(v));
    mesh.vertices.row(v) << p[0], p[1], p[2];
  }
  const auto& sizes = importer.face_sizes();
  const auto& ids = importer.face_vertices();
  const long read_faces = static_cast<long>(sizes.size());
  if (read_faces != declared->faces) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the ", fmt, " data declares ", declared->faces, " faces but the reader returned ",
        read_faces, ": ", declared->faces - read_faces, " faces would have been lost",
        reader_says));
  }
  if (nv != declared->vertices) {
    return absl::InvalidArgumentError(absl::StrCat("the ", fmt, " data ",
                                                   merges_vertices ? "has " : "declares ",
                                                   declared->vertices,
                                                   " vertices but the reader returned ", nv,
                                                   reader_says));
  }
  if (declared->has_digests) {
    MeshDigest points;
    for (int v = 0; v < nv; ++v) {
      const auto& p = om.point(OpenMesh::VertexHandle(v));  // doubles from the reader's floats
      points.Point(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2]));
    }
    if (points.value() != declared->point_digest) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the ", fmt, " reader returned other vertex coordinates than the data lists: an "
          "unsupported variant of the format", reader_says));
    }
    // The same vertices in the same order: keep the double precision the data was written in
    // (the readers store floats, which would move coordinates by up to 6e-8 relative).
    if (declared->coordinates.size() == 3 * static_cast<size_t>(nv)) {
      for (int v = 0; v < nv; ++v) {
        for (int c = 0; c < 3; ++c) mesh.vertices(v, c) = declared->coordinates[3 * v + c];
      }
    }
    MeshDigest digest;
    for (size_t f = 0, k = 0; f < sizes.size(); k += sizes[f], ++f) {
      digest.Face(sizes[f]);
      for (int j = 0; j < sizes[f]; ++j) digest.Vertex(ids[k + j]);
    }
    if (digest.value() != declared->face_digest) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the ", fmt, " reader returned other faces than the data lists (",
          FirstFaceDifference(bytes, format, sizes, ids),
          "): an unsupported variant of the format", reader_says));
    }
  }
  long triangles = 0;
  for (size_t f = 0, k = 0; f < sizes.size(); k += sizes[f], ++f) {
    if (sizes[f] < 3) {
      return absl::InvalidArgumentError(absl::StrCat("face ", f, " has ", sizes[f],
                                                     " vertices; a face needs at least 3"));
    }
    for (int j = 0; j < sizes[f]; ++j) {
      const int32_t v = ids[k + j];
      if (v < 0 || v >= nv) {
        return absl::InvalidArgumentError(absl::StrCat(
            "face ", f, " refers to vertex ", v, ", which is out of range: the data has ", nv,
            " vertices (valid ids 0..", nv - 1, ")"));
      }
    }
    triangles += sizes[f] - 2;
  }
  if (triangles > std::numeric_limits<int32_t>::max()) {
    return absl::InvalidArgumentError("too many faces for 32-bit face indices");
  }
  mesh.faces.resize(triangles, 3);
  int row = 0;
  for (size_t f = 0, k = 0; f < sizes.size(); k += sizes[f], ++f) {
    for (int j = 1; j + 1 < sizes[f]; ++j) {
      mesh.faces.row(row++) << ids[k], ids[k + j], ids[k + j + 1];
    }
  }
  if (mesh.num_vertices() == 0) {
    return absl::InvalidArgumentError(absl::StrCat("the ", fmt, " data has no vertices",
                                                   reader_says));
  }
  if (mesh.num_faces() == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the ", fmt, " data has ", nv, " vertices but no faces (a point cloud is not a mesh)",
        reader_says));
  }
  if (absl::Status s = ValidateMesh(mesh); !s.ok()) return s;
  return mesh;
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
