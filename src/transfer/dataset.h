// The training data set of texture transfer (METHOD.md section 5): renders of the textured
// source mesh, each from a random view and of a randomly augmented copy of the mesh, on a random
// solid background, cropped to the object, with the depth conditioning the depth UNet expects,
// and labelled with the direction word of the view. docs/TRANSFER.md "Training data set"
// describes every choice; the numbers are in MethodConfig::transfer (dataset_*).
//
// A sample is a pure function of (seed, index): `texture learn` can resume at any step and see
// exactly the images an uninterrupted run would have seen, and `texture dataset` writes the same
// images the training uses.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/method_config.h"
#include "geometry/augment.h"
#include "geometry/mesh.h"
#include "image/image.h"
#include "io/mesh_io.h"

namespace texture {

// The source of a concept: a mesh with UVs, normalised (normalize_mesh with the default
// GeometryConfig), and its base-colour texture (3 channels). The texture lives here only: the
// mesh's materials keep their names and paths but not the pixels, so copying the mesh (once per
// sample) does not copy the texture.
struct TexturedMesh {
  Mesh mesh;
  Image texture;
};

// Loads MESH with its base-colour texture (OBJ + MTL map_Kd, GLB / glTF embedded
// baseColorTexture). Errors "PATH: has no texture (texture learn needs a textured mesh: OBJ+MTL
// with map_Kd, or GLB with a base-colour texture)" when there is none, the same requirement when
// the mesh has a texture but no UVs, and "PATH: has N different textures ..." when the faces use
// more than one (one atlas is needed). `options.load_textures` is forced on.
TexturedMesh load_textured_mesh(const std::string& path, const MeshLoadOptions& options);

// The six direction words, in label order (TrainingSample::direction indexes this).
inline constexpr const char* kConceptDirections[6] = {"front", "left", "back", "right", "overhead", "bottom"};
inline constexpr int kConceptDirectionCount = 6;

struct TrainingSample {
  int index = 0;
  Image image;  // S x S x 3 in [0, 1] (S = transfer.dataset_image_size): the textured render on
                // a random solid background, cropped to the object (square) and resized
  Image depth;  // latent x latent x 1 (DatasetOptions::latent_size, S / 8 by default), prepared as
                // the depth UNet expects (paint/depth_prep.h prepare_depth on the same crop)
  int direction = 0;           // index into kConceptDirections
  std::string direction_word;  // kConceptDirections[direction]
  float azimuth_deg = 0, polar_deg = 0, radius = 0;
  std::array<float, 3> background{0.f, 0.f, 0.f};  // the solid background colour
  std::string augmentations;  // e.g. "spectral(8+,18-) axis(stretch z, squash x)" or "none"
};

struct DatasetOptions {
  int images_per_direction = TransferConfig{}.dataset_images_per_direction;  // 256
  std::uint64_t seed = 0;
  // Side of TrainingSample::depth: the UNet's latent size, dataset_image_size divided by the VAE's
  // downsample factor. 0 = dataset_image_size / 8 (Stable Diffusion's VAE); a trainer with
  // another VAE (the tiny test models) sets image_size / vae.downsample_factor().
  int latent_size = 0;
};

// Everything random about one sample, drawn without touching the mesh (cheap): the view, the
// background and which augmentations apply. The augmentations' own choices (eigenfunctions,
// signs, axes) are drawn from `augment_seed` when the mesh is deformed.
struct SamplePlan {
  int index = 0;
  int direction = 0;
  ViewSpec view;
  std::array<float, 3> background{0.f, 0.f, 0.f};
  bool spectral = false;
  bool axis = false;
  std::uint64_t augment_seed = 0;
};

// The plan of sample `index` (0 <= index < 6 * images_per_direction): direction = index /
// images_per_direction; the view is drawn from the reference's distribution (radius uniform in
// [dataset_radius_min, dataset_radius_max], azimuth uniform, upper hemisphere with probability
// dataset_upper_fraction, uniform over the hemisphere's area) conditioned on its direction word
// (render/camera.h direction_word with config.camera) being the sample's direction, by rejection.
// Error for an index out of range, invalid dataset numbers, or a direction the view
// distribution cannot produce (e.g. dataset_upper_fraction = 1 leaves no "bottom" view).
SamplePlan plan_sample(const MethodConfig& config, const DatasetOptions& options, int index);

class ConceptDataset {
 public:
  // Normalises the mesh with config.geometry and computes the spectral basis once (the expensive
  // part: seconds on a large mesh). Error for an untextured source, invalid options or a mesh that
  // cannot carry a spectral deformation.
  ConceptDataset(TexturedMesh source, const MethodConfig& config, const DatasetOptions& options);

  int size() const;  // 6 * images_per_direction
  int images_per_direction() const { return options_.images_per_direction; }
  int latent_size() const { return latent_size_; }
  const SpectralBasis& spectral_basis() const { return basis_; }

  SamplePlan plan(int index) const { return plan_sample(config_, options_, index); }
  // Deterministic in (seed, index): the same index always gives the same sample, in any order
  // and on any thread (the dataset is not modified). index / images_per_direction = direction.
  TrainingSample sample(int index) const;

 private:
  TexturedMesh source_;
  MethodConfig config_;
  DatasetOptions options_;
  SpectralBasis basis_;
  int latent_size_ = 0;
};

}  // namespace texture
