#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "geometry/laplacian.h"
#include "geometry/procedural_meshes.h"

namespace texture {
namespace {

using test::icosphere;

// The checks every Laplacian must pass: symmetric, constants in the null space, PSD.
void expect_symmetric_psd_with_constant_null_space(const CotanLaplacian& lap) {
  const Eigen::SparseMatrix<double>& L = lap.stiffness;
  ASSERT_EQ(L.rows(), L.cols());
  const Eigen::SparseMatrix<double> asym = L - Eigen::SparseMatrix<double>(L.transpose());
  const double scale = L.norm();
  ASSERT_GT(scale, 0.0);
  EXPECT_LE(asym.norm(), 1e-14 * scale) << "L is not symmetric";

  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(L.rows());
  EXPECT_LE((L * ones).norm(), 1e-12 * scale) << "constants are not in the null space";

  // PSD: the smallest eigenvalue of the dense matrix is 0 up to round-off.
  const Eigen::MatrixXd dense(L);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(dense, Eigen::EigenvaluesOnly);
  ASSERT_EQ(eig.info(), Eigen::Success);
  const double lmax = eig.eigenvalues().maxCoeff();
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-10 * lmax) << "L has a negative eigenvalue";

  for (Eigen::Index i = 0; i < lap.mass.size(); ++i) EXPECT_GE(lap.mass[i], 0.0);
}

TEST(CotanLaplacian, SymmetricPsdOnAnIcosphere) {
  const Mesh sphere = icosphere(2);
  const CotanLaplacian lap = build_cotan_laplacian(sphere);
  expect_symmetric_psd_with_constant_null_space(lap);
  EXPECT_EQ(lap.mollify_delta, 0.0) << "a clean mesh must not be mollified";
  // The lumped mass sums to the surface area of the inscribed polyhedron (a bit below 4 pi).
  EXPECT_NEAR(lap.mass.sum(), 4.0 * M_PI, 0.05 * 4.0 * M_PI);
  EXPECT_LT(lap.mass.sum(), 4.0 * M_PI);
}

TEST(CotanLaplacian, DirichletEnergyOfALinearFunctionIsItsGradientIntegral) {
  // For a linear f on a flat mesh, f^T L f = |grad f|^2 * area exactly (linear FEM is exact).
  const Mesh grid = [] {
    Mesh g = test::irregular_grid(8, 6, 3);
    for (auto& p : g.positions) p.y() = 0.f;  // flatten
    return g;
  }();
  const CotanLaplacian lap = build_cotan_laplacian(grid);
  Eigen::VectorXd f(grid.positions.size());
  for (size_t i = 0; i < grid.positions.size(); ++i) f[i] = 2.0 * grid.positions[i].x() - 0.5 * grid.positions[i].z();
  const double area = lap.mass.sum();
  EXPECT_NEAR(area, 8.0 * 6.0, 1e-4);
  EXPECT_NEAR(f.dot(lap.stiffness * f), (4.0 + 0.25) * area, 1e-6 * area);
}

TEST(CotanLaplacian, RobustToIrregularDegenerateAndNonManifoldInput) {
  Mesh m = test::irregular_grid(7, 5, 11);  // obtuse triangles, boundary
  const int n = static_cast<int>(m.positions.size());
  // A non-manifold fin: a third triangle on an existing interior edge.
  m.positions.emplace_back(3.f, 2.f, 2.f);
  m.faces.emplace_back(m.faces[20][0], m.faces[20][1], n);
  // A zero-area (collinear) triangle and one with two coincident vertices.
  m.positions.emplace_back(10.f, 0.f, 0.f);
  m.positions.emplace_back(11.f, 0.f, 0.f);
  m.positions.emplace_back(12.f, 0.f, 0.f);
  m.faces.emplace_back(n + 1, n + 2, n + 3);
  m.positions.emplace_back(10.f, 0.f, 0.f);  // same point as n + 1
  m.faces.emplace_back(n + 1, n + 4, 0);
  // A face that repeats an index, and an unreferenced vertex.
  m.faces.emplace_back(1, 1, 2);
  m.positions.emplace_back(50.f, 50.f, 50.f);
  // A second component.
  test::append_mesh(m, icosphere(2, 2.f, Eigen::Vector3f(20.f, 0.f, 0.f)));

  const CotanLaplacian lap = build_cotan_laplacian(m);
  EXPECT_GT(lap.mollify_delta, 0.0);
  EXPECT_EQ(lap.skipped_faces, 1u);
  for (Eigen::Index c = 0; c < lap.stiffness.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(lap.stiffness, c); it; ++it)
      ASSERT_TRUE(std::isfinite(it.value()));
  EXPECT_EQ(lap.mass[n + 5], 0.0) << "unreferenced vertex has mass";
  expect_symmetric_psd_with_constant_null_space(lap);

  // The eigen solve copes: Lanczos agrees with the dense solver, the spectrum starts at 0,
  // eigenvectors are finite, M-orthonormal and zero on the unreferenced vertex.
  EigenSolveOptions lanczos_options;
  lanczos_options.dense_max_vertices = 0;  // Lanczos even on this small mesh
  const LaplaceSpectrum s = smallest_eigenpairs(lap, 8, lanczos_options);
  EigenSolveOptions dense_options;
  dense_options.dense_max_vertices = 100000;
  const LaplaceSpectrum d = smallest_eigenpairs(lap, 8, dense_options);
  ASSERT_FALSE(s.used_dense_solver);
  ASSERT_EQ(s.eigenvalues.size(), 8);
  ASSERT_TRUE(d.used_dense_solver);
  EXPECT_NEAR(s.eigenvalues[0], 0.0, 1e-8);
  EXPECT_NEAR(s.eigenvalues[1], 0.0, 1e-8);  // two components
  // The collinear / coincident-vertex triangles join the grid only through near-zero
  // cotangent weights, so they add a near-zero eigenvalue, itself ill-conditioned (its mode
  // lives on vertices of mass ~1e-6 coupled by weights ~1e6): both solvers only agree that it
  // is tiny. Everything else is well conditioned and agrees closely.
  EXPECT_LT(s.eigenvalues[2], 1e-3);
  EXPECT_LT(d.eigenvalues[2], 1e-3);
  EXPECT_GT(s.eigenvalues[3], 0.1);
  for (int i = 0; i < 8; ++i)
    if (i != 2) {
      EXPECT_NEAR(s.eigenvalues[i], d.eigenvalues[i], 1e-8 * (1.0 + d.eigenvalues[i])) << i;
    }
  EXPECT_TRUE(s.eigenvectors.allFinite());
  EXPECT_EQ(s.eigenvectors.row(n + 5).norm(), 0.0);
  const Eigen::MatrixXd gram = s.eigenvectors.transpose() * lap.mass.asDiagonal() * s.eigenvectors;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(CotanLaplacian, BadInputIsAnError) {
  Mesh m = icosphere(0);
  m.faces.emplace_back(0, 1, 99);
  EXPECT_THROW(build_cotan_laplacian(m), Error);
  m = icosphere(0);
  m.positions[3].x() = NAN;
  EXPECT_THROW(build_cotan_laplacian(m), Error);
  Mesh empty;
  EXPECT_THROW(build_cotan_laplacian(empty), Error);
  Mesh points;
  points.positions.assign(3, Eigen::Vector3f::Ones());
  points.faces.emplace_back(0, 1, 2);
  EXPECT_THROW(build_cotan_laplacian(points), Error) << "all-coincident triangle";
}

// Groups ascending eigenvalues into clusters separated by relative gaps above `gap`.
std::vector<std::vector<double>> clusters(const Eigen::VectorXd& values, double gap) {
  std::vector<std::vector<double>> out{{values[0]}};
  for (Eigen::Index i = 1; i < values.size(); ++i) {
    if (values[i] - values[i - 1] > gap * std::max(values[i], 1e-9)) out.emplace_back();
    out.back().push_back(values[i]);
  }
  return out;
}

TEST(LaplaceSpectrum, SphereShowsSphericalHarmonicMultiplicities) {
  const Mesh sphere = icosphere(4);  // 2562 vertices
  ASSERT_EQ(sphere.positions.size(), 2562u);
  const CotanLaplacian lap = build_cotan_laplacian(sphere);
  const LaplaceSpectrum s = smallest_eigenpairs(lap, 21);
  ASSERT_FALSE(s.used_dense_solver);
  ASSERT_EQ(s.eigenvalues.size(), 21);
  const auto bands = clusters(s.eigenvalues, 0.2);
  ASSERT_GE(bands.size(), 4u);
  // Band l has 2l + 1 eigenfunctions with eigenvalue l (l + 1) on the unit sphere.
  for (int l = 0; l < 4; ++l) {
    EXPECT_EQ(bands[l].size(), static_cast<size_t>(2 * l + 1)) << "band " << l;
    for (double v : bands[l]) EXPECT_NEAR(v, l * (l + 1), 0.02 * l * (l + 1) + 1e-8) << "band " << l;
  }
  // Band 1 is spanned by the coordinate functions x, y, z.
  const Eigen::VectorXd& mass = lap.mass;
  const Eigen::MatrixXd band1 = s.eigenvectors.middleCols(1, 3);
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::VectorXd f(sphere.positions.size());
    for (size_t i = 0; i < sphere.positions.size(); ++i) f[i] = sphere.positions[i][axis];
    const Eigen::VectorXd projected = band1 * (band1.transpose() * mass.asDiagonal() * f);
    EXPECT_LT((f - projected).norm(), 0.01 * f.norm()) << "axis " << axis;
  }
  // M-orthonormal.
  const Eigen::MatrixXd gram = s.eigenvectors.transpose() * mass.asDiagonal() * s.eigenvectors;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(21, 21)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(LaplaceSpectrum, LanczosAgreesWithTheDenseSolverAndIsDeterministic) {
  Mesh m = icosphere(2);  // 162 vertices
  test::TestRandom rng(5);
  for (auto& p : m.positions) p *= static_cast<float>(rng.uniform(0.9, 1.1));  // break the symmetry
  const CotanLaplacian lap = build_cotan_laplacian(m);
  EigenSolveOptions lanczos_options;
  lanczos_options.dense_max_vertices = 0;
  const LaplaceSpectrum a = smallest_eigenpairs(lap, 21, lanczos_options);
  const LaplaceSpectrum b = smallest_eigenpairs(lap, 21, lanczos_options);
  EigenSolveOptions dense_options;
  dense_options.dense_max_vertices = 100000;
  const LaplaceSpectrum d = smallest_eigenpairs(lap, 21, dense_options);
  ASSERT_FALSE(a.used_dense_solver);
  ASSERT_TRUE(d.used_dense_solver);
  EXPECT_EQ(a.eigenvalues, b.eigenvalues);
  EXPECT_EQ(a.eigenvectors, b.eigenvectors);
  for (int i = 0; i < 21; ++i) EXPECT_NEAR(a.eigenvalues[i], d.eigenvalues[i], 1e-8 * (1.0 + d.eigenvalues[i]));
  // Same eigenvectors (the jitter makes the eigenvalues simple; signs are canonical).
  for (int i = 1; i < 21; ++i) EXPECT_LT((a.eigenvectors.col(i) - d.eigenvectors.col(i)).cwiseAbs().maxCoeff(), 1e-5) << i;
}

TEST(LaplaceSpectrum, SeveralComponentsGiveOneZeroEigenvaluePerComponent) {
  Mesh m = icosphere(3, 1.f);
  test::append_mesh(m, icosphere(3, 2.f, Eigen::Vector3f(5.f, 0.f, 0.f)));
  const CotanLaplacian lap = build_cotan_laplacian(m);
  const LaplaceSpectrum s = smallest_eigenpairs(lap, 8);
  ASSERT_FALSE(s.used_dense_solver);
  EXPECT_NEAR(s.eigenvalues[0], 0.0, 1e-8);
  EXPECT_NEAR(s.eigenvalues[1], 0.0, 1e-8);
  // Then band 1 of the radius-2 sphere, 2 / 2^2, three times, then 6 / 4 ... (before the
  // radius-1 sphere's band 1 at 2).
  for (int i = 2; i < 5; ++i) EXPECT_NEAR(s.eigenvalues[i], 0.5, 0.02);
  for (int i = 5; i < 8; ++i) EXPECT_NEAR(s.eigenvalues[i], 1.5, 0.05);
}

}  // namespace
}  // namespace texture
