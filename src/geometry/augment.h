// Mesh augmentations for texture transfer (METHOD.md section 5): the concept is learnt from
// renders of deformed copies of the source mesh, so that it captures the texture rather than
// the exact shape.
// - spectral: displace vertices radially by 0.25 x (s1 phi_i + s2 phi_j), with phi the
//   range-normalised low-frequency Laplacian eigenfunctions, i one of the first 10, j one of
//   the others, s1, s2 random signs;
// - axis: stretch one random axis x1.6, squash another x0.7.
// Every augmentation starts from and ends with a mesh normalised as in METHOD.md section 2
// (normalize_mesh with MethodConfig::geometry), so its numbers mean the same on any input.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "core/method_config.h"
#include "geometry/mesh.h"

namespace texture {

// A seeded random source whose results are the same with every standard library.
// std::mt19937_64 is fully specified by the C++ standard (its output sequence is fixed), but
// std::uniform_int_distribution, std::uniform_real_distribution and std::bernoulli_distribution
// are not: libstdc++, libc++ and MSVC map the same engine output to different values. So the
// distributions used here are written out explicitly on top of the raw engine output.
class AugmentRng {
 public:
  explicit AugmentRng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t next() { return engine_(); }
  // Uniform in [0, 1): the top 53 bits of one draw, scaled by 2^-53 (exactly representable).
  double uniform01();
  // Uniform integer in [0, n), n >= 1, unbiased: draws below 2^64 mod n are rejected, so the
  // accepted range is a whole number of copies of [0, n).
  std::uint64_t uniform_index(std::uint64_t n);
  // +1 or -1 with equal probability (the top bit of one draw).
  int sign();
  // True with probability p.
  bool bernoulli(double p) { return uniform01() < p; }

 private:
  std::mt19937_64 engine_;
};

// The deformation basis of one mesh: computed once, reused for every augmented copy.
struct SpectralBasis {
  // n x K (K = spectral_eigenpairs - 1 on meshes with enough vertices): eigenfunctions 2..21
  // of L phi = lambda M phi, each divided by its range (max - min) over the referenced
  // vertices, so each spans an interval of length 1. Rows of unreferenced vertices are 0.
  Eigen::MatrixXd functions;
  Eigen::VectorXd eigenvalues;  // of the kept functions, ascending (the mesh's own scale)
  int low_band = 0;             // functions [0, low_band) are the low band, the rest the high band
  double solve_seconds = 0.0;   // wall time of the Laplacian + eigen solve
};

// Throws texture::Error when the mesh cannot carry a spectral deformation (fewer than three
// vertices with area, or a config outside its valid range).
SpectralBasis compute_spectral_basis(const Mesh& mesh, const TransferConfig& config);

struct SpectralChoice {
  int low_index = -1;   // column of SpectralBasis::functions, in the low band
  int high_index = -1;  // in the high band
  int low_sign = 1;
  int high_sign = 1;
};

struct AxisChoice {
  int stretch_axis = -1;  // 0 = x, 1 = y, 2 = z (of the normalised, y-up mesh)
  int squash_axis = -1;
};

// Moves each vertex by amount[i] along its unit direction from the vertex mean; a vertex at
// the mean stays where it is. amount.size() must equal the vertex count.
void displace_radially(Mesh& mesh, const Eigen::VectorXd& amount);

// Normalises the mesh, applies one spectral deformation drawn from `rng` (two eigenfunction
// indices, then two signs), renormalises. `basis` must come from this mesh's vertices.
SpectralChoice apply_spectral_augmentation(Mesh& mesh, const SpectralBasis& basis, AugmentRng& rng,
                                           const MethodConfig& config);
// The deterministic part, for a given choice.
void apply_spectral_augmentation(Mesh& mesh, const SpectralBasis& basis, const SpectralChoice& choice,
                                 const MethodConfig& config);

// Normalises the mesh, stretches one random axis and squashes another (scaling about the
// centre), renormalises.
AxisChoice apply_axis_augmentation(Mesh& mesh, AugmentRng& rng, const MethodConfig& config);
void apply_axis_augmentation(Mesh& mesh, const AxisChoice& choice, const MethodConfig& config);

struct AugmentationRecord {
  bool spectral = false;
  bool axis = false;
  SpectralChoice spectral_choice;
  AxisChoice axis_choice;
};

// What the reference does for every training render: spectral with probability p, then axis
// with probability p (p = augment_probability), each drawn from `rng`. The mesh is normalised
// on return whether or not anything was applied.
AugmentationRecord apply_random_augmentation(Mesh& mesh, const SpectralBasis& basis, AugmentRng& rng,
                                             const MethodConfig& config);

}  // namespace texture
