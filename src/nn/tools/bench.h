// `texture bench`: seconds per call of the networks on this machine (like llama.cpp's
// llama-bench), with random weights of the tiny or the real SD2 sizes (no download) or a
// model folder. The numbers recorded in docs/PERFORMANCE.md come from here.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace texture::diffusion {

struct BenchOptions {
  std::string what;             // unet | vae-encode | vae-decode | text-encoder | attention | load | train-step
                                // | depth-estimator | saliency
  std::string dtype = "auto";   // fp32 | bf16 | fp16 | auto
  std::string device = "auto";  // auto | cpu | cuda
  bool full_size = false;       // random weights of SD2's sizes (else the tiny sizes)
  std::vector<std::string> model_dirs;  // load real folders instead (unet/, vae/, text_encoder/)
  int repeat = 3;
  int warmup = 1;
  int threads = 0;               // 0: all cores
  std::int64_t latent_size = 64;  // unet / vae-decode latent side; vae-encode uses 8x this
  std::int64_t query_block = 0;  // attention tiling (0: automatic)
  std::int64_t key_block = 0;
  // train-step only: recompute UNet block activations in the backward (nn/diffusion/checkpointing.h).
  bool gradient_checkpointing = false;
  bool optimizer = true;  // train-step: false = forward + backward only (no AdamW state)
};

struct BenchRow {
  std::string label;           // e.g. "unet bf16 full B2 64x64 seq77"
  double median_s = 0;
  double min_s = 0;
  // Median process CPU time (user + system, all threads) per call. On a shared machine the
  // wall time includes waiting for cores; cpu_s / threads is what an idle machine would take
  // if the threads scale perfectly (an optimistic bound, reported beside the wall time).
  double cpu_s = 0;
  double gflop = 0;            // per call, 0 when unknown
  std::vector<double> times_s;
};

struct BenchReport {
  BenchOptions options;
  std::string dtype;  // resolved
  std::string device;
  int threads = 0;
  std::int64_t parameters = 0;
  double model_gb = 0;
  double setup_s = 0;  // building / loading the models
  double peak_rss_gb = 0;
  std::optional<double> peak_gpu_gb;  // CUDA only
  std::vector<BenchRow> rows;
};

BenchReport run_bench(const BenchOptions& o);
std::string bench_report_text(const BenchReport& r);
std::string bench_report_json(const BenchReport& r);
double peak_rss_gb();  // getrusage ru_maxrss of this process

}  // namespace texture::diffusion
