// `texture paint` through the binary (issue 6): Debian's CGAL meshes painted end to end with
// tiny random-weight models, every output checked and the GLB run through the Khronos
// validator; and a run killed with SIGKILL mid-way, checked for a consistent run folder and
// resumed to exactly the atlas of an uninterrupted run.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include "cli/paint_cli_fixtures.h"
#include "core/error.h"
#include "core/method_config.h"
#include "image/image_io.h"
#include "pipeline/run_dir.h"

extern char** environ;

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

std::string mesh_arg(const std::string& name) {
  return shell_quote((test::cgal_meshes_dir() / (name + ".off")).string());
}

// Every view image the issue asks for, per painted view.
const char* const kViewImages[] = {"render.png", "depth.png", "trimap.png", "input.png",
                                   "output.png", "mask.png",  "atlas.png"};

struct MeshCase {
  const char* mesh;
  const char* views;  // "" = the full 10-view schedule
  int view_count;
};

class PaintCgalMesh : public ::testing::TestWithParam<MeshCase> {};

TEST_P(PaintCgalMesh, CompletesWritesEveryOutputAndTheGlbValidates) {
  const MeshCase& c = GetParam();
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir(std::string("paint_cli_") + c.mesh);
  const fs::path run = dir / "run";
  std::string args = "paint " + mesh_arg(c.mesh) + " --prompt 'a painted animal' -o " + shell_quote(run.string()) +
                     test::tiny_model_args() + " --config " + shell_quote(test::fast_paint_config(dir).string()) +
                     " --turntable-frames 4";
  if (*c.views) args += std::string(" --views '") + c.views + "'";
  const auto r = test::run_cli(args, 600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mesh.glb"), std::string::npos) << r.out;

  for (const char* f : {"texture.png", "mesh.obj", "mesh.mtl", "mesh.glb", "turntable.png", "config.json",
                        "checkpoint.safetensors"})
    EXPECT_TRUE(fs::is_regular_file(run / f)) << f;
  const Image texture = load_image_rgb((run / "texture.png").string());
  EXPECT_EQ(texture.width, 64);
  EXPECT_EQ(texture.height, 64);
  // The MTL names the atlas the OBJ ships with, and the turntable strip holds its frames.
  EXPECT_NE(test::read_text(run / "mesh.mtl").find("map_Kd"), std::string::npos);
  const Image strip = load_image_rgb((run / "turntable.png").string());
  for (int i = 0; i < 4; ++i) {
    const fs::path frame = run / "turntable" / ("0" + std::to_string(i) + ".png");
    ASSERT_TRUE(fs::is_regular_file(frame)) << frame;
    const Image f = load_image_rgb(frame.string());
    EXPECT_EQ(strip.width, 4 * f.width);
    EXPECT_EQ(strip.height, f.height);
  }
  EXPECT_FALSE(fs::exists(run / "turntable" / "04.png"));
  for (int v = 1; v <= c.view_count; ++v) {
    char name[8];
    std::snprintf(name, sizeof name, "%02d", v);
    for (const char* image : kViewImages)
      EXPECT_TRUE(fs::is_regular_file(run / "views" / name / image)) << name << "/" << image;
  }
  char after_last[8];
  std::snprintf(after_last, sizeof after_last, "%02d", c.view_count + 1);
  EXPECT_FALSE(fs::exists(run / "views" / after_last));
  // The run painted every view it was given (the checkpoint says so).
  const auto checkpoint = load_checkpoint(run);
  ASSERT_TRUE(checkpoint);
  EXPECT_EQ(checkpoint->state.next_view, c.view_count);
  EXPECT_EQ(static_cast<int>(load_method_config((run / "config.json").string()).camera.views.size()), c.view_count);

  TEXTURE_REQUIRE(test::gltf_validator_available(), "node or gltf-validator");
  const auto [code, report] = test::validate_gltf(run / "mesh.glb");
  EXPECT_EQ(code, 0) << report;
  EXPECT_NE(report.find(": 0 errors"), std::string::npos) << report;
}

// Two meshes with three views around the object, one with the full schedule of ten.
INSTANTIATE_TEST_SUITE_P(Cgal, PaintCgalMesh,
                         ::testing::Values(MeshCase{"cow", "", 10},
                                           MeshCase{"elephant", "0,60,1.5;120,60,1.5;240,60,1.5", 3},
                                           MeshCase{"bunny00", "0,60,1.5;120,60,1.5;240,60,1.5", 3}),
                         [](const auto& info) { return std::string(info.param.mesh); });

float max_abs_diff(const Image& a, const Image& b) {
  if (a.data.size() != b.data.size()) return INFINITY;
  float m = 0.f;
  for (size_t i = 0; i < a.data.size(); ++i) m = std::max(m, std::fabs(a.data[i] - b.data[i]));
  return m;
}

TEST(PaintCli, SigkillAfterViewThreeLeavesAConsistentFolderAndResumeMatches) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("paint_cli_sigkill");
  const std::string mesh = (test::cgal_meshes_dir() / "cow.off").string();
  const std::string views = "0,60,1.5;45,60,1.5;315,60,1.5;90,60,1.5;270,60,1.5";
  const int total_views = 5;
  std::vector<std::string> common = {"--prompt", "a wooden cow", "--views", views, "--config",
                                     test::fast_paint_config(dir).string(), "--turntable-frames", "2"};
  for (const auto& a : test::tiny_model_argv()) common.push_back(a);

  // The uninterrupted run.
  std::string whole_args = "paint " + shell_quote(mesh) + " -o " + shell_quote((dir / "whole").string());
  for (const auto& a : common) whole_args += " " + shell_quote(a);
  const auto whole = test::run_cli(whole_args, 600);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;

  // The killed run: SIGKILL as soon as the checkpoint says three views are done.
  const fs::path killed = dir / "killed";
  std::vector<std::string> args = {"paint", mesh, "-o", killed.string()};
  args.insert(args.end(), common.begin(), common.end());
  const pid_t pid = test::spawn_cli(args, dir / "killed.log");
  ASSERT_GT(pid, 0);
  int killed_at = -1, read_errors = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  int status = 0;
  bool exited = false;
  while (std::chrono::steady_clock::now() < deadline) {
    try {
      // Written by rename, so a reader sees the old or the new checkpoint, never half of one.
      if (const auto c = load_checkpoint(killed); c && c->state.next_view >= 3) {
        ::kill(pid, SIGKILL);
        killed_at = c->state.next_view;
        break;
      }
    } catch (const Error& e) {
      ++read_errors;
      ADD_FAILURE() << "checkpoint unreadable while the run writes it: " << e.what();
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!exited) {
    if (killed_at < 0) ::kill(pid, SIGKILL);  // the deadline passed: do not leave it running
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  }
  ASSERT_GE(killed_at, 3) << "the run never checkpointed view 3 (log: " << test::read_text(dir / "killed.log") << ")";
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "the run ended on its own before the kill (log: " << test::read_text(dir / "killed.log") << ")";
  EXPECT_EQ(read_errors, 0);

  // The folder is consistent: a readable checkpoint of some view in [3, total), a readable
  // config, no final outputs yet, and every file with a final name decodes. A temporary
  // sibling (".NAME.tmpPID...") may be left by the kill; it never carries a final name.
  const auto checkpoint = load_checkpoint(killed);
  ASSERT_TRUE(checkpoint);
  EXPECT_GE(checkpoint->state.next_view, killed_at);
  EXPECT_LT(checkpoint->state.next_view, total_views) << "the kill came too late to test anything";
  EXPECT_NO_THROW(load_method_config((killed / "config.json").string()));
  EXPECT_FALSE(fs::exists(killed / "texture.png"));
  EXPECT_FALSE(fs::exists(killed / "mesh.glb"));
  size_t images = 0;
  for (const auto& entry : fs::recursive_directory_iterator(killed)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (name[0] == '.') {
      EXPECT_NE(name.find(".tmp"), std::string::npos) << "unexpected hidden file " << entry.path();
      continue;
    }
    if (entry.path().extension() == ".png") {
      EXPECT_NO_THROW(load_image(entry.path().string())) << entry.path();
      ++images;
    }
  }
  EXPECT_GE(images, 3u * std::size(kViewImages));

  // Resume to the end with nothing but the folder (RUN/run.json, written before
  // the first view, holds the mesh, the models and every option): exactly the
  // uninterrupted atlas, in the checkpoint and in texture.png.
  const auto resumed = test::run_cli("paint --resume " + shell_quote(killed.string()), 600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  const auto a = load_checkpoint(dir / "whole"), b = load_checkpoint(killed);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(b->state.next_view, total_views);
  EXPECT_EQ(max_abs_diff(a->state.texture, b->state.texture), 0.f);
  EXPECT_EQ(max_abs_diff(a->state.meta, b->state.meta), 0.f);
  EXPECT_EQ(test::read_text(dir / "whole" / "texture.png"), test::read_text(killed / "texture.png"));
  EXPECT_EQ(max_abs_diff(load_image_rgb((dir / "whole" / "texture.png").string()),
                         load_image_rgb((killed / "texture.png").string())),
            0.f);
}

}  // namespace
}  // namespace texture
