// The reference fixtures (tests/fixtures/reference/texture, README there) read into the paint
// layer's types, and one runner per component that computes every expected tensor of a case
// with the library functions the pipeline calls. `texture debug run trimap|checkerboard|crop|
// depth-prep|project-back` and the parity tests both go through these runners.
#pragma once

#include <string>

#include "image/image.h"
#include "image/mask.h"
#include "io/safetensors.h"
#include "render/raster_frame.h"

namespace texture {

// [1, C, H, W] or [C, H, W] or [H, W] float tensor -> Image (HWC).
Image image_from_tensor(const TensorView& t);
// The same shapes, any dtype, non-zero -> 1.
Mask mask_from_tensor(const TensorView& t);
// The reference's render cache (render_cache.uv_features [1,H,W,2], face_idx [1,H,W],
// face_normals [1,F,3], depth_map [1,H,W,1]) as the frame our rasteriser would produce;
// normal_z = face_normals[face_idx].z (background -1 wraps to the last face, as torch
// indexing does). Error on inconsistent shapes or a face index out of range.
RasterFrame frame_from_render_cache(const SafetensorsFile& f);

// Writers in the fixtures' layout: [1, C, H, W] F32 / U8.
void add_image(SafetensorsWriter& w, const std::string& name, const Image& img);
void add_mask(SafetensorsWriter& w, const std::string& name, const Mask& m, bool batch_dims = true);

// Each runner reads the inputs the README lists and adds every expected / intermediate tensor
// under the fixture's name.
void run_trimap_case(const SafetensorsFile& in, SafetensorsWriter& out);
void run_checkerboard_case(const SafetensorsFile& in, SafetensorsWriter& out);
void run_crop_case(const SafetensorsFile& in, SafetensorsWriter& out);
void run_depth_prep_case(const SafetensorsFile& in, SafetensorsWriter& out);
// solver: "adam" (the reference; writes the loss curve and the 10 / 50 step snapshots) or
// "direct" (this project's solver on the same inputs; writes its fitted textures and renders
// under the same names, and its loss as `loss_direct`).
void run_project_back_case(const SafetensorsFile& in, SafetensorsWriter& out, const std::string& solver = "adam");

}  // namespace texture
