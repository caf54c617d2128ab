// The per-format readers (core/mesh/read_*.h) on their own: thread safety, precision, STL's
// vertex merging, and the variants each refuses (those OpenMesh's readers, which read every
// upload before these, misread: refusing them keeps every earlier refusal a refusal).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "core/mesh/read_obj.h"
#include "core/mesh/read_off.h"
#include "core/mesh/read_ply.h"
#include "core/mesh/read_stl.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

template <typename T>
void Append(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

std::string EncodeObj(const Mesh& m) {
  std::string obj;
  for (int v = 0; v < m.num_vertices(); ++v) {
    absl::StrAppendFormat(&obj, "v %.17g %.17g %.17g\n", m.vertices(v, 0), m.vertices(v, 1),
                          m.vertices(v, 2));
  }
  for (int f = 0; f < m.num_faces(); ++f) {
    absl::StrAppend(&obj, "f ", m.faces(f, 0) + 1, " ", m.faces(f, 1) + 1, " ", m.faces(f, 2) + 1,
                    "\n");
  }
  return obj;
}

std::string EncodeBinaryPly(const Mesh& m) {
  std::string ply =
      absl::StrCat("ply\nformat binary_little_endian 1.0\nelement vertex ", m.num_vertices(),
                   "\nproperty float x\nproperty float y\n"
                   "property float z\nelement face ",
                   m.num_faces(), "\nproperty list uchar int vertex_indices\nend_header\n");
  for (int v = 0; v < m.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) Append(&ply, static_cast<float>(m.vertices(v, c)));
  }
  for (int f = 0; f < m.num_faces(); ++f) {
    ply.push_back(3);
    for (int c = 0; c < 3; ++c) Append(&ply, m.faces(f, c));
  }
  return ply;
}

std::string EncodeAsciiStl(const Mesh& m) {
  std::string stl = "solid s\n";
  for (int f = 0; f < m.num_faces(); ++f) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int c = 0; c < 3; ++c) {
      const int v = m.faces(f, c);
      absl::StrAppendFormat(&stl, "vertex %.9g %.9g %.9g\n", m.vertices(v, 0), m.vertices(v, 1),
                            m.vertices(v, 2));
    }
    stl += "endloop\nendfacet\n";
  }
  return stl + "endsolid s\n";
}

// Binary STL of facets given as 9 floats each.
std::string BinaryStl(const std::vector<std::array<float, 9>>& facets) {
  std::string stl(80, ' ');
  Append(&stl, static_cast<uint32_t>(facets.size()));
  for (const auto& f : facets) {
    for (int k = 0; k < 3; ++k) Append(&stl, 0.0f);  // normal
    for (float x : f) Append(&stl, x);
    stl.append(2, '\0');
  }
  return stl;
}

std::string ErrorOf(absl::string_view bytes, MeshFormat format) {
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(bytes, format);
  EXPECT_FALSE(m.ok()) << "expected an error for:\n" << bytes;
  if (m.ok()) return "";
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument) << m.status();
  return std::string(m.status().message());
}

constexpr char kFourVertices[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";

// The old global mutex is gone: eight threads reading the same inputs at once, each in its own
// order, get exactly the meshes one thread gets.
TEST(MeshReadersTest, ConcurrentReadsGiveTheSameMeshes) {
  Mesh noisy = MakeIcosphere(3, 2.5);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 1e-3);
  for (int v = 0; v < noisy.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) noisy.vertices(v, c) += noise(rng);
  }
  const Mesh torus = MakeTorus(2, 0.6, 24, 12);
  std::vector<std::pair<MeshFormat, std::string>> inputs;
  for (const Mesh* m : {static_cast<const Mesh*>(&noisy), &torus}) {
    inputs.push_back({MeshFormat::kOff, EncodeMeshOff(*m)});
    inputs.push_back({MeshFormat::kPly, EncodeMeshPly(*m)});
    inputs.push_back({MeshFormat::kPly, EncodeBinaryPly(*m)});
    inputs.push_back({MeshFormat::kObj, EncodeObj(*m)});
    inputs.push_back({MeshFormat::kStl, EncodeAsciiStl(*m)});
  }
  std::vector<std::string> expected;
  for (const auto& [format, bytes] : inputs) {
    absl::StatusOr<Mesh> m = ReadMeshFromBytes(bytes, format);
    ASSERT_TRUE(m.ok()) << m.status();
    expected.push_back(MeshContentHash(*m));
  }
  // The per-format entry points are what ReadMeshFromBytes dispatches to.
  EXPECT_EQ(MeshContentHash(*ReadOff(inputs[0].second)), expected[0]);
  EXPECT_EQ(MeshContentHash(*ReadPly(inputs[1].second)), expected[1]);
  EXPECT_EQ(MeshContentHash(*ReadObj(inputs[3].second)), expected[3]);
  EXPECT_EQ(MeshContentHash(*ReadStl(inputs[4].second)), expected[4]);
  // The text formats keep the doubles written; binary PLY and STL hold floats.
  EXPECT_EQ(expected[0], MeshContentHash(noisy));
  EXPECT_NE(expected[2], expected[0]);

  constexpr int kThreads = 8, kRounds = 4;
  std::vector<std::vector<std::string>> got(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      std::vector<size_t> order(inputs.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::mt19937 shuffle(static_cast<unsigned>(t));
      got[t].assign(inputs.size(), "");
      for (int round = 0; round < kRounds; ++round) {
        std::shuffle(order.begin(), order.end(), shuffle);
        for (size_t i : order) {
          absl::StatusOr<Mesh> m = ReadMeshFromBytes(inputs[i].second, inputs[i].first);
          const std::string id = m.ok() ? MeshContentHash(*m) : m.status().ToString();
          if (round == 0) got[t][i] = id;
          if (got[t][i] != id) got[t][i] = "differs between rounds";
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(got[t], expected) << "thread " << t;
}

TEST(MeshReadersTest, StlIsSinglePrecisionAndTextFormatsDouble) {
  const std::string stl =
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0.1 0.2 0.3\nvertex 1 0 0\n"
      "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
  absl::StatusOr<Mesh> m = ReadStl(stl);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->vertices(0, 0), static_cast<double>(0.1f));
  EXPECT_EQ(m->vertices(0, 2), static_cast<double>(0.3f));
  EXPECT_NE(m->vertices(0, 0), 0.1);
  absl::StatusOr<Mesh> off = ReadOff("OFF\n3 1 0\n0.1 0.2 0.3\n1 0 0\n0 1 0\n3 0 1 2\n");
  ASSERT_TRUE(off.ok()) << off.status();
  EXPECT_EQ(off->vertices(0, 0), 0.1);
  EXPECT_EQ(off->vertices(0, 2), 0.3);
}

TEST(MeshReadersTest, IntegersBeyond64BitsAreNoIntegers) {
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 ";
  EXPECT_THAT(ErrorOf(head + "9223372036854775807\n", MeshFormat::kOff),
              HasSubstr("line 6: face 0 refers to vertex 9223372036854775807, which is out of "
                        "range"));
  EXPECT_THAT(ErrorOf(head + "9223372036854775808\n", MeshFormat::kOff),
              HasSubstr("line 6: face 0: vertex index '9223372036854775808' is not an integer"));
  EXPECT_THAT(ErrorOf(head + "-9223372036854775808\n", MeshFormat::kOff),
              HasSubstr("refers to vertex -9223372036854775808"));
  EXPECT_THAT(ErrorOf(head + "-9223372036854775809\n", MeshFormat::kOff),
              HasSubstr("is not an integer"));
  EXPECT_THAT(ErrorOf(std::string(kFourVertices) + "f 1 2 +-3\n", MeshFormat::kObj),
              HasSubstr("line 5: face 0: vertex reference '+-3' is not a valid OBJ index"));
  EXPECT_TRUE(ReadOff(head + "+2\n").ok());
}

TEST(MeshReadersTest, StlMergesCornersAtOnePositionAndWithinFltMinOfZero) {
  // -0 and +0, and values within FLT_MIN of 0, are one position; the vertex keeps the first
  // corner's coordinates.
  const float tiny = FLT_MIN / 4;  // subnormal
  absl::StatusOr<Mesh> m = ReadStl(BinaryStl({{-0.0f, 0, 0, 1, 0, 0, 0, 1, 0},
                                              {tiny, 0, 0, 0, 1, 0, 0, 0, 1},
                                              {1, 0, 0, 0, 1, 0, 0, 0, 1}}));
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_vertices(), 4);
  EXPECT_EQ(m->faces.row(1), Eigen::RowVector3i(0, 2, 3).cast<int32_t>());
  EXPECT_TRUE(std::signbit(m->vertices(0, 0)));
  // Distinct floats merge only when equal: nextafter(1) is its own vertex.
  absl::StatusOr<Mesh> near =
      ReadStl(BinaryStl({{1, 0, 0, std::nextafter(1.0f, 2.0f), 0, 0, 0, 1, 0}}));
  ASSERT_TRUE(near.ok()) << near.status();
  EXPECT_EQ(near->num_vertices(), 3);
}

TEST(MeshReadersTest, StlRefusesDegenerateAndAmbiguousFacets) {
  EXPECT_THAT(ErrorOf(BinaryStl({{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0, 0, 0, 0, 0, 1, 0}}),
                      MeshFormat::kStl),
              HasSubstr("byte 134: facet 1 has two corners at the same position: a "
                        "degenerate facet"));
  EXPECT_THAT(ErrorOf("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                      "vertex -0 0 0\nendloop\nendfacet\nendsolid t\n",
                      MeshFormat::kStl),
              HasSubstr("line 8: facet 0 has two corners at the same position"));
  // Near 0, FLT_MIN per coordinate is no equivalence: 1e-38 and -1e-38 are both within FLT_MIN
  // of 0 but 2e-38 apart; 1e-35 and the next float are apart but within FLT_MIN.
  EXPECT_THAT(
      ErrorOf(BinaryStl({{1e-38f, 0, 0, 1, 0, 0, 0, 1, 0}, {-1e-38f, 0, 0, 1, 1, 0, 0, 1, 0}}),
              MeshFormat::kStl),
      HasSubstr("cannot be merged unambiguously"));
  EXPECT_THAT(ErrorOf(BinaryStl({{1e-35f, 0, 0, 1, 0, 0, 0, 1, 0},
                                 {std::nextafter(1e-35f, 1.0f), 0, 0, 1, 1, 0, 0, 1, 0}}),
                      MeshFormat::kStl),
              HasSubstr("byte 134: facet 1 corner 0"));
  // Small but unambiguous coordinates read.
  absl::StatusOr<Mesh> small =
      ReadStl(BinaryStl({{1e-35f, 0, 0, 1, 0, 0, 0, 1, 0}, {1e-35f, 0, 0, 0, 1, 0, 0, 0, 1}}));
  ASSERT_TRUE(small.ok()) << small.status();
  EXPECT_EQ(small->num_vertices(), 4);
}

TEST(MeshReadersTest, ObjRefusesWhatOpenMeshMisread) {
  const std::string v = kFourVertices;
  EXPECT_THAT(ErrorOf(v + "f 1 2 3\nf 1 2 2 4\n", MeshFormat::kObj),
              HasSubstr("line 6: face 1 lists vertex 2 twice"));
  // A 20-gon takes the sorted path.
  std::string big;
  for (int i = 0; i < 20; ++i)
    absl::StrAppend(&big, "v ", std::cos(i * 0.3), " ", std::sin(i * 0.3), " 0\n");
  big += "f";
  for (int i = 1; i <= 20; ++i) absl::StrAppend(&big, " ", i == 20 ? 7 : i);
  EXPECT_THAT(ErrorOf(big + "\n", MeshFormat::kObj), HasSubstr("face 0 lists vertex 7 twice"));
  EXPECT_THAT(ErrorOf(v + "f 1 2 3 # 4\n", MeshFormat::kObj),
              HasSubstr("line 5: face 0: the comment after its corners holds '4', which reads "
                        "as another corner"));
  EXPECT_THAT(ErrorOf(v + "f 1 2 3 # see a/b\n", MeshFormat::kObj), HasSubstr("'a/b'"));
  EXPECT_THAT(ErrorOf(v + "vt 0.5\nf 1 2 3\n", MeshFormat::kObj),
              HasSubstr("line 5: texture coordinate line 'vt' needs two numbers"));
  EXPECT_THAT(ErrorOf(v + "vt 0.5 #0.5\nf 1 2 3\n", MeshFormat::kObj), HasSubstr("line 5"));
  EXPECT_THAT(ErrorOf(v + "vt 0.5 1e39\nf 1 2 3\n", MeshFormat::kObj), HasSubstr("line 5"));
  EXPECT_THAT(ErrorOf("v 0 0 0\n\fv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::kObj),
              HasSubstr("line 2: a 'v' line may not start with a form feed"));
  EXPECT_THAT(ErrorOf(v + "\vf 1 2 3\n", MeshFormat::kObj),
              HasSubstr("line 5: an 'f' line may not start with a form feed"));
  // What OpenMesh read right still reads: comments that name no other corner, a corner
  // repeated in a comment (it dropped repeats), texture coordinates with three values or a
  // comment after two, relative indices, corners with texture and normal indices.
  for (const std::string& obj :
       {v + "f 1 2 3 # a triangle\n", v + "f 1 2 3 # 1 2\n", v + "f 1 2 3#4\n",
        v + "vt 0.5 0.5 0\nvt 1 1 # uv\nf 1/1 2/2 3/1\n", v + "f -4 -3 -2\n",
        v + "vn 0 0 1\nf 1//1 2//1 3//1\n", v + "vt 0.5 2x\nf 1 2 3\n"}) {
    absl::StatusOr<Mesh> m = ReadObj(obj);
    ASSERT_TRUE(m.ok()) << obj << m.status();
    EXPECT_EQ(m->faces.row(0), Eigen::RowVector3i(0, 1, 2).cast<int32_t>()) << obj;
  }
}

const std::string kPlyVertices =
    "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
const std::string kPlyFaces = "element face 1\nproperty list uchar int vertex_indices\n";

std::string AsciiPly(const std::string& header, const std::string& body) {
  return "ply\nformat ascii 1.0\n" + header + "end_header\n" + body;
}

TEST(MeshReadersTest, PlyRefusesWhatOpenMeshMisread) {
  const std::string xyz = "0 0 0\n1 0 0\n0 1 0\n";
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "element face 1\nproperty list ushort int "
                                              "vertex_indices\n",
                               xyz + "3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("line 8: list 'vertex_indices' has the length type 'ushort'"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyFaces + kPlyVertices, "3 0 1 2\n" + xyz), MeshFormat::kPly),
              HasSubstr("line 3: the 'face' element must follow the 'vertex' element"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + kPlyFaces + kPlyFaces, xyz + "3 0 1 2\n3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("a second 'face' element"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "element face 1\nproperty int flags\n"
                                              "property list uchar int vertex_indices\n",
                               xyz + "7 3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("line 8: the face element's first property must be its vertex_indices"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "property float x\n" + kPlyFaces,
                               "0 0 0 0\n1 0 0 1\n0 1 0 0\n3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("line 3: the vertex element has more than one x"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "property list uchar float uv\n" + kPlyFaces,
                               "0 0 0 0\n1 0 0 2 0.5 0.5\n0 1 0 0\n3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("line 12: vertex 1: list 'uv' has 2 values"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "property double red\n" + kPlyFaces,
                               "0 0 0 1\n1 0 0 0.5\n0 1 0 1\n3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("line 12: vertex 1: colour 'red' = '0.5' is not an integer"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "property float nx\n" + kPlyFaces,
                               "0 0 0 1\n1 0 0 1e300\n0 1 0 1\n3 0 1 2\n"),
                      MeshFormat::kPly),
              HasSubstr("line 12: vertex 1: 'nx' = '1e300' is not a number in single"));
  EXPECT_THAT(ErrorOf(AsciiPly(kPlyVertices + "element face 2\nproperty list uchar float "
                                              "vertex_indices\n",
                               xyz + "3 0 1.0 2\n3 0 2 1\n"),
                      MeshFormat::kPly),
              HasSubstr("line 13: face 0: vertex index '1.0' is not written as an integer"));
  // Binary: integer coordinates, double colours, float indices, a property named like a type.
  auto binary = [&](const std::string& vertex_header, const std::string& record_tail) {
    std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n" + vertex_header +
                      kPlyFaces + "end_header\n";
    const float p[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    for (const auto& row : p) {
      for (float x : row) Append(&ply, x);
      ply += record_tail;
    }
    ply.push_back(3);
    for (int32_t i : {0, 1, 2}) Append(&ply, i);
    return ply;
  };
  const std::string float_xyz = "property float x\nproperty float y\nproperty float z\n";
  EXPECT_THAT(
      ErrorOf(binary(float_xyz + "property int nx\n", std::string(4, '\0')), MeshFormat::kPly),
      HasSubstr("line 7: binary PLY: 'nx' has the integer type 'int'"));
  EXPECT_THAT(
      ErrorOf(binary(float_xyz + "property double red\n", std::string(8, '\0')), MeshFormat::kPly),
      HasSubstr("line 7: binary PLY: colour 'red' has the type 'double'"));
  EXPECT_THAT(
      ErrorOf(binary(float_xyz + "property uchar float\n", std::string(1, '\0')), MeshFormat::kPly),
      HasSubstr("line 7: binary PLY: a property named like a type of another size"));
  // What OpenMesh read right still reads: integer colours in a double property, empty lists,
  // a property named like a type of the same size, colours and normals, other elements, any
  // list after the faces' indices in the last face.
  for (const std::string& ply :
       {AsciiPly(kPlyVertices + "property double red\n" + kPlyFaces,
                 "0 0 0 1\n1 0 0 0\n0 1 0 255\n3 0 1 2\n"),
        AsciiPly(kPlyVertices + "property list uchar float uv\n" + kPlyFaces,
                 "0 0 0 0\n1 0 0 0\n0 1 0 0\n3 0 1 2\n"),
        AsciiPly("element edge 1\nproperty int a\n" + kPlyVertices + kPlyFaces +
                     "property uchar red\nproperty list uchar int other\n",
                 "5\n" + xyz + "3 0 1 2 255 2 7 8\n"),
        binary(float_xyz + "property int float\n", std::string(4, '\0')),
        binary(float_xyz + "property double nx\nproperty uchar red\n", std::string(9, '\0'))}) {
    absl::StatusOr<Mesh> m = ReadPly(ply);
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_EQ(m->faces.row(0), Eigen::RowVector3i(0, 1, 2).cast<int32_t>());
    EXPECT_EQ(m->vertices(1, 0), 1.0);
  }
}

}  // namespace
}  // namespace fuzzygeo
