#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "core/error.h"
#include "geometry/augment.h"
#include "geometry/procedural_meshes.h"

namespace texture {
namespace {
using test::extents;

// A sphere with a few bumps, so the eigenvalues are simple and the shape is not trivial.
Mesh bumpy_sphere() {
  Mesh m = test::icosphere(3);  // 642 vertices
  for (auto& p : m.positions) p *= 1.f + 0.1f * std::sin(3.f * p.x()) * std::cos(2.f * p.z());
  return m;
}

Eigen::Vector3d mean_of(const Mesh& m) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : m.positions) c += p.cast<double>();
  return c / static_cast<double>(m.positions.size());
}

void expect_normalised(const Mesh& m, const MethodConfig& cfg) {
  const Eigen::Vector3d c = mean_of(m);
  EXPECT_NEAR(c.x(), 0.0, 1e-5);
  EXPECT_NEAR(c.y(), cfg.geometry.normalize_y_shift, 1e-5);
  EXPECT_NEAR(c.z(), 0.0, 1e-5);
  double max_norm = 0.0;
  for (const auto& p : m.positions) max_norm = std::max(max_norm, (p.cast<double>() - c).norm());
  EXPECT_NEAR(max_norm, cfg.geometry.normalize_scale, 1e-5);
}

TEST(AugmentRng, EngineIsTheStandardOneAndDistributionsAreExplicit) {
  // The standard fixes mt19937_64's 10000th output for the default seed; that guarantee is
  // what makes seeds portable once the distributions are our own.
  std::mt19937_64 reference;
  reference.discard(9999);
  EXPECT_EQ(reference(), 9981545732273789042ull);

  AugmentRng a(42), b(42);
  std::mt19937_64 raw(42);
  for (int i = 0; i < 100; ++i) {
    const double u = a.uniform01();
    EXPECT_EQ(u, static_cast<double>(raw() >> 11) * 0x1.0p-53);
    EXPECT_EQ(u, b.uniform01());
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(AugmentRng, UniformIndexCoversTheRangeEvenly) {
  AugmentRng rng(7);
  int counts[7] = {0};
  const int draws = 70000;
  for (int i = 0; i < draws; ++i) {
    const auto v = rng.uniform_index(7);
    ASSERT_LT(v, 7u);
    ++counts[v];
  }
  for (int c : counts) EXPECT_NEAR(c, draws / 7, 500);  // ~5 standard deviations
  int signs = 0;
  for (int i = 0; i < 10000; ++i) signs += rng.sign();
  EXPECT_LT(std::abs(signs), 500);
  EXPECT_EQ(rng.uniform_index(1), 0u);
  EXPECT_THROW(rng.uniform_index(0), Error);
}

TEST(SpectralBasis, TwentyRangeNormalisedFunctionsInTwoBands) {
  const Mesh m = bumpy_sphere();
  const TransferConfig cfg;
  const SpectralBasis basis = compute_spectral_basis(m, cfg);
  ASSERT_EQ(basis.functions.rows(), static_cast<Eigen::Index>(m.positions.size()));
  ASSERT_EQ(basis.functions.cols(), cfg.spectral_eigenpairs - 1);
  EXPECT_EQ(basis.low_band, cfg.spectral_low_band);
  for (int c = 0; c < basis.functions.cols(); ++c) {
    EXPECT_NEAR(basis.functions.col(c).maxCoeff() - basis.functions.col(c).minCoeff(), 1.0, 1e-12) << c;
    EXPECT_GT(basis.eigenvalues[c], 1e-3) << "the constant eigenfunction was not dropped";
    if (c > 0) {
      EXPECT_GE(basis.eigenvalues[c], basis.eigenvalues[c - 1]);
    }
  }
  // Deterministic.
  const SpectralBasis again = compute_spectral_basis(m, cfg);
  EXPECT_EQ(again.functions, basis.functions);
}

TEST(SpectralBasis, SmallMeshesShrinkTheBandsAndBadInputIsAnError) {
  const Mesh tetra = test::icosphere(0);  // 12 vertices: fewer than 21 eigenpairs exist
  const SpectralBasis b = compute_spectral_basis(tetra, TransferConfig());
  EXPECT_EQ(b.functions.cols(), 11);
  EXPECT_EQ(b.low_band, 10);
  Mesh triangle;
  triangle.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  triangle.faces = {{0, 1, 2}};
  const SpectralBasis t = compute_spectral_basis(triangle, TransferConfig());
  EXPECT_EQ(t.functions.cols(), 2);
  EXPECT_EQ(t.low_band, 1);
  AugmentRng rng(1);
  MethodConfig cfg;
  Mesh copy = triangle;
  EXPECT_NO_THROW(apply_spectral_augmentation(copy, t, rng, cfg));
  EXPECT_TRUE(copy.positions[0].allFinite());

  TransferConfig bad;
  bad.spectral_eigenpairs = 2;
  EXPECT_THROW(compute_spectral_basis(tetra, bad), Error);
  // A basis of one mesh on another.
  Mesh other = bumpy_sphere();
  EXPECT_THROW(apply_spectral_augmentation(other, b, rng, cfg), Error);
  cfg.transfer.augment_probability = 1.5f;
  EXPECT_THROW(apply_random_augmentation(copy, t, rng, cfg), Error);
}

TEST(DisplaceRadially, MovesEachVertexAlongItsDirectionFromTheCentre) {
  const Mesh m = bumpy_sphere();
  Mesh moved = m;
  Eigen::VectorXd amount(m.positions.size());
  for (Eigen::Index i = 0; i < amount.size(); ++i) amount[i] = 0.01 * static_cast<double>(i % 7) - 0.03;
  displace_radially(moved, amount);
  const Eigen::Vector3d c = mean_of(m);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Eigen::Vector3d radial = (m.positions[i].cast<double>() - c).normalized();
    const Eigen::Vector3d d = (moved.positions[i] - m.positions[i]).cast<double>();
    EXPECT_NEAR(d.dot(radial), amount[i], 1e-6);
    EXPECT_LT((d - d.dot(radial) * radial).norm(), 1e-6);
  }
  EXPECT_THROW(displace_radially(moved, Eigen::VectorXd::Zero(3)), Error);
}

TEST(SpectralAugmentation, KeepsTopologyIsDeterministicPerSeedAndDiffersBetweenSeeds) {
  const Mesh source = bumpy_sphere();
  const MethodConfig cfg;
  const SpectralBasis basis = compute_spectral_basis(source, cfg.transfer);
  auto run = [&](std::uint64_t seed, SpectralChoice* choice_out) {
    Mesh m = source;
    AugmentRng rng(seed);
    const SpectralChoice c = apply_spectral_augmentation(m, basis, rng, cfg);
    if (choice_out) *choice_out = c;
    return m;
  };
  SpectralChoice c1, c1b, c2;
  const Mesh a = run(1, &c1), a_again = run(1, &c1b), b = run(2, &c2);
  EXPECT_EQ(a.faces, source.faces);
  EXPECT_EQ(a.positions.size(), source.positions.size());
  EXPECT_EQ(a.positions, a_again.positions);
  EXPECT_NE(a.positions, b.positions);
  expect_normalised(a, cfg);
  EXPECT_GE(c1.low_index, 0);
  EXPECT_LT(c1.low_index, basis.low_band);
  EXPECT_GE(c1.high_index, basis.low_band);
  EXPECT_LT(c1.high_index, basis.functions.cols());
  EXPECT_TRUE(c1.low_sign == 1 || c1.low_sign == -1);

  // Every index of both bands and both signs show up over many seeds.
  std::set<int> low, high, signs;
  for (std::uint64_t seed = 0; seed < 400; ++seed) {
    AugmentRng rng(seed);
    Mesh m = source;
    const SpectralChoice c = apply_spectral_augmentation(m, basis, rng, cfg);
    low.insert(c.low_index);
    high.insert(c.high_index);
    signs.insert(c.low_sign);
    signs.insert(c.high_sign);
  }
  EXPECT_EQ(low.size(), static_cast<size_t>(basis.low_band));
  EXPECT_EQ(high.size(), static_cast<size_t>(basis.functions.cols() - basis.low_band));
  EXPECT_EQ(signs.size(), 2u);
}

TEST(SpectralAugmentation, RadiusFollowsTheChosenEigenfunctions) {
  // On a round sphere the displaced radius is 0.6 + 0.25 (s1 phi_i + s2 phi_j) up to the
  // final rescale. Function 3 is in band l = 2 and 14 in band l = 3 (band 1, the coordinate
  // functions, would translate the sphere); neither has a first moment, so the centre stays.
  const Mesh sphere = test::icosphere(3);
  const MethodConfig cfg;
  const SpectralBasis basis = compute_spectral_basis(sphere, cfg.transfer);
  const SpectralChoice choice{3, 14, 1, -1};
  Mesh m = sphere;
  apply_spectral_augmentation(m, basis, choice, cfg);
  const Eigen::VectorXd field = basis.functions.col(3) - basis.functions.col(14);
  const Eigen::Vector3d c = mean_of(m);
  Eigen::VectorXd radius(m.positions.size()), expected(m.positions.size());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    radius[i] = (m.positions[i].cast<double>() - c).norm();
    expected[i] = cfg.geometry.normalize_scale + cfg.transfer.spectral_displacement * field[i];
  }
  // Equal up to one common scale factor.
  const double scale = radius.dot(expected) / expected.dot(expected);
  EXPECT_LT((radius - scale * expected).cwiseAbs().maxCoeff(), 0.01 * cfg.geometry.normalize_scale);
  EXPECT_GT(field.cwiseAbs().maxCoeff(), 0.3) << "the deformation is not small";
}

TEST(AxisAugmentation, StretchesOneAxisAndSquashesAnother) {
  const Mesh cube = test::box(1.f, 1.f, 1.f, 2);
  const MethodConfig cfg;
  std::set<std::pair<int, int>> seen;
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    Mesh m = cube;
    AugmentRng rng(seed);
    const AxisChoice c = apply_axis_augmentation(m, rng, cfg);
    ASSERT_NE(c.stretch_axis, c.squash_axis);
    seen.insert({c.stretch_axis, c.squash_axis});
    const int untouched = 3 - c.stretch_axis - c.squash_axis;
    const Eigen::Vector3d e = extents(m);
    EXPECT_NEAR(e[c.stretch_axis] / e[untouched], cfg.transfer.axis_stretch, 1e-5);
    EXPECT_NEAR(e[c.squash_axis] / e[untouched], cfg.transfer.axis_squash, 1e-5);
    EXPECT_EQ(m.faces, cube.faces);
    expect_normalised(m, cfg);
  }
  EXPECT_EQ(seen.size(), 6u) << "every ordered pair of axes occurs";
  Mesh m = cube;
  EXPECT_THROW(apply_axis_augmentation(m, AxisChoice{1, 1}, cfg), Error);
}

TEST(RandomAugmentation, EachAugmentationAppliesWithItsProbability) {
  const Mesh source = bumpy_sphere();
  MethodConfig cfg;
  const SpectralBasis basis = compute_spectral_basis(source, cfg.transfer);
  AugmentRng rng(3);
  int spectral = 0, axis = 0;
  const int trials = 300;
  for (int i = 0; i < trials; ++i) {
    Mesh m = source;
    const AugmentationRecord r = apply_random_augmentation(m, basis, rng, cfg);
    spectral += r.spectral;
    axis += r.axis;
    EXPECT_EQ(m.faces.size(), source.faces.size());
  }
  EXPECT_NEAR(spectral, trials / 2, 45);  // ~5 standard deviations
  EXPECT_NEAR(axis, trials / 2, 45);

  cfg.transfer.augment_probability = 0.f;
  Mesh untouched = source;
  const AugmentationRecord none = apply_random_augmentation(untouched, basis, rng, cfg);
  EXPECT_FALSE(none.spectral || none.axis);
  expect_normalised(untouched, cfg);
  Mesh plain = source;
  normalize_mesh(plain, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);
  EXPECT_EQ(untouched.positions, plain.positions);
}

}  // namespace
}  // namespace texture
