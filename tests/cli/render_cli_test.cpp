// `texture render`: the built binary, on a procedural OBJ with UVs and on a CGAL mesh.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "image/image.h"
#include "image/image_io.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::run_cli;
using test::shell_quote;

// A square facing +Z, UVs over the whole atlas.
fs::path write_quad_obj(const fs::path& dir) {
  const fs::path obj = dir / "quad.obj";
  std::ofstream f(obj);
  f << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
       "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
       "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
  return obj;
}

fs::path write_texture(const fs::path& dir, const std::string& name, int w, int h) {
  Image t(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      t.at(x, y, 0) = 0.2f;
      t.at(x, y, 1) = 0.4f;
      t.at(x, y, 2) = 0.6f;
    }
  const fs::path png = dir / name;
  save_png(png.string(), t);
  return png;
}

TEST(RenderCli, ColourOfATexturedQuadHeadOn) {
  const fs::path dir = test::temp_dir("render_cli_colour");
  const fs::path obj = write_quad_obj(dir), tex = write_texture(dir, "atlas.png", 8, 8);
  const fs::path out = dir / "out.png";
  // Polar 90: level with the look-at point, where normalisation puts the quad's centre.
  const auto r = run_cli("render " + shell_quote(obj.string()) + " --texture " + shell_quote(tex.string()) +
                         " --view 0,90,1.5 --size 64 --what color -o " + shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("front view"), std::string::npos) << r.out;
  const Image img = load_image(out.string());
  ASSERT_EQ(img.width, 64);
  ASSERT_EQ(img.height, 64);
  ASSERT_GE(img.channels, 3);
  EXPECT_NEAR(img.at(32, 32, 0), 0.2f, 1.f / 255);
  EXPECT_NEAR(img.at(32, 32, 1), 0.4f, 1.f / 255);
  EXPECT_NEAR(img.at(32, 32, 2), 0.6f, 1.f / 255);
  EXPECT_NEAR(img.at(0, 0, 0), 1.f, 1.f / 255);  // white background by default
}

TEST(RenderCli, MaskDepthAndNormalOfACgalMesh) {
  const fs::path meshes = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!meshes.empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("render_cli_cow");
  for (const char* what : {"mask", "depth", "normal"}) {
    const fs::path out = dir / (std::string(what) + ".png");
    const auto r = run_cli("render " + shell_quote((meshes / "cow.off").string()) + " --view 45,60,1.5 --size 96 --what " +
                           what + " -o " + shell_quote(out.string()));
    ASSERT_EQ(r.exit_code, 0) << what << ": " << r.err;
    const Image img = load_image(out.string());
    ASSERT_EQ(img.width, 96);
    int object = 0, bright = 0;
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x) {
        object += img.at(x, y, 0) > 0.f;
        bright += img.at(x, y, 0) > 0.99f;
      }
    EXPECT_GT(object, 500) << what;
    if (std::string(what) == "mask") EXPECT_EQ(bright, object);
    if (std::string(what) == "depth") EXPECT_LT(bright, object / 4);  // only the nearest part is ~1
  }
}

TEST(RenderCli, BadInputsAreOneLineErrors) {
  const fs::path dir = test::temp_dir("render_cli_errors");
  const fs::path obj = write_quad_obj(dir);
  const fs::path out = dir / "out.png";
  const std::string base = "render " + shell_quote(obj.string()) + " --size 32 -o " + shell_quote(out.string());
  struct Case {
    std::string args, message;
  } cases[] = {
      {" --view 0,90,1e9", "out of frame"},
      {" --view 0,90", "AZ,POLAR,R"},
      {" --view 0,90,1.5 --texture " + shell_quote(write_texture(dir, "wide.png", 16, 8).string()), "square"},
      {" --view 0,90,1.5 --texture " + shell_quote(write_texture(dir, "odd.png", 12, 12).string()), "power of two"},
      {" --view 0,90,1.5 --texture " + shell_quote((dir / "missing.png").string()), "missing.png"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli(base + c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const fs::path meshes = test::cgal_meshes_dir();
  if (!meshes.empty()) {  // an OFF file has no UVs: no colour to render
    const auto r = run_cli("render " + shell_quote((meshes / "cow.off").string()) + " --view 0,60,1.5 --size 32 -o " +
                           shell_quote(out.string()));
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("no UVs"), std::string::npos) << r.err;
  }
  const auto missing = run_cli("render " + shell_quote((dir / "none.obj").string()) + " --view 0,60,1.5 -o " +
                               shell_quote(out.string()));
  EXPECT_EQ(missing.exit_code, 1);
}

}  // namespace
}  // namespace texture
