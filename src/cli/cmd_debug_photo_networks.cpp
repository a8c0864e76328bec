// `texture debug run depth-estimator | saliency --model DIR --case CASE -o OUT`: the photo
// networks on a depth_saliency reference case, outputs named as the fixture's.
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "cli/debug_registry.h"
#include "nn/tools/photo_debug_runners.h"

namespace texture::cli {
namespace {

struct PhotoNetworkArgs {
  std::string model, case_path, out;
  diffusion::RunnerDevice device;
};

void setup(CLI::App& run, const char* name, const char* help, const char* model_help,
           void (*fn)(const std::string&, const std::string&, const std::string&, const diffusion::RunnerDevice&)) {
  auto a = std::make_shared<PhotoNetworkArgs>();
  auto* cmd = run.add_subcommand(name, help);
  cmd->add_option("--model", a->model, model_help)->required();
  cmd->add_option("--case", a->case_path, "reference case file (.safetensors)")->required();
  cmd->add_option("-o,--output", a->out, "output .safetensors")->required();
  cmd->add_option("--dtype", a->device.dtype, "fp32 (default, as the fixtures) | bf16 | auto");
  cmd->add_option("--device", a->device.device, "cpu (default) | cuda | auto");
  cmd->callback([a, fn] { fn(a->model, a->case_path, a->out, a->device); });
}

void setup_depth_estimator(CLI::App& run) {
  setup(run, "depth-estimator", "DPTForDepthEstimation: pixel_values -> predicted_depth, depth_map",
        "DPT folder (config.json + model.safetensors) or SD2-depth pipeline folder / repo id",
        diffusion::run_depth_estimator_case);
}
void setup_saliency(CLI::App& run) {
  setup(run, "saliency", "U^2-Net: image -> input, d0 ... d6, mask (normPRED of d0)",
        "U^2-Net folder with model.safetensors (or the .safetensors file)", diffusion::run_saliency_case);
}

}  // namespace

TEXTURE_DEBUG_COMPONENT("depth-estimator", setup_depth_estimator);
TEXTURE_DEBUG_COMPONENT("saliency", setup_saliency);

}  // namespace texture::cli
