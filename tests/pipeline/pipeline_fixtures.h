// Shared set-up for the painting tests: a procedural mesh with UVs, tiny random-weight
// diffusion models made once per test binary, and a small, fast MethodConfig.
#pragma once

#include <cmath>
#include <filesystem>
#include <mutex>
#include <string>

#include "core/method_config.h"
#include "nn/diffusion/tiny_model.h"
#include "geometry/mesh.h"
#include "geometry/procedural_meshes.h"
#include "support/test_support.h"

namespace texture::test {

// Tiny depth and inpainting models, written once per process into the build tree.
inline const std::filesystem::path& tiny_models_dir() {
  static std::once_flag once;
  static std::filesystem::path dir;
  std::call_once(once, [] {
    dir = temp_dir("tiny-models");
    diffusion::MakeModelOptions depth;
    depth.kind = diffusion::ModelKind::Depth;
    diffusion::make_random_model((dir / "depth").string(), depth);
    diffusion::MakeModelOptions inpaint;
    inpaint.kind = diffusion::ModelKind::Inpaint;
    inpaint.seed = 1;
    diffusion::make_random_model((dir / "inpaint").string(), inpaint);
  });
  return dir;
}

// Small sizes so a whole painting takes seconds: 128 px renders, 64 px crops (32 latents
// with the tiny VAE), a 64-texel atlas and 20 steps (21 PNDM iterations, so the inpainting
// iterations 11..19 still happen).
inline MethodConfig fast_config(int views = 4) {
  MethodConfig c;
  c.camera.render_size = 128;
  c.crop.image_size = 64;
  c.atlas.texture_size = 64;
  c.guide.num_inference_steps = 20;
  c.guide.prompt = "a ceramic teapot";
  c.guide.dtype = "fp32";
  c.camera.views.resize(static_cast<size_t>(views));
  return c;
}

}  // namespace texture::test
