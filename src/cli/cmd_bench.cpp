// `texture bench unet|vae-encode|vae-decode|text-encoder|attention|load`: seconds per call
// (median), GFLOP/s and peak RSS on this machine; see docs/PERFORMANCE.md.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "cli/network_commands.h"
#include "cli/registry.h"
#include "nn/tools/bench.h"

namespace texture::cli {
namespace {

void setup_bench(CLI::App& app) {
  auto o = std::make_shared<diffusion::BenchOptions>();
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("bench", network_command_description("bench"));
  cmd->add_option("what", o->what,
                  "unet (CFG batch 2, 64x64 latent, 77 tokens) | vae-encode | vae-decode | text-encoder | attention | "
                  "load | train-step (UNet forward + backward + AdamW, batch 1, fp32 master weights) | "
                  "depth-estimator (DPT-hybrid, one 384 px image; --model DIR: a DPT / SD2-depth folder) | "
                  "saliency (U^2-Net at 320 px; tiny: U2NETP, --full-size: U2NET) | unet-deepcache (a DeepCache "
                  "full pass and a cached step, branch 0) | tiny-vae-encode | tiny-vae-decode (TAESD; --model DIR: "
                  "its folder)")
      ->required()
      ->check(CLI::IsMember({"unet", "vae-encode", "vae-decode", "text-encoder", "attention", "load", "train-step",
                             "depth-estimator", "saliency", "unet-deepcache", "tiny-vae-encode", "tiny-vae-decode"}));
  cmd->add_option("--dtype", o->dtype, "fp32 | bf16 | fp16 | auto (bf16 on AVX-512 BF16 CPUs, fp16 on CUDA)")
      ->check(CLI::IsMember({"fp32", "bf16", "fp16", "auto"}));
  cmd->add_option("--device", o->device, "auto | cpu | cuda");
  cmd->add_flag("--full-size", o->full_size, "random weights of the real SD2 sizes (default: the tiny sizes)");
  cmd->add_option("--model", o->model_dirs, "a diffusers model folder instead of random weights (load: one or more)");
  cmd->add_option("--repeat", o->repeat, "timed calls (after one warm-up)")->check(CLI::Range(1, 1000));
  cmd->add_option("--threads", o->threads, "intra-op threads (default: all cores)")->check(CLI::Range(0, 4096));
  cmd->add_option("--latent-size", o->latent_size, "latent side (image side = 8x for vae-encode)")
      ->check(CLI::Range(1, 512));
  cmd->add_option("--query-block", o->query_block, "attention tiling: queries per tile (0 = automatic)");
  cmd->add_option("--key-block", o->key_block, "attention tiling: keys per step (0 = automatic)");
  cmd->add_flag("--gradient-checkpointing", o->gradient_checkpointing, "train-step: checkpoint each UNet block");
  cmd->add_flag("!--no-optimizer", o->optimizer, "train-step: forward + backward only (no AdamW update or state)");
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([o, json] {
    const auto r = diffusion::run_bench(*o);
    std::fputs((*json ? diffusion::bench_report_json(r) : diffusion::bench_report_text(r)).c_str(), stdout);
  });
}

}  // namespace

TEXTURE_COMMAND("bench", setup_bench);

}  // namespace texture::cli
