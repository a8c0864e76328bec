// `texture info` says whether a mesh is textured from the texture's header alone (no decode);
// what the header already shows to be wrong stays an error, as for every command.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "image/image.h"
#include "image/image_io.h"
#include "paint_cli_fixtures.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

void write_textured_obj(const fs::path& dir, const std::string& texture_name) {
  test::write_text(dir / "m.mtl", "newmtl skin\nKd 1 1 1\nmap_Kd " + texture_name + "\n");
  test::write_text(dir / "m.obj",
                   "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl skin\nf 1/1 2/2 3/3\n");
}

TEST(InfoCli, TexturedFromTheHeaderWithoutDecoding) {
  const fs::path dir = test::temp_dir("info_cli_texture");
  Image skin(8, 4, 3);
  save_png((dir / "skin.png").string(), skin);
  write_textured_obj(dir, "skin.png");
  auto r = test::run_cli("info " + shell_quote((dir / "m.obj").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(textured)"), std::string::npos) << r.out;

  // The PNG cut after its header: info reads the header only, so it still says textured, while
  // a command that decodes the texture (render --what color) refuses the file.
  const std::string png = test::read_text(dir / "skin.png");
  test::write_text(dir / "cut.png", png.substr(0, 33));
  write_textured_obj(dir, "cut.png");
  r = test::run_cli("info " + shell_quote((dir / "m.obj").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(textured)"), std::string::npos) << r.out;
  r = test::run_cli("render " + shell_quote((dir / "m.obj").string()) + " --what color --view 0,60,1.5 -o " +
                    shell_quote((dir / "c.png").string()));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cut.png"), std::string::npos) << r.err;

  // A missing texture is still an error of info (the load path's message).
  write_textured_obj(dir, "missing.png");
  r = test::run_cli("info " + shell_quote((dir / "m.obj").string()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("missing texture"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace texture
