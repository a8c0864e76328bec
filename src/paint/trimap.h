// The trimap of one view (METHOD.md s4.2 and s6): which pixels to generate, to refine and to
// keep, exactly as the reference's TEXTure.calculate_trimap (trainer.py:330) computes them,
// including its quirks (see docs/REFERENCE_PARITY.md): the sentinel test runs on the raw render
// with its background, the object mask comes from depth != 0, cv2's border rule, and dilated
// generate pixels outside the object stay in the update mask.
#pragma once

#include "core/method_config.h"
#include "image/image.h"
#include "image/mask.h"
#include "render/raster_frame.h"

namespace texture {

// What the renderer produces for one view, in the reference's terms. All images have the same
// size (Error otherwise).
struct TrimapInputs {
  Image rgb_raw;    // 3 channels: the atlas as is (sentinel texels kept) over the background
  Image depth;      // 1 channel: normalised depth, 0 on the background
  Image z_normals;  // 1 channel: clamp(camera-space normal z, 0, 1)
  Image z_cache;    // 1 channel: meta render channel 0 (best z so far), clamp(0, 1)
  Image edited;     // 1 channel: meta render channel 1 (scribble edit mask)
  Image pending;    // 1 channel: meta render channel 2 (edited texels no view has
                    // refined yet); empty = none (the reference has no such channel)
  Mask mask;        // object mask (face id > -1)
};

// Builds the inputs from a rasterised view, its raw colour render and its meta-texture render
// (channel 0 z cache, channel 1 edit mask, channel 2 edits not yet refined; clamped to [0, 1]
// here as paint_viewpoint does).
TrimapInputs trimap_inputs_from_render(const RasterFrame& frame, const Image& rgb_raw, const Image& meta_render);

// The reference's three branches, chosen by cfg.guide.initial_texture / reference_texture.
enum class TrimapMode {
  generation,       // no initial texture: refine only where the z cache is non-zero
  initial_texture,  // text refinement of an existing texture: refine anywhere on the object
  scribble_edit,    // initial and reference texture: refine edited texels, dilated 31x31
};
TrimapMode trimap_mode(bool has_initial_texture, bool has_reference_texture);

struct Trimap {
  Mask update;    // generate OR refine, restricted to erode(object) OR generate
  Mask generate;  // dilate(exact_generate)
  Mask refine;    // after the opening
  float update_ratio = 0.f;  // float32(count(update)) / float32(H * W), as paint_viewpoint
  std::size_t update_pixels = 0;  // count(update)

  // Intermediate values, kept for the parity checks and the debug images.
  Mask exact_generate;    // L1(rgb_raw, default colour) < sentinel_l1
  Mask object_eroded;     // erode(depth != 0)
  Mask refine_dilated;    // scribble edit only: refine candidates after the 31x31 dilation
  Mask refine_opened_in;  // refine entering the opening
  Mask refine_eroded;     // after the opening's erosion
};

Trimap calculate_trimap(const TrimapInputs& in, TrimapMode mode, const TrimapConfig& cfg);

// A colour-coded view of the trimap over the render for a person to look at: generate red,
// refine yellow, keep as rendered (dimmed outside the update mask).
Image trimap_overlay(const Trimap& trimap, const Image& rgb);

}  // namespace texture
