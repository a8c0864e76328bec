#include "geometry/laplacian.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include "core/error.h"

namespace texture {
namespace {

// Mollification margin, relative to the mean edge length (Sharp & Crane's default).
constexpr double kMollifyRelative = 1e-6;
// Shift of the shift-invert transform, relative to 1 / surface area (the scale of the low
// eigenvalues): far enough below 0 that L - sigma M is safely positive definite, close
// enough that the wanted eigenvalues dominate the transformed spectrum.
constexpr double kShiftRelative = 1e-2;

double edge_length(const Mesh& mesh, int a, int b) {
  return (mesh.positions[a].cast<double>() - mesh.positions[b].cast<double>()).norm();
}

// Area from three edge lengths (Heron's formula in the cancellation-free ordering of
// Kahan's "Miscalculating area and angles of a needle-like triangle").
double triangle_area(double a, double b, double c) {
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return 0.25 * std::sqrt(std::max(p, 0.0));
}

bool is_usable_face(const Eigen::Vector3i& f) { return f[0] != f[1] && f[1] != f[2] && f[2] != f[0]; }

void check_mesh(const Mesh& mesh) {
  const int n = static_cast<int>(mesh.positions.size());
  for (const auto& p : mesh.positions)
    if (!p.allFinite()) fail("mesh has a non-finite vertex position");
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || f[k] >= n)
        fail("mesh face index " + std::to_string(f[k]) + " is out of range (" + std::to_string(n) +
             " vertices)");
}

// Spectra's operator y = (L - sigma M)^{-1} x, with a sparse LDL^T instead of the SparseLU
// that Spectra's own SymShiftInvert uses: L - sigma M is symmetric positive definite here, and
// LDL^T is about twice as fast and half the memory.
class ShiftInvertLdlt {
 public:
  using Scalar = double;

  ShiftInvertLdlt(const Eigen::SparseMatrix<double>& stiffness, const Eigen::VectorXd& mass)
      : stiffness_(stiffness), mass_(mass) {}

  Eigen::Index rows() const { return stiffness_.rows(); }
  Eigen::Index cols() const { return stiffness_.cols(); }

  void set_shift(const Scalar& sigma) {
    Eigen::SparseMatrix<double> shifted = stiffness_;
    for (Eigen::Index i = 0; i < shifted.rows(); ++i) shifted.coeffRef(i, i) -= sigma * mass_[i];
    ldlt_.compute(shifted);
    if (ldlt_.info() != Eigen::Success) fail("Laplacian eigen solve: factorisation of L - sigma M failed");
  }

  void perform_op(const Scalar* x_in, Scalar* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = ldlt_.solve(x);
  }

 private:
  const Eigen::SparseMatrix<double>& stiffness_;
  const Eigen::VectorXd& mass_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
};

// Fixes each eigenvector's arbitrary sign so results do not depend on the solver's start.
void canonicalise_signs(Eigen::MatrixXd& vectors) {
  for (Eigen::Index c = 0; c < vectors.cols(); ++c) {
    Eigen::Index arg = 0;
    vectors.col(c).cwiseAbs().maxCoeff(&arg);
    if (vectors(arg, c) < 0.0) vectors.col(c) = -vectors.col(c);
  }
}

}  // namespace

CotanLaplacian build_cotan_laplacian(const Mesh& mesh) {
  check_mesh(mesh);
  const int n = static_cast<int>(mesh.positions.size());
  CotanLaplacian out;

  // Pass 1: the mollification length, from the worst triangle-inequality margin.
  double length_sum = 0.0;
  std::size_t length_count = 0;
  for (const auto& f : mesh.faces) {
    if (!is_usable_face(f)) continue;
    for (int k = 0; k < 3; ++k) length_sum += edge_length(mesh, f[k], f[(k + 1) % 3]);
    length_count += 3;
  }
  if (length_count == 0 || !(length_sum > 0.0)) fail("mesh has no triangle with a positive size");
  const double epsilon = kMollifyRelative * length_sum / static_cast<double>(length_count);
  double delta = 0.0;
  for (const auto& f : mesh.faces) {
    if (!is_usable_face(f)) continue;
    double l[3];
    for (int k = 0; k < 3; ++k) l[k] = edge_length(mesh, f[k], f[(k + 1) % 3]);
    for (int k = 0; k < 3; ++k) delta = std::max(delta, epsilon - (l[k] + l[(k + 1) % 3] - l[(k + 2) % 3]));
  }
  out.mollify_delta = delta;

  // Pass 2: per-triangle stiffness and mass.
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(mesh.faces.size() * 12);
  out.mass = Eigen::VectorXd::Zero(n);
  for (const auto& f : mesh.faces) {
    if (!is_usable_face(f)) {
      ++out.skipped_faces;
      continue;
    }
    // l[k] is the edge opposite corner k (from f[k+1] to f[k+2]).
    double l[3];
    for (int k = 0; k < 3; ++k) l[k] = edge_length(mesh, f[(k + 1) % 3], f[(k + 2) % 3]) + delta;
    const double area = triangle_area(l[0], l[1], l[2]);
    if (!(area > 0.0)) continue;  // only when every length is 0, which delta > 0 rules out
    for (int k = 0; k < 3; ++k) {
      const double a = l[(k + 1) % 3], b = l[(k + 2) % 3], c = l[k];
      const double half_cot = (a * a + b * b - c * c) / (8.0 * area);  // cot(angle k) / 2
      const int i = f[(k + 1) % 3], j = f[(k + 2) % 3];
      triplets.emplace_back(i, j, -half_cot);
      triplets.emplace_back(j, i, -half_cot);
      triplets.emplace_back(i, i, half_cot);
      triplets.emplace_back(j, j, half_cot);
      out.mass[f[k]] += area / 3.0;
    }
  }
  out.stiffness.resize(n, n);
  out.stiffness.setFromTriplets(triplets.begin(), triplets.end());
  out.stiffness.makeCompressed();
  return out;
}

LaplaceSpectrum smallest_eigenpairs(const CotanLaplacian& laplacian, int count,
                                    const EigenSolveOptions& options) {
  if (count < 1) fail("Laplacian eigen solve: the number of eigenpairs must be at least 1");
  const Eigen::Index n_all = laplacian.mass.size();
  if (laplacian.stiffness.rows() != n_all || laplacian.stiffness.cols() != n_all)
    fail("Laplacian eigen solve: stiffness and mass sizes differ");

  // Unreferenced vertices have no mass and no stiffness: solve on the others only.
  std::vector<int> compact(n_all, -1), original;
  for (Eigen::Index i = 0; i < n_all; ++i)
    if (laplacian.mass[i] > 0.0) {
      compact[i] = static_cast<int>(original.size());
      original.push_back(static_cast<int>(i));
    }
  const int n = static_cast<int>(original.size());
  if (n == 0) fail("Laplacian eigen solve: the mesh has no vertex with positive area");
  const int k = std::min(count, n);

  Eigen::VectorXd mass(n);
  for (int i = 0; i < n; ++i) mass[i] = laplacian.mass[original[i]];
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(laplacian.stiffness.nonZeros());
  for (Eigen::Index c = 0; c < laplacian.stiffness.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(laplacian.stiffness, c); it; ++it) {
      const int r = compact[it.row()], cc = compact[it.col()];
      if (r >= 0 && cc >= 0) triplets.emplace_back(r, cc, it.value());
    }
  Eigen::SparseMatrix<double> stiffness(n, n);
  stiffness.setFromTriplets(triplets.begin(), triplets.end());
  stiffness.makeCompressed();

  LaplaceSpectrum out;
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  const int ncv = std::min(n, std::max(2 * k + 1, k + 20));
  const double sigma = -kShiftRelative / mass.sum();
  if (n <= options.dense_max_vertices || k >= n - 1 || ncv <= k) {
    // The same shift-invert transform, densely: the eigenvalues nu = 1 / (lambda - sigma) of
    // M^1/2 (L - sigma M)^-1 M^1/2. Solving L directly (M^-1/2 L M^-1/2) would lose the small
    // eigenvalues to round-off on meshes with near-degenerate triangles, whose cotangent
    // weights and tiny masses make that matrix's norm huge.
    Eigen::MatrixXd shifted(stiffness);
    shifted.diagonal() -= sigma * mass;
    const Eigen::LLT<Eigen::MatrixXd> llt(shifted);
    if (llt.info() != Eigen::Success) fail("Laplacian eigen solve: factorisation of L - sigma M failed");
    const Eigen::VectorXd sqrt_mass = mass.cwiseSqrt();
    Eigen::MatrixXd transformed = sqrt_mass.asDiagonal() * llt.solve(Eigen::MatrixXd(sqrt_mass.asDiagonal()));
    transformed = 0.5 * (transformed + transformed.transpose()).eval();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(transformed);
    if (solver.info() != Eigen::Success) fail("Laplacian eigen solve: the dense solver failed");
    values.resize(k);
    vectors.resize(n, k);
    for (int c = 0; c < k; ++c) {  // ascending nu: the wanted ones are the last k, reversed
      const Eigen::Index src = n - 1 - c;
      values[c] = sigma + 1.0 / solver.eigenvalues()[src];
      vectors.col(c) = solver.eigenvectors().col(src).cwiseQuotient(sqrt_mass);
    }
    out.used_dense_solver = true;
  } else {
    ShiftInvertLdlt op(stiffness, mass);
    Eigen::SparseMatrix<double> mass_matrix(n, n);
    {
      std::vector<Eigen::Triplet<double>> diag;
      diag.reserve(n);
      for (int i = 0; i < n; ++i) diag.emplace_back(i, i, mass[i]);
      mass_matrix.setFromTriplets(diag.begin(), diag.end());
    }
    Spectra::SparseSymMatProd<double> mass_op(mass_matrix);
    Spectra::SymGEigsShiftSolver<ShiftInvertLdlt, Spectra::SparseSymMatProd<double>,
                                 Spectra::GEigsMode::ShiftInvert>
        solver(op, mass_op, k, ncv, sigma);
    solver.init();
    solver.compute(Spectra::SortRule::LargestMagn, options.max_restarts, options.tolerance);
    if (solver.info() != Spectra::CompInfo::Successful)
      fail("Laplacian eigen solve: Lanczos did not converge (" + std::to_string(n) + " vertices)");
    const Eigen::VectorXd raw_values = solver.eigenvalues();
    const Eigen::MatrixXd raw_vectors = solver.eigenvectors();
    std::vector<int> order(raw_values.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return raw_values[a] < raw_values[b]; });
    values.resize(k);
    vectors.resize(n, k);
    for (int c = 0; c < k; ++c) {
      values[c] = raw_values[order[c]];
      vectors.col(c) = raw_vectors.col(order[c]);
    }
    out.iterations = static_cast<int>(solver.num_iterations());
  }

  // M-normalise explicitly (the solvers already do, up to their tolerance).
  for (int c = 0; c < k; ++c) {
    const double norm = std::sqrt(vectors.col(c).dot(mass.asDiagonal() * vectors.col(c)));
    if (norm > 0.0) vectors.col(c) /= norm;
  }
  canonicalise_signs(vectors);

  out.eigenvalues = values;
  out.eigenvectors = Eigen::MatrixXd::Zero(n_all, k);
  for (int i = 0; i < n; ++i) out.eigenvectors.row(original[i]) = vectors.row(i);
  return out;
}

}  // namespace texture
