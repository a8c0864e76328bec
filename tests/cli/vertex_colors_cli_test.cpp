// `texture paint --colors vertex` through the binary (issue 28): no atlas, mesh.ply with
// per-vertex RGB and mesh.glb with COLOR_0 (Khronos-validator clean), filled.ply, a resume
// that keeps the vertex colours, the report's viewer given the colours, and one-line errors.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "io/mesh_io.h"
#include "paint_cli_fixtures.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

TEST(VertexColorsCli, PaintWritesColouredPlyAndGlbAndResumes) {
  const fs::path dir = test::temp_dir("vertex_colors_cli");
  const fs::path run = dir / "run";
  const std::string vase = (test::source_dir() / "examples" / "vase.obj").string();
  const std::string base = "paint " + shell_quote(vase) + " --prompt 'a vase' -o " + shell_quote(run.string()) +
                           test::tiny_model_args() + " --config " + shell_quote(test::fast_paint_config(dir).string()) +
                           " --views '0,60,1.5;180,60,1.5' --turntable-frames 2";
  auto r = test::run_cli(base + " --colors vertex --stop-after 1", 600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(run / "mesh.ply"));
  EXPECT_FALSE(fs::exists(run / "views" / "01" / "atlas.png"));  // no atlas to show
  EXPECT_TRUE(fs::exists(run / "views" / "01" / "output.png"));
  // --resume takes --colors from the run (config.json's projection.target).
  r = test::run_cli("paint --resume " + shell_quote(run.string()) + " -q", 600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"mesh.ply", "mesh.glb", "filled.ply", "turntable.png", "report.html"})
    EXPECT_TRUE(fs::is_regular_file(run / f)) << f;
  for (const char* f : {"texture.png", "mesh.obj", "filled.png"}) EXPECT_FALSE(fs::exists(run / f)) << f;
  const auto config = nlohmann::json::parse(test::read_text(run / "config.json"));
  EXPECT_EQ(config.at("projection").at("target"), "vertex");

  const std::string header = test::read_text(run / "mesh.ply").substr(0, 400);
  EXPECT_NE(header.find("property uchar red"), std::string::npos) << header;
  const Mesh ply = load_mesh((run / "mesh.ply").string());
  const Mesh glb = load_mesh((run / "mesh.glb").string());
  ASSERT_TRUE(ply.has_colors());
  ASSERT_TRUE(glb.has_colors());
  const Mesh input = load_mesh(vase);
  EXPECT_EQ(ply.positions.size(), input.positions.size());
  EXPECT_EQ(ply.faces.size(), input.faces.size());
  // Random weights paint noise, but not the sentinel magenta and not one colour.
  double lo = 1, hi = 0;
  for (const auto& c : ply.colors) lo = std::min<double>(lo, c.y()), hi = std::max<double>(hi, c.y());
  EXPECT_GT(hi - lo, 0.1);
  if (test::gltf_validator_available()) {
    const auto [code, report] = test::validate_gltf(run / "mesh.glb");
    EXPECT_EQ(code, 0) << report;
    EXPECT_NE(report.find(": 0 errors"), std::string::npos) << report;
  } else if (test::running_in_ci()) {
    ADD_FAILURE() << "node or gltf-validator is missing, and CI=true requires it";
  }
  // `texture render` shows a vertex-coloured mesh's colours (it has no texture or UVs to sample).
  r = test::run_cli("render " + shell_quote((run / "mesh.ply").string()) + " --view 0,60,1.5 --size 96 -o " +
                    shell_quote((dir / "render.png").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image shown = load_image_rgb((dir / "render.png").string());
  double shown_lo = 1, shown_hi = 0;
  for (int y = 0; y < shown.height; ++y)
    for (int x = 0; x < shown.width; ++x)
      if (shown.at(x, y, 0) < 0.99f || shown.at(x, y, 1) < 0.99f)  // not the white background
        shown_lo = std::min<double>(shown_lo, shown.at(x, y, 1)),
        shown_hi = std::max<double>(shown_hi, shown.at(x, y, 1));
  EXPECT_GT(shown_hi - shown_lo, 0.1);
  // The report's viewer gets the colours (three.js vertexColors).
  EXPECT_NE(test::read_text(run / "report.html").find("\"colors\""), std::string::npos);

  // `texture edit --colors vertex` refines the painted mesh's own colours (text refinement).
  const fs::path edit = dir / "edit";
  r = test::run_cli("edit " + shell_quote((run / "mesh.ply").string()) + " --colors vertex --prompt 'a red vase' -o " +
                        shell_quote(edit.string()) + test::tiny_model_args() + " --config " +
                        shell_quote(test::fast_paint_config(dir).string()) + " --views '0,60,1.5' -q",
                    600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mesh.ply"), std::string::npos) << r.out;
  const Mesh edited = load_mesh((edit / "mesh.ply").string());
  ASSERT_TRUE(edited.has_colors());
  ASSERT_EQ(edited.positions.size(), ply.positions.size());
  // The same loader reads both files in the same vertex order (the exports keep the input's order;
  // positions only differ by the normalisation's round trip).
  std::size_t changed = 0, kept = 0;
  for (std::size_t i = 0; i < edited.positions.size(); ++i) {
    ASSERT_LT((edited.positions[i] - ply.positions[i]).norm(), 1e-4f) << i;
    ((ply.colors[i] - edited.colors[i]).cwiseAbs().maxCoeff() > 2.f / 255 ? changed : kept) += 1;
  }
  // One front view refines what it sees; the back keeps its colours.
  EXPECT_GT(changed, edited.positions.size() / 20) << changed << " changed, " << kept << " kept";
  EXPECT_GT(kept, edited.positions.size() / 5) << changed << " changed, " << kept << " kept";
  r = test::run_cli("edit " + shell_quote((run / "mesh.ply").string()) + " --colors vertex --texture " +
                    shell_quote((run / "views" / "01" / "output.png").string()) + " --prompt p -o " +
                    shell_quote((dir / "edit2").string()) + test::tiny_model_args());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("refines the mesh's own vertex colours"), std::string::npos) << r.err;
}

TEST(VertexColorsCli, ProjectOntoTheVerticesReproducesTheImage) {
  const fs::path dir = test::temp_dir("vertex_colors_cli_project");
  const std::string vase = (test::source_dir() / "examples" / "vase.obj").string();
  // The textured vase seen from one view, projected back onto the vertices of the same mesh.
  auto r = test::run_cli("render " + shell_quote(vase) + " --view 30,70,1.4 --size 256 -o " +
                         shell_quote((dir / "view.png").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_cli("project " + shell_quote(vase) + " --colors vertex --view 30,70,1.4 --image " +
                    shell_quote((dir / "view.png").string()) + " -o " + shell_quote((dir / "vase.ply").string()) +
                    " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("colors"), "vertex");
  EXPECT_GT(j.at("painted_vertices").get<int>(), 500);
  EXPECT_GT(j.at("filled_vertices").get<int>(), 500);  // the back and the inside
  // The vase's texture has detail finer than its 3842 vertices: the fit is close, not exact.
  EXPECT_LT(j.at("views").at(0).at("loss_rgb").get<double>(), 0.01);
  const Mesh out = load_mesh((dir / "vase.ply").string());
  ASSERT_TRUE(out.has_colors());
  r = test::run_cli("project " + shell_quote(vase) + " --colors vertex --view 30,70,1.4 --image " +
                    shell_quote((dir / "view.png").string()) + " -o " + shell_quote((dir / "vase.png").string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("writes the coloured mesh, .ply or .glb"), std::string::npos) << r.err;
}

TEST(VertexColorsCli, BadCombinationsAreOneLineErrors) {
  const fs::path dir = test::temp_dir("vertex_colors_cli_errors");
  const std::string vase = (test::source_dir() / "examples" / "vase.obj").string();
  const std::string base =
      "paint " + shell_quote(vase) + " --prompt x -o " + shell_quote((dir / "run").string()) + test::tiny_model_args();
  for (const auto& [flags, expect] : std::vector<std::pair<std::string, std::string>>{
           {" --colors texels", "--colors texels: expected atlas or vertex"},
           {" --colors vertex --unwrap", "--unwrap makes an atlas"},
           {" --colors vertex --solver adam", "--colors vertex fits the vertex colours with the direct solver"}}) {
    const auto r = test::run_cli(base + flags);
    EXPECT_EQ(r.exit_code, 1) << flags << ": " << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
    EXPECT_EQ(test::nonempty_lines(r.err), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "run"));
}

}  // namespace
}  // namespace texture
