// Mesh reading benchmark: ReadMeshFromBytes (our strict one-pass readers) on a large SHREC'07
// mesh and a generated ~400k-vertex mesh in every format, against two baselines run in the
// same process on the same bytes: splitting the text at whitespace and converting every token
// with strtod (what any text reader pays at least, without a single check), and OpenMesh's own
// reader (OpenMesh::IO::read_mesh into its default PolyMesh, which is not strict: see
// core/mesh/read_ply.h for what it misreads). Single-threaded, median of repeats.
//
//   mesh_read_bench [--quick]      (--quick: 3 repeats instead of 7)
#include <OpenMesh/Core/IO/MeshIO.hh>  // before the mesh type, as OpenMesh wants
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo::bench {
namespace {

struct Input {
  std::string mesh;
  MeshFormat format;
  bool binary = false;
  std::string bytes;
};

template <typename T>
void Append(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

std::string Obj(const Mesh& m) {
  std::string s;
  for (int v = 0; v < m.num_vertices(); ++v) {
    absl::StrAppendFormat(&s, "v %.17g %.17g %.17g\n", m.vertices(v, 0), m.vertices(v, 1),
                          m.vertices(v, 2));
  }
  for (int f = 0; f < m.num_faces(); ++f) {
    absl::StrAppend(&s, "f ", m.faces(f, 0) + 1, " ", m.faces(f, 1) + 1, " ", m.faces(f, 2) + 1,
                    "\n");
  }
  return s;
}

std::string BinaryPly(const Mesh& m) {
  std::string s = absl::StrCat("ply\nformat binary_little_endian 1.0\nelement vertex ",
                               m.num_vertices(),
                               "\nproperty double x\nproperty double y\nproperty double z\n"
                               "element face ",
                               m.num_faces(), "\nproperty list uchar int vertex_indices\nend_header\n");
  for (int v = 0; v < m.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) Append(&s, m.vertices(v, c));
  }
  for (int f = 0; f < m.num_faces(); ++f) {
    s.push_back(3);
    for (int c = 0; c < 3; ++c) Append(&s, m.faces(f, c));
  }
  return s;
}

std::string BinaryStl(const Mesh& m) {
  std::string s(80, ' ');
  Append(&s, static_cast<uint32_t>(m.num_faces()));
  for (int f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) Append(&s, 0.0f);
    for (int c = 0; c < 3; ++c) {
      for (int a = 0; a < 3; ++a) Append(&s, static_cast<float>(m.vertices(m.faces(f, c), a)));
    }
    s.append(2, '\0');
  }
  return s;
}

// The floor of a text reader: every whitespace-separated token converted with strtod.
double TokeniseWithStrtod(const std::string& bytes) {
  double sum = 0;
  const char* p = bytes.c_str();
  const char* end = p + bytes.size();
  char token[64];
  while (p < end) {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    const char* start = p;
    while (p < end && !std::isspace(static_cast<unsigned char>(*p))) ++p;
    const size_t n = std::min<size_t>(p - start, sizeof(token) - 1);
    if (n == 0) continue;
    std::memcpy(token, start, n);
    token[n] = '\0';
    sum += std::strtod(token, nullptr);
  }
  return sum;
}

using OmMesh = OpenMesh::PolyMesh_ArrayKernelT<>;

bool ReadWithOpenMesh(const Input& in, size_t* vertices) {
  OmMesh mesh;
  std::istringstream stream(in.bytes);
  OpenMesh::IO::Options options;
  if (in.binary) options += OpenMesh::IO::Options::Binary;
  const bool ok = OpenMesh::IO::read_mesh(mesh, stream,
                                          std::string(".") + std::string(MeshFormatName(in.format)),
                                          options);
  *vertices = mesh.n_vertices();
  return ok;
}

std::string Ms(double seconds) { return absl::StrFormat("%.1f", seconds * 1e3); }

}  // namespace

int Main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int repeats = quick ? 3 : 7;
  // OpenMesh logs to the standard streams.
  omlog().disable();
  omerr().disable();

  std::vector<Input> inputs;
  const std::string shrec = DataRoot() + "/shrec07/meshes/287.off";
  if (FileExists(shrec)) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(shrec);
    if (bytes.ok()) inputs.push_back({"SHREC'07 287 (1.7 MB)", MeshFormat::kOff, false, *bytes});
  } else {
    std::printf("note: %s not found, SHREC'07 row skipped\n", shrec.c_str());
  }
  const Mesh grid = MakeGrid(631, 631, 3.0, 3.0);  // 399,424 vertices, 796,322 triangles
  const std::string name = "grid 632 x 632 (399k vertices)";
  inputs.push_back({name, MeshFormat::kOff, false, EncodeMeshOff(grid)});
  inputs.push_back({name, MeshFormat::kObj, false, Obj(grid)});
  inputs.push_back({name, MeshFormat::kPly, true, BinaryPly(grid)});
  inputs.push_back({name, MeshFormat::kStl, true, BinaryStl(grid)});

  std::printf("## Reading a mesh from bytes (ms), single thread, median of %d\n\n", repeats);
  Table table({"mesh", "format", "MB", "ReadMeshFromBytes", "strtod tokens", "OpenMesh read_mesh",
               "ours / strtod", "ours / OpenMesh"});
  for (const Input& in : inputs) {
    absl::StatusOr<Mesh> check = ReadMeshFromBytes(in.bytes, in.format);
    size_t om_vertices = 0;
    if (!check.ok() || !ReadWithOpenMesh(in, &om_vertices) ||
        om_vertices != static_cast<size_t>(check->num_vertices())) {
      std::fprintf(stderr, "%s %s: %s, OpenMesh read %zu vertices\n", in.mesh.c_str(),
                   std::string(MeshFormatName(in.format)).c_str(),
                   check.ok() ? "ok" : check.status().ToString().c_str(), om_vertices);
      return 1;
    }
    const double ours = MedianSeconds([&] { (void)ReadMeshFromBytes(in.bytes, in.format); },
                                      repeats);
    double sink = 0;
    const double tokens =
        in.binary ? 0 : MedianSeconds([&] { sink += TokeniseWithStrtod(in.bytes); }, repeats);
    const double om = MedianSeconds(
        [&] {
          size_t n;
          ReadWithOpenMesh(in, &n);
        },
        repeats);
    table.AddRow({in.mesh, std::string(MeshFormatName(in.format)) + (in.binary ? " (binary)" : ""),
                  absl::StrFormat("%.1f", in.bytes.size() / 1e6), Ms(ours),
                  in.binary ? "" : Ms(tokens), Ms(om),
                  in.binary ? "" : absl::StrFormat("%.2fx", ours / tokens),
                  absl::StrFormat("%.2fx", ours / om)});
    if (sink == 12345.678) std::printf(" ");  // keeps the tokenising from being optimised away
  }
  table.Print();
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
