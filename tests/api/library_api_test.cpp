// <texture/texture.h> (issue 26): the library does what the CLI does. Its renders are the
// pixels of `texture render`, its coverage the numbers of `texture views --json`, an unwrapped
// mesh saves and loads back with its atlas, and errors are one-line std::runtime_errors.
// Linked against the shared texture::geometry alone: only the public header is on this
// target's path besides the test support.
#include <texture/texture.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::shell_quote;

std::string vase() { return (test::source_dir() / "examples" / "vase.obj").string(); }

// The largest difference between two images of the same size, in [0, 1] units.
float max_difference(const api::Image& a, const api::Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.channels, b.channels);
  if (a.pixels.size() != b.pixels.size()) return 1.f;
  float worst = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) worst = std::max(worst, std::abs(a.pixels[i] - b.pixels[i]));
  return worst;
}

TEST(LibraryApi, RendersAreTheCommandLinesPixels) {
  const fs::path dir = test::temp_dir("library_api_render");
  const api::Mesh mesh = api::Mesh::load(vase());
  ASSERT_TRUE(mesh.has_uvs());
  ASSERT_TRUE(mesh.has_texture());
  const api::View view{30.f, 70.f, 1.5f};
  for (const auto& [what, output] :
       {std::pair{"mask", api::RenderOutput::mask}, std::pair{"depth", api::RenderOutput::depth},
        std::pair{"color", api::RenderOutput::color}}) {
    const fs::path png = dir / (std::string(what) + ".png");
    const auto r = test::run_cli("render " + shell_quote(vase()) + " --view 30,70,1.5 --size 96 --what " + what +
                                 " -o " + shell_quote(png.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    api::RenderSettings settings;
    settings.size = 96;
    settings.output = output;
    const api::Image ours = api::render(mesh, view, settings);
    api::Image cli = api::Image::load(png.string());
    if (ours.channels == 1 && cli.channels > 1) {  // a grey PNG may come back as RGB
      api::Image grey{cli.width, cli.height, 1, {}};
      for (std::size_t i = 0; i < cli.pixels.size(); i += cli.channels) grey.pixels.push_back(cli.pixels[i]);
      cli = grey;
    }
    EXPECT_LE(max_difference(ours, cli), 0.5f / 255 + 1e-6f) << what << ": the PNG's 8-bit rounding at most";
    int object = 0;
    if (output == api::RenderOutput::mask)
      for (float v : ours.pixels) object += v > 0.5f;
    if (output == api::RenderOutput::mask) EXPECT_GT(object, 500) << "the vase is in the view";
  }
}

TEST(LibraryApi, CoverageIsTexturesViewsNumbers) {
  const auto r = test::run_cli("views " + shell_quote(vase()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json cli = nlohmann::json::parse(r.out);
  const api::Coverage c = api::coverage(api::Mesh::load(vase()), api::default_views());
  EXPECT_EQ(c.views.size(), api::default_views().size());
  EXPECT_DOUBLE_EQ(c.unseen_fraction, cli["unseen_fraction"].get<double>());
  EXPECT_DOUBLE_EQ(c.grazing_fraction, cli["grazing_fraction"].get<double>());
  EXPECT_DOUBLE_EQ(c.enclosed_fraction, cli["enclosed_fraction"].get<double>());
  EXPECT_GT(c.unseen_fraction, 0.0);    // the schedule misses a little of the vase
  EXPECT_GT(c.enclosed_fraction, 0.1);  // its inside
}

TEST(LibraryApi, UnwrappedMeshSavesAndLoadsWithItsAtlas) {
  const fs::path dir = test::temp_dir("library_api_unwrap");
  std::ofstream(dir / "box.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                                    "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                                    "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  api::Mesh mesh = api::Mesh::load((dir / "box.obj").string());
  EXPECT_EQ(mesh.vertex_count(), 8u);
  EXPECT_EQ(mesh.face_count(), 12u);
  EXPECT_EQ(mesh.faces().size(), 36u);
  EXPECT_FALSE(mesh.has_uvs());
  EXPECT_THROW(api::render(mesh, api::View{}, api::RenderSettings{}), std::runtime_error) << "colour needs UVs";
  const api::UnwrapStats s = mesh.unwrap(128);
  EXPECT_GE(s.charts, 1);
  EXPECT_GT(s.utilization, 0.1);
  ASSERT_TRUE(mesh.has_uvs());
  api::Image red{128, 128, 3, std::vector<float>(128 * 128 * 3, 0.f)};
  for (std::size_t i = 0; i < red.pixels.size(); i += 3) red.pixels[i] = 1.f;
  mesh.save((dir / "box.glb").string(), &red);
  const api::Mesh back = api::Mesh::load((dir / "box.glb").string());
  EXPECT_TRUE(back.has_uvs());
  EXPECT_EQ(back.uvs().size(), mesh.uvs().size());
  ASSERT_TRUE(back.has_texture());
  api::RenderSettings settings;
  settings.size = 64;
  const api::Image view = api::render(back, api::View{20.f, 60.f, 2.f}, settings);
  double red_sum = 0, green_sum = 0;
  for (std::size_t i = 0; i < view.pixels.size(); i += 3) red_sum += view.pixels[i], green_sum += view.pixels[i + 1];
  EXPECT_GT(red_sum, green_sum + 100) << "the saved texture is on the box";
}

TEST(LibraryApi, ErrorsAreOneLineRuntimeErrors) {
  try {
    api::Mesh::load("/nonexistent/mesh.obj");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/nonexistent/mesh.obj"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  api::RenderSettings tiny;
  tiny.size = 2;
  tiny.output = api::RenderOutput::mask;
  EXPECT_THROW(api::render(api::Mesh::load(vase()), api::View{}, tiny), std::runtime_error);
  EXPECT_THROW(api::coverage(api::Mesh::load(vase()), {}), std::runtime_error);
  EXPECT_THROW(api::parse_views("1,2"), std::runtime_error);
  EXPECT_EQ(api::parse_views("0,60,1.5;90,60,1.5").size(), 2u);
}

}  // namespace
}  // namespace texture
