// DeepCache (Ma et al., "DeepCache: Accelerating Diffusion Models for Free", CVPR 2024):
// between full UNet passes every cache_interval steps, a cached step runs only a shallow
// branch of the UNet and takes the deep features from the last full pass. Where the paper and
// the authors' code (DeepCache 0.1.1, DeepCacheSDHelper) differ, this follows the code, which
// tests/fixtures/deepcache/ checks:
//   * branch id b names up block (n - 1 - b / 3) from the top and its layer (b % 3) counted from
//     the block's end. A cached step runs time embedding, conv_in, the down blocks above b / 3
//     fully, the first b % 3 layers (resnet + attention) of down block b / 3 (none for
//     b % 3 = 0: the paper's "first layer of the first down block" is not run for branch 0),
//     then from the cached hidden state the last b % 3 + 1 layers of that up block, its
//     upsampler, the up blocks below and conv_out. The mid block never runs on a cached step.
//   * the step index is the position of the timestep in the scheduler's full timesteps (the
//     first one: PNDM's repeated timestep counts twice), and full passes are counted from the
//     first step run (img2img starts after the strength truncation): full when
//     (index - start) % cache_interval == 0.
//   * one cache per UNet call, i.e. for the batched [unconditional, conditional] pair: each
//     classifier-free-guidance half has its own cached rows.
// Not in the authors' code (it has one UNet): TEXTure interleaves the inpainting UNet, so a
// step whose UNet differs from the previous step's runs a full pass and restarts that UNet's
// count there (the helper disabled and enabled again, as the fixture script does).
#pragma once

#include <cstdint>
#include <string>

#include <ATen/Tensor.h>

namespace texture::diffusion {

class UNet2DConditionModelImpl;
class Scheduler;
struct UNetConfig;

// DeepCacheSDHelper.set_params: cache_block_id = branch / 3, cache_layer_id = branch % 3.
struct CacheBranch {
  std::size_t block = 0;  // counted from the UNet's outermost level (0 = conv_in's resolution)
  std::size_t layer = 0;  // layers of that level's down block a cached step still runs
  static CacheBranch from_id(int branch);
  // Error unless the UNet has this level (block < blocks) and the layer exists (layer <
  // layers_per_block + 1, the up block's resnets).
  void check(const UNetConfig& config) const;
};

// What a full pass leaves for the cached ones: the hidden state that enters the up block's
// first shallow layer, [B, C, h, w] for the batched call.
struct DeepCacheFeatures {
  at::Tensor hidden;
};

// Per sampling loop: decides full or cached for each UNet call and keeps one cache per UNet.
class FeatureCache {
 public:
  // interval 1 = off: forward() is exactly unet.forward(). `scheduler` gives the step index
  // (its timesteps after set_timesteps); it must outlive this object.
  FeatureCache(int cache_interval, int cache_branch, const Scheduler& scheduler);

  // The UNet's prediction for step timestep `t` (also given as the tensor the UNet takes).
  at::Tensor forward(UNet2DConditionModelImpl& unet, const at::Tensor& sample, std::int64_t t,
                     const at::Tensor& timestep_tensor, const at::Tensor& encoder_hidden_states);

  bool enabled() const { return interval_ > 1; }
  std::int64_t full_passes() const { return full_passes_; }
  std::int64_t cached_passes() const { return cached_passes_; }
  double full_seconds() const { return full_seconds_; }
  double cached_seconds() const { return cached_seconds_; }
  bool last_was_full() const { return last_full_; }

 private:
  std::int64_t step_index(std::int64_t t) const;
  int interval_;
  CacheBranch branch_;
  const Scheduler& scheduler_;
  const UNet2DConditionModelImpl* unet_ = nullptr;  // whose features are cached
  std::int64_t start_ = 0;                          // that UNet's first full pass (step index)
  DeepCacheFeatures features_;
  std::int64_t full_passes_ = 0, cached_passes_ = 0;
  double full_seconds_ = 0, cached_seconds_ = 0;
  bool last_full_ = true;
};

}  // namespace texture::diffusion
