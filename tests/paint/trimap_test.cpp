// Synthetic trimap cases of issue 3 (a never-seen region is all generate; seen head-on then
// obliquely is keep; seen obliquely then head-on is refine), the same rules on a real mesh
// (CGAL's cow, two views of the default schedule, the first painted through the projection),
// the mode selection, crop and checkerboard rules on small hand-checked inputs, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "atlas/unwrap.h"
#include "core/error.h"
#include "image/ops.h"
#include "io/mesh_io.h"
#include "paint/checkerboard.h"
#include "paint/crop.h"
#include "paint/depth_prep.h"
#include "paint/projection.h"
#include "paint/texel_taps.h"
#include "paint/trimap.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "support/test_support.h"

namespace texture {
namespace {

constexpr int kSize = 64;

// A disc object of radius 22 in a 64x64 view, uniformly coloured `colour`, with a z-normal
// of `z` and a z cache of `cache` on the object (0 on the background, as the meta render).
TrimapInputs disc_view(const std::array<float, 3>& colour, float z, float cache) {
  TrimapInputs in;
  in.rgb_raw = Image(kSize, kSize, 3, 0.5f);  // grey background, far from the sentinel
  in.depth = Image(kSize, kSize, 1, 0.f);
  in.z_normals = Image(kSize, kSize, 1, 0.72f);  // background: the last face's normal
  in.z_cache = Image(kSize, kSize, 1, 0.f);
  in.edited = Image(kSize, kSize, 1, 0.f);
  in.mask = Mask(kSize, kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const float dx = x - 31.5f, dy = y - 31.5f;
      if (dx * dx + dy * dy > 22.f * 22.f) continue;
      for (int c = 0; c < 3; ++c) in.rgb_raw.at(x, y, c) = colour[c];
      in.depth.at(x, y) = 0.75f;
      in.z_normals.at(x, y) = z;
      in.z_cache.at(x, y) = cache;
      in.mask.at(x, y) = 1;
    }
  return in;
}

std::size_t count_on_object(const Mask& m, const Mask& object) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < m.size(); ++i) n += m.data[i] && object.data[i];
  return n;
}

const TrimapConfig kCfg = MethodConfig().trimap;
const std::array<float, 3> kPainted{0.2f, 0.6f, 0.3f};

TEST(TrimapSynthetic, NeverSeenRegionIsAllGenerate) {
  const TrimapInputs in = disc_view(kCfg.default_color, 0.9f, 0.f);
  const Trimap t = calculate_trimap(in, TrimapMode::generation, kCfg);
  const std::size_t object = in.mask.count();
  ASSERT_GT(object, 1000u);
  EXPECT_EQ(count_on_object(t.generate, in.mask), object);
  EXPECT_EQ(count_on_object(t.update, in.mask), object);
  EXPECT_EQ(t.refine.count(), 0u);
  // The 19x19 dilation reaches 9 pixels past the silhouette (the disc's top row is 10), and
  // stays in the update mask even outside the object (a reference quirk).
  ASSERT_EQ(in.mask.at(31, 10), 1);
  ASSERT_EQ(in.mask.at(31, 9), 0);
  EXPECT_EQ(t.update.at(31, 1), 1);
  EXPECT_EQ(t.update.at(31, 0), 0);
}

TEST(TrimapSynthetic, SeenHeadOnThenObliquelyIsKeep) {
  const TrimapInputs in = disc_view(kPainted, 0.3f, 0.95f);
  const Trimap t = calculate_trimap(in, TrimapMode::generation, kCfg);
  EXPECT_EQ(t.generate.count(), 0u);
  EXPECT_EQ(t.refine.count(), 0u);
  EXPECT_EQ(t.update.count(), 0u);
  EXPECT_EQ(t.update_ratio, 0.f);
}

TEST(TrimapSynthetic, SeenObliquelyThenHeadOnIsRefine) {
  const TrimapInputs in = disc_view(kPainted, 0.95f, 0.3f);
  const Trimap t = calculate_trimap(in, TrimapMode::generation, kCfg);
  EXPECT_EQ(t.generate.count(), 0u);
  // The 5x5 opening keeps a disc; the update is restricted to the 7x7-eroded object.
  EXPECT_EQ(t.refine.count(), in.mask.count());
  EXPECT_EQ(t.update.count(), t.object_eroded.count());
  EXPECT_GT(t.update.count(), 1000u);
  // Equal to cache + threshold is not better (strict >).
  const Trimap same = calculate_trimap(disc_view(kPainted, 0.5f, 0.3f), TrimapMode::generation, kCfg);
  EXPECT_EQ(same.refine.count(), 0u);
}

TEST(TrimapSynthetic, InitialTextureRefinesWithoutCacheAndEditNeedsTheEditMask) {
  TrimapInputs in = disc_view(kPainted, 0.95f, 0.f);
  // Generation: a zero cache is "never painted", so no refine.
  EXPECT_EQ(calculate_trimap(in, TrimapMode::generation, kCfg).refine.count(), 0u);
  // Text refinement of an initial texture: the whole object is refined.
  EXPECT_EQ(calculate_trimap(in, TrimapMode::initial_texture, kCfg).refine.count(), in.mask.count());
  // Scribble editing: only around the edited texels (dilated 31x31, within the object).
  EXPECT_EQ(calculate_trimap(in, TrimapMode::scribble_edit, kCfg).refine.count(), 0u);
  for (int y = 31; y < 33; ++y)
    for (int x = 31; x < 33; ++x) in.edited.at(x, y) = 1.f;
  const Trimap e = calculate_trimap(in, TrimapMode::scribble_edit, kCfg);
  EXPECT_EQ(e.refine_dilated.count(), 32u * 32u);  // 2x2 dilated by 31x31, inside the disc
  EXPECT_EQ(e.refine.count(), 32u * 32u);
  // Bad angles are not refined in editing.
  in.z_normals = Image(kSize, kSize, 1, 0.35f);
  EXPECT_EQ(calculate_trimap(in, TrimapMode::scribble_edit, kCfg).refine.count(), 0u);
}

// --- A real mesh: CGAL's cow, views 0 and 1 of the default schedule ------------------------
// The expectations are computed here from the rasteriser's per-pixel data (UVs, normal z,
// mask) and the atlas texels, with brute-force window tests, never through calculate_trimap
// or image/ops.

// True when every pixel of the k x k window centred at (x, y) satisfies `pred` (pixels outside
// the image satisfy it when `outside` is true).
template <typename Pred>
bool window_all(int x, int y, int k, int w, int h, bool outside, Pred pred) {
  for (int dy = -(k / 2); dy <= k / 2; ++dy)
    for (int dx = -(k / 2); dx <= k / 2; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= w || yy >= h) {
        if (!outside) return false;
        continue;
      }
      if (!pred(static_cast<std::size_t>(yy) * w + xx)) return false;
    }
  return true;
}

// Per pixel of a view: whether all / none of the texels its colour lookup reads (the bilinear
// footprint of its UV, grid_sample's convention: x = u W - 0.5, y = (1 - v) H - 0.5, clamped)
// hold a painted value. Recomputed here rather than through texel_taps.
enum class Footprint : std::uint8_t { background, unpainted, painted, mixed };
std::vector<Footprint> footprints(const RasterFrame& f, const std::vector<std::uint8_t>& painted, int n) {
  std::vector<Footprint> out(f.pixels(), Footprint::background);
  for (std::size_t i = 0; i < f.pixels(); ++i) {
    if (!f.mask[i]) continue;
    const float u = std::min(std::max(f.uv[2 * i], 0.f), 1.f), v = std::min(std::max(f.uv[2 * i + 1], 0.f), 1.f);
    const float x = std::min(std::max(u * n - 0.5f, 0.f), n - 1.f), y = std::min(std::max((1 - v) * n - 0.5f, 0.f), n - 1.f);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    int seen = 0, read = 0;
    for (int dy = 0; dy <= 1; ++dy)
      for (int dx = 0; dx <= 1; ++dx) {
        // Corners past the last row / column, or with a (float) zero weight, are not read.
        const float wx = dx ? x - x0 : 1 - (x - x0), wy = dy ? y - y0 : 1 - (y - y0);
        if (x0 + dx >= n || y0 + dy >= n || wx * wy == 0.f) continue;
        ++read;
        seen += painted[static_cast<std::size_t>(y0 + dy) * n + x0 + dx];
      }
    out[i] = seen == 0 ? Footprint::unpainted : seen == read ? Footprint::painted : Footprint::mixed;
  }
  return out;
}

TEST(TrimapOnCgalMesh, CowSecondViewAgainstPerPixelExpectations) {
  const std::filesystem::path cow = test::cgal_meshes_dir() / "cow.off";
  ASSERT_TRUE(std::filesystem::exists(cow)) << cow;
  MethodConfig cfg;
  const int size = 384, n = 128;  // ~8 pixels per texel: the footprints are dense
  Mesh mesh = load_mesh(cow.string());
  UnwrapOptions uo;
  uo.resolution = n;
  unwrap(mesh, uo);
  normalize_mesh(mesh, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);
  const TrimapConfig& tc = cfg.trimap;
  const Image background(size, size, 3, 0.5f);  // grey: far from the sentinel
  Image atlas(n, n, 3), meta(n, n, 3, 0.f);
  for (std::size_t i = 0; i < static_cast<std::size_t>(n) * n; ++i)
    for (int c = 0; c < 3; ++c) atlas.data[3 * i + c] = tc.default_color[c];

  auto trimap_of = [&](const RasterFrame& f) {
    const Image rgb_raw = render_from_frame(f, atlas, &background, true);
    const Image meta_render = render_from_frame(f, meta, nullptr, false);
    return calculate_trimap(trimap_inputs_from_render(f, rgb_raw, meta_render), TrimapMode::generation, tc);
  };

  // View 1: the atlas is empty, so every object pixel is an exact generate pixel and nothing
  // is refined.
  const RasterFrame f1 = rasterize(mesh, orbit_camera(cfg.camera.views[0], cfg.camera, size));
  const Trimap t1 = trimap_of(f1);
  ASSERT_GT(object_pixel_count(f1), 5000u);
  for (std::size_t i = 0; i < f1.pixels(); ++i) {
    ASSERT_EQ(t1.exact_generate.data[i], f1.mask[i]) << "pixel " << i;
    if (f1.mask[i]) ASSERT_EQ(t1.update.data[i], 1) << "pixel " << i;
  }
  EXPECT_EQ(t1.refine.count(), 0u);

  // Paint view 1 through the projection with colours far from the sentinel (green > 0.5).
  Image painting(size, size, 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      painting.at(x, y, 0) = 0.2f + 0.3f * x / size;
      painting.at(x, y, 1) = 0.7f;
      painting.at(x, y, 2) = 0.2f + 0.3f * y / size;
    }
  Image z1(size, size, 1);
  for (std::size_t i = 0; i < f1.pixels(); ++i) z1.data[i] = std::min(std::max(f1.normal_z[i], 0.f), 1.f);
  Image z_cache = render_from_frame(f1, meta, nullptr, false);
  ProjectBackInputs pb{&f1, background, painting, t1.update, z1};
  project_back(pb, z_cache, atlas, meta, cfg.projection);

  // The painted texels, read off the atlas: everything that no longer holds the sentinel.
  std::vector<std::uint8_t> painted(static_cast<std::size_t>(n) * n, 0);
  for (std::size_t t = 0; t < painted.size(); ++t)
    for (int c = 0; c < 3; ++c) painted[t] |= atlas.data[3 * t + c] != tc.default_color[c];

  // View 2 (azimuth 45).
  const RasterFrame f2 = rasterize(mesh, orbit_camera(cfg.camera.views[1], cfg.camera, size));
  const Trimap t2 = trimap_of(f2);
  const std::vector<Footprint> fp = footprints(f2, painted, n);
  // The stored z-normal a pixel sees (the meta texture's render) and the new one.
  const Image stored = render_from_frame(f2, meta, nullptr, false);
  auto z_new = [&](std::size_t i) { return std::min(std::max(f2.normal_z[i], 0.f), 1.f); };
  auto z_old = [&](std::size_t i) { return std::min(std::max(stored.data[i * stored.channels], 0.f), 1.f); };
  auto better = [&](std::size_t i) { return f2.mask[i] && z_old(i) > 0.f && z_new(i) > z_old(i) + tc.z_update_thr; };
  auto not_better = [&](std::size_t i) { return !f2.mask[i] || z_new(i) <= z_old(i) + tc.z_update_thr; };
  // Pixels that may be generate: unpainted or partly painted footprints (a blend may or may
  // not pass the sentinel test).
  auto may_generate = [&](std::size_t i) { return fp[i] == Footprint::unpainted || fp[i] == Footprint::mixed; };

  std::size_t n_generate = 0, n_keep = 0, n_refine = 0, n_refine_core = 0;
  const int g = tc.generate_dilation, o = tc.refine_opening, e = tc.object_erosion;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * size + x;
      // Generate exactly where the texels are unpainted.
      if (fp[i] == Footprint::unpainted) {
        ASSERT_EQ(t2.exact_generate.data[i], 1) << x << "," << y;
        ++n_generate;
      }
      if (fp[i] == Footprint::painted || fp[i] == Footprint::background) ASSERT_EQ(t2.exact_generate.data[i], 0) << x << "," << y;
      // Generate = the 19x19 neighbourhood of those pixels.
      const bool near_unpainted = !window_all(x, y, g, size, size, true, [&](std::size_t j) { return !may_generate(j); });
      if (!near_unpainted) ASSERT_EQ(t2.generate.data[i], 0) << x << "," << y;
      const bool near_surely_unpainted =
          !window_all(x, y, g, size, size, true, [&](std::size_t j) { return fp[j] != Footprint::unpainted; });
      if (near_surely_unpainted) ASSERT_EQ(t2.generate.data[i], 1) << x << "," << y;
      // Refine only where the new z-normal beats the stored one by the margin (the opening
      // can only remove pixels), and certainly inside a 5x5 block of such pixels.
      if (t2.refine.data[i]) {
        ASSERT_TRUE(better(i)) << x << "," << y;
        ++n_refine;
      }
      if (window_all(x, y, o, size, size, true, better)) {
        ASSERT_EQ(t2.refine.data[i], 1) << x << "," << y;
        ++n_refine_core;
      }
      // Keep: painted, the stored z-normal as good (within the margin), no unpainted pixel
      // within the generate dilation and no refine candidate within the opening's reach.
      if (fp[i] == Footprint::painted && !near_unpainted &&
          window_all(x, y, 2 * o - 1, size, size, true, not_better)) {
        ASSERT_EQ(t2.update.data[i], 0) << x << "," << y;
        ++n_keep;
      }
      // Update = generate, or refine inside the 7x7-eroded object.
      const bool inner = window_all(x, y, e, size, size, true, [&](std::size_t j) { return f2.mask[j] != 0; });
      ASSERT_EQ(t2.update.data[i], t2.generate.data[i] || (t2.refine.data[i] && inner)) << x << "," << y;
    }
  // Each rule was exercised on a real number of pixels.
  std::printf("cow view 2: %zu unpainted, %zu keep, %zu refine (%zu inside 5x5 blocks) pixels\n", n_generate, n_keep,
              n_refine, n_refine_core);
  EXPECT_GT(n_generate, 300u);
  EXPECT_GT(n_keep, 500u);
  EXPECT_GT(n_refine_core, 100u);
}

TEST(TrimapMode, FromReferenceFlags) {
  EXPECT_EQ(trimap_mode(false, false), TrimapMode::generation);
  EXPECT_EQ(trimap_mode(false, true), TrimapMode::generation);  // reference_texture unused
  EXPECT_EQ(trimap_mode(true, false), TrimapMode::initial_texture);
  EXPECT_EQ(trimap_mode(true, true), TrimapMode::scribble_edit);
}

TEST(TrimapInput, MismatchedSizesAreErrors) {
  TrimapInputs in = disc_view(kPainted, 0.9f, 0.2f);
  in.z_cache = Image(10, 10, 1);
  EXPECT_THROW(calculate_trimap(in, TrimapMode::generation, kCfg), Error);
  in = disc_view(kPainted, 0.9f, 0.2f);
  in.mask = Mask(3, 3);
  EXPECT_THROW(calculate_trimap(in, TrimapMode::generation, kCfg), Error);
}

TEST(Crop, BoxRulesOfTheReference) {
  Mask m(20, 20);
  m.at(7, 5) = 1;  // single pixel at row 5, column 7: the box (4, 6, 5, 7) misses it
  CropBox b = get_nonzero_region(m, 1.1f);
  EXPECT_EQ(b.min_h, 4);
  EXPECT_EQ(b.min_w, 6);
  EXPECT_EQ(b.max_h, 5);
  EXPECT_EQ(b.max_w, 7);
  EXPECT_THROW(get_nonzero_region(Mask(8, 8), 1.1f), Error);
  Image img(20, 20, 3, 0.25f);
  EXPECT_THROW(crop(img, CropBox{0, 0, 21, 5}), Error);
  const Image pasted = paste_output(img, Image(4, 4, 3, 1.f), CropBox{2, 3, 6, 9});
  EXPECT_EQ(pasted.at(3, 2, 0), 1.f);
  EXPECT_EQ(pasted.at(8, 5, 2), 1.f);
  EXPECT_EQ(pasted.at(9, 5, 0), 0.25f);
}

TEST(Checkerboard, OnlyOldPixelsGetTheBoard) {
  Mask update(8, 8, 1), refine(8, 8, 0), generate(8, 8, 1);
  for (int x = 0; x < 4; ++x)
    for (int y = 0; y < 8; ++y) {
      refine.at(x, y) = 1;  // left half refined only
      generate.at(x, y) = 0;
    }
  const Mask c = generate_checkerboard(update, refine, generate, 32, 512);
  ASSERT_EQ(c.width, 512);
  // Right half: the update mask (1). Left half: 16-pixel cells, 1 where row + col is odd.
  EXPECT_EQ(c.at(300, 5), 1);
  EXPECT_EQ(c.at(5, 5), 0);
  EXPECT_EQ(c.at(20, 5), 1);
  EXPECT_EQ(c.at(20, 20), 0);
  EXPECT_THROW(generate_checkerboard(update, Mask(4, 4), generate, 32, 512), Error);
}

TEST(DepthPrep, MinMaxOverTheWholeResizedCrop) {
  Image d(20, 20, 1, 0.f);
  for (int y = 5; y < 15; ++y)
    for (int x = 5; x < 15; ++x) d.at(x, y) = 0.5f + 0.05f * (x - 5);
  const Image out = prepare_depth(d, 8);
  float lo = 1e9f, hi = -1e9f;
  for (float v : out.data) lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_FLOAT_EQ(lo, -1.f);
  EXPECT_FLOAT_EQ(hi, 1.f);
  EXPECT_THROW(prepare_depth(Image(6, 6, 1, 0.7f), 4), Error);  // constant: no NaN
}

}  // namespace
}  // namespace texture
