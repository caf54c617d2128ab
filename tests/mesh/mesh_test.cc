#include <Eigen/Geometry>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/mesh/generators.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_topology.h"
#include "core/mesh/operators.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

MeshStats StatsOf(const Mesh& m) { return ComputeMeshStats(m, BuildMeshTopology(m)); }

TEST(MeshStatsTest, IcosphereCountsAreaAndGenus) {
  for (int s : {0, 2, 4}) {
    const Mesh m = MakeIcosphere(s, 2.0);
    const MeshStats st = StatsOf(m);
    const int expect_v = 10 * (1 << (2 * s)) + 2;
    EXPECT_EQ(st.num_vertices, expect_v);
    EXPECT_EQ(st.num_faces, 2 * expect_v - 4);
    EXPECT_EQ(st.num_edges, 3 * expect_v - 6);
    EXPECT_EQ(st.num_components, 1);
    EXPECT_EQ(st.genus, 0);
    EXPECT_EQ(st.num_boundary_loops, 0);
    EXPECT_EQ(st.num_degenerate_faces, 0);
    // Inscribed polyhedron: area below the sphere's, approaching it.
    EXPECT_LT(st.surface_area, 4 * std::numbers::pi * 4.0);
    if (s == 4) {
      EXPECT_NEAR(st.surface_area, 16 * std::numbers::pi, 0.01 * 16 * std::numbers::pi);
    }
    EXPECT_NEAR(m.vertices.rowwise().norm().maxCoeff(), 2.0, 1e-12);
    EXPECT_NEAR(m.vertices.rowwise().norm().minCoeff(), 2.0, 1e-12);
    EXPECT_LE(st.bbox_max.maxCoeff(), 2.0);
    EXPECT_GE(st.bbox_min.minCoeff(), -2.0);
  }
}

TEST(MeshStatsTest, TorusHasGenusOne) {
  const MeshStats st = StatsOf(MakeTorus(2.0, 0.5, 40, 20));
  EXPECT_EQ(st.genus, 1);
  EXPECT_EQ(st.num_components, 1);
  EXPECT_NEAR(st.surface_area, 4 * std::numbers::pi * std::numbers::pi * 2.0 * 0.5, 0.5);
}

TEST(MeshStatsTest, GridIsADiskWithOneBoundaryLoop) {
  const MeshStats st = StatsOf(MakeGrid(10, 5, 2.0, 1.0));
  EXPECT_EQ(st.num_vertices, 66);
  EXPECT_EQ(st.num_faces, 100);
  EXPECT_EQ(st.num_boundary_loops, 1);
  EXPECT_EQ(st.genus, 0);
  EXPECT_NEAR(st.surface_area, 2.0, 1e-12);
  // 60 horizontal and 55 vertical edges of 0.2, 50 diagonals of 0.2 * sqrt(2).
  EXPECT_EQ(st.num_edges, 165);
  EXPECT_NEAR(st.mean_edge_length, (115 * 0.2 + 50 * 0.2 * std::sqrt(2.0)) / 165, 1e-12);
}

TEST(MeshStatsTest, SeveralComponentsAreCounted) {
  Mesh a = MakeIcosphere(1), b = MakeIcosphere(1);
  b.vertices.col(0).array() += 5.0;
  const Mesh m = ConcatenateMeshes({a, b, MakeTorus(1, 0.3, 10, 6)});
  const MeshTopology t = BuildMeshTopology(m);
  const MeshStats st = ComputeMeshStats(m, t);
  EXPECT_EQ(st.num_components, 3);
  EXPECT_EQ(st.genus, 1);
  EXPECT_EQ(t.component[0], 0);
  EXPECT_EQ(t.component[a.num_vertices()], 1);
  EXPECT_EQ(t.component[m.num_vertices() - 1], 2);
}

TEST(MeshStatsTest, DegenerateFacesAndIsolatedVerticesAreCounted) {
  Mesh m = MakeGrid(2, 2, 1.0, 1.0);  // 9 vertices
  // A zero-area face (three collinear vertices along the bottom row), a face repeating a
  // vertex, and an unreferenced vertex.
  m.faces.conservativeResize(m.num_faces() + 2, 3);
  m.faces.row(m.num_faces() - 2) << 0, 1, 2;
  m.faces.row(m.num_faces() - 1) << 4, 4, 5;
  m.vertices.conservativeResize(10, 3);
  m.vertices.row(9) << 9, 9, 9;
  const MeshTopology t = BuildMeshTopology(m);
  const MeshStats st = ComputeMeshStats(m, t);
  EXPECT_EQ(st.num_degenerate_faces, 2);
  EXPECT_EQ(st.num_isolated_vertices, 1);
  EXPECT_EQ(st.num_components, 2);
  const Eigen::VectorXd areas = VertexAreas(m, t);
  EXPECT_TRUE(areas.allFinite());
  EXPECT_NEAR(areas.sum(), 1.0, 1e-12);
  const SparseMatrix L = CotanLaplacian(m, t);
  EXPECT_TRUE(Eigen::MatrixXd(L).allFinite());
}

TEST(MeshStatsTest, NonManifoldEdgeMakesGenusUndefined) {
  Mesh m;
  m.vertices.resize(5, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  m.faces.resize(3, 3);
  m.faces << 0, 1, 2, 1, 0, 3, 0, 1, 4;  // edge (0,1) has three faces
  const MeshStats st = StatsOf(m);
  EXPECT_EQ(st.num_nonmanifold_edges, 1);
  EXPECT_EQ(st.genus, -1);
  EXPECT_EQ(st.num_faces, 3);
}

TEST(CotanLaplacianTest, RowsSumToZeroAndLinearFunctionsAreHarmonicInside) {
  const Mesh m = MakeGrid(8, 8, 1.0, 1.0);
  const MeshTopology t = BuildMeshTopology(m);
  const SparseMatrix L = CotanLaplacian(m, t);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(m.num_vertices());
  EXPECT_LT((L * ones).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::VectorXd x = m.vertices.col(0);
  const Eigen::VectorXd lx = L * x;
  for (int j = 1; j < 8; ++j) {
    for (int i = 1; i < 8; ++i) EXPECT_NEAR(lx[j * 9 + i], 0.0, 1e-12);
  }
  // Dirichlet energy of x over the unit square is its area, 1 (L = G^T A G).
  EXPECT_NEAR(x.dot(lx), 1.0, 1e-12);
}

// The triplet assembly CotanLaplacian replaced (the textbook form), kept as the reference.
SparseMatrix TripletCotanLaplacian(const Mesh& mesh, const MeshTopology& topology) {
  std::vector<Eigen::Triplet<double>> triplets;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    if (topology.face_degenerate[f]) continue;
    const int idx[3] = {mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2)};
    const Eigen::Vector3d p[3] = {mesh.vertices.row(idx[0]), mesh.vertices.row(idx[1]),
                                  mesh.vertices.row(idx[2])};
    const double twice_area = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    for (int c = 0; c < 3; ++c) {
      const int i = (c + 1) % 3, j = (c + 2) % 3;
      const double w = 0.5 * (p[i] - p[c]).dot(p[j] - p[c]) / twice_area;
      triplets.emplace_back(idx[i], idx[j], -w);
      triplets.emplace_back(idx[j], idx[i], -w);
      triplets.emplace_back(idx[i], idx[i], w);
      triplets.emplace_back(idx[j], idx[j], w);
    }
  }
  SparseMatrix L(mesh.num_vertices(), mesh.num_vertices());
  L.setFromTriplets(triplets.begin(), triplets.end());
  return L;
}

void ExpectSameToTheBit(const SparseMatrix& a, const SparseMatrix& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.nonZeros(), b.nonZeros());
  for (int c = 0; c < a.outerSize(); ++c) {
    ASSERT_EQ(a.outerIndexPtr()[c + 1], b.outerIndexPtr()[c + 1]) << "column " << c;
  }
  for (int k = 0; k < a.nonZeros(); ++k) {
    ASSERT_EQ(a.innerIndexPtr()[k], b.innerIndexPtr()[k]) << "entry " << k;
    ASSERT_EQ(std::bit_cast<uint64_t>(a.valuePtr()[k]), std::bit_cast<uint64_t>(b.valuePtr()[k]))
        << "entry " << k << ": " << a.valuePtr()[k] << " vs " << b.valuePtr()[k];
  }
}

TEST(CotanLaplacianTest, IsTheTripletAssemblyToTheBit) {
  // Irregular valences (a star, an icosphere), a torus, a boundary (grid), and a mesh with
  // degenerate faces and a vertex used by no face.
  const StarShape star = MakeStar(IcosahedronDirections(), {1.0, 1.3, 0.8, 1.7, 1.1, 1.2, 0.9,
                                                            1.5, 1.4, 1.0, 1.6, 0.7},
                                  0.4, 2);
  Mesh degenerate = MakeGrid(4, 4, 1.0, 1.0);
  degenerate.vertices.conservativeResize(degenerate.num_vertices() + 1, 3);
  degenerate.vertices.row(degenerate.num_vertices() - 1) << 5, 5, 5;  // used by no face
  degenerate.faces.conservativeResize(degenerate.num_faces() + 2, 3);
  degenerate.faces.row(degenerate.num_faces() - 2) << 0, 1, 2;  // collinear: zero area
  degenerate.faces.row(degenerate.num_faces() - 1) << 6, 6, 7;  // a repeated vertex
  for (const Mesh& m : {star.mesh, MakeTorus(1.0, 0.3, 40, 24), MakeGrid(9, 7, 2.0, 1.0),
                        MakeIcosphere(3), degenerate}) {
    const MeshTopology t = BuildMeshTopology(m);
    ExpectSameToTheBit(CotanLaplacian(m, t), TripletCotanLaplacian(m, t));
  }
}

TEST(FaceGradientTest, GradientOfLinearFunctionIsExact) {
  const Mesh m = MakeIcosphere(2);
  const MeshTopology t = BuildMeshTopology(m);
  const SparseMatrix G = FaceGradient(m, t);
  // f = a . p restricted to each flat face has gradient = projection of a onto the face plane.
  const Eigen::Vector3d a(0.3, -1.2, 0.7);
  const Eigen::VectorXd f = m.vertices * a;
  const Eigen::VectorXd g = G * f;
  for (int k = 0; k < m.num_faces(); ++k) {
    const Eigen::Vector3d p0 = m.vertices.row(m.faces(k, 0)), p1 = m.vertices.row(m.faces(k, 1)),
                          p2 = m.vertices.row(m.faces(k, 2));
    const Eigen::Vector3d n = (p1 - p0).cross(p2 - p0).normalized();
    const Eigen::Vector3d expect = a - a.dot(n) * n;
    EXPECT_LT((g.segment<3>(3 * k) - expect).norm(), 1e-10);
  }
  // And L = G^T A G.
  const Eigen::VectorXd fa = FaceAreas(m);
  Eigen::VectorXd w(3 * m.num_faces());
  for (int k = 0; k < m.num_faces(); ++k) w.segment<3>(3 * k).setConstant(fa[k]);
  const Eigen::MatrixXd diff =
      Eigen::MatrixXd(SparseMatrix(G.transpose() * w.asDiagonal() * G)) -
      Eigen::MatrixXd(CotanLaplacian(m, t));
  EXPECT_LT(diff.cwiseAbs().maxCoeff(), 1e-10);
}

TEST(MeshValidationTest, RejectsNonFiniteCoordinatesAndBadIndices) {
  Mesh m = MakeIcosphere(0);
  EXPECT_TRUE(ValidateMesh(m).ok());
  Mesh nan = m;
  nan.vertices(5, 1) = std::nan("");
  EXPECT_THAT(std::string(ValidateMesh(nan).message()), HasSubstr("vertex 5"));
  EXPECT_THAT(std::string(ValidateMesh(nan).message()), HasSubstr("y = nan"));
  Mesh inf = m;
  inf.vertices(2, 2) = INFINITY;
  EXPECT_THAT(std::string(ValidateMesh(inf).message()), HasSubstr("non-finite"));
  Mesh bad = m;
  bad.faces(7, 2) = 12;
  const absl::Status s = ValidateMesh(bad);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("face 7 refers to vertex 12"));
  Mesh empty;
  EXPECT_THAT(std::string(ValidateMesh(empty).message()), HasSubstr("no vertices"));
}

TEST(MeshDataTest, PointSetOnDifferentComponentsIsAFailedPrecondition) {
  Mesh b = MakeIcosphere(1);
  b.vertices.col(0).array() += 3.0;
  auto data = PrepareMesh(ConcatenateMeshes({MakeIcosphere(1), b}));
  ASSERT_TRUE(data.ok());
  const int n = MakeIcosphere(1).num_vertices();
  EXPECT_TRUE(ValidatePointSet(**data, {0, 5, 7}, "points").ok());
  const absl::Status s = ValidatePointSet(**data, {0, 5, n + 2}, "points");
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(s.message()), HasSubstr("different connected components"));
  EXPECT_THAT(std::string(s.message()), HasSubstr("points[2]"));
  const absl::Status r = ValidatePointSet(**data, {0, 2 * n}, "points");
  EXPECT_EQ(r.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.message()), HasSubstr("out of range"));
}

TEST(MeshHashTest, DependsOnArraysAndVertexOrder) {
  const Mesh m = MakeIcosphere(2);
  const std::string id = MeshContentHash(m);
  EXPECT_TRUE(IsMeshId(id));
  EXPECT_EQ(id, MeshContentHash(MakeIcosphere(2)));
  // Reordering vertices (and re-indexing faces to keep the same surface) is another mesh.
  Mesh swapped = m;
  swapped.vertices.row(0).swap(swapped.vertices.row(1));
  for (int f = 0; f < swapped.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      int& v = swapped.faces(f, c);
      v = v == 0 ? 1 : (v == 1 ? 0 : v);
    }
  }
  EXPECT_NE(MeshContentHash(swapped), id);
  Mesh moved = m;
  moved.vertices(3, 0) = std::nextafter(moved.vertices(3, 0), 10.0);
  EXPECT_NE(MeshContentHash(moved), id);
  // -0.0 and +0.0 are the same coordinate.
  Mesh z = m, nz = m;
  z.vertices(0, 0) = 0.0;
  nz.vertices(0, 0) = -0.0;
  EXPECT_EQ(MeshContentHash(z), MeshContentHash(nz));
  EXPECT_FALSE(IsMeshId("abc"));
  EXPECT_FALSE(IsMeshId(std::string(64, 'G')));
}

TEST(MeshHashTest, CanonicalEncodingRoundTripsAndIsWhatTheIdHashes) {
  const Mesh m = MakeTorus(1.0, 0.25, 9, 7);
  const std::string bytes = EncodeCanonicalMesh(m);
  EXPECT_EQ(Sha256Hex(bytes), MeshContentHash(m));
  absl::StatusOr<Mesh> back = DecodeCanonicalMesh(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->vertices, m.vertices);
  EXPECT_EQ(back->faces, m.faces);
  EXPECT_EQ(DecodeCanonicalMesh(bytes.substr(0, bytes.size() - 1)).status().code(),
            absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecodeCanonicalMesh("garbage").status().code(), absl::StatusCode::kDataLoss);
  // SHA-256 of the empty string, a fixed point of the standard.
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

}  // namespace
}  // namespace fuzzygeo
