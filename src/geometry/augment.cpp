#include "geometry/augment.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/stopwatch.h"
#include "geometry/laplacian.h"

namespace texture {
namespace {

constexpr int kMaxEigenpairs = 1000;  // far beyond any useful deformation basis

void check_config(const TransferConfig& c) {
  if (c.spectral_eigenpairs < 3 || c.spectral_eigenpairs > kMaxEigenpairs)
    fail("config: transfer.spectral_eigenpairs must be in [3, " + std::to_string(kMaxEigenpairs) + "]");
  if (c.spectral_low_band < 1) fail("config: transfer.spectral_low_band must be at least 1");
  if (!std::isfinite(c.spectral_displacement)) fail("config: transfer.spectral_displacement must be finite");
  if (!(c.axis_stretch > 0.f) || !std::isfinite(c.axis_stretch))
    fail("config: transfer.axis_stretch must be a positive number");
  if (!(c.axis_squash > 0.f) || !std::isfinite(c.axis_squash))
    fail("config: transfer.axis_squash must be a positive number");
  if (!(c.augment_probability >= 0.f && c.augment_probability <= 1.f))
    fail("config: transfer.augment_probability must be in [0, 1]");
}

void normalize(Mesh& mesh, const MethodConfig& config) {
  normalize_mesh(mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
}

// Shading normals follow the deformed surface.
void refresh_normals(Mesh& mesh) {
  if (mesh.has_normals()) compute_vertex_normals(mesh);
}

Eigen::Vector3d vertex_mean(const Mesh& mesh) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : mesh.positions) mean += p.cast<double>();
  return mean / static_cast<double>(std::max<std::size_t>(mesh.positions.size(), 1));
}

}  // namespace

double AugmentRng::uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

std::uint64_t AugmentRng::uniform_index(std::uint64_t n) {
  if (n == 0) fail("AugmentRng::uniform_index: empty range");
  const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
  for (;;) {
    const std::uint64_t x = engine_();
    if (x >= threshold) return x % n;
  }
}

int AugmentRng::sign() { return (engine_() >> 63) ? 1 : -1; }

SpectralBasis compute_spectral_basis(const Mesh& mesh, const TransferConfig& config) {
  check_config(config);
  const auto start = SteadyClock::now();
  const CotanLaplacian laplacian = build_cotan_laplacian(mesh);
  const LaplaceSpectrum spectrum = smallest_eigenpairs(laplacian, config.spectral_eigenpairs);
  const int kept = static_cast<int>(spectrum.eigenvalues.size()) - 1;  // drop the constant one
  if (kept < 2)
    fail("spectral augmentation needs a mesh with at least three vertices on triangles of positive area");

  SpectralBasis basis;
  basis.eigenvalues = spectrum.eigenvalues.tail(kept);
  basis.functions = spectrum.eigenvectors.rightCols(kept);
  for (int c = 0; c < kept; ++c) {
    double lo = INFINITY, hi = -INFINITY;
    for (Eigen::Index i = 0; i < basis.functions.rows(); ++i) {
      if (!(laplacian.mass[i] > 0.0)) continue;
      lo = std::min(lo, basis.functions(i, c));
      hi = std::max(hi, basis.functions(i, c));
    }
    const double range = hi - lo;
    // A function with no range carries no deformation (only possible through round-off).
    if (range > 0.0) basis.functions.col(c) /= range;
    else basis.functions.col(c).setZero();
  }
  // The low band keeps the configured size unless the mesh is too small to leave a high band.
  basis.low_band = std::min(config.spectral_low_band, kept - 1);
  basis.solve_seconds =
      seconds_since(start);
  return basis;
}

void displace_radially(Mesh& mesh, const Eigen::VectorXd& amount) {
  if (amount.size() != static_cast<Eigen::Index>(mesh.positions.size()))
    fail("displace_radially: " + std::to_string(amount.size()) + " amounts for " +
         std::to_string(mesh.positions.size()) + " vertices");
  const Eigen::Vector3d centre = vertex_mean(mesh);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3d offset = mesh.positions[i].cast<double>() - centre;
    const double length = offset.norm();
    if (!(length > 0.0)) continue;
    mesh.positions[i] = (mesh.positions[i].cast<double>() + amount[i] * offset / length).cast<float>();
  }
}

SpectralChoice apply_spectral_augmentation(Mesh& mesh, const SpectralBasis& basis, AugmentRng& rng,
                                           const MethodConfig& config) {
  const int kept = static_cast<int>(basis.functions.cols());
  if (basis.low_band < 1 || basis.low_band >= kept) fail("spectral augmentation: the basis has no high band");
  SpectralChoice choice;
  choice.low_index = static_cast<int>(rng.uniform_index(basis.low_band));
  choice.high_index = basis.low_band + static_cast<int>(rng.uniform_index(kept - basis.low_band));
  choice.low_sign = rng.sign();
  choice.high_sign = rng.sign();
  apply_spectral_augmentation(mesh, basis, choice, config);
  return choice;
}

void apply_spectral_augmentation(Mesh& mesh, const SpectralBasis& basis, const SpectralChoice& choice,
                                 const MethodConfig& config) {
  check_config(config.transfer);
  if (basis.functions.rows() != static_cast<Eigen::Index>(mesh.positions.size()))
    fail("spectral augmentation: the basis was computed for another mesh (" +
         std::to_string(basis.functions.rows()) + " vertices, this one has " +
         std::to_string(mesh.positions.size()) + ")");
  const int kept = static_cast<int>(basis.functions.cols());
  if (choice.low_index < 0 || choice.low_index >= kept || choice.high_index < 0 || choice.high_index >= kept)
    fail("spectral augmentation: eigenfunction index out of range");
  normalize(mesh, config);
  const Eigen::VectorXd amount =
      static_cast<double>(config.transfer.spectral_displacement) *
      (choice.low_sign * basis.functions.col(choice.low_index) +
       choice.high_sign * basis.functions.col(choice.high_index));
  displace_radially(mesh, amount);
  normalize(mesh, config);
  refresh_normals(mesh);
}

AxisChoice apply_axis_augmentation(Mesh& mesh, AugmentRng& rng, const MethodConfig& config) {
  AxisChoice choice;
  choice.stretch_axis = static_cast<int>(rng.uniform_index(3));
  const int others[3][2] = {{1, 2}, {0, 2}, {0, 1}};
  choice.squash_axis = others[choice.stretch_axis][rng.uniform_index(2)];
  apply_axis_augmentation(mesh, choice, config);
  return choice;
}

void apply_axis_augmentation(Mesh& mesh, const AxisChoice& choice, const MethodConfig& config) {
  check_config(config.transfer);
  if (choice.stretch_axis < 0 || choice.stretch_axis > 2 || choice.squash_axis < 0 || choice.squash_axis > 2 ||
      choice.stretch_axis == choice.squash_axis)
    fail("axis augmentation: the stretch and squash axes must be two different axes of x, y, z");
  normalize(mesh, config);
  const Eigen::Vector3d centre = vertex_mean(mesh);
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  scale[choice.stretch_axis] = config.transfer.axis_stretch;
  scale[choice.squash_axis] = config.transfer.axis_squash;
  for (auto& p : mesh.positions)
    p = (centre + scale.cwiseProduct(p.cast<double>() - centre)).cast<float>();
  normalize(mesh, config);
  refresh_normals(mesh);
}

AugmentationRecord apply_random_augmentation(Mesh& mesh, const SpectralBasis& basis, AugmentRng& rng,
                                             const MethodConfig& config) {
  check_config(config.transfer);
  AugmentationRecord record;
  normalize(mesh, config);
  const double p = config.transfer.augment_probability;
  if (rng.bernoulli(p)) {
    record.spectral = true;
    record.spectral_choice = apply_spectral_augmentation(mesh, basis, rng, config);
  }
  if (rng.bernoulli(p)) {
    record.axis = true;
    record.axis_choice = apply_axis_augmentation(mesh, rng, config);
  }
  return record;
}

}  // namespace texture
