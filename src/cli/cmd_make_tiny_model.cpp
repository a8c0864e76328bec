// `texture make-tiny-model --kind depth|inpaint OUT_DIR [--full-size] [--seed N]`: a complete
// diffusers model folder with random weights (tiny by default, the real SD2 sizes with
// --full-size for benchmarks), readable like any downloaded model.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "cli/network_commands.h"
#include "cli/registry.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/tiny_autoencoder.h"
#include "nn/diffusion/tiny_model.h"
#include "nn/diffusion/tiny_vision_models.h"

namespace texture::cli {
namespace {

struct MakeArgs {
  std::string kind = "depth";
  std::string out;
  bool full_size = false;
  std::uint64_t seed = 0;
};

void setup_make_tiny_model(CLI::App& app) {
  auto args = std::make_shared<MakeArgs>();
  auto* cmd = app.add_subcommand("make-tiny-model", network_command_description("make-tiny-model"));
  cmd->add_option("--kind", args->kind,
                  "depth (5-channel UNet) or inpaint (9-channel UNet) pipelines; dpt-hybrid (SD2-depth's "
                  "depth_estimator) or dpt (Intel/dpt-large layout) depth estimators; u2netp or u2net saliency; "
                  "taesd (the tiny autoencoder, madebyollin/taesd layout)")
      ->check(CLI::IsMember({"depth", "inpaint", "dpt-hybrid", "dpt", "u2netp", "u2net", "taesd"}));
  cmd->add_option("OUT_DIR", args->out, "folder to write")->required();
  cmd->add_flag("--full-size", args->full_size, "the real SD2 sizes (about 2.6 GB of float16 weights) instead of tiny");
  cmd->add_option("--seed", args->seed, "random seed");
  cmd->callback([args] {
    diffusion::init_torch_runtime();
    if (args->kind == "taesd") {
      diffusion::make_random_tiny_autoencoder(args->out, args->full_size, args->seed);
      std::printf("wrote %s (%s, %s)\n", args->out.c_str(), args->kind.c_str(), args->full_size ? "full size" : "tiny");
      return;
    }
    if (diffusion::is_vision_model_kind(args->kind)) {
      diffusion::make_random_vision_model(args->out, diffusion::parse_vision_model_kind(args->kind), args->full_size,
                                          args->seed);
      std::printf("wrote %s (%s, %s)\n", args->out.c_str(), args->kind.c_str(), args->full_size ? "full size" : "tiny");
      return;
    }
    diffusion::MakeModelOptions o;
    o.kind = diffusion::parse_model_kind(args->kind);
    o.full_size = args->full_size;
    o.seed = args->seed;
    diffusion::make_random_model(args->out, o);
    std::printf("wrote %s (%s, %s)\n", args->out.c_str(), args->kind.c_str(), args->full_size ? "full size" : "tiny");
  });
}

}  // namespace

TEXTURE_COMMAND("make-tiny-model", setup_make_tiny_model);

}  // namespace texture::cli
