// `texture info` says whether a mesh is textured from the texture's header alone, and a texture
// it cannot read is a line of the report, not a failed command.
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

TEST(InfoCli, TexturedFromTheHeaderAndUnreadableTexturesAreReported) {
  const fs::path dir = test::temp_dir("info_cli_texture");
  Image skin(8, 4, 3);
  save_png((dir / "skin.png").string(), skin);
  write_textured_obj(dir, "skin.png");
  auto r = test::run_cli("info " + shell_quote((dir / "m.obj").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(textured)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("texture problem"), std::string::npos) << r.out;

  // Missing and undecodable textures: info still describes the mesh, and names the problem.
  for (const std::string& name : {std::string("missing.png"), std::string("broken.png")}) {
    SCOPED_TRACE(name);
    test::write_text(dir / "broken.png", "not a png at all");
    write_textured_obj(dir, name);
    r = test::run_cli("info " + shell_quote((dir / "m.obj").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("faces:                 1"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("(textured)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("texture problem:       material 'skin': "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(name), std::string::npos) << r.out;
    r = test::run_cli("info --json " + shell_quote((dir / "m.obj").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("\"has_texture\": false"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"texture_problems\": ["), std::string::npos) << r.out;
  }
}

}  // namespace
}  // namespace texture
