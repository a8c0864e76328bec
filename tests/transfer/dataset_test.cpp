// The transfer training data set (transfer/dataset.h): labels, determinism, framing, depth and
// the augmentation draws. Small sizes (64 px images from 96 px renders) keep each test fast.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "io/obj_export.h"
#include "geometry/procedural_meshes.h"
#include "render/camera.h"
#include "support/test_support.h"
#include "transfer/dataset.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

// A latitude-longitude sphere with its natural UVs (u = longitude, v = latitude) and a
// saturated two-colour checker texture, so that object pixels are easy to tell from any
// random background.
TexturedMesh textured_sphere(int rings = 12, int segments = 24) {
  TexturedMesh t;
  t.mesh = test::uv_sphere(rings, segments);
  t.texture = Image(16, 16, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool a = ((x / 4) + (y / 4)) % 2 == 0;
      t.texture.at(x, y, 0) = a ? 1.f : 0.f;
      t.texture.at(x, y, 1) = 0.f;
      t.texture.at(x, y, 2) = a ? 0.f : 1.f;
    }
  const GeometryConfig g;
  normalize_mesh(t.mesh, g.normalize_scale, g.normalize_y_shift);
  return t;
}

MethodConfig small_config() {
  MethodConfig c;
  c.transfer.dataset_image_size = 64;
  c.transfer.dataset_render_size = 96;
  return c;
}

DatasetOptions options(int k, std::uint64_t seed) {
  DatasetOptions o;
  o.images_per_direction = k;
  o.seed = seed;
  return o;
}

float l1(const Image& im, int x, int y, const std::array<float, 3>& c) {
  float d = 0.f;
  for (int k = 0; k < 3; ++k) d += std::fabs(im.at(x, y, k) - c[static_cast<std::size_t>(k)]);
  return d;
}

TEST(ConceptDataset, EverySampleIsLabelledWithTheDirectionOfItsView) {
  const MethodConfig config = small_config();
  const ConceptDataset data(textured_sphere(), config, options(2, 7));
  ASSERT_EQ(data.size(), 12);
  for (int i = 0; i < data.size(); ++i) {
    const TrainingSample s = data.sample(i);
    EXPECT_EQ(s.index, i);
    EXPECT_EQ(s.direction, i / 2);
    EXPECT_EQ(s.direction_word, kConceptDirections[i / 2]);
    ViewSpec v;
    v.azimuth_deg = s.azimuth_deg;
    v.polar_deg = s.polar_deg;
    v.radius = s.radius;
    EXPECT_EQ(direction_word(v, config.camera), s.direction_word) << "sample " << i;
    EXPECT_GE(s.radius, config.transfer.dataset_radius_min);
    EXPECT_LE(s.radius, config.transfer.dataset_radius_max);
    // The description matches the plan's decisions.
    const SamplePlan plan = data.plan(i);
    EXPECT_EQ(s.augmentations.find("spectral(") != std::string::npos, plan.spectral) << s.augmentations;
    EXPECT_EQ(s.augmentations.find("axis(") != std::string::npos, plan.axis) << s.augmentations;
    EXPECT_EQ(s.augmentations == "none", !plan.spectral && !plan.axis);
  }
}

TEST(ConceptDataset, ViewsFollowTheReferenceDistributionWithinEachSector) {
  // Many plans (no rendering): labels match, radius uniform in [1, 1.5], and in the four side
  // sectors (polar 40..140, symmetric about the equator) the upper hemisphere keeps its 70%.
  MethodConfig config;
  const DatasetOptions o = options(500, 3);
  int side = 0, upper = 0;
  double radius_sum = 0, overhead_cos_sum = 0;
  int overhead = 0;
  for (int i = 0; i < 6 * 500; ++i) {
    const SamplePlan p = plan_sample(config, o, i);
    ASSERT_EQ(direction_word(p.view, config.camera), kConceptDirections[p.direction]) << i;
    radius_sum += p.view.radius;
    if (p.direction < 4) {
      ++side;
      upper += p.view.polar_deg < 90.f;
    }
    if (p.direction == 4) {
      ++overhead;
      overhead_cos_sum += std::cos(p.view.polar_deg * 3.14159265358979 / 180.0);
    }
    for (float c : p.background) {
      EXPECT_GE(c, 0.f);
      EXPECT_LT(c, 1.f);
    }
  }
  EXPECT_NEAR(static_cast<double>(upper) / side, 0.7, 0.04);
  EXPECT_NEAR(radius_sum / (6 * 500), 1.25, 0.02);
  // Uniform over the cap's area: cos(polar) uniform in [cos 40, 1], mean 0.883.
  EXPECT_NEAR(overhead_cos_sum / overhead, 0.5 * (1.0 + std::cos(40.0 * 3.14159265358979 / 180.0)), 0.01);
}

TEST(ConceptDataset, SameSeedAndIndexGiveTheSameSampleInAnyOrder) {
  const MethodConfig config = small_config();
  const ConceptDataset a(textured_sphere(), config, options(2, 11));
  const ConceptDataset b(textured_sphere(), config, options(2, 11));
  const ConceptDataset other(textured_sphere(), config, options(2, 12));
  const TrainingSample later = a.sample(9);  // out of order first
  const TrainingSample first = a.sample(1);
  EXPECT_EQ(b.sample(1).image.data, first.image.data);
  EXPECT_EQ(b.sample(1).depth.data, first.depth.data);
  EXPECT_EQ(b.sample(9).image.data, later.image.data);
  EXPECT_EQ(a.sample(9).augmentations, later.augmentations);
  const TrainingSample o = other.sample(1);
  EXPECT_NE(o.image.data, first.image.data);
  EXPECT_NE(o.azimuth_deg, first.azimuth_deg);
}

TEST(ConceptDataset, ImageIsTheObjectCroppedOnASolidBackgroundWithLatentDepth) {
  const MethodConfig config = small_config();
  const ConceptDataset data(textured_sphere(), config, options(2, 5));
  const int size = config.transfer.dataset_image_size;
  EXPECT_EQ(data.latent_size(), size / 8);
  for (int i = 0; i < data.size(); ++i) {
    const TrainingSample s = data.sample(i);
    ASSERT_EQ(s.image.width, size);
    ASSERT_EQ(s.image.height, size);
    ASSERT_EQ(s.image.channels, 3);
    for (int cy : {0, size - 1})
      for (int cx : {0, size - 1}) EXPECT_LT(l1(s.image, cx, cy, s.background), 1e-5f) << "sample " << i;
    // The object: pixels far from the background colour, whose box fills the crop up to the
    // crop margin (box side = crop_scale x the object's extent).
    int lo_x = size, hi_x = -1, lo_y = size, hi_y = -1, object = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        if (l1(s.image, x, y, s.background) > 0.05f) {
          ++object;
          lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x), lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
        }
    EXPECT_GT(object, size * size / 4) << "sample " << i;
    const int extent = std::max(hi_x - lo_x + 1, hi_y - lo_y + 1);
    EXPECT_GT(extent, 0.8 * size / config.crop.crop_scale) << "sample " << i;
    EXPECT_LE(extent, size);
    for (float v : s.image.data) ASSERT_TRUE(v >= 0.f && v <= 1.f);

    const int n = data.latent_size();
    ASSERT_EQ(s.depth.width, n);
    ASSERT_EQ(s.depth.height, n);
    ASSERT_EQ(s.depth.channels, 1);
    float lo = 2.f, hi = -2.f;
    for (float v : s.depth.data) lo = std::min(lo, v), hi = std::max(hi, v);
    EXPECT_FLOAT_EQ(lo, -1.f);
    EXPECT_FLOAT_EQ(hi, 1.f);
    // The object (centre) is nearer than the background (corner).
    EXPECT_GT(s.depth.at(n / 2, n / 2), s.depth.at(0, 0) + 0.5f) << "sample " << i;
  }
}

TEST(ConceptDataset, AugmentationsAreDrawnWithProbabilityOneHalfEach) {
  const MethodConfig config;
  const DatasetOptions o = options(1000, 21);
  int spectral = 0, axis = 0, both = 0;
  const int n = 6 * 1000;
  for (int i = 0; i < n; ++i) {
    const SamplePlan p = plan_sample(config, o, i);
    spectral += p.spectral, axis += p.axis, both += p.spectral && p.axis;
  }
  // Binomial(6000, 0.5): standard deviation 0.0065.
  EXPECT_NEAR(static_cast<double>(spectral) / n, 0.5, 0.03);
  EXPECT_NEAR(static_cast<double>(axis) / n, 0.5, 0.03);
  EXPECT_NEAR(static_cast<double>(both) / n, 0.25, 0.03);  // independent
}

TEST(ConceptDataset, AugmentationsChangeTheRenderedShape) {
  // The draw order puts the view and background before the decisions, so the same seed and
  // index give the same view whether or not the augmentations are on.
  MethodConfig plain = small_config();
  plain.transfer.augment_probability = 0.f;
  MethodConfig deformed = small_config();
  deformed.transfer.augment_probability = 1.f;
  const ConceptDataset a(textured_sphere(), plain, options(1, 4));
  const ConceptDataset b(textured_sphere(), deformed, options(1, 4));
  const TrainingSample s = a.sample(0), t = b.sample(0);
  EXPECT_EQ(s.azimuth_deg, t.azimuth_deg);
  EXPECT_EQ(s.augmentations, "none");
  EXPECT_NE(t.augmentations.find("spectral("), std::string::npos);
  EXPECT_NE(t.augmentations.find("axis("), std::string::npos);
  EXPECT_NE(s.depth.data, t.depth.data);
}

TEST(ConceptDataset, BadInputIsAnError) {
  const MethodConfig config = small_config();
  TexturedMesh untextured = textured_sphere();
  untextured.texture = Image();
  EXPECT_THROW(ConceptDataset(untextured, config, options(1, 0)), Error);
  const ConceptDataset data(textured_sphere(), config, options(1, 0));
  EXPECT_THROW(data.sample(6), Error);
  EXPECT_THROW(data.sample(-1), Error);
  EXPECT_THROW(plan_sample(config, options(0, 0), 0), Error);
  // No lower-hemisphere views: "bottom" cannot be drawn, which is a clear error, not a hang.
  MethodConfig top = config;
  top.transfer.dataset_upper_fraction = 1.f;
  EXPECT_NO_THROW(plan_sample(top, options(1, 0), 4));
  EXPECT_THROW(plan_sample(top, options(1, 0), 5), Error);
  MethodConfig odd = config;
  odd.transfer.dataset_image_size = 60;  // not a multiple of the VAE's 8
  EXPECT_THROW(plan_sample(odd, options(1, 0), 0), Error);
}

TEST(LoadTexturedMesh, ReadsTheTextureAndRefusesAnUntexturedMesh) {
  const fs::path dir = test::temp_dir("dataset_load");
  const TexturedMesh sphere = textured_sphere();
  save_obj((dir / "textured.obj").string(), sphere.mesh, &sphere.texture);
  save_obj((dir / "plain.obj").string(), sphere.mesh, nullptr);

  const TexturedMesh t = load_textured_mesh((dir / "textured.obj").string(), {});
  EXPECT_EQ(t.texture.width, 16);
  EXPECT_EQ(t.texture.channels, 3);
  EXPECT_TRUE(t.mesh.has_uvs());
  EXPECT_FALSE(t.mesh.has_texture());  // the pixels live in TexturedMesh::texture only
  double max_norm = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : t.mesh.positions) mean += p.cast<double>();
  mean /= static_cast<double>(t.mesh.positions.size());
  for (const auto& p : t.mesh.positions) max_norm = std::max(max_norm, (p.cast<double>() - mean).norm());
  EXPECT_NEAR(max_norm, GeometryConfig{}.normalize_scale, 1e-4);

  const std::string plain = (dir / "plain.obj").string();
  try {
    load_textured_mesh(plain, {});
    FAIL() << "an untextured mesh was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), plain + ": has no texture (texture learn needs a textured mesh: OBJ+MTL with "
                                             "map_Kd, or GLB with a base-colour texture)");
  }
  EXPECT_THROW(load_textured_mesh((dir / "missing.obj").string(), {}), Error);
}

}  // namespace
}  // namespace texture
