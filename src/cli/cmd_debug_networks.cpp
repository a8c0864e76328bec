// `texture debug run unet | vae-encode | vae-decode --model DIR --case CASE -o OUT`: runs one
// network on a reference case file (inputs named as in tests/fixtures/reference/README.md) and
// writes every expected output of that case under the same name, as F32, plus the
// `intermediate.*` module outputs the case lists, for localising a mismatch.
#include <CLI/CLI.hpp>

#include <map>
#include <memory>
#include <string>

#include <torch/utils.h>

#include "cli/debug_registry.h"
#include "core/error.h"
#include "nn/tools/case_file.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "nn/diffusion/weights.h"
#include "io/safetensors.h"

namespace texture::cli {
namespace {

using namespace texture::diffusion;

struct NetworkArgs {
  std::string model, case_path, out, dtype = "fp32", device = "cpu";
};

void add_common(CLI::App* cmd, NetworkArgs& a) {
  cmd->add_option("--model", a.model, "component folder (config.json + diffusion_pytorch_model.safetensors)")->required();
  cmd->add_option("--case", a.case_path, "reference case file (.safetensors)")->required();
  cmd->add_option("-o,--output", a.out, "output .safetensors")->required();
  cmd->add_option("--dtype", a.dtype, "fp32 (default, as the fixtures) | bf16 | fp16 | auto");
  cmd->add_option("--device", a.device, "cpu (default) | cuda | auto");
}

// Writes outputs, plus each captured intermediate the case file lists (same name).
void write_outputs(const std::string& path, const CaseFile& cs, const std::map<std::string, torch::Tensor>& outputs,
                   const std::map<std::string, torch::Tensor>& intermediates) {
  SafetensorsWriter w;
  for (const auto& [name, t] : outputs) add_tensor(w, name, t);
  for (const auto& [name, t] : intermediates)
    if (cs.has("intermediate." + name)) add_tensor(w, "intermediate." + name, t);
  w.set_metadata("format", "pt");
  w.write(path);
}

void run_unet(const NetworkArgs& a) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  const auto device = choose_device(a.device);
  const auto dtype = parse_dtype(a.dtype, device);
  CaseFile cs(a.case_path);
  auto unet = load_unet(a.model, dtype, device);
  std::map<std::string, torch::Tensor> inter;
  unet->capture_intermediates(&inter);
  auto sample = cs.tensor("sample").to(device, dtype);
  auto ehs = cs.tensor("encoder_hidden_states").to(device, dtype);
  auto t = cs.tensor("timestep");
  auto out = unet->forward(sample, t, ehs);
  unet->capture_intermediates(nullptr);
  write_outputs(a.out, cs, {{"out_sample", out}}, inter);
}

void run_vae_encode(const NetworkArgs& a) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  const auto device = choose_device(a.device);
  const auto dtype = parse_dtype(a.dtype, device);
  CaseFile cs(a.case_path);
  auto vae = load_vae(a.model, dtype, device);
  std::map<std::string, torch::Tensor> inter;
  vae->capture_intermediates(&inter);
  auto post = vae->encode(cs.tensor("image").to(device, dtype));
  vae->capture_intermediates(nullptr);
  std::map<std::string, torch::Tensor> outputs{
      {"moments", post.moments}, {"mean", post.mean}, {"logvar", post.logvar}, {"std", post.std}};
  if (cs.has("noise")) {
    auto sample = post.sample(cs.tensor("noise").to(device, dtype));
    outputs["sample"] = sample;
    outputs["sample_scaled"] = sample * vae->scaling_factor();
  }
  write_outputs(a.out, cs, outputs, inter);
}

void run_vae_decode(const NetworkArgs& a) {
  init_torch_runtime();
  torch::NoGradGuard no_grad;
  const auto device = choose_device(a.device);
  const auto dtype = parse_dtype(a.dtype, device);
  CaseFile cs(a.case_path);
  auto vae = load_vae(a.model, dtype, device);
  std::map<std::string, torch::Tensor> inter;
  vae->capture_intermediates(&inter);
  auto image = vae->decode(cs.tensor("latent").to(device, dtype));
  vae->capture_intermediates(nullptr);
  write_outputs(a.out, cs, {{"image", image}}, inter);
}

void setup_component(CLI::App& run, const char* name, const char* help, void (*fn)(const NetworkArgs&)) {
  auto args = std::make_shared<NetworkArgs>();
  auto* cmd = run.add_subcommand(name, help);
  add_common(cmd, *args);
  cmd->callback([args, fn] { fn(*args); });
}

void setup_unet(CLI::App& run) {
  setup_component(run, "unet", "UNet2DConditionModel forward: sample, timestep, encoder_hidden_states -> out_sample",
                  run_unet);
}
void setup_vae_encode(CLI::App& run) {
  setup_component(run, "vae-encode", "AutoencoderKL.encode: image [, noise] -> moments, mean, logvar, std, sample",
                  run_vae_encode);
}
void setup_vae_decode(CLI::App& run) {
  setup_component(run, "vae-decode", "AutoencoderKL.decode: latent -> image", run_vae_decode);
}

}  // namespace

TEXTURE_DEBUG_COMPONENT("unet", setup_unet);
TEXTURE_DEBUG_COMPONENT("vae-encode", setup_vae_encode);
TEXTURE_DEBUG_COMPONENT("vae-decode", setup_vae_decode);

}  // namespace texture::cli
