// info / convert / demo through the binary, and every GLB checked by the Khronos glTF
// validator (scripts/validate-gltf.mjs): the bundled textured vase, an untextured mesh, and
// every mesh of Debian's libcgal-demo data.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "geometry/topology.h"
#include "io/glb_export.h"
#include "io/io_test_files.h"
#include "io/mesh_io.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

// Runs the validator on `files`; returns its exit code and output.
std::pair<int, std::string> validate(const std::vector<fs::path>& files) {
  const fs::path out = test::temp_dir("io_validate_out") / "report.txt";
  std::string cmd = "node " + shell_quote((test::source_dir() / "scripts" / "validate-gltf.mjs").string());
  for (const auto& f : files) cmd += " " + shell_quote(f.string());
  cmd += " >" + shell_quote(out.string()) + " 2>&1";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, test::read_whole(out)};
}

// Without the validator: a failure under CI, a note elsewhere (the rest of the test still runs).
void expect_valid(const std::vector<fs::path>& files) {
  if (!test::gltf_validator_available()) {
    if (test::running_in_ci()) ADD_FAILURE() << "node or gltf-validator is missing, and CI=true requires it";
    else std::printf("note: node or gltf-validator missing; %zu GLB(s) not validated\n", files.size());
    return;
  }
  const auto [code, report] = validate(files);
  EXPECT_EQ(code, 0) << report;
  size_t clean = 0;
  for (size_t at = report.find(": 0 errors"); at != std::string::npos; at = report.find(": 0 errors", at + 1)) ++clean;
  EXPECT_EQ(clean, files.size()) << report;
}

TEST(IoCli, ConvertWritesObjAndGlbThatValidate) {
  TEXTURE_REQUIRE(test::gltf_validator_available(), "node or gltf-validator");
  const fs::path dir = test::temp_dir("io_cli_convert");
  const std::string vase = (test::source_dir() / "examples" / "vase.obj").string();
  test::write_file(dir / "plain.obj", test::cube_obj(false));
  for (const auto& [in, out] : std::vector<std::pair<std::string, fs::path>>{
           {vase, dir / "vase.glb"}, {vase, dir / "vase.obj"}, {(dir / "plain.obj").string(), dir / "plain.glb"}}) {
    const auto r = test::run_cli("convert " + shell_quote(in) + " " + shell_quote(out.string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_TRUE(fs::exists(dir / "vase_texture.png"));
  EXPECT_NE(test::read_whole(dir / "vase.mtl").find("map_Kd vase_texture.png"), std::string::npos);
  expect_valid({dir / "vase.glb", dir / "plain.glb"});
}

// Needs no validator: always runs.
TEST(IoCli, ConvertNormalizedUsesThePaintersFrameAndDefaultKeepsTheInputs) {
  const fs::path dir = test::temp_dir("io_cli_convert_normalized");
  const std::string vase = (test::source_dir() / "examples" / "vase.obj").string();
  // --normalized: the painter's frame (max distance from the mean 0.6, mean at (0, 0.25, 0)).
  auto r = test::run_cli("convert --normalized " + shell_quote(vase) + " " + shell_quote((dir / "n.glb").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh n = load_mesh((dir / "n.glb").string());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : n.positions) mean += p.cast<double>();
  mean /= static_cast<double>(n.positions.size());
  double max_norm = 0;
  for (const auto& p : n.positions) max_norm = std::max(max_norm, (p.cast<double>() - mean).norm());
  EXPECT_NEAR(max_norm, 0.6, 1e-4);
  EXPECT_NEAR(mean.y(), 0.25, 1e-4);
  // Default: the input's own frame.
  r = test::run_cli("convert " + shell_quote(vase) + " " + shell_quote((dir / "vase.glb").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const MeshStats original = compute_mesh_stats(load_mesh(vase));
  const MeshStats converted = compute_mesh_stats(load_mesh((dir / "vase.glb").string()));
  EXPECT_TRUE(original.bbox_max.isApprox(converted.bbox_max, 1e-6f));
  // and the normalised copy really moved (the vase is not already in the painter's frame)
  const MeshStats moved = compute_mesh_stats(load_mesh((dir / "n.glb").string()));
  EXPECT_FALSE(original.bbox_max.isApprox(moved.bbox_max, 1e-3f));
}

TEST(IoCli, DemoExportsTheBundledExample) {
  const fs::path dir = test::temp_dir("io_cli_demo");
  const auto r = test::run_cli("demo --tiny -o " + shell_quote(dir.string()), 1200);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("TINY RANDOM-WEIGHT"), std::string::npos) << "the demo must say it uses tiny models";
  for (const char* f : {"mesh.obj", "mesh.mtl", "texture.png", "mesh.glb", "turntable.png", "views/10/atlas.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const Mesh m = load_mesh((dir / "mesh.glb").string());
  EXPECT_TRUE(m.has_uvs());
  EXPECT_TRUE(m.has_texture());
  expect_valid({dir / "mesh.glb"});
}

TEST(IoCli, InfoJsonReportsTopology) {
  const fs::path dir = test::temp_dir("io_cli_info");
  test::write_file(dir / "cube.obj", test::cube_obj(true));
  const auto r = test::run_cli("info --json " + shell_quote((dir / "cube.obj").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["vertices"], 8);
  EXPECT_EQ(j["faces"], 12);
  EXPECT_EQ(j["boundary_edges"], 0);
  EXPECT_EQ(j["connected_components"], 1);
  EXPECT_EQ(j["has_uvs"], true);
  EXPECT_EQ(j["bbox_max"], nlohmann::json({1.0, 1.0, 1.0}));
  const auto z = test::run_cli("info --json --up z " + shell_quote((dir / "cube.obj").string()));
  ASSERT_EQ(z.exit_code, 0) << z.err;
  EXPECT_EQ(nlohmann::json::parse(z.out)["bbox_min"], nlohmann::json({0.0, 0.0, -1.0}));
}

// Every CGAL mesh: loaded and exported in-process (the code `info` and `convert` run; one CLI
// start costs seconds, 138 of them would dominate the suite), every GLB validated in one
// validator run, and the named meshes through the binary, whose GLB must be
// byte-identical to the in-process one.
TEST(IoCli, EveryCgalMeshLoadsConvertsAndValidates) {
  const fs::path meshes = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!meshes.empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("io_cli_cgal");
  std::vector<fs::path> glbs;
  for (const auto& e : fs::directory_iterator(meshes)) {
    if (e.path().extension() != ".off") continue;
    SCOPED_TRACE(e.path().string());
    Mesh m;
    ASSERT_NO_THROW(m = load_mesh(e.path().string()));
    const MeshStats s = compute_mesh_stats(m);
    EXPECT_GT(s.faces, 0u);
    EXPECT_GE(s.connected_components, 1u);
    glbs.push_back(dir / (e.path().stem().string() + ".glb"));
    ASSERT_NO_THROW(save_glb(glbs.back().string(), m, nullptr));
  }
  EXPECT_GT(glbs.size(), 100u);
  expect_valid(glbs);

  for (const char* name : {"elephant", "cow", "bunny00", "bear", "camel", "armadillo"}) {
    SCOPED_TRACE(name);
    const fs::path off = meshes / (std::string(name) + ".off");
    const fs::path glb = dir / (std::string(name) + "_cli.glb");
    const auto info = test::run_cli("info --json " + shell_quote(off.string()));
    ASSERT_EQ(info.exit_code, 0) << info.err;
    EXPECT_EQ(nlohmann::json::parse(info.out)["faces"].get<size_t>(), load_mesh(off.string()).faces.size());
    const auto conv = test::run_cli("convert " + shell_quote(off.string()) + " " + shell_quote(glb.string()));
    ASSERT_EQ(conv.exit_code, 0) << conv.err;
    EXPECT_EQ(test::read_whole(glb), test::read_whole(dir / (std::string(name) + ".glb")));
  }
}

}  // namespace
}  // namespace texture
