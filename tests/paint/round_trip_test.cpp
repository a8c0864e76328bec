// Round trip of issue 3: a mesh with a known procedural texture is rendered from the 10
// default views by the renderer, the renders are projected back into an empty atlas
// (paint/multiview_projection.h: trimap + project_back per view, as `texture project`), and the
// result is rendered again: >= 35 dB PSNR over object pixels, and the texels some view
// constrained are recovered within 2/255 mean absolute error.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "geometry/mesh.h"
#include "paint/multiview_projection.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/render_test_meshes.h"
#include "render/texture_sampling.h"

namespace texture {
namespace {

Image procedural_atlas(int n) {
  Image t(n, n, 3);
  const float pi = 3.14159265f;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float u = (x + 0.5f) / n, v = (y + 0.5f) / n;
      t.at(x, y, 0) = 0.5f + 0.3f * std::sin(2 * pi * 3 * u) * std::cos(2 * pi * v);
      t.at(x, y, 1) = 0.45f + 0.25f * std::cos(2 * pi * 2 * v + 1.f);
      t.at(x, y, 2) = 0.4f + 0.2f * std::sin(2 * pi * (u + v));
    }
  return t;
}

struct RoundTrip {
  double psnr = 0, texel_mae = 0;
  std::size_t painted = 0;
};

RoundTrip round_trip(const std::string& solver, int render_size, int texture_size) {
  Mesh mesh = test::make_sphere(Eigen::Vector3f(0, 0, 0), 1.f, 48, 24);
  MethodConfig cfg;
  normalize_mesh(mesh, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);
  cfg.atlas.texture_size = texture_size;
  cfg.projection.solver = solver;
  const Image truth = procedural_atlas(texture_size);
  const float background[3] = {0.3f, 0.3f, 0.35f};
  std::vector<ViewImage> views;
  std::vector<RasterFrame> frames;
  for (const auto& v : cfg.camera.views) {
    frames.push_back(rasterize(mesh, orbit_camera(v, cfg.camera, render_size)));
    views.push_back({v, render_color(frames.back(), truth, background), ""});
  }
  const MultiviewProjection result = project_views(mesh, views, cfg);
  RoundTrip rt;
  double se = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Image again = render_color(frames[k], result.atlas, background);
    for (std::size_t i = 0; i < frames[k].pixels(); ++i) {
      if (!frames[k].mask[i]) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = double(again.data[3 * i + c]) - views[k].image.data[3 * i + c];
        se += d * d;
        ++n;
      }
    }
  }
  rt.psnr = 10 * std::log10(1.0 / (se / n));
  double ae = 0;
  for (std::size_t t = 0; t < result.painted.size(); ++t) {
    if (!result.painted[t]) continue;
    ++rt.painted;
    for (int c = 0; c < 3; ++c) ae += std::fabs(double(result.atlas.data[3 * t + c]) - truth.data[3 * t + c]);
  }
  rt.texel_mae = ae / (3.0 * rt.painted);
  return rt;
}

TEST(RoundTrip, DirectSolverRecoversTheTexture) {
  const RoundTrip rt = round_trip("direct", 384, 128);
  std::printf("round trip (direct): PSNR %.2f dB, painted texels %zu, texel MAE %.5f (x255 = %.3f)\n", rt.psnr,
              rt.painted, rt.texel_mae, rt.texel_mae * 255);
  EXPECT_GT(rt.painted, 128u * 128u / 2);
  EXPECT_GE(rt.psnr, 35.0);
  EXPECT_LE(rt.texel_mae, 2.0 / 255.0);
}

TEST(RoundTrip, BadInputIsAnError) {
  Mesh mesh = test::make_sphere(Eigen::Vector3f(0, 0, 0), 1.f, 12, 6);
  MethodConfig cfg;
  normalize_mesh(mesh, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);
  cfg.atlas.texture_size = 64;
  std::vector<ViewImage> views = {{cfg.camera.views[0], Image(64, 64, 3, 0.5f), "a.png"},
                                  {cfg.camera.views[1], Image(32, 32, 3, 0.5f), "b.png"}};
  EXPECT_THROW(project_views(mesh, views, cfg), Error);  // wrong image size
  views.pop_back();
  views[0].image = Image(64, 48, 3, 0.5f);
  EXPECT_THROW(project_views(mesh, views, cfg), Error);  // not square
  views[0].image = Image(64, 64, 3, 0.5f);
  cfg.atlas.texture_size = 96;
  EXPECT_THROW(project_views(mesh, views, cfg), Error);  // not a power of two
  cfg.atlas.texture_size = 64;
  ViewSpec away{0, 60, 1.5f};
  Mesh far = mesh;
  for (auto& p : far.positions) p += Eigen::Vector3f(0, 0, 50);  // behind the camera
  std::vector<ViewImage> out_of_frame = {{away, Image(64, 64, 3, 0.5f), "c.png"}};
  EXPECT_THROW(project_views(far, out_of_frame, cfg), Error);
  Mesh no_uv = mesh;
  no_uv.uvs.clear();
  no_uv.uv_faces.clear();
  EXPECT_THROW(project_views(no_uv, views, cfg), Error);
}

}  // namespace
}  // namespace texture
