// Discrete differential operators on triangle meshes (cotangent Laplacian, lumped mass,
// face gradient), shared by the heat method and the Laplace-Beltrami spectrum.
//
// Conventions: L is positive semi-definite (L = G^T A G with G the face gradient and A the
// face areas), so the Laplace-Beltrami eigenproblem reads L phi = lambda M phi with
// lambda >= 0. Degenerate faces (MeshTopology::face_degenerate) contribute nothing, which
// keeps every entry finite.
#ifndef FUZZYGEO_CORE_MESH_OPERATORS_H_
#define FUZZYGEO_CORE_MESH_OPERATORS_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "core/mesh/mesh.h"
#include "core/mesh/mesh_topology.h"

namespace fuzzygeo {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// #V x #V cotangent Laplacian: L_ij = -(cot a_ij + cot b_ij) / 2, L_ii = -sum_j L_ij.
SparseMatrix CotanLaplacian(const Mesh& mesh, const MeshTopology& topology);

// Gradients of the three hat (barycentric) functions of the triangle (p0, p1, p2), as the
// columns of a 3x3 matrix: grad phi_c = N x e_c / (2A), e_c the edge opposite corner c. The
// triangle must not be degenerate.
Eigen::Matrix3d HatGradients(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                             const Eigen::Vector3d& p2);

// 3#F x #V gradient operator: rows 3f..3f+2 give the (constant) gradient on face f of the
// piecewise-linear function with vertex values u. Zero rows on degenerate faces.
SparseMatrix FaceGradient(const Mesh& mesh, const MeshTopology& topology);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MESH_OPERATORS_H_
