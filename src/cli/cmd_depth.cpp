// `texture depth IMAGE -o DEPTH.png` and `texture segment IMAGE -o MASK.png`: what the photo
// networks see (the depth estimator and the saliency model that `learn --images` uses), as
// pictures at the photo's size.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/network_commands.h"
#include "cli/registry.h"
#include "core/error.h"
#include "nn/diffusion/depth_estimator.h"
#include "nn/diffusion/saliency.h"
#include "image/image_io.h"
#include "image/ops.h"
#include "image/photo_orientation.h"

namespace texture::cli {
namespace {

struct DepthArgs {
  std::string image, out, model = "stabilityai/stable-diffusion-2-depth", dtype = "fp32", device = "auto";
  int latent_size = 0;
};

void normalise_to_unit(Image& d) {
  const auto [lo, hi] = std::minmax_element(d.data.begin(), d.data.end());
  const float a = *lo, range = *hi - *lo;
  for (float& v : d.data) v = range > 0 ? (v - a) / range : 0.f;
}

void run_depth(const DepthArgs& a) {
  const Image rgb = load_photo(a.image);
  diffusion::DepthEstimatorOptions o;
  o.dtype = a.dtype;
  o.device = a.device;
  const auto est = diffusion::DepthEstimator::load(a.model, o);
  Image out;
  if (a.latent_size > 0) {
    // The depth2img conditioning itself, [-1, 1] shown as [0, 1].
    out = est->depth_map(rgb, a.latent_size);
    for (float& v : out.data) v = 0.5f * (v + 1.f);
  } else {
    // Relative inverse depth (near = white), at the photo's size.
    out = resize_bicubic(est->predict_depth(rgb), rgb.width, rgb.height);
    normalise_to_unit(out);
  }
  save_png(a.out, out);
  std::printf("%s (%dx%d)\n", a.out.c_str(), out.width, out.height);
}

void setup_depth(CLI::App& app) {
  auto a = std::make_shared<DepthArgs>();
  auto* cmd = app.add_subcommand("depth", network_command_description("depth"));
  cmd->add_option("IMAGE", a->image, "photo (PNG / JPEG)")->required();
  cmd->add_option("-o,--output", a->out, "depth PNG (near = white)")->required();
  cmd->add_option("--depth-estimator", a->model,
                  "DPT folder (config.json + model.safetensors) or SD2-depth pipeline folder / repo id "
                  "(default stabilityai/stable-diffusion-2-depth from the Hugging Face cache)");
  cmd->add_option("--dtype", a->dtype, "fp32 (default) | bf16 | auto")->check(CLI::IsMember({"fp32", "bf16", "auto"}));
  cmd->add_option("--device", a->device, "auto | cpu | cuda");
  cmd->add_option("--latent-size", a->latent_size,
                  "write the depth2img conditioning at this latent size instead (64 for 512 px)")
      ->check(CLI::Range(1, 1024));
  cmd->callback([a] { run_depth(*a); });
}

struct SegmentArgs {
  std::string image, out, model, dtype = "fp32", device = "auto";
};

void setup_segment(CLI::App& app) {
  auto a = std::make_shared<SegmentArgs>();
  auto* cmd = app.add_subcommand("segment", network_command_description("segment"));
  cmd->add_option("IMAGE", a->image, "photo (PNG / JPEG)")->required();
  cmd->add_option("-o,--output", a->out, "mask PNG (object = white)")->required();
  cmd->add_option("--saliency-model", a->model, "U^2-Net folder with model.safetensors (docs/MODELS.md)")->required();
  cmd->add_option("--dtype", a->dtype, "fp32 (default) | bf16 | auto")->check(CLI::IsMember({"fp32", "bf16", "auto"}));
  cmd->add_option("--device", a->device, "auto | cpu | cuda");
  cmd->callback([a] {
    const Image rgb = load_photo(a->image);
    diffusion::DepthEstimatorOptions o;
    o.dtype = a->dtype;
    o.device = a->device;
    const auto net = diffusion::SaliencyModel::load(a->model, o);
    const Image mask = net->predict_mask(rgb);
    save_png(a->out, mask);
    std::printf("%s (%dx%d)\n", a->out.c_str(), mask.width, mask.height);
  });
}

}  // namespace

TEXTURE_COMMAND("depth", setup_depth);
TEXTURE_COMMAND("segment", setup_segment);

}  // namespace texture::cli
