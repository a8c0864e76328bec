#include "transfer/dataset.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <set>
#include <string>

#include "core/error.h"
#include "core/seed_mix.h"
#include "image/mask.h"
#include "image/ops.h"
#include "paint/crop.h"
#include "paint/depth_prep.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/texture_sampling.h"

namespace texture {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rejection sampling of a view in a direction's sector: the rarest sector under the default
// numbers ("bottom", about 7% of the view distribution) needs ~15 draws on average. A sector
// that 100,000 draws never hit has (for practical purposes) probability zero under the config.
constexpr int kMaxViewDraws = 100000;

// Pixels of slack around the crop box when the frustum is fitted to the object, so that the
// rasterised silhouette's box (pixel-quantised) never reaches the image border.
constexpr float kFitMarginPixels = 4.f;

// One independent stream per (seed, index): splitmix64's finaliser over the seed and the
// index, so neighbouring indices and seeds give unrelated streams.
std::uint64_t sample_stream_seed(std::uint64_t seed, int index) {
  return mix64(seed ^ (kGoldenGamma * (static_cast<std::uint64_t>(index) + 1)));
}

void check_dataset_numbers(const MethodConfig& config, const DatasetOptions& options) {
  const TransferConfig& t = config.transfer;
  if (options.images_per_direction < 1 || options.images_per_direction > INT_MAX / kConceptDirectionCount)
    fail("dataset: images per direction must be in [1, " + std::to_string(INT_MAX / kConceptDirectionCount) + "]");
  if (!(std::isfinite(t.dataset_radius_min) && std::isfinite(t.dataset_radius_max) && t.dataset_radius_min > 0.f &&
        t.dataset_radius_max >= t.dataset_radius_min))
    fail("config: transfer.dataset_radius_min / dataset_radius_max must be finite with 0 < min <= max");
  if (!(t.dataset_upper_fraction >= 0.f && t.dataset_upper_fraction <= 1.f))
    fail("config: transfer.dataset_upper_fraction must be in [0, 1]");
  if (!(t.augment_probability >= 0.f && t.augment_probability <= 1.f))
    fail("config: transfer.augment_probability must be in [0, 1]");
  if (t.dataset_image_size < 8 || t.dataset_image_size > 8192)
    fail("config: transfer.dataset_image_size must be in [8, 8192]");
  if (t.dataset_render_size < 8 || t.dataset_render_size > 16384)
    fail("config: transfer.dataset_render_size must be in [8, 16384]");
  if (options.latent_size == 0 && t.dataset_image_size % 8 != 0)
    fail("config: transfer.dataset_image_size must be a multiple of 8 (the VAE's downsample factor)");
  if (options.latent_size < 0 || options.latent_size > t.dataset_image_size)
    fail("dataset: the latent size must be in [1, dataset_image_size] (0 = dataset_image_size / 8)");
  if (!(std::isfinite(config.crop.crop_scale) && config.crop.crop_scale > 0.f))
    fail("config: crop.crop_scale must be positive");
}

// 3 channels, as render_color samples them: grey is replicated, alpha dropped.
Image to_rgb(const Image& in) {
  if (in.channels == 3) return in;
  Image out(in.width, in.height, 3);
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x)
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = in.at(x, y, in.channels >= 3 ? c : 0);
  return out;
}

void check_texture(const Image& t, const std::string& what) {
  if (t.width < 1 || t.height < 1 || t.channels < 1 || t.channels > 4 ||
      t.data.size() != static_cast<std::size_t>(t.width) * t.height * t.channels)
    fail(what + ": malformed texture image");
  for (float v : t.data)
    if (!std::isfinite(v)) fail(what + ": the texture holds a non-finite value");
}

// The square [x0, x0 + side) x [y0, y0 + side) of `image`; pixels outside the image take `fill`.
Image crop_square(const Image& image, int x0, int y0, int side, const float* fill) {
  Image out(side, side, image.channels);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int sx = x0 + x, sy = y0 + y;
      const bool inside = sx >= 0 && sy >= 0 && sx < image.width && sy < image.height;
      for (int c = 0; c < image.channels; ++c) out.at(x, y, c) = inside ? image.at(sx, sy, c) : fill[c];
    }
  return out;
}

const char* axis_name(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

}  // namespace

TexturedMesh load_textured_mesh(const std::string& path, const MeshLoadOptions& options) {
  MeshLoadOptions o = options;
  o.load_textures = true;
  TexturedMesh out;
  out.mesh = load_mesh(path, o);
  Mesh& m = out.mesh;
  const std::string need = "texture learn needs a textured mesh: OBJ+MTL with map_Kd, or GLB with a base-colour texture";

  // The materials the faces use (all of them when the file assigns none per face).
  std::set<int> used;
  if (m.face_material.size() == m.faces.size()) {
    for (int f : m.face_material)
      if (f >= 0 && f < static_cast<int>(m.materials.size())) used.insert(f);
  } else {
    for (int i = 0; i < static_cast<int>(m.materials.size()); ++i) used.insert(i);
  }
  std::set<std::string> textures;  // distinct images (embedded ones are named by material)
  int textured = -1, untextured = -1;
  for (int i : used) {
    const Material& mat = m.materials[static_cast<std::size_t>(i)];
    if (mat.diffuse_texture.empty()) {
      untextured = i;
      continue;
    }
    textured = i;
    textures.insert(mat.diffuse_texture_path.empty() ? "#material" + std::to_string(i) : mat.diffuse_texture_path);
  }
  if (textured < 0) fail_file(path, "has no texture (" + need + ")");
  if (textures.size() > 1)
    fail_file(path, "has " + std::to_string(textures.size()) +
                        " different textures (texture learn needs one base-colour texture for the whole mesh; bake "
                        "them into one atlas first)");
  if (untextured >= 0)
    fail_file(path, "material '" + m.materials[static_cast<std::size_t>(untextured)].name +
                        "' has no texture while others have one (texture learn needs the texture on every face)");
  if (!m.has_uvs()) fail_file(path, "has a texture but no UVs (" + need + ")");

  out.texture = to_rgb(m.materials[static_cast<std::size_t>(textured)].diffuse_texture);
  check_texture(out.texture, path);
  for (Material& mat : m.materials) mat.diffuse_texture = Image();  // the pixels live in out.texture only
  const GeometryConfig g;
  normalize_mesh(m, g.normalize_scale, g.normalize_y_shift);
  return out;
}

SamplePlan plan_sample(const MethodConfig& config, const DatasetOptions& options, int index) {
  check_dataset_numbers(config, options);
  const int count = kConceptDirectionCount * options.images_per_direction;
  if (index < 0 || index >= count)
    fail("dataset: sample " + std::to_string(index) + " out of range (the data set has " + std::to_string(count) +
         " samples)");
  const TransferConfig& t = config.transfer;
  SamplePlan plan;
  plan.index = index;
  plan.direction = index / options.images_per_direction;
  const std::string wanted = kConceptDirections[plan.direction];
  AugmentRng rng(sample_stream_seed(options.seed, index));

  // The reference's rand_poses (biased_angles): the upper hemisphere with probability 0.7, each
  // hemisphere uniform over its area (cos polar uniform), azimuth uniform; restricted here to
  // the sample's sector by rejection, so the label always matches the view.
  bool found = false;
  for (int draw = 0; draw < kMaxViewDraws && !found; ++draw) {
    const bool upper = rng.bernoulli(t.dataset_upper_fraction);
    const double u = rng.uniform01();
    const double cos_polar = upper ? 1.0 - u : -u;  // upper (0, 1], lower (-1, 0]
    plan.view.polar_deg = static_cast<float>(std::acos(cos_polar) * 180.0 / kPi);
    plan.view.azimuth_deg = static_cast<float>(rng.uniform01() * 360.0);
    found = direction_word(plan.view, config.camera) == wanted;
  }
  if (!found)
    fail("dataset: no random view falls in the '" + wanted + "' sector (check camera.front_half_deg, " +
         "camera.overhead_deg and transfer.dataset_upper_fraction)");
  plan.view.radius = static_cast<float>(t.dataset_radius_min + (t.dataset_radius_max - t.dataset_radius_min) * rng.uniform01());
  for (float& c : plan.background) c = static_cast<float>(rng.uniform01());
  plan.spectral = rng.bernoulli(t.augment_probability);
  plan.axis = rng.bernoulli(t.augment_probability);
  plan.augment_seed = rng.next();
  return plan;
}

ConceptDataset::ConceptDataset(TexturedMesh source, const MethodConfig& config, const DatasetOptions& options)
    : source_(std::move(source)), config_(config), options_(options) {
  check_dataset_numbers(config_, options_);
  if (!source_.mesh.has_uvs()) fail("dataset: the source mesh has no UVs");
  if (source_.texture.empty()) fail("dataset: the source mesh has no texture");
  check_texture(source_.texture, "dataset");
  source_.texture = to_rgb(source_.texture);
  for (Material& mat : source_.mesh.materials) mat.diffuse_texture = Image();  // never copied per sample
  latent_size_ = options_.latent_size > 0 ? options_.latent_size : config_.transfer.dataset_image_size / 8;
  normalize_mesh(source_.mesh, config_.geometry.normalize_scale, config_.geometry.normalize_y_shift);
  // The same basis serves every sample: the augmentations only move vertices.
  basis_ = compute_spectral_basis(source_.mesh, config_.transfer);
}

int ConceptDataset::size() const { return kConceptDirectionCount * options_.images_per_direction; }

TrainingSample ConceptDataset::sample(int index) const {
  const SamplePlan plan = this->plan(index);
  const std::string what = "dataset sample " + std::to_string(index);
  TrainingSample s;
  s.index = index;
  s.direction = plan.direction;
  s.direction_word = kConceptDirections[plan.direction];
  s.azimuth_deg = plan.view.azimuth_deg;
  s.polar_deg = plan.view.polar_deg;
  s.radius = plan.view.radius;
  s.background = plan.background;

  // 1. The augmented copy (each augmentation normalises before and after itself).
  Mesh mesh = source_.mesh;
  AugmentRng rng(plan.augment_seed);
  if (plan.spectral) {
    const SpectralChoice c = apply_spectral_augmentation(mesh, basis_, rng, config_);
    // 1-based eigenfunction numbers with the constant one as number 0 (as `texture augment`).
    s.augmentations = "spectral(" + std::to_string(c.low_index + 1) + (c.low_sign > 0 ? "+" : "-") + "," +
                      std::to_string(c.high_index + 1) + (c.high_sign > 0 ? "+" : "-") + ")";
  }
  if (plan.axis) {
    const AxisChoice c = apply_axis_augmentation(mesh, rng, config_);
    if (!s.augmentations.empty()) s.augmentations += " ";
    s.augmentations += std::string("axis(stretch ") + axis_name(c.stretch_axis) + ", squash " +
                       axis_name(c.squash_axis) + ")";
  }
  if (s.augmentations.empty()) s.augmentations = "none";

  // 2. The camera of the view, its frustum fitted to the crop box. A crop of a wider render is
  //    the same picture as a narrower render from the same eye (the perspective depends on the
  //    eye only), so fitting the field of view renders the crop at full resolution and never
  //    cuts the object at the frame's edge, whatever the radius.
  const int render = config_.transfer.dataset_render_size;
  Camera camera = orbit_camera(plan.view, config_.camera, render);
  float lo_x = INFINITY, hi_x = -INFINITY, lo_y = INFINITY, hi_y = -INFINITY;
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f c = camera.to_camera(mesh.positions[static_cast<std::size_t>(f[k])]);
      const float depth = -c.z();
      // The mesh lies within normalize_scale of its mean (the look-at point by default).
      if (!(depth > 1e-3f))
        fail(what + ": the camera (radius " + std::to_string(plan.view.radius) +
             ") is inside or too close to the object; transfer.dataset_radius_min must exceed geometry.normalize_scale");
      lo_x = std::min(lo_x, c.x() / depth);
      hi_x = std::max(hi_x, c.x() / depth);
      lo_y = std::min(lo_y, c.y() / depth);
      hi_y = std::max(hi_y, c.y() / depth);
    }
  // Projected triangles lie within their projected corners, so this box holds the silhouette.
  const float half_box = 0.5f * config_.crop.crop_scale * std::max(hi_x - lo_x, hi_y - lo_y);
  const float reach = std::max(std::fabs(0.5f * (lo_x + hi_x)), std::fabs(0.5f * (lo_y + hi_y))) + half_box;
  const float tan_half = reach * (1.f + 2.f * kFitMarginPixels / static_cast<float>(render));
  if (!(tan_half > 0.f && std::isfinite(tan_half))) fail(what + ": the object has no extent in this view");
  camera.fov_deg = static_cast<float>(2.0 * std::atan(static_cast<double>(tan_half)) * 180.0 / kPi);

  // 3. Render, crop as the painting crops (paint/crop.h), resize; the depth of the same crop.
  const RasterFrame frame = rasterize(mesh, camera);
  require_object_in_frame(frame, what);
  const Image colour = render_color(frame, source_.texture, plan.background.data());
  Mask mask(frame.width, frame.height);
  mask.data = frame.mask;
  const CropBox box = get_nonzero_region(mask, config_.crop.crop_scale);
  // get_nonzero_region clips a box at the border; the fitted frustum keeps it inside, and should
  // rounding ever clip it, the box is squared again around its centre (outside = background).
  const int side = std::max(box.width(), box.height());
  const int x0 = box.min_w - (side - box.width()) / 2, y0 = box.min_h - (side - box.height()) / 2;
  const int size = config_.transfer.dataset_image_size;
  s.image = resize_bilinear(crop_square(colour, x0, y0, side, plan.background.data()), size, size);
  Image depth(frame.width, frame.height, 1);
  std::copy(frame.depth.begin(), frame.depth.end(), depth.data.begin());
  const float no_depth = 0.f;  // the render's background depth
  s.depth = prepare_depth(crop_square(depth, x0, y0, side, &no_depth), latent_size_);
  return s;
}

}  // namespace texture
