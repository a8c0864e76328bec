// `texture unwrap` end to end: the OBJ it writes is checked by the project's independent
// checker tests/tools/atlas_check.py, and the numbers the command prints must agree with it.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

// atlas_check.py needs numpy; Debian's python3 has it (a pyenv python3 on PATH may not).
std::string python_with_numpy() {
  for (const char* py : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(py) + " -c 'import numpy' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return "";
}

std::string run_and_capture(const std::string& cmd) {
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), pipe.get())) out.append(buf, n);
  return out;
}

TEST(UnwrapCli, AgreesWithTheIndependentChecker) {
  const fs::path dir = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!dir.empty(), "libcgal-demo data");
  const std::string py = python_with_numpy();
  TEXTURE_REQUIRE(!py.empty(), "python3-numpy");
  const fs::path checker = test::tools_dir() / "atlas_check.py";
  const fs::path out = test::temp_dir("unwrap_cli") / "cow.obj";
  const auto r = test::run_cli("unwrap " + test::shell_quote((dir / "cow.off").string()) + " -o " +
                               test::shell_quote(out.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json mine = nlohmann::json::parse(r.out);
  const std::string checked =
      run_and_capture(py + " " + test::shell_quote(checker.string()) + " " + test::shell_quote(out.string()));
  const nlohmann::json ref = nlohmann::json::parse(checked);
  EXPECT_DOUBLE_EQ(ref["uv_faces"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(ref["out_of_range"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(ref["flipped"].get<double>(), 0.0);
  EXPECT_LE(ref["overlap"].get<double>(), 0.001);
  EXPECT_LE(ref["stretch_l2"].get<double>(), 1.2);
  EXPECT_EQ(mine["charts"].get<int>(), ref["charts"].get<int>());
  // The OBJ stores UVs with 9 significant digits: the metrics agree to rounding.
  EXPECT_NEAR(mine["utilization"].get<double>(), ref["utilization"].get<double>(), 1e-4);
  EXPECT_NEAR(mine["overlap"].get<double>(), ref["overlap"].get<double>(), 1e-4);
  EXPECT_NEAR(mine["stretch_l2"].get<double>(), ref["stretch_l2"].get<double>(), 1e-5);
  EXPECT_NEAR(mine["stretch_max_p99"].get<double>(), ref["stretch_max_p99"].get<double>(), 1e-4);
}

// The checker itself sees what it is there to catch: a triangle folded back over its chart's
// neighbour (one of the chart's two windings, and texels under both), a face without UVs, and
// an out-of-range UV that no face uses (not counted).
TEST(AtlasChecker, SeesFoldsOverlapsAndFacesWithoutUvs) {
  const std::string py = python_with_numpy();
  TEXTURE_REQUIRE(!py.empty(), "python3-numpy");
  const fs::path obj = test::temp_dir("atlas_checker") / "folded.obj";
  std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                        "vt 0.1 0.1\nvt 0.9 0.1\nvt 0.1 0.9\nvt 0.3 0.3\nvt 1.5 0.5\n"
                        "f 1/1 2/2 3/3\nf 2/2 4/4 3/3\nf 1 2 4\n";
  const auto j = nlohmann::json::parse(
      run_and_capture(py + " " + test::shell_quote((test::tools_dir() / "atlas_check.py").string()) + " " +
                      test::shell_quote(obj.string()) + " 64"));
  EXPECT_EQ(j["faces"].get<int>(), 3);
  EXPECT_DOUBLE_EQ(j["uv_faces"].get<double>(), 2.0 / 3.0);
  EXPECT_EQ(j["charts"].get<int>(), 1);
  EXPECT_DOUBLE_EQ(j["flipped"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["out_of_range"].get<double>(), 0.0);
  EXPECT_GT(j["overlap"].get<double>(), 0.05);
}

TEST(UnwrapCli, KeepsOwnUvsUnlessReunwrap) {
  const fs::path dir = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!dir.empty(), "libcgal-demo data");
  const fs::path tmp = test::temp_dir("unwrap_cli_keep");
  const std::string first = (tmp / "first.obj").string(), second = (tmp / "second.obj").string();
  auto r = test::run_cli("unwrap " + test::shell_quote((dir / "nefertiti.off").string()) + " -o " +
                         test::shell_quote(first) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["kept_own_uvs"].get<bool>());
  r = test::run_cli("unwrap " + test::shell_quote(first) + " -o " + test::shell_quote(second) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["kept_own_uvs"].get<bool>());
  r = test::run_cli("unwrap " + test::shell_quote(first) + " -o " + test::shell_quote(second) +
                    " --json --reunwrap --resolution 512 --gutter 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["kept_own_uvs"].get<bool>());
  EXPECT_EQ(j["resolution"].get<int>(), 512);
}

TEST(UnwrapCli, MissingOrBrokenInputIsOneLineError) {
  const fs::path tmp = test::temp_dir("unwrap_cli_bad");
  auto r = test::run_cli("unwrap " + test::shell_quote((tmp / "missing.off").string()) + " -o " +
                         test::shell_quote((tmp / "out.obj").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(r.signaled);
  EXPECT_FALSE(fs::exists(tmp / "out.obj"));
  const fs::path broken = tmp / "broken.off";
  std::ofstream(broken) << "OFF\n3 1 0\n0 0 0\n1 0 0\n";  // truncated
  r = test::run_cli("unwrap " + test::shell_quote(broken.string()) + " -o " + test::shell_quote((tmp / "out.obj").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(r.signaled);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("broken.off"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
}

}  // namespace
}  // namespace texture
