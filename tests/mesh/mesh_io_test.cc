#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstring>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "core/mesh/mesh_topology.h"
#include "core/util/file_util.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(absl::string_view bytes, MeshFormat format) {
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(bytes, format);
  EXPECT_FALSE(m.ok()) << "expected an error for:\n" << bytes;
  if (m.ok()) return "";
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument) << m.status();
  return std::string(m.status().message());
}

constexpr char kTetraOff[] =
    "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

TEST(MeshIoTest, ParsesFormatNames) {
  EXPECT_EQ(*ParseMeshFormat(".OFF"), MeshFormat::kOff);
  EXPECT_EQ(*ParseMeshFormat("ply"), MeshFormat::kPly);
  EXPECT_EQ(*MeshFormatFromPath("/a/b.c/x.stl"), MeshFormat::kStl);
  EXPECT_THAT(std::string(ParseMeshFormat("vtk").status().message()), HasSubstr("'vtk'"));
  EXPECT_THAT(std::string(MeshFormatFromPath("/a.b/mesh").status().message()),
              HasSubstr("no extension"));
}

TEST(MeshIoTest, ReadsOff) {
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(kTetraOff, MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_vertices(), 4);
  EXPECT_EQ(m->num_faces(), 4);
  EXPECT_EQ(m->faces.row(0), Eigen::RowVector3i(0, 2, 1).cast<int32_t>());
  EXPECT_EQ(m->vertices(3, 2), 1.0);
}

// OBJ text of a mesh, coordinates with 17 significant digits (the library writes OFF and PLY).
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

// The readers store floats; the mesh keeps the doubles the data was written in. Far from the
// origin (a georeferenced scan, here 1e6 + 1/3) float precision alone would move vertices by
// up to 0.06.
TEST(MeshIoTest, KeepsDoublePrecisionInEveryTextFormat) {
  Mesh m = MakeIcosphere(1, 1.0 / 3.0);
  m.vertices.col(0).array() += 1e6;
  const std::string obj = EncodeObj(m);
  // Binary little-endian PLY with double properties.
  std::string ply = absl::StrCat("ply\nformat binary_little_endian 1.0\nelement vertex ",
                                 m.num_vertices(), "\nproperty double x\nproperty double y\n"
                                 "property double z\nelement face ", m.num_faces(),
                                 "\nproperty list uchar int vertex_indices\nend_header\n");
  for (int v = 0; v < m.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) ply.append(reinterpret_cast<const char*>(&m.vertices(v, c)), 8);
  }
  for (int f = 0; f < m.num_faces(); ++f) {
    ply.push_back(3);
    for (int c = 0; c < 3; ++c) ply.append(reinterpret_cast<const char*>(&m.faces(f, c)), 4);
  }
  const std::pair<MeshFormat, std::string> inputs[] = {{MeshFormat::kOff, EncodeMeshOff(m)},
                                                       {MeshFormat::kPly, EncodeMeshPly(m)},
                                                       {MeshFormat::kObj, obj},
                                                       {MeshFormat::kPly, ply}};
  for (const auto& [format, bytes] : inputs) {
    absl::StatusOr<Mesh> back = ReadMeshFromBytes(bytes, format);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ((back->vertices - m.vertices).cwiseAbs().maxCoeff(), 0.0) << MeshFormatName(format);
    EXPECT_EQ(back->faces, m.faces);
    EXPECT_EQ(MeshContentHash(*back), MeshContentHash(m)) << MeshFormatName(format);
  }
  // The float a reader would have stored is that far off: the test can fail.
  EXPECT_GT(std::abs(static_cast<double>(static_cast<float>(m.vertices(0, 0))) - m.vertices(0, 0)),
            1e-3);
}

// Limits are enforced while scanning, before the scan's own memory grows with the counts:
// RESOURCE_EXHAUSTED naming the count and the limit, for every format.
TEST(MeshIoTest, ReadLimitsRefuseEarlyInEveryFormat) {
  const Mesh m = MakeIcosphere(2);  // 162 vertices, 320 faces
  MeshReadLimits few_vertices;
  few_vertices.max_vertices = 100;
  MeshReadLimits few_faces;
  few_faces.max_faces = 200;
  const std::string obj = EncodeObj(m);
  const std::pair<MeshFormat, std::string> inputs[] = {
      {MeshFormat::kOff, EncodeMeshOff(m)}, {MeshFormat::kPly, EncodeMeshPly(m)},
      {MeshFormat::kObj, obj}};
  for (const auto& [format, bytes] : inputs) {
    absl::StatusOr<Mesh> v = ReadMeshFromBytes(bytes, format, few_vertices);
    EXPECT_TRUE(absl::IsResourceExhausted(v.status())) << v.status();
    EXPECT_THAT(v.status().message(), HasSubstr("vertices, more than the limit of 100"));
    absl::StatusOr<Mesh> f = ReadMeshFromBytes(bytes, format, few_faces);
    EXPECT_TRUE(absl::IsResourceExhausted(f.status())) << f.status();
    EXPECT_THAT(f.status().message(), HasSubstr("triangle faces, more than the limit of 200"));
    EXPECT_TRUE(ReadMeshFromBytes(bytes, format).ok());
  }
  // ASCII STL: 320 facets, 162 distinct corners.
  std::string stl = "solid s\n";
  for (int f = 0; f < m.num_faces(); ++f) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int c = 0; c < 3; ++c) {
      absl::StrAppendFormat(&stl, "vertex %.9g %.9g %.9g\n", m.vertices(m.faces(f, c), 0),
                            m.vertices(m.faces(f, c), 1), m.vertices(m.faces(f, c), 2));
    }
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid s\n";
  for (const MeshReadLimits& limits : {few_vertices, few_faces}) {
    absl::StatusOr<Mesh> refused = ReadMeshFromBytes(stl, MeshFormat::kStl, limits);
    EXPECT_TRUE(absl::IsResourceExhausted(refused.status())) << refused.status();
  }
  absl::StatusOr<Mesh> all = ReadMeshFromBytes(stl, MeshFormat::kStl);
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(all->num_vertices(), 162);
}

TEST(MeshIoTest, SameArraysAsOffAndPlyHaveTheSameId) {
  const Mesh m = MakeTorus(1.5, 0.5, 12, 8);
  absl::StatusOr<Mesh> off = ReadMeshFromBytes(EncodeMeshOff(m), MeshFormat::kOff);
  absl::StatusOr<Mesh> ply = ReadMeshFromBytes(EncodeMeshPly(m), MeshFormat::kPly);
  ASSERT_TRUE(off.ok() && ply.ok());
  EXPECT_EQ(MeshContentHash(*off), MeshContentHash(*ply));
  EXPECT_EQ(MeshContentHash(*off), MeshContentHash(m));
}

TEST(MeshIoTest, TriangulatesPolygons) {
  constexpr char kCubeQuads[] =
      "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
      "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(kCubeQuads, MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_faces(), 12);
  const MeshStats st = ComputeMeshStats(*m, BuildMeshTopology(*m));
  EXPECT_NEAR(st.surface_area, 6.0, 1e-12);
  EXPECT_EQ(st.genus, 0);
}

TEST(MeshIoTest, ReadsObjWithPolygonsAndSlashes) {
  constexpr char kObj[] =
      "# a square pyramid\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
      "f 1/1 4/4 3/3 2/2\nf 1/1 2/2 5/5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(kObj, MeshFormat::kObj);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_vertices(), 5);
  EXPECT_EQ(m->num_faces(), 6);
  EXPECT_EQ(ComputeMeshStats(*m, BuildMeshTopology(*m)).genus, 0);
}

TEST(MeshIoTest, ReadsAsciiAndBinaryStl) {
  const Mesh tet = *ReadMeshFromBytes(kTetraOff, MeshFormat::kOff);
  std::string ascii = "solid t\n";
  std::string binary(80, ' ');
  const uint32_t n = tet.num_faces();
  binary.append(reinterpret_cast<const char*>(&n), 4);
  for (int f = 0; f < tet.num_faces(); ++f) {
    ascii += " facet normal 0 0 0\n  outer loop\n";
    float normal[3] = {0, 0, 0};
    binary.append(reinterpret_cast<const char*>(normal), 12);
    for (int c = 0; c < 3; ++c) {
      const auto p = tet.vertices.row(tet.faces(f, c));
      ascii += "   vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
               std::to_string(p[2]) + "\n";
      float q[3] = {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
      binary.append(reinterpret_cast<const char*>(q), 12);
    }
    ascii += "  endloop\n endfacet\n";
    binary.append(2, '\0');
  }
  ascii += "endsolid t\n";
  for (const std::string* bytes : {&ascii, &binary}) {
    absl::StatusOr<Mesh> m = ReadMeshFromBytes(*bytes, MeshFormat::kStl);
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_EQ(m->num_faces(), 4);
    EXPECT_EQ(m->num_vertices(), 4) << "STL vertices are merged by position";
    const MeshStats st = ComputeMeshStats(*m, BuildMeshTopology(*m));
    EXPECT_EQ(st.genus, 0);
    EXPECT_NEAR(st.surface_area, 1.5 + std::sqrt(3.0) / 2, 1e-6);
  }
}

TEST(MeshIoTest, ReadsBinaryPly) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n";
  const float v[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  ply.append(reinterpret_cast<const char*>(v), sizeof(v));
  const int32_t f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (const auto& face : f) {
    ply.push_back(3);
    ply.append(reinterpret_cast<const char*>(face), 12);
  }
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(ply, MeshFormat::kPly);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_faces(), 4);
  EXPECT_EQ(m->faces(3, 2), 3);
}

TEST(MeshIoTest, KeepsFacesOnNonManifoldEdges) {
  // Three triangles on edge (0, 1): OpenMesh's kernel would drop or re-wire one of them.
  constexpr char kFin[] =
      "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n";
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(kFin, MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_vertices(), 5) << "no vertex may be duplicated (landmark ids)";
  EXPECT_EQ(m->num_faces(), 3);
  EXPECT_EQ(ComputeMeshStats(*m, BuildMeshTopology(*m)).num_nonmanifold_edges, 1);
}

TEST(MeshIoErrorsTest, EmptyData) {
  EXPECT_THAT(ErrorOf("", MeshFormat::kOff), HasSubstr("empty OFF data"));
  EXPECT_THAT(ErrorOf("  \n\t", MeshFormat::kPly), HasSubstr("empty PLY data"));
}

TEST(MeshIoErrorsTest, Garbage) {
  EXPECT_THAT(ErrorOf("this is not a mesh at all\n", MeshFormat::kOff),
              HasSubstr("OFF data: line 1: expected the OFF keyword"));
  EXPECT_THAT(ErrorOf("ply\nformat nonsense\n", MeshFormat::kPly),
              HasSubstr("line 2: expected 'format ascii|binary_little_endian|binary_big_endian"));
  EXPECT_THAT(ErrorOf("ply\nformat ascii 1.0\nelement vertex 0\n", MeshFormat::kPly),
              HasSubstr("not a PLY file"));
  EXPECT_THAT(ErrorOf("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n"
                      "0\n1\n2\n",
                      MeshFormat::kPly),
              HasSubstr("no 'y' property"));
  EXPECT_THAT(ErrorOf("solid x\n facet normal 0 0 1\n banana\n", MeshFormat::kStl),
              HasSubstr("line 3: unexpected 'banana'"));
  // Random bytes in every format: a clear error, quickly, and no huge allocation.
  std::string random(3000, '\0');
  for (size_t i = 0; i < random.size(); ++i) random[i] = static_cast<char>((i * 7919) % 251);
  for (MeshFormat f : {MeshFormat::kOff, MeshFormat::kObj, MeshFormat::kPly, MeshFormat::kStl}) {
    EXPECT_FALSE(ReadMeshFromBytes(random, f).ok()) << MeshFormatName(f);
  }
}

TEST(MeshIoErrorsTest, HeaderCountsLargerThanTheData) {
  EXPECT_THAT(ErrorOf("OFF\n1000000000 1 0\n0 0 0\n", MeshFormat::kOff),
              HasSubstr("declares 1000000000 vertices but the data has only"));
  EXPECT_THAT(ErrorOf("ply\nformat binary_little_endian 1.0\nelement vertex 99999999\n"
                      "property float x\nproperty float y\nproperty float z\nend_header\n",
                      MeshFormat::kPly),
              HasSubstr("declares 99999999 'vertex' records"));
}

TEST(MeshIoErrorsTest, NonFiniteCoordinates) {
  EXPECT_THAT(ErrorOf("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff),
              HasSubstr("line 4: vertex 1 has a non-finite coordinate (y = nan)"));
  EXPECT_THAT(ErrorOf("v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::kObj),
              HasSubstr("line 2: vertex 1 has a non-finite coordinate (y = inf)"));
  EXPECT_THAT(ErrorOf("OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff),
              HasSubstr("line 4: vertex 1: y coordinate 'zero' is not a number"));
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, std::numeric_limits<float>::infinity(), 0};
  ply.append(reinterpret_cast<const char*>(v), sizeof(v));
  const int32_t f[3] = {0, 1, 2};
  ply.push_back(3);
  ply.append(reinterpret_cast<const char*>(f), sizeof(f));
  EXPECT_THAT(ErrorOf(ply, MeshFormat::kPly),
              HasSubstr("vertex 2 has a non-finite coordinate (y = inf)"));
}

TEST(MeshIoErrorsTest, FaceIndexOutOfRange) {
  EXPECT_THAT(ErrorOf("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 7\n", MeshFormat::kOff),
              HasSubstr("line 7: face 1 refers to vertex 7, which is out of range: the data has "
                        "3 vertices (valid ids 0..2)"));
  EXPECT_THAT(ErrorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 9\n", MeshFormat::kObj),
              HasSubstr("line 5: face 1 refers to vertex 9, which is out of range: the data has "
                        "3 vertices (OBJ indices 1..3)"));
  EXPECT_THAT(ErrorOf("v 0 0 0\nf 1 -2 1\n", MeshFormat::kObj),
              HasSubstr("refers to vertex -2"));
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n";
  EXPECT_THAT(ErrorOf(ply, MeshFormat::kPly),
              HasSubstr("line 13: face 0 refers to vertex 5, which is out of range"));
}

TEST(MeshIoErrorsTest, MalformedFaces) {
  EXPECT_THAT(ErrorOf("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", MeshFormat::kOff),
              HasSubstr("line 6: face 0 has 2 vertices; a face needs at least 3"));
  EXPECT_THAT(ErrorOf("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", MeshFormat::kOff),
              HasSubstr("face 0 declares 4 vertices but lists 3"));
  EXPECT_THAT(ErrorOf("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                      "endloop\nendfacet\nendsolid\n",
                      MeshFormat::kStl),
              HasSubstr("line 7: facet 0 has 2 vertices"));
}

TEST(MeshIoErrorsTest, TruncatedData) {
  EXPECT_THAT(ErrorOf("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n",
                      MeshFormat::kOff),
              HasSubstr("declares 4 faces but the data ends after 2"));
  EXPECT_THAT(ErrorOf("OFF\n4 1 0\n0 0 0\n1 0 0\n", MeshFormat::kOff),
              HasSubstr("declares 4 vertices but the data has only 22 bytes"));
  EXPECT_THAT(ErrorOf("OFF\n4 1 0\n0 0 0\n1 0 0\n# a long comment that pads the data\n",
                      MeshFormat::kOff),
              HasSubstr("declares 4 vertices but the data ends after 2"));
  const std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n" + std::string(20, '\0');
  EXPECT_THAT(ErrorOf(ply, MeshFormat::kPly),
              HasSubstr("declares 3 vertex records but the data ends in vertex 1"));
}

TEST(MeshIoErrorsTest, PointCloudWithoutFaces) {
  EXPECT_THAT(ErrorOf("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", MeshFormat::kOff),
              HasSubstr("no faces"));
}

// ---- Regressions from fuzzing (tests/fuzz): the scan accepted these, and OpenMesh's token
// reader then read other faces than the data lists, or far more of them.

FaceMatrix Faces(std::initializer_list<std::array<int32_t, 3>> rows) {
  FaceMatrix f(static_cast<int>(rows.size()), 3);
  int r = 0;
  for (const auto& row : rows) f.row(r++) << row[0], row[1], row[2];
  return f;
}

TEST(MeshIoFuzzRegressionTest, OffCountsOnTheKeywordLine) {
  absl::StatusOr<Mesh> m =
      ReadMeshFromBytes("OFF 4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n",
                        MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->faces, Faces({{0, 1, 2}, {0, 1, 3}}));
}

TEST(MeshIoFuzzRegressionTest, OffCommentsAndPerFaceColours) {
  // Per-face colours follow the indices (in plain OFF too); comments may end any line.
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(
      "# header comment\nOFF\n4 2 0\n0 0 0 # a vertex\n1 0 0\n# a line of its own\n0 1 0\n"
      "0 0 1\n3 0 1 2 3\n3 0 1 3 255 0 0 # red\n",
      MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->faces, Faces({{0, 1, 2}, {0, 1, 3}}));
  absl::StatusOr<Mesh> colours = ReadMeshFromBytes(
      "COFF\n4 2 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n0 1 0 1 0 0 1\n0 0 1 1 0 0 1\n"
      "3 0 1 2 1 2 3\n3 0 1 3\n",
      MeshFormat::kOff);
  ASSERT_TRUE(colours.ok()) << colours.status();
  EXPECT_EQ(colours->faces, Faces({{0, 1, 2}, {0, 1, 3}}));
}

TEST(MeshIoFuzzRegressionTest, A159ByteOffDoesNotBecome25MillionTriangles) {
  // The fuzzer's input (tests/fuzz/regressions/mesh_off/coff_face_colour_blowup.off): a COFF
  // face colour "25255255" used to be read as the next face's vertex count.
  absl::StatusOr<std::string> bytes = ReadFileBytes(
      std::string(FUZZYGEO_SOURCE_DIR) + "/tests/fuzz/regressions/mesh_off/coff_face_colour_blowup.off");
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  ASSERT_LT(bytes->size(), 200u);
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(*bytes, MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_vertices(), 5);
  EXPECT_EQ(m->faces, Faces({{0, 1, 2}, {1, 3, 2}}));
}

TEST(MeshIoFuzzRegressionTest, NumbersTheReadersWouldStopInside) {
  EXPECT_THAT(ErrorOf("OFF\n3 1 0\n0x10 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff),
              HasSubstr("line 3: vertex 0: x coordinate '0x10' is not a plain decimal number"));
  EXPECT_THAT(ErrorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 +2 0x3\n", MeshFormat::kObj),
              HasSubstr("line 4: face 0: vertex reference '0x3' is not a valid OBJ index"));
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n"
      "0 0 0 1\n1 0 0 2.0\n0 1 0 3\n3 0 1 2\n";
  EXPECT_THAT(ErrorOf(ply, MeshFormat::kPly),
              HasSubstr("line 12: vertex 1: '2.0' is not a plain integer, as its property type "
                        "says"));
  // Finite in double precision, infinite in the single precision the readers store.
  EXPECT_THAT(ErrorOf("OFF\n3 1 0\n0 1e39 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::kOff),
              HasSubstr("line 3: vertex 0: y = 1e39 is beyond single precision"));
  // Plain decimals in every spelling still read.
  absl::StatusOr<Mesh> m = ReadMeshFromBytes(
      "OFF\n3 1 0\n+.5 -1. 2e-3\n1E+2 0 0\n0 1 0\n+3 0 +1 2\n", MeshFormat::kOff);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_FLOAT_EQ(static_cast<float>(m->vertices(0, 0)), 0.5f);
  EXPECT_FLOAT_EQ(static_cast<float>(m->vertices(1, 0)), 100.0f);
}

// Runs ReadMeshFromBytes on a thread of its own and gives up after `seconds`, so that a reader
// that loops for ever fails the test instead of hanging it (the thread is left behind).
std::optional<absl::StatusOr<Mesh>> ReadWithin(const std::string& bytes, MeshFormat format,
                                               int seconds) {
  auto done = std::make_shared<std::promise<absl::StatusOr<Mesh>>>();
  std::future<absl::StatusOr<Mesh>> result = done->get_future();
  std::thread([bytes, format, done] { done->set_value(ReadMeshFromBytes(bytes, format)); })
      .detach();
  if (result.wait_for(std::chrono::seconds(seconds)) != std::future_status::ready) {
    return std::nullopt;
  }
  return result.get();
}

TEST(MeshIoFuzzRegressionTest, PlyHeadersAreReadLineByLine) {
  // OpenMesh reads a PLY header as a token stream and loops for ever when no token is exactly
  // "end_header" (the fuzzer's input, tests/fuzz/regressions/mesh_ply/, ends it with
  // "end_header;"), and an "obj_info" or "comment" line is keywords to it. The scan reads the
  // header line by line and hands the reader a canonical copy.
  absl::StatusOr<std::string> fuzzed = ReadFileBytes(
      std::string(FUZZYGEO_SOURCE_DIR) +
      "/tests/fuzz/regressions/mesh_ply/end_header_with_semicolon.ply");
  ASSERT_TRUE(fuzzed.ok()) << fuzzed.status();
  ASSERT_THAT(*fuzzed, HasSubstr("end_header;\n"));
  std::optional<absl::StatusOr<Mesh>> m = ReadWithin(*fuzzed, MeshFormat::kPly, 20);
  ASSERT_TRUE(m.has_value()) << "the PLY read did not finish";
  ASSERT_FALSE(m->ok());
  EXPECT_EQ(m->status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(m->status().message(),
              HasSubstr("line 10: unknown PLY header keyword 'end_header;'"));

  const std::string vertices =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string faces = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  // "end_header" only inside a comment: the header runs on into the body.
  EXPECT_THAT(ErrorOf("ply\nformat ascii 1.0\ncomment end_header\n" + vertices + faces + body,
                      MeshFormat::kPly),
              HasSubstr("line 10: unknown PLY header keyword '0' (header lines are format, "
                        "element, property, comment, obj_info and a last 'end_header' line)"));
  EXPECT_THAT(ErrorOf("ply\nformat ascii 1.0\ncomment end_header\n" + vertices + faces,
                      MeshFormat::kPly),
              HasSubstr("have an 'end_header' line"));
  EXPECT_THAT(ErrorOf("ply\nformat ascii 1.0\n" + vertices + faces + "end_header x\n" + body,
                      MeshFormat::kPly),
              HasSubstr("line 9: expected 'end_header' alone on its line"));
  EXPECT_THAT(ErrorOf("ply 1\nformat ascii 1.0\n" + vertices + faces + "end_header\n" + body,
                      MeshFormat::kPly),
              HasSubstr("line 1: expected 'ply' alone on the first line"));
  // Comments and obj_info lines that hold header keywords, odd spacing, CRLF line ends and
  // another format version still read as the same triangle.
  const std::string odd =
      "ply\r\nformat   ascii 1.1\r\ncomment element vertex 100\r\nobj_info end_header\r\n"
      "element\tvertex 3\r\nproperty float  x\r\nproperty float y\r\nproperty float z\r\n"
      "comment property float w\r\n" + faces + "end_header\r\n" + body;
  std::optional<absl::StatusOr<Mesh>> read = ReadWithin(odd, MeshFormat::kPly, 20);
  ASSERT_TRUE(read.has_value()) << "the PLY read did not finish";
  ASSERT_TRUE(read->ok()) << read->status();
  EXPECT_EQ((*read)->num_vertices(), 3);
  EXPECT_EQ((*read)->faces, Faces({{0, 1, 2}}));
  EXPECT_DOUBLE_EQ((*read)->vertices(1, 0), 1.0);
}

TEST(MeshIoFuzzRegressionTest, StlCornersAreReadFromTheirOwnLines) {
  // The upload fuzzer's input (tests/fuzz/regressions/upload/, first byte = the format): an
  // ASCII STL facet with an "outer lo" line before "outer loop". OpenMesh took the three lines
  // after the first as the corners, so one corner came from "outer loop" and was uninitialised
  // memory: the same bytes read as a different mesh (and mesh id) each time.
  absl::StatusOr<std::string> bytes = ReadFileBytes(
      std::string(FUZZYGEO_SOURCE_DIR) +
      "/tests/fuzz/regressions/upload/stl_upload_not_idempotent.bin");
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  ASSERT_THAT(*bytes, HasSubstr("outer lo\n"));
  EXPECT_THAT(ErrorOf(bytes->substr(1), MeshFormat::kStl),
              HasSubstr("STL data: line 3: expected 'outer loop'"));

  const std::string facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                            "vertex 0 1 0\nendloop\nendfacet\n";
  // Blank lines and other spacing between the corners, -0 for 0 (one vertex): the reader reads
  // the canonical copy, and the scan's digests check its vertices and faces.
  const std::string odd =
      "solid t\n  facet normal 0 0 1\n\n   outer   loop\n\n vertex 0 0 0\n\n\tvertex 1 0 0\r\n"
      "vertex 0 1 0\n endloop\n endfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\n"
      "vertex -0 -0 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid t\n";
  for (int i = 0; i < 3; ++i) {
    absl::StatusOr<Mesh> m = ReadMeshFromBytes(odd, MeshFormat::kStl);
    ASSERT_TRUE(m.ok()) << m.status();
    ASSERT_EQ(m->num_vertices(), 4);
    EXPECT_EQ(m->faces, Faces({{0, 1, 2}, {1, 0, 3}}));
    EXPECT_EQ(m->vertices.row(0), Eigen::RowVector3d(0, 0, 0));
    EXPECT_EQ(m->vertices.row(3), Eigen::RowVector3d(1, 1, 0));
  }
  EXPECT_THAT(ErrorOf("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                      "vertex 0 1 0\nvertex 1 1 0\nendloop\nendfacet\nendsolid t\n",
                      MeshFormat::kStl),
              HasSubstr("line 7: facet 0 has more than 3 vertices"));
  EXPECT_THAT(ErrorOf("solid t\nfacet normal 0 0 1\nvertex 0 0 0\nouter loop\nvertex 1 0 0\n"
                      "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
                      MeshFormat::kStl),
              HasSubstr("line 4: 'outer loop' outside a facet or after a vertex"));
  ASSERT_TRUE(ReadMeshFromBytes("solid t\n" + facet + "endsolid t\n", MeshFormat::kStl).ok());
}

TEST(MeshIoFuzzRegressionTest, ObjMaterialLibrariesAreNotOpened) {
  // OpenMesh opened the file an "mtllib" line names, relative to the server's folder: a FIFO
  // (or /dev/zero, or /dev/stdin) hung the read and, with it, every other upload. The read
  // must finish without opening the FIFO; if it blocks, opening the FIFO for writing here
  // releases it, and the test fails instead of hanging.
  const std::string fifo = ::testing::TempDir() + "/fuzzygeo_mtllib_fifo";
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string obj = "mtllib " + fifo + "\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
  std::future<absl::StatusOr<Mesh>> read = std::async(std::launch::async, [&] {
    return ReadMeshFromBytes(obj, MeshFormat::kObj);
  });
  const bool finished = read.wait_for(std::chrono::seconds(20)) == std::future_status::ready;
  if (!finished) {
    const int fd = ::open(fifo.c_str(), O_WRONLY);  // unblocks the reader's open()
    if (fd >= 0) ::close(fd);
  }
  EXPECT_TRUE(finished) << "the OBJ reader opened the material library";
  absl::StatusOr<Mesh> m = read.get();
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->faces, Faces({{0, 1, 2}}));
  ::unlink(fifo.c_str());
}

TEST(MeshIoTest, FileRoundTripAndMissingFile) {
  const std::string path = ::testing::TempDir() + "/roundtrip.off";
  const Mesh m = MakeIcosphere(1);
  ASSERT_TRUE(WriteMeshFile(m, path).ok());
  absl::StatusOr<Mesh> back = ReadMeshFromFile(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->faces, m.faces);
  absl::StatusOr<Mesh> missing = ReadMeshFromFile(::testing::TempDir() + "/nope.off");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(missing.status().message()), HasSubstr("nope.off"));
}

TEST(MeshIoTest, ReadsEveryShrecMeshWithItsLandmarkCoordinates) {
  FUZZYGEO_REQUIRE_SHREC07();
  for (int id : {1, 81, 121, 181, 281, 381}) {
    const std::string dir = testing::Shrec07Dir();
    absl::StatusOr<Mesh> m = ReadMeshFromFile(dir + "/meshes/" + std::to_string(id) + ".off");
    ASSERT_TRUE(m.ok()) << m.status();
    const MeshStats st = ComputeMeshStats(*m, BuildMeshTopology(*m));
    EXPECT_EQ(st.num_components, 1) << id;
    EXPECT_EQ(st.num_boundary_loops, 0) << id;
    EXPECT_EQ(st.num_nonmanifold_edges, 0) << id;
    // The first landmark's coordinates match the OFF vertex it names.
    absl::StatusOr<std::string> vts = ReadFileBytes(dir + "/gt/" + std::to_string(id) + ".vts");
    ASSERT_TRUE(vts.ok());
    int v = -1;
    double x, y, z;
    ASSERT_EQ(std::sscanf(vts->c_str(), "%d %lf %lf %lf", &v, &x, &y, &z), 4);
    ASSERT_GE(v, 0);
    ASSERT_LT(v, m->num_vertices());
    EXPECT_NEAR(m->vertices(v, 0), x, 1e-5);
    EXPECT_NEAR(m->vertices(v, 1), y, 1e-5);
    EXPECT_NEAR(m->vertices(v, 2), z, 1e-5);
  }
}

}  // namespace
}  // namespace fuzzygeo
