// Synthetic trimap cases of issue 3 (a never-seen region is all generate; seen head-on then
// obliquely is keep; seen obliquely then head-on is refine), the mode selection, crop and
// checkerboard rules on small hand-checked inputs, and bad input.
#include <gtest/gtest.h>

#include "core/error.h"
#include "image/ops.h"
#include "paint/checkerboard.h"
#include "paint/crop.h"
#include "paint/depth_prep.h"
#include "paint/trimap.h"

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
