// `texture project` through the built binary: renders of a textured sphere from three views
// projected back give an atlas that renders those views again; bad input (wrong image size,
// a texture size that is not a power of two, views without images) is a one-line error.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image_io.h"
#include "io/obj_export.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/render_test_meshes.h"
#include "render/texture_sampling.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

struct Scene {
  fs::path dir, obj;
  std::vector<std::string> views = {"0,60,1.5", "120,60,1.5", "240,70,1.5"};
  std::vector<fs::path> images;
  std::vector<RasterFrame> frames;
  Image truth;
};

Scene make_scene(const std::string& name) {
  Scene s;
  s.dir = test::temp_dir(name);
  Mesh mesh = test::make_sphere(Eigen::Vector3f(0, 0, 0), 1.f, 32, 16);
  s.obj = s.dir / "sphere.obj";
  save_obj(s.obj.string(), mesh, nullptr);
  MethodConfig cfg;
  normalize_mesh(mesh, cfg.geometry.normalize_scale, cfg.geometry.normalize_y_shift);  // as the CLI does
  s.truth = Image(64, 64, 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      s.truth.at(x, y, 0) = 0.5f + 0.3f * std::sin(0.2f * x);
      s.truth.at(x, y, 1) = 0.5f + 0.3f * std::cos(0.15f * y);
      s.truth.at(x, y, 2) = 0.4f;
    }
  const float bg[3] = {1, 1, 1};
  for (std::size_t i = 0; i < s.views.size(); ++i) {
    s.frames.push_back(rasterize(mesh, orbit_camera(parse_view_spec(s.views[i]), cfg.camera, 256)));
    s.images.push_back(s.dir / ("view" + std::to_string(i) + ".png"));
    save_png(s.images.back().string(), render_color(s.frames.back(), s.truth, bg));
  }
  return s;
}

std::string view_args(const Scene& s) {
  std::string a;
  for (std::size_t i = 0; i < s.views.size(); ++i)
    a += " --view " + s.views[i] + " --image " + shell_quote(s.images[i].string());
  return a;
}

TEST(ProjectCli, ProjectsRendersBackOntoTheAtlas) {
  const Scene s = make_scene("cli-project");
  const auto atlas = s.dir / "atlas.png";
  const auto r = test::run_cli("project " + shell_quote(s.obj.string()) + view_args(s) + " -o " +
                               shell_quote(atlas.string()) + " --texture-size 64 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["solver"], "direct");
  ASSERT_EQ(j["views"].size(), 3u);
  EXPECT_GT(j["views"][0]["weighted_pixels"].get<int>(), 1000);
  const Image a = load_image_rgb(atlas.string());
  ASSERT_EQ(a.width, 64);
  const float bg[3] = {1, 1, 1};
  double se = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const Image want = load_image_rgb(s.images[k].string());
    const Image got = render_color(s.frames[k], a, bg);
    for (std::size_t i = 0; i < s.frames[k].pixels(); ++i)
      if (s.frames[k].mask[i])
        for (int c = 0; c < 3; ++c) {
          const double d = double(got.data[3 * i + c]) - want.data[3 * i + c];
          se += d * d;
          ++n;
        }
  }
  // Three views only, and the 5-pixel silhouette band is never in the loss (it is filled by
  // padding), so this is a sanity bound, not the round-trip test (tests/paint): about 29 dB
  // here, while the unpainted atlas (the sentinel colour) would score about 9 dB.
  const double psnr = 10 * std::log10(n / se);
  EXPECT_GT(psnr, 25.0);
}

// The Adam solver is libtorch code: the torch-free `texture` hands the command line to
// texture-nn, and the result is the reference solver's (200 steps), not the direct one.
TEST(ProjectCli, AdamSolverRunsThroughTheFrontEnd) {
  const Scene s = make_scene("cli-project-adam");
  const auto atlas = s.dir / "atlas.png";
  const auto r = test::run_cli("project " + shell_quote(s.obj.string()) + " --view " + s.views[0] + " --image " +
                               shell_quote(s.images[0].string()) + " -o " + shell_quote(atlas.string()) +
                               " --texture-size 64 --solver adam --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["solver"], "adam");
  ASSERT_EQ(j["views"].size(), 1u);
  EXPECT_EQ(j["views"][0]["iterations"].get<int>(), MethodConfig().projection.adam_steps);
  EXPECT_EQ(load_image_rgb(atlas.string()).width, 64);
}

TEST(ProjectCli, BadInputIsOneLineError) {
  const Scene s = make_scene("cli-project-bad");
  const auto atlas = (s.dir / "atlas.png").string();
  auto expect_error = [&](const std::string& args, const std::string& words) {
    const auto r = test::run_cli("project " + shell_quote(s.obj.string()) + args + " -o " + shell_quote(atlas));
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_FALSE(r.signaled);
    EXPECT_NE(r.err.find(words), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(atlas));
  };
  expect_error(view_args(s) + " --texture-size 100", "power-of-two");
  // An image of another size than the others.
  Image small(128, 128, 3, 0.5f);
  const auto small_png = s.dir / "small.png";
  save_png(small_png.string(), small);
  expect_error(view_args(s) + " --view 60,60,1.5 --image " + shell_quote(small_png.string()), "small.png");
  Image wide(256, 128, 3, 0.5f);
  const auto wide_png = s.dir / "wide.png";
  save_png(wide_png.string(), wide);
  expect_error(" --view 0,60,1.5 --image " + shell_quote(wide_png.string()), "square");
  expect_error(" --view 0,60,1.5 --view 90,60,1.5 --image " + shell_quote(s.images[0].string()), "one image per view");
}

}  // namespace
}  // namespace texture
