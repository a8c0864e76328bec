// Reading the inputs of a reference case file into a sampler's input structs: one place, used
// by `texture debug run depth2img|img2img-step` and by the fixture tests, so both run the
// same path.
#pragma once

#include "nn/tools/case_file.h"
#include "nn/diffusion/depth2img.h"
#include "nn/diffusion/texture_sampler.h"

namespace texture::diffusion {

// Image, depth, draws and settings of a pipeline_depth2img case (the prompt is not stored in
// the case: the caller sets it and checks it against the case's ids).
void read_depth2img_case(const CaseFile& c, Depth2ImgRequest& r);
// Every input of an img2img-step case (texture/img2img).
TextureSamplerInputs read_texture_sampler_case(const CaseFile& c);

}  // namespace texture::diffusion
