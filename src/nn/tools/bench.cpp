#include "nn/tools/bench.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include <ATen/ATen.h>
#include <nlohmann/json.hpp>
#include <torch/utils.h>
#include <torch/types.h>
#include <torch/nn/utils/clip_grad.h>
#include <torch/cuda.h>
#include <torch/optim/adamw.h>

#include "core/error.h"
#include "core/stopwatch.h"
#include "nn/diffusion/attention.h"
#include "nn/diffusion/autocast_kernels.h"
#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/deep_cache.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/photo_networks.h"
#include "nn/diffusion/tiny_autoencoder.h"
#include "nn/diffusion/tiny_model.h"
#include "nn/diffusion/torch_compat.h"
#include "nn/diffusion/tiny_vision_models.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace {

using clock_type = SteadyClock;

double process_cpu_seconds() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <class F>
BenchRow time_calls(const std::string& label, const BenchOptions& o, F&& call) {
  BenchRow row;
  row.label = label;
  // CUDA kernels run asynchronously: a call is done when the device is idle again.
  const bool cuda = choose_device(o.device).is_cuda();
  auto call_and_wait = [&] {
    call();
    if (cuda) torch::cuda::synchronize();
  };
  {
    FlopCounter counter;
    call_and_wait();  // the first call is also the warm-up; it counts the FLOPs
    row.gflop = counter.flops() / 1e9;
  }
  for (int i = 1; i < o.warmup; ++i) call_and_wait();
  reset_cuda_peak_allocated();  // the peak of the timed calls, not of the set-up
  std::vector<double> cpu;
  for (int i = 0; i < std::max(1, o.repeat); ++i) {
    const auto t0 = clock_type::now();
    const double c0 = process_cpu_seconds();
    call_and_wait();
    row.times_s.push_back(seconds_since(t0));
    cpu.push_back(process_cpu_seconds() - c0);
  }
  row.median_s = median(row.times_s);
  row.min_s = *std::min_element(row.times_s.begin(), row.times_s.end());
  row.cpu_s = median(cpu);
  return row;
}

std::string size_label(const BenchOptions& o) {
  return o.model_dirs.empty() ? (o.full_size ? "full" : "tiny") : "folder";
}

void note_model(BenchReport& r, const torch::nn::Module& m) {
  const auto s = model_size(m);
  r.parameters += s.parameters;
  r.model_gb += double(s.bytes) / 1e9;
}

}  // namespace

double peak_rss_gb() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) * 1024.0 / 1e9;  // ru_maxrss is in KiB on Linux
}

BenchReport run_bench(const BenchOptions& o) {
  BenchReport r;
  r.options = o;
  r.threads = init_torch_runtime(o.threads);
  const c10::Device device = choose_device(o.device);
  const auto dtype = parse_dtype(o.dtype, device);
  r.dtype = dtype_label(dtype);
  r.device = device.str();
  torch::NoGradGuard no_grad;
  set_attention_tiling({o.query_block, o.key_block});
  const auto opts = at::TensorOptions().dtype(dtype).device(device);
  const std::string tag = r.dtype + " " + size_label(o);
  const std::string dir = o.model_dirs.empty() ? std::string() : o.model_dirs.front();
  auto t_setup = clock_type::now();

  if (o.what == "unet" || o.what == "unet-deepcache") {
    UNet2DConditionModel unet = dir.empty() ? random_unet(random_unet_config(ModelKind::Depth, o.full_size), dtype, 0)
                                            : load_unet(dir + "/unet", dtype, device);
    if (!device.is_cpu()) unet->to(device);
    r.setup_s = seconds_since(t_setup);
    note_model(r, *unet);
    const auto& c = unet->config();
    const auto L = o.latent_size;
    auto sample = at::randn({2, c.in_channels, L, L}, at::TensorOptions().dtype(at::kFloat)).to(opts);
    auto ehs = at::randn({2, 77, c.cross_attention_dim}, at::TensorOptions().dtype(at::kFloat)).to(opts);
    auto t = at::full({1}, 500, at::TensorOptions().dtype(at::kLong));
    const std::string shape = " B2 " + std::to_string(L) + "x" + std::to_string(L) + " seq77";
    if (o.what == "unet") {
      r.rows.push_back(time_calls("unet " + tag + shape, o, [&] { unet->forward(sample, t, ehs); }));
    } else {
      // DeepCache (nn/diffusion/deep_cache.h) with `texture paint --fast`'s branch 0: a full pass
      // that fills the cache, and a cached step (the shallow branch only), same inputs.
      const CacheBranch branch{};
      DeepCacheFeatures features;
      r.rows.push_back(time_calls("unet " + tag + shape + " DeepCache full pass", o,
                                  [&] { unet->forward_deep_cache(sample, t, ehs, branch, features, true); }));
      r.rows.push_back(time_calls("unet " + tag + shape + " DeepCache cached step (branch 0)", o,
                                  [&] { unet->forward_deep_cache(sample, t, ehs, branch, features, false); }));
    }
  } else if (o.what == "tiny-vae-encode" || o.what == "tiny-vae-decode") {
    // TAESD (nn/diffusion/tiny_autoencoder.h): random weights of its real sizes with --full-size.
    TinyAutoencoder taesd{nullptr};
    if (!dir.empty()) {
      taesd = load_tiny_autoencoder(dir, dtype, device);
    } else {
      taesd = TinyAutoencoder(random_tiny_autoencoder_config(o.full_size), LayerAlloc{dtype});
      init_random_weights(*taesd, 0);
      finish_random_init(*taesd, 0);
    }
    if (!device.is_cpu()) taesd->to(device);
    taesd->eval();
    r.setup_s = seconds_since(t_setup);
    note_model(r, *taesd);
    const auto f = taesd->downsample_factor();
    const auto L = o.latent_size;
    if (o.what == "tiny-vae-encode") {
      auto x = (at::rand({1, 3, L * f, L * f}) * 2 - 1).to(opts);
      r.rows.push_back(time_calls("tiny-vae-encode " + tag + " " + std::to_string(L * f) + "x" + std::to_string(L * f),
                                  o, [&] { taesd->encode(x); }));
    } else {
      auto z = at::randn({1, taesd->config().latent_channels, L, L}).to(opts);
      r.rows.push_back(time_calls("tiny-vae-decode " + tag + " latent " + std::to_string(L) + "x" + std::to_string(L),
                                  o, [&] { taesd->decode(z); }));
    }
  } else if (o.what == "train-step") {
    // One step of texture-transfer training (nn/training/trainer.h) minus the frozen parts:
    // UNet forward + backward at batch 1 with float32 master weights (dtype bf16 / fp16 =
    // autocast, as the trainer does), gradient clipping and the AdamW update. The VAE encode
    // (no grad) and the 2-layer-deep part of the text encoder the token rows need are left
    // out; `texture bench vae-encode` / `text-encoder` time them.
    at::AutoGradMode grad(true);
    ensure_autocast_kernels();
    UNet2DConditionModel unet{nullptr};
    if (!dir.empty())
      unet = load_unet(dir + "/unet", at::kFloat, device);
    else
      unet = random_unet(random_unet_config(ModelKind::Depth, o.full_size), at::kFloat, 0);
    if (!device.is_cpu()) unet->to(device);
    unet->train();
    unet->set_gradient_checkpointing(o.gradient_checkpointing);
    torch::optim::AdamW optimizer(unet->parameters(), torch::optim::AdamWOptions(5e-6).weight_decay(1e-2));
    r.setup_s = seconds_since(t_setup);
    note_model(r, *unet);
    const auto& c = unet->config();
    const auto L = o.latent_size;
    const auto f32 = at::TensorOptions().dtype(at::kFloat).device(device);
    auto sample = at::randn({1, c.in_channels, L, L}, f32);
    auto ehs = at::randn({1, 77, c.cross_attention_dim}, f32).requires_grad_(true);
    auto target = at::randn({1, c.out_channels, L, L}, f32);
    auto t = at::full({1}, 500, at::TensorOptions().dtype(at::kLong));
    const bool autocast = dtype != at::kFloat;
    const std::string label = "train-step " + r.dtype + (autocast ? " autocast " : " ") + size_label(o) + " B1 " +
                              std::to_string(L) + "x" + std::to_string(L) +
                              (o.gradient_checkpointing ? " checkpointed" : "") + (o.optimizer ? " +AdamW" : " fwd+bwd");
    r.rows.push_back(time_calls(label, o, [&] {
      optimizer.zero_grad();
      {
        at::Tensor loss;
        {
          AutocastScope scope(device, dtype);  // the trainer's autocast, for the forward only
          loss = at::mse_loss(unet->forward(sample, t, ehs).to(at::kFloat), target);
        }
        loss.backward();
      }
      if (o.optimizer) {
        torch::nn::utils::clip_grad_norm_(unet->parameters(), 1.0);
        optimizer.step();
      }
    }));
  } else if (o.what == "vae-encode" || o.what == "vae-decode") {
    AutoencoderKL vae{nullptr};
    if (!dir.empty())
      vae = load_vae(dir + "/vae", dtype, device);
    else
      vae = random_vae(random_vae_config(o.full_size), dtype, 0);
    if (!device.is_cpu()) vae->to(device);
    r.setup_s = seconds_since(t_setup);
    note_model(r, *vae);
    const auto f = vae->downsample_factor();
    const auto L = o.latent_size;
    if (o.what == "vae-encode") {
      auto x = (at::rand({1, vae->config().in_channels, L * f, L * f}) * 2 - 1).to(opts);
      r.rows.push_back(time_calls("vae-encode " + tag + " " + std::to_string(L * f) + "x" + std::to_string(L * f), o,
                                  [&] { vae->encode(x); }));
    } else {
      auto z = at::randn({1, vae->config().latent_channels, L, L}).to(opts);
      r.rows.push_back(time_calls("vae-decode " + tag + " latent " + std::to_string(L) + "x" + std::to_string(L), o,
                                  [&] { vae->decode(z); }));
    }
  } else if (o.what == "depth-estimator") {
    // One image through DPTForDepthEstimation at its input size (384 px for SD2-depth's).
    DPTForDepthEstimation dpt{nullptr};
    if (!dir.empty()) {
      DepthEstimatorOptions eo;
      eo.dtype = r.dtype;
      eo.device = r.device;
      dpt = DepthEstimator::Impl::open(dir, eo)->model;
    } else {
      const auto config = DPTConfig::from_json(random_dpt_config(true, o.full_size), "dpt-hybrid");
      dpt = random_dpt(config, dtype, 0);
    }
    if (!device.is_cpu()) dpt->to(device);
    r.setup_s = seconds_since(t_setup);
    note_model(r, *dpt);
    const auto S = dpt->config().image_size;
    auto x = (at::rand({1, 3, S, S}) * 2 - 1).to(opts);
    r.rows.push_back(time_calls("depth-estimator " + std::string(dpt->config().is_hybrid ? "dpt-hybrid " : "dpt ") +
                                    tag + " " + std::to_string(S) + "x" + std::to_string(S),
                                o, [&] { dpt->forward(x); }));
  } else if (o.what == "saliency") {
    U2Net net{nullptr};
    if (!dir.empty())
      net = load_u2net(dir, dtype, device);
    else
      net = random_u2net(o.full_size ? U2NetConfig::u2net() : U2NetConfig::u2netp(), dtype, 0);
    if (!device.is_cpu()) net->to(device);
    r.setup_s = seconds_since(t_setup);
    note_model(r, *net);
    auto x = at::randn({1, 3, 320, 320}).to(opts);
    r.rows.push_back(time_calls(std::string(o.full_size ? "saliency u2net " : "saliency u2netp ") + tag + " 320x320", o,
                                [&] { net->forward(x); }));
  } else if (o.what == "text-encoder") {
    CLIPTextModel te{nullptr};
    if (!dir.empty())
      te = load_clip_text(dir + "/text_encoder", dtype, device);
    else
      te = random_text_encoder(random_text_config(o.full_size, static_cast<std::int64_t>(tiny_vocabulary().tokens.size())),
                               dtype, 0);
    if (!device.is_cpu()) te->to(device);
    r.setup_s = seconds_since(t_setup);
    note_model(r, *te);
    auto ids = at::randint(0, std::min<std::int64_t>(te->config().vocab_size, 400), {2, 77},
                           at::TensorOptions().dtype(at::kLong)).to(device);
    r.rows.push_back(time_calls("text-encoder " + tag + " B2 seq77", o, [&] { te->forward(ids); }));
  } else if (o.what == "attention") {
    // The UNet's largest self-attention (first level at a 64x64 latent, batch 2) with the
    // head layout of the configuration, for each tiling: how the defaults were chosen.
    const auto c = random_unet_config(ModelKind::Depth, o.full_size);
    const std::int64_t heads = c.attention_heads[0], C = c.block_out_channels[0];
    const std::int64_t N = o.latent_size * o.latent_size;
    auto q = at::randn({2, N, C}).to(opts), k = at::randn({2, N, C}).to(opts), v = at::randn({2, N, C}).to(opts);
    const double scale = 1.0 / std::sqrt(double(C / heads));
    r.setup_s = seconds_since(t_setup);
    std::vector<AttentionTiling> tilings;
    if (o.query_block > 0 || o.key_block > 0)
      tilings.push_back({o.query_block, o.key_block});
    else
      tilings = {{64, N}, {128, N}, {256, N}, {512, N}, {256, N, true}, {256, 1024}, {256, 2048}, {128, 1024}};
    const std::string shape = "B2 N" + std::to_string(N) + " H" + std::to_string(heads) + " D" + std::to_string(C / heads);
    for (const auto& tl : tilings)
      r.rows.push_back(time_calls("attention tiled " + r.dtype + " " + shape + " q" + std::to_string(tl.query_block) + " k" +
                                      std::to_string(tl.key_block) + (tl.stock_softmax ? " stock-softmax" : ""),
                                  o, [&] { attention_tiled(q, k, v, heads, scale, tl); }));
    r.rows.push_back(time_calls("attention reference " + r.dtype + " " + shape, o,
                                [&] { attention_reference(q, k, v, heads, scale, false); }));
    for (auto& row : r.rows) row.gflop = 4.0 * 2 * double(N) * double(N) * double(C) / 1e9;
  } else if (o.what == "load") {
    // Every network of a painting run, as the pipeline holds them: the first folder's UNet,
    // VAE and text encoder, and the UNet of every further folder (the inpainting model).
    if (o.model_dirs.empty()) fail("bench load: give the model folders with --model DIR [--model DIR2]");
    std::vector<std::shared_ptr<torch::nn::Module>> keep;
    auto t0 = clock_type::now();
    for (std::size_t i = 0; i < o.model_dirs.size(); ++i) {
      auto unet = load_unet(o.model_dirs[i] + "/unet", dtype, device);
      note_model(r, *unet);
      keep.push_back(unet.ptr());
      if (i == 0) {
        auto vae = load_vae(o.model_dirs[i] + "/vae", dtype, device);
        note_model(r, *vae);
        keep.push_back(vae.ptr());
        auto te = load_clip_text(o.model_dirs[i] + "/text_encoder", dtype, device);
        note_model(r, *te);
        keep.push_back(te.ptr());
      }
    }
    r.setup_s = seconds_since(t0);
    BenchRow row;
    row.label = "load " + r.dtype + " " + std::to_string(o.model_dirs.size()) + " UNet(s) + VAE + text encoder";
    row.median_s = row.min_s = r.setup_s;
    row.times_s = {r.setup_s};
    r.rows.push_back(row);
  } else {
    fail("bench: unknown benchmark " + o.what +
         " (expected unet, unet-deepcache, vae-encode, vae-decode, tiny-vae-encode, tiny-vae-decode, text-encoder, "
         "attention, load or train-step)");
  }
  r.peak_rss_gb = peak_rss_gb();
  r.peak_gpu_gb = cuda_peak_allocated_gb();
  return r;
}

std::string bench_report_text(const BenchReport& r) {
  std::string s;
  char buf[256];
  std::snprintf(buf, sizeof buf, "device %s, dtype %s, %d threads; model %.1f M parameters (%.2f GB), set-up %.2f s\n",
                r.device.c_str(), r.dtype.c_str(), r.threads, double(r.parameters) / 1e6, r.model_gb, r.setup_s);
  s += buf;
  for (const auto& row : r.rows) {
    std::snprintf(buf, sizeof buf, "%-58s median %8.4f s  min %8.4f s  cpu %8.4f s", row.label.c_str(), row.median_s,
                  row.min_s, row.cpu_s);
    s += buf;
    if (row.gflop > 0) {
      std::snprintf(buf, sizeof buf, "  %8.1f GFLOP  %7.1f GFLOP/s", row.gflop, row.gflop / row.median_s);
      s += buf;
    }
    s += "\n";
  }
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3) {
    std::snprintf(buf, sizeof buf, "load average %.1f (the machine's other work shares the cores)\n", load[0]);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, "peak RSS %.2f GB\n", r.peak_rss_gb);
  s += buf;
  if (r.peak_gpu_gb) {
    std::snprintf(buf, sizeof buf, "peak GPU memory %.2f GB (the timed calls)\n", *r.peak_gpu_gb);
    s += buf;
  }
  return s;
}

std::string bench_report_json(const BenchReport& r) {
  nlohmann::json j;
  j["benchmark"] = r.options.what;
  j["dtype"] = r.dtype;
  j["device"] = r.device;
  j["threads"] = r.threads;
  j["full_size"] = r.options.full_size;
  j["model_dirs"] = r.options.model_dirs;
  j["parameters"] = r.parameters;
  j["model_gb"] = r.model_gb;
  j["setup_s"] = r.setup_s;
  j["peak_rss_gb"] = r.peak_rss_gb;
  if (r.peak_gpu_gb) j["peak_gpu_gb"] = *r.peak_gpu_gb;
  j["libtorch"] = torch_version_string();
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3) j["load_average"] = load[0];
  j["rows"] = nlohmann::json::array();
  for (const auto& row : r.rows) {
    nlohmann::json e = {{"label", row.label}, {"median_s", row.median_s}, {"min_s", row.min_s}, {"cpu_s", row.cpu_s},
                          {"times_s", row.times_s}};
    if (row.gflop > 0) {
      e["gflop"] = row.gflop;
      e["gflop_per_s"] = row.gflop / row.median_s;
    }
    j["rows"].push_back(e);
  }
  return j.dump(2) + "\n";
}

}  // namespace texture::diffusion
