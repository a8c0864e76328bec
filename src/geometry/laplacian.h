// The cotangent Laplace-Beltrami operator of a triangle mesh and its smallest eigenpairs
// (METHOD.md section 5: the low-frequency basis the spectral augmentation deforms along).
//
// Discretisation (docs/TRANSFER.md explains the choices):
// - stiffness L: the linear-FEM matrix, (L f)_i = sum_j w_ij (f_i - f_j) with
//   w_ij = (cot alpha_ij + cot beta_ij) / 2. Symmetric positive semi-definite for any
//   triangles, obtuse ones included (it is the Dirichlet energy of the piecewise-linear f);
//   its null space is the functions constant on each connected component.
// - mass M: lumped barycentric, one third of every incident triangle's area. Always positive
//   (unlike the mixed-Voronoi mass, which needs special cases for obtuse triangles).
// - Degenerate triangles (zero area, coincident vertices) are handled by intrinsic
//   mollification (Sharp & Crane 2020): one small length delta is added to every edge so that
//   every triangle satisfies the triangle inequality with a margin; on a clean mesh delta = 0
//   and L is exactly the cotangent Laplacian. Faces that repeat a vertex index are skipped.
// - Non-manifold and boundary edges need no special case: per-triangle contributions are
//   summed (natural / Neumann boundary conditions).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "geometry/mesh.h"

namespace texture {

struct CotanLaplacian {
  Eigen::SparseMatrix<double> stiffness;  // L, n x n (n = all positions), both triangles stored
  Eigen::VectorXd mass;                   // diagonal of M; 0 for unreferenced vertices
  double mollify_delta = 0.0;             // length added to every edge (0 on a clean mesh)
  std::size_t skipped_faces = 0;          // faces with a repeated vertex index
};

// Throws texture::Error on non-finite positions, out-of-range indices, or a mesh with no
// usable triangle.
CotanLaplacian build_cotan_laplacian(const Mesh& mesh);

struct LaplaceSpectrum {
  Eigen::VectorXd eigenvalues;   // ascending, >= 0 up to round-off
  Eigen::MatrixXd eigenvectors;  // n x k, M-orthonormal; rows of unreferenced vertices are 0
  int iterations = 0;            // Lanczos restarts (0 for the dense solver)
  bool used_dense_solver = false;
};

struct EigenSolveOptions {
  // Problems with at most this many (referenced) vertices use a dense solver of the same
  // shift-inverted problem (Lanczos needs more vertices than its subspace size anyway).
  int dense_max_vertices = 300;
  double tolerance = 1e-10;  // Spectra's relative tolerance on the shift-inverted eigenvalues
  int max_restarts = 1000;
};

// The `count` smallest eigenpairs of L phi = lambda M phi (fewer when the mesh has fewer
// referenced vertices), by shift-invert Lanczos (Spectra's SymGEigsShiftSolver, with a sparse
// LDL^T of L - sigma M, sigma slightly below 0 so the factorised matrix is positive definite
// even though L is singular). Deterministic: Spectra starts from a fixed pseudo-random vector,
// and each eigenvector's sign is fixed so that its largest-magnitude entry is positive.
// Throws texture::Error when the solver does not converge.
LaplaceSpectrum smallest_eigenpairs(const CotanLaplacian& laplacian, int count,
                                    const EigenSolveOptions& options = {});

}  // namespace texture
