#include "nn/diffusion/deep_cache.h"

#include <algorithm>

#include "core/error.h"
#include "core/stopwatch.h"
#include "nn/diffusion/schedulers.h"
#include "nn/diffusion/unet.h"

namespace texture::diffusion {

CacheBranch CacheBranch::from_id(int branch) {
  if (branch < 0) fail("diffusion.cache_branch must be >= 0, got " + std::to_string(branch));
  return {static_cast<std::size_t>(branch) / 3, static_cast<std::size_t>(branch) % 3};
}

void CacheBranch::check(const UNetConfig& config) const {
  const std::size_t levels = config.block_out_channels.size();
  const auto layers = static_cast<std::size_t>(config.layers_per_block) + 1;
  if (block >= levels || layer >= layers)
    fail("diffusion.cache_branch " + std::to_string(block * 3 + layer) + " is not a branch of this UNet (" +
         std::to_string(levels) + " levels of " + std::to_string(layers) + " up layers: 0 to " +
         std::to_string(3 * (levels - 1) + std::min<std::size_t>(layers, 3) - 1) + ")");
}

FeatureCache::FeatureCache(int cache_interval, int cache_branch, const Scheduler& scheduler)
    : interval_(cache_interval), branch_(CacheBranch::from_id(cache_branch)), scheduler_(scheduler) {
  if (cache_interval < 1)
    fail("diffusion.cache_interval must be >= 1 (1 = off), got " + std::to_string(cache_interval));
}

std::int64_t FeatureCache::step_index(std::int64_t t) const {
  // DeepCacheSDHelper: list(scheduler.timesteps).index(t), the first position.
  const auto& ts = scheduler_.timesteps();
  const auto it = std::find(ts.begin(), ts.end(), t);
  if (it == ts.end()) fail("feature cache: timestep " + std::to_string(t) + " is not one of the scheduler's");
  return static_cast<std::int64_t>(it - ts.begin());
}

at::Tensor FeatureCache::forward(UNet2DConditionModelImpl& unet, const at::Tensor& sample, std::int64_t t,
                                 const at::Tensor& timestep_tensor, const at::Tensor& encoder_hidden_states) {
  const auto start_time = SteadyClock::now();
  if (!enabled()) {
    ++full_passes_;
    at::Tensor out = unet.forward(sample, timestep_tensor, encoder_hidden_states);
    full_seconds_ += seconds_since(start_time);
    return out;
  }
  const std::int64_t index = step_index(t);
  // A new UNet (the first call, or TEXTure switching between the depth and the inpainting UNet)
  // has nothing cached: a full pass, from which its count restarts.
  if (&unet != unet_ || !features_.hidden.defined() || features_.hidden.size(0) != sample.size(0)) {
    unet_ = &unet;
    start_ = index;
  }
  last_full_ = (index - start_) % interval_ == 0;
  at::Tensor out =
      unet.forward_deep_cache(sample, timestep_tensor, encoder_hidden_states, branch_, features_, last_full_);
  (last_full_ ? full_passes_ : cached_passes_) += 1;
  (last_full_ ? full_seconds_ : cached_seconds_) += seconds_since(start_time);
  return out;
}

}  // namespace texture::diffusion
