// `texture debug run trimap|checkerboard|crop|depth-prep|project-back` through the built
// binary: each writes every expected output of its reference case within the stated
// tolerance; bad input is a one-line error with exit code 1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/safetensors.h"
#include "paint/parity_compare.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

void check_debug_component(const std::string& component, const std::string& rel, int expected_tensors,
                           const std::string& extra = "") {
  const fs::path case_path = test::texture_case(rel);
  const auto out = test::temp_dir("cli-paint-" + component) / "out.safetensors";
  const auto r = test::run_cli("debug run " + component + " --case " + shell_quote(case_path.string()) + " -o " +
                               shell_quote(out.string()) + extra);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto expected = SafetensorsFile::open(case_path.string());
  const auto got = SafetensorsFile::open(out.string());
  EXPECT_EQ(test::expect_matches_reference(*expected, *got), expected_tensors) << component;
}

TEST(PaintDebugCli, Trimap) {
  check_debug_component("trimap", "trimap/case_later_view.safetensors", 8);
  check_debug_component("trimap", "trimap/case_scribble_edit.safetensors", 9);
}
TEST(PaintDebugCli, Checkerboard) { check_debug_component("checkerboard", "checkerboard/case_later_view.safetensors", 1); }
TEST(PaintDebugCli, Crop) { check_debug_component("crop", "crop/case_get_nonzero_region.safetensors", 12); }
TEST(PaintDebugCli, DepthPrep) { check_debug_component("depth-prep", "depth/case_depth_prep.safetensors", 3); }
TEST(PaintDebugCli, ProjectBackAdam) {
  check_debug_component("project-back", "project_back/case_later_view.safetensors", 17);
}

TEST(PaintDebugCli, BadInputIsOneLineError) {
  const auto dir = test::temp_dir("cli-paint-bad");
  const auto out = (dir / "out.safetensors").string();
  // A case of another component: the tensor it needs is named in the message.
  auto r = test::run_cli("debug run crop --case " +
                         shell_quote(test::texture_case("trimap/case_first_view.safetensors").string()) + " -o " +
                         shell_quote(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("mask.0"), std::string::npos) << r.err;
  // A truncated file.
  const auto bad = dir / "truncated.safetensors";
  {
    std::ofstream f(bad, std::ios::binary);
    f << "\x10\x00\x00\x00\x00\x00\x00\x00{\"a\":";
  }
  r = test::run_cli("debug run trimap --case " + shell_quote(bad.string()) + " -o " + shell_quote(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(r.signaled);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace texture
