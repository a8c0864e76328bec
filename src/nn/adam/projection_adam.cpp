#include "nn/adam/projection_adam.h"

#include <torch/torch.h>

#include <charconv>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/stopwatch.h"

namespace texture {
namespace {

// float -> shortest decimal -> double: 0.01f becomes the double 0.01 the reference uses.
double as_written(float f) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), f);
  double d = f;
  std::from_chars(buf, res.ptr, d);
  return d;
}

// HWC image -> [1, C, H, W] float32 tensor (a copy).
torch::Tensor to_nchw(const Image& img) {
  auto t = torch::from_blob(const_cast<float*>(img.data.data()), {1, img.height, img.width, img.channels},
                            torch::kFloat32);
  return t.permute({0, 3, 1, 2}).contiguous().clone();
}

Image from_nchw(const torch::Tensor& t) {
  auto c = t.detach().to(torch::kFloat32).permute({0, 2, 3, 1}).contiguous();
  Image img(static_cast<int>(c.size(2)), static_cast<int>(c.size(1)), static_cast<int>(c.size(3)));
  std::copy_n(c.data_ptr<float>(), img.data.size(), img.data.data());
  return img;
}

struct AdamState {
  torch::Tensor exp_avg, exp_avg_sq;
};

// torch 1.13 _single_tensor_adam (no weight decay, no amsgrad), step count k >= 1.
void adam_step(torch::Tensor& param, AdamState& s, int k, const AdamOptions& o) {
  torch::NoGradGuard no_grad;
  const auto grad = param.grad();
  s.exp_avg.mul_(o.beta1).add_(grad, 1 - o.beta1);
  s.exp_avg_sq.mul_(o.beta2).addcmul_(grad, grad, 1 - o.beta2);
  const double bias_correction1 = 1 - std::pow(o.beta1, k);
  const double bias_correction2 = 1 - std::pow(o.beta2, k);
  const double step_size = o.lr / bias_correction1;
  const auto denom = (s.exp_avg_sq.sqrt() / std::sqrt(bias_correction2)).add_(o.eps);
  param.addcdiv_(s.exp_avg, denom, -step_size);
}

}  // namespace

AdamOptions adam_options_from_config(const ProjectionConfig& cfg) {
  AdamOptions o;
  o.steps = cfg.adam_steps;
  o.lr = as_written(cfg.lr);
  o.beta1 = as_written(cfg.beta1);
  o.beta2 = as_written(cfg.beta2);
  o.eps = as_written(cfg.eps);
  return o;
}

ProjectionResult solve_projection_adam(const ProjectionProblem& p, Image& texture, Image& meta_texture,
                                       const AdamOptions& options, std::map<int, AdamSnapshot>* snapshots) {
  validate_problem(p, texture, meta_texture);
  if (options.steps < 1) fail("projection: adam_steps must be >= 1");
  const auto t0 = SteadyClock::now();
  torch::AutoGradMode grad_mode(true);
  const RasterFrame& f = *p.frame;
  const int H = f.height, W = f.width;

  // kaolin texture_mapping's grid: uv clamped to [0, 1], * 2 - 1, v negated.
  auto uv = torch::from_blob(const_cast<float*>(f.uv.data()), {1, H, W, 2}, torch::kFloat32).clone();
  auto grid = uv.clamp(0, 1) * 2 - 1;
  grid.select(3, 1).neg_();
  std::vector<float> mask_f(f.pixels());
  for (std::size_t i = 0; i < f.pixels(); ++i) mask_f[i] = f.mask[i] ? 1.f : 0.f;
  const auto mask = torch::from_blob(mask_f.data(), {1, 1, H, W}, torch::kFloat32).clone();
  const auto background = to_nchw(p.background).slice(1, 0, 3);
  const auto target = to_nchw(p.target).slice(1, 0, 3).reshape({1, 3, -1});
  const auto weights = to_nchw(p.weights).slice(1, 0, 1).flatten();
  const auto selected = torch::nonzero(weights > 0).flatten();
  const auto masked_weights = weights.index_select(0, selected);
  const auto masked_target = target.index_select(2, selected);
  const auto object = torch::nonzero(mask.flatten() == 1).flatten();
  if (object.numel() == 0) fail("projection: the view has no object pixel (the mesh is out of frame)");
  const int cache_c = p.z_cache.channels;
  const auto cache = to_nchw(p.z_cache).reshape({1, cache_c, -1}).index_select(2, object).slice(1, 0, 1);

  auto tex = to_nchw(texture).requires_grad_(true);
  auto meta = to_nchw(meta_texture).requires_grad_(true);
  AdamState s_tex{torch::zeros_like(tex), torch::zeros_like(tex)};
  AdamState s_meta{torch::zeros_like(meta), torch::zeros_like(meta)};
  const int meta_c = meta_texture.channels;

  ProjectionResult r;
  torch::Tensor rgb_render, meta_render;
  for (int step = 1; step <= options.steps; ++step) {
    if (tex.grad().defined()) tex.mutable_grad().zero_();
    if (meta.grad().defined()) meta.mutable_grad().zero_();
    // TexturedMeshModel.render: features * mask over the background, clamped for colour.
    auto features = torch::grid_sampler(tex, grid, /*bilinear*/ 0, /*border*/ 1, /*align_corners*/ false) * mask;
    rgb_render = (background * (1 - mask) + features * mask).clamp(0, 1);
    auto pred = rgb_render.reshape({1, 3, -1}).index_select(2, selected);
    // The reference adds ((pred - pred.detach())^2 * w).mean(): exactly 0 with a zero
    // gradient, so it is left out.
    // With no weighted pixel the reference's mean is NaN and its backward writes NaN into
    // the texture; here the colour term is then left out (the texture keeps its values).
    auto loss = selected.numel() > 0 ? ((pred - masked_target).pow(2) * masked_weights).mean()
                                     : torch::zeros({}, torch::kFloat32);
    auto meta_features = torch::grid_sampler(meta, grid, 0, 1, false) * mask;
    meta_render = meta_features * mask;  // over a black background, not clamped
    auto z = meta_render.reshape({1, meta_c, -1}).index_select(2, object).slice(1, 0, 1);
    loss = loss + (z - cache).pow(2).mean();
    loss.backward();
    r.loss_curve.push_back(loss.item<float>());
    if (tex.grad().defined()) adam_step(tex, s_tex, step, options);
    if (meta.grad().defined()) adam_step(meta, s_meta, step, options);
    if (snapshots)
      for (int k : options.snapshot_steps)
        if (k == step) (*snapshots)[k] = {from_nchw(tex), from_nchw(meta)};
  }
  texture = from_nchw(tex);
  meta_texture = from_nchw(meta);
  r.rgb_render = from_nchw(rgb_render);
  r.meta_render = from_nchw(meta_render);
  r.iterations = options.steps;
  r.seconds = seconds_since(t0);
  r.loss = projection_loss(p, texture, meta_texture);
  return r;
}

void install_adam_projection() {
  set_adam_projection_solver([](const ProjectionProblem& p, Image& texture, Image& meta_texture,
                                const ProjectionConfig& cfg) {
    return solve_projection_adam(p, texture, meta_texture, adam_options_from_config(cfg));
  });
}

}  // namespace texture
