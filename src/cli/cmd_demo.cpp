// `texture demo`: the quick start's main job: paint the bundled example (examples/vase.obj)
// end to end, with the real SD2 weights when the Hugging Face cache has them, else with tiny
// random-weight models made on the spot (and it says so).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>

#include "cli/network_commands.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/method_config.h"
#include "models/model_folder.h"
#include "nn/diffusion/tiny_model.h"
#include "nn/diffusion_generator.h"
#include "pipeline/paint_run.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

constexpr const char* kExampleMesh = "vase.obj";

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// The source tree's examples/ (build tree use), else beside an installed binary.
fs::path find_example() {
  std::vector<fs::path> candidates;
#ifdef TEXTURE_EXAMPLES_DIR
  candidates.emplace_back(TEXTURE_EXAMPLES_DIR);
#endif
  const fs::path exe = executable_dir();
  if (!exe.empty()) {
    candidates.push_back(exe / "examples");
    candidates.push_back(exe / ".." / "examples");
    candidates.push_back(exe / ".." / "share" / "texture" / "examples");
  }
  std::error_code ec;
  for (const auto& dir : candidates)
    if (fs::is_regular_file(dir / kExampleMesh, ec)) return dir / kExampleMesh;
  fail(std::string("cannot find the bundled example ") + kExampleMesh + " (looked in examples/ of the source tree and beside the executable)");
}

struct DemoArgs {
  std::string out_dir = "demo-out";
  std::string mesh;  // empty: the bundled example
  std::string prompt = "a ceramic vase with blue floral patterns";
  bool tiny = false;  // use tiny models even when real weights are present
};

constexpr const char* kDepthRepo = "stabilityai/stable-diffusion-2-depth";
constexpr const char* kInpaintRepo = "stabilityai/stable-diffusion-2-inpainting";

bool real_weights_present() {
  try {
    models::resolve_model_location(kDepthRepo);
    models::resolve_model_location(kInpaintRepo);
    return true;
  } catch (const Error&) {
    return false;
  }
}

void run_demo(const DemoArgs& args) {
  install_interrupt_handler();
  const std::string path = args.mesh.empty() ? find_example().string() : args.mesh;
  const fs::path dir(args.out_dir);
  std::printf("demo: painting %s\n", path.c_str());

  MethodConfig config;
  config.guide.prompt = args.prompt;
  DiffusionModelPaths models{kDepthRepo, kInpaintRepo, "", ""};
  if (args.tiny || !real_weights_present()) {
    // No real weights on this machine (they are never downloaded at run time): paint with tiny
    // random-weight models in the exact diffusers layout. The pipeline runs end to end, but
    // random weights paint noise-like textures.
    std::printf("demo: no Stable Diffusion 2 weights found in the Hugging Face cache (%s):\n"
                "demo: painting with TINY RANDOM-WEIGHT models, so the texture will look like noise.\n"
                "demo: docs/MODELS.md says how to get the real weights.\n",
                models::hf_hub_cache_dir().c_str());
    const fs::path tiny = dir / "tiny-models";
    for (const auto& [kind, name] : {std::pair{diffusion::ModelKind::Depth, "depth"},
                                     std::pair{diffusion::ModelKind::Inpaint, "inpaint"}}) {
      if (fs::exists(tiny / name / "model_index.json")) continue;
      diffusion::MakeModelOptions o;
      o.kind = kind;
      o.seed = kind == diffusion::ModelKind::Depth ? 0 : 1;
      diffusion::make_random_model((tiny / name).string(), o);
    }
    models = {(tiny / "depth").string(), (tiny / "inpaint").string(), "", ""};
    // Sizes that keep the demo to a minute or two on a laptop CPU.
    config.camera.render_size = 384;
    config.crop.image_size = 256;
    config.atlas.texture_size = 512;
    config.guide.num_inference_steps = 20;
  } else {
    std::printf("demo: using the real Stable Diffusion 2 weights from the Hugging Face cache\n");
  }

  const bool resume = fs::exists(dir / "checkpoint.safetensors");
  if (resume) {
    config = load_method_config((dir / "config.json").string());
    std::printf("demo: continuing the run in %s\n", dir.c_str());
  }
  const PreparedMesh mesh = prepare_mesh(path, MeshLoadOptions{}, config);
  std::printf("demo: %zu vertices, %zu faces, %s\n", mesh.mesh.positions.size(), mesh.mesh.faces.size(),
              mesh.unwrapped ? "unwrapped (the mesh had no UVs)" : "keeping the mesh's UVs");
  DiffusionViewGenerator generator(config, models);
  std::printf("%s", generator.describe().c_str());
  PaintJob job;
  job.run_dir = dir;
  job.resume = resume;
  job.mode = parse_paint_mode(config.guide.mode);
  const PaintOutcome outcome = run_paint_job(mesh, config, job, generator);
  if (!outcome.complete) return;
  std::printf("demo: painted %d view(s) in %.1f s\n", outcome.views_painted, outcome.seconds);
  std::printf("demo: wrote %s (+ mesh.mtl, texture.png), %s, %s, and views/NN/*.png\n",
              (dir / "mesh.obj").c_str(), (dir / "mesh.glb").c_str(), (dir / "turntable.png").c_str());
}

void setup_demo(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  auto* cmd = app.add_subcommand("demo", network_command_description("demo"));
  cmd->add_option("-o,--output", args->out_dir, "Output directory (default: demo-out)");
  cmd->add_option("--mesh", args->mesh, "Use this mesh instead of the bundled example");
  cmd->add_option("--prompt", args->prompt, "Prompt")->capture_default_str();
  cmd->add_flag("--tiny", args->tiny, "Use tiny random-weight models even when real weights are present");
  cmd->callback([args] { run_demo(*args); });
}

}  // namespace

TEXTURE_COMMAND("demo", setup_demo);

}  // namespace texture::cli
