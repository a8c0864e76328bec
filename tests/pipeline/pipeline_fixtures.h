// Shared set-up for the painting tests: a procedural mesh with UVs, tiny random-weight
// diffusion models made once per test binary, and a small, fast MethodConfig.
#pragma once

#include <cmath>
#include <filesystem>
#include <mutex>
#include <string>

#include "core/method_config.h"
#include "diffusion/tiny_model.h"
#include "geometry/mesh.h"
#include "support/test_support.h"

namespace texture::test {

// A latitude-longitude sphere (radius 1, then normalised as the pipeline does) with its
// natural UVs: u = longitude, v = latitude; the seam column has its own UV vertices.
inline Mesh uv_sphere(int rings = 24, int segments = 48) {
  Mesh m;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const float theta = static_cast<float>(M_PI) * r / rings, phi = 2.f * static_cast<float>(M_PI) * s / segments;
      m.positions.emplace_back(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    }
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= segments; ++s)
      m.uvs.emplace_back(static_cast<float>(s) / segments, 1.f - static_cast<float>(r) / rings);
  auto p = [&](int r, int s) { return r * segments + (s % segments); };
  auto t = [&](int r, int s) { return r * (segments + 1) + s; };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      // Counter-clockwise seen from outside.
      if (r > 0) {
        m.faces.emplace_back(p(r, s), p(r, s + 1), p(r + 1, s));
        m.uv_faces.emplace_back(t(r, s), t(r, s + 1), t(r + 1, s));
      }
      if (r < rings - 1) {
        m.faces.emplace_back(p(r, s + 1), p(r + 1, s + 1), p(r + 1, s));
        m.uv_faces.emplace_back(t(r, s + 1), t(r + 1, s + 1), t(r + 1, s));
      }
    }
  return m;
}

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
