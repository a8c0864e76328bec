// `texture debug inspect FILE` and the diffusion fixture runners of `texture debug run`
// (text-encoder, scheduler, depth2img, img2img-step). The runners live in
// nn/tools/debug_runners.h so this file stays free of libtorch headers.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "cli/debug_registry.h"
#include "nn/tools/debug_runners.h"
#include "io/safetensors.h"

namespace texture::cli {
namespace {

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

void setup_inspect(CLI::App& debug) {
  auto* cmd = debug.add_subcommand("inspect", "List the tensors of a .safetensors file (name, dtype, shape)");
  auto path = std::make_shared<std::string>();
  cmd->add_option("file", *path, "FILE.safetensors")->required();
  cmd->callback([path] {
    const auto file = SafetensorsFile::open(*path);
    std::int64_t elements = 0;
    std::size_t bytes = 0;
    for (const auto& [key, value] : file->metadata()) std::printf("# %s: %s\n", key.c_str(), value.c_str());
    for (const auto& t : file->tensors()) {
      std::printf("%s\t%s\t%s\n", t.name.c_str(), dtype_name(t.dtype), shape_text(t.shape).c_str());
      elements += t.numel();
      bytes += t.nbytes;
    }
    std::printf("# %zu tensors, %lld elements, %zu bytes\n", file->tensors().size(),
                static_cast<long long>(elements), bytes);
  });
}

struct RunnerArgs {
  std::string model, case_path, out, unet, inpaint_unet, vae, text_encoder, tokenizer, scheduler, prompt, negative;
  diffusion::RunnerDevice device;
};

void add_case_options(CLI::App* cmd, RunnerArgs& a, bool with_dtype) {
  cmd->add_option("--case", a.case_path, "reference case file (.safetensors)")->required();
  cmd->add_option("-o,--output", a.out, "output .safetensors (every expected output, same names)")->required();
  if (with_dtype) {
    cmd->add_option("--dtype", a.device.dtype, "fp32 (default, as the fixtures) | bf16 | fp16 | auto");
    cmd->add_option("--device", a.device.device, "cpu (default) | cuda | auto");
    cmd->add_option("--threads", a.device.threads, "intra-op threads (default: all cores)")->check(CLI::Range(0, 1024));
  }
}

void setup_text_encoder(CLI::App& run) {
  auto a = std::make_shared<RunnerArgs>();
  auto* cmd = run.add_subcommand("text-encoder", "CLIPTextModel on a clip_text_* case");
  cmd->add_option("--model", a->model, "text encoder folder (config.json + model.safetensors)")->required();
  add_case_options(cmd, *a, true);
  cmd->callback([a] { diffusion::run_text_encoder_case(a->model, a->case_path, a->out, a->device); });
}

void setup_scheduler(CLI::App& run) {
  auto a = std::make_shared<RunnerArgs>();
  auto* cmd = run.add_subcommand("scheduler", "DDIM / PNDM / DPM-Solver++ on a schedulers/ case");
  cmd->add_option("--model", a->model, "folder with scheduler_config.json (the class from its _class_name)")->required();
  add_case_options(cmd, *a, false);
  cmd->callback([a] { diffusion::run_scheduler_case(a->model, a->case_path, a->out); });
}

void setup_depth2img(CLI::App& run) {
  auto a = std::make_shared<RunnerArgs>();
  auto* cmd = run.add_subcommand("depth2img", "StableDiffusionDepth2ImgPipeline on a pipeline_depth2img case");
  cmd->add_option("--unet", a->unet, "depth UNet folder")->required();
  cmd->add_option("--vae", a->vae, "VAE folder")->required();
  cmd->add_option("--text-encoder", a->text_encoder, "text encoder folder")->required();
  cmd->add_option("--tokenizer", a->tokenizer, "bpe_simple_vocab_16e6.txt.gz or a tokenizer folder")->required();
  cmd->add_option("--scheduler", a->scheduler, "folder with scheduler_config.json")->required();
  cmd->add_option("--prompt", a->prompt, "default: the prompt the case names");
  cmd->add_option("--negative-prompt", a->negative, "default: empty");
  add_case_options(cmd, *a, true);
  cmd->callback([a] {
    diffusion::Depth2ImgRunnerPaths p{a->unet, a->vae, a->text_encoder, a->tokenizer, a->scheduler, a->prompt, a->negative};
    diffusion::run_depth2img_case(p, a->case_path, a->out, a->device);
  });
}

void setup_img2img_step(CLI::App& run) {
  auto a = std::make_shared<RunnerArgs>();
  auto* cmd = run.add_subcommand("img2img-step", "TEXTure's img2img_step sampling loop on a texture/img2img case");
  cmd->add_option("--unet", a->unet, "depth UNet folder")->required();
  cmd->add_option("--inpaint-unet", a->inpaint_unet, "inpainting UNet folder (cases with use_inpaint)");
  cmd->add_option("--vae", a->vae, "VAE folder")->required();
  cmd->add_option("--scheduler", a->scheduler, "folder with scheduler_config.json (default: the reference's PNDM)");
  add_case_options(cmd, *a, true);
  cmd->callback([a] {
    diffusion::run_img2img_step_case(a->unet, a->inpaint_unet, a->vae, a->scheduler, a->case_path, a->out, a->device);
  });
}

TEXTURE_DEBUG_COMMAND("inspect", setup_inspect);
TEXTURE_DEBUG_COMPONENT("text-encoder", setup_text_encoder);
TEXTURE_DEBUG_COMPONENT("scheduler", setup_scheduler);
TEXTURE_DEBUG_COMPONENT("depth2img", setup_depth2img);
TEXTURE_DEBUG_COMPONENT("img2img-step", setup_img2img_step);

}  // namespace
}  // namespace texture::cli
