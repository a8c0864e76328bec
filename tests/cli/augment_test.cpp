// `texture augment`: one augmented copy of a mesh, deterministic per seed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <string>

#include "core/file_util.h"
#include "geometry/procedural_meshes.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"
#include "support/test_support.h"

namespace texture {
namespace {
using test::extents;

namespace fs = std::filesystem;

fs::path write_bumpy_sphere(const fs::path& dir) {
  Mesh m = test::icosphere(3);
  for (auto& p : m.positions) p *= 1.f + 0.1f * std::sin(3.f * p.x()) * std::cos(2.f * p.z());
  const fs::path path = dir / "sphere.obj";
  save_obj(path.string(), m, nullptr);
  return path;
}

TEST(CliAugment, WritesADeterministicCopyWithTheSameFaces) {
  const fs::path dir = test::temp_dir("cli-augment");
  const fs::path in = write_bumpy_sphere(dir);
  const Mesh source = load_mesh(in.string());
  // Same file name in different folders, so the OBJ's mtllib line matches too.
  auto run = [&](const std::string& folder, int seed) {
    fs::create_directories(dir / folder);
    const fs::path out = dir / folder / "out.obj";
    const auto r = test::run_cli("augment " + test::shell_quote(in.string()) + " -o " +
                                 test::shell_quote(out.string()) + " --seed " + std::to_string(seed));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("applied: spectral"), std::string::npos) << r.out;
    return out;
  };
  const fs::path a = run("a", 1), a_again = run("a_again", 1), b = run("b", 2);
  EXPECT_EQ(read_file_text(a), read_file_text(a_again));
  EXPECT_NE(read_file_text(a), read_file_text(b));
  const Mesh out = load_mesh(a.string());
  EXPECT_EQ(out.faces.size(), source.faces.size());
  EXPECT_EQ(out.positions.size(), source.positions.size());
  // In the normalised frame: centred on (0, 0.25, 0), largest vertex norm 0.6.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : out.positions) c += p.cast<double>();
  c /= static_cast<double>(out.positions.size());
  EXPECT_NEAR(c.y(), 0.25, 1e-3);
  double max_norm = 0.0;
  for (const auto& p : out.positions) max_norm = std::max(max_norm, (p.cast<double>() - c).norm());
  EXPECT_NEAR(max_norm, 0.6, 1e-3);
}

TEST(CliAugment, AxisKindStretchesAndSquashesTheReportedAxes) {
  const fs::path dir = test::temp_dir("cli-augment-axis");
  const fs::path in = write_bumpy_sphere(dir);
  const Eigen::Vector3d before = extents(load_mesh(in.string()));
  const fs::path out = dir / "axis.obj";
  const auto r = test::run_cli("augment " + test::shell_quote(in.string()) + " -o " + test::shell_quote(out.string()) +
                               " --seed 5 --kind axis");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("stretch ([xyz]), squash ([xyz])"))) << r.out;
  const int stretch = m[1].str()[0] - 'x', squash = m[2].str()[0] - 'x', other = 3 - stretch - squash;
  ASSERT_NE(stretch, squash);
  const Eigen::Vector3d after = extents(load_mesh(out.string()));
  // Extent ratios against the untouched axis change by exactly the configured factors.
  EXPECT_NEAR((after[stretch] / after[other]) / (before[stretch] / before[other]), 1.6, 1e-3);
  EXPECT_NEAR((after[squash] / after[other]) / (before[squash] / before[other]), 0.7, 1e-3);
}

TEST(CliAugment, BadInputIsAOneLineError) {
  const fs::path dir = test::temp_dir("cli-augment-bad");
  auto r = test::run_cli("augment " + test::shell_quote((dir / "missing.obj").string()) + " -o " +
                         test::shell_quote((dir / "out.obj").string()) + " --seed 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("missing.obj"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_FALSE(fs::exists(dir / "out.obj"));

  const fs::path in = write_bumpy_sphere(dir);
  r = test::run_cli("augment " + test::shell_quote(in.string()) + " -o " + test::shell_quote((dir / "o.obj").string()) +
                    " --seed 1 --kind sideways");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(dir / "o.obj"));

  const fs::path config = dir / "bad.json";
  write_text_atomically(config, R"({"transfer": {"spectral_eigenpairs": 1}})");
  r = test::run_cli("augment " + test::shell_quote(in.string()) + " -o " + test::shell_quote((dir / "o.obj").string()) +
                    " --seed 1 --config " + test::shell_quote(config.string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("spectral_eigenpairs"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.obj"));
}

}  // namespace
}  // namespace texture
