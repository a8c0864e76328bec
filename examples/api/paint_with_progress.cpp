// Paints a mesh with texture.cpp's library, showing progress; Ctrl-C stops after the current
// view, and running it again on the same run folder continues the run.
//
//   paint_with_progress MESH RUN_DIR "PROMPT" [DEPTH_MODEL INPAINT_MODEL [CONFIG]]
//
// Models default to the Hugging Face cache (docs/MODELS.md); CONFIG is a MethodConfig file.
#include <texture/texture.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

namespace {
std::atomic<bool> stop_requested{false};
void on_interrupt(int) { stop_requested = true; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 && argc != 6 && argc != 7) {
    std::fprintf(stderr, "usage: %s MESH RUN_DIR PROMPT [DEPTH_MODEL INPAINT_MODEL [CONFIG]]\n", argv[0]);
    return 2;
  }
  const std::string mesh = argv[1], run = argv[2];
  texture::api::PaintSettings settings;
  settings.prompt = argv[3];
  if (argc >= 6) settings.depth_model = argv[4], settings.inpaint_model = argv[5];
  if (argc == 7) settings.config_file = argv[6];
  settings.on_progress = [](const texture::api::PaintProgress& p) {
    std::fprintf(stderr, "\rview %d/%d  step %2d/%d", p.view + 1, p.views, p.step, p.steps);
    if (p.step == p.steps) std::fprintf(stderr, "\n");
  };
  settings.should_stop = [] { return stop_requested.load(); };
  std::signal(SIGINT, on_interrupt);
  try {
    const bool resume = std::filesystem::exists(std::filesystem::path(run) / "run.json");
    const texture::api::PaintResult r =
        resume ? texture::api::resume_paint(run, settings) : texture::api::paint(mesh, run, settings);
    if (!r.complete) {
      std::printf("stopped after %d view(s); run again to continue %s\n", r.views_painted, r.run_dir.c_str());
      return 130;
    }
    std::printf("%s\n", r.mesh_glb.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
