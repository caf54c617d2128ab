#include <cstring>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/io/field_io.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

TEST(FieldIoTest, NpyRoundTrip) {
  Eigen::MatrixXd f(5, 3);
  f.setRandom();
  f(2, 1) = std::numeric_limits<double>::infinity();
  const std::string bytes = EncodeFieldsNpy(f);
  EXPECT_EQ(bytes.substr(0, 6), std::string("\x93NUMPY", 6));
  // Header (magic + len + dict) is padded to a multiple of 64 bytes.
  uint16_t header_len;
  std::memcpy(&header_len, bytes.data() + 8, 2);
  EXPECT_EQ((10 + header_len) % 64, 0);
  EXPECT_NE(bytes.find("'shape': (5, 3)"), std::string::npos);
  absl::StatusOr<Eigen::MatrixXd> back = DecodeFieldsNpy(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->rows(), 5);
  ASSERT_EQ(back->cols(), 3);
  EXPECT_TRUE((back->array() == f.array()).all()) << *back;
}

TEST(FieldIoTest, CsvHasHeaderRowsAndInf) {
  Eigen::MatrixXd f(2, 2);
  f << 0.5, 1, std::numeric_limits<double>::infinity(), 0.25;
  EXPECT_EQ(EncodeFieldsCsv(f, {"d_3", "d_7"}), "d_3,d_7\n0.5,1\ninf,0.25\n");
  EXPECT_EQ(EncodeFieldsCsv(f.col(1), {}), "1\n0.25\n");
}

TEST(FieldIoTest, PlyCarriesValuesAndColours) {
  const Mesh m = MakeIcosphere(1);
  Eigen::VectorXd f = m.vertices.col(2);
  const std::string ply = EncodeFieldPly(m, f);
  EXPECT_NE(ply.find("property double value"), std::string::npos);
  EXPECT_NE(ply.find("property uchar red"), std::string::npos);
  // The mesh part reads back through our PLY reader with the same faces.
  absl::StatusOr<Mesh> back = ReadMeshFromBytes(ply, MeshFormat::kPly);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->faces, m.faces);
  EXPECT_LT((back->vertices - m.vertices).cwiseAbs().maxCoeff(), 1e-6);
  // Lowest value gets the first colour of the map, highest the last.
  const auto colors = ColorizeField(f);
  int lo, hi;
  f.minCoeff(&lo);
  f.maxCoeff(&hi);
  EXPECT_EQ(colors.row(lo).transpose(), ColorMap(0.0));
  EXPECT_EQ(colors.row(hi).transpose(), ColorMap(1.0));
  EXPECT_NE(ColorMap(0.0), ColorMap(1.0));
  EXPECT_EQ(ColorMap(NAN), (Eigen::Matrix<uint8_t, 3, 1>(128, 128, 128)));
}

TEST(FieldIoTest, WriteFieldsChoosesByExtensionAndChecksShape) {
  const Mesh m = MakeIcosphere(0);
  Eigen::MatrixXd two(m.num_vertices(), 2);
  two.setOnes();
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(WriteFields(dir + "/f.csv", two, {"a", "b"}, nullptr).ok());
  EXPECT_EQ(ReadFileBytes(dir + "/f.csv")->substr(0, 8), "a,b\n1,1\n");
  ASSERT_TRUE(WriteFields(dir + "/f.npy", two, {}, nullptr).ok());
  EXPECT_EQ(DecodeFieldsNpy(*ReadFileBytes(dir + "/f.npy"))->cols(), 2);
  EXPECT_THAT(std::string(WriteFields(dir + "/f.ply", two, {}, &m).message()),
              HasSubstr("holds one field"));
  EXPECT_THAT(std::string(WriteFields(dir + "/f.ply", two.col(0), {}, nullptr).message()),
              HasSubstr("needs the mesh"));
  EXPECT_TRUE(WriteFields(dir + "/f.ply", two.col(0), {}, &m).ok());
  EXPECT_THAT(std::string(WriteFields(dir + "/f.txt", two, {}, nullptr).message()),
              HasSubstr(".csv, .npy or .ply"));
}

}  // namespace
}  // namespace fuzzygeo
