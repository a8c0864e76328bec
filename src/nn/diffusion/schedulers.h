// The noise schedulers of Stable Diffusion (diffusers 0.25): DDIM (eta 0), PNDM with
// skip_prk_steps (the reference's 51 iterations for 50 steps) and DPM-Solver++ multistep
// (order 2, midpoint, lower_order_final), configured from a scheduler_config.json. The
// arithmetic mirrors the library operation for operation, in float32 on 0-dim tensors as the
// library does, so rollouts match to float32 rounding.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ATen/Tensor.h>
#include <nlohmann/json.hpp>

namespace texture::diffusion {

struct SchedulerConfig {
  std::string class_name = "PNDMScheduler";  // DDIMScheduler | PNDMScheduler | DPMSolverMultistepScheduler
  std::int64_t num_train_timesteps = 1000;
  double beta_start = 0.0001;
  double beta_end = 0.02;
  std::string beta_schedule = "linear";  // linear | scaled_linear
  std::int64_t steps_offset = 0;
  bool set_alpha_to_one = false;  // from_json: the class default (DDIM true, PNDM false)
  bool skip_prk_steps = false;
  std::string prediction_type = "epsilon";  // epsilon | v_prediction (DDIM, PNDM)
  std::string timestep_spacing;  // leading | linspace | trailing; "" = the class default
  // DPM-Solver++ only.
  std::int64_t solver_order = 2;
  std::string algorithm_type = "dpmsolver++";
  std::string solver_type = "midpoint";
  bool lower_order_final = true;
  bool euler_at_final = false;

  // Unsupported options (clip_sample, thresholding, karras sigmas, other betas, ...) are an
  // Error naming `path`, never silently ignored.
  static SchedulerConfig from_json(const nlohmann::json& j, const std::string& path);
  // DIR/scheduler_config.json (or DIR itself when it names a file).
  static SchedulerConfig load(const std::string& dir_or_file);
  // The same config for another class (`Class.from_config(cfg)`), e.g. "ddim" / "pndm" /
  // "dpmsolver++" from MethodConfig::guide.scheduler.
  SchedulerConfig with_class(const std::string& name) const;
};

class Scheduler {
 public:
  explicit Scheduler(const SchedulerConfig& config);
  virtual ~Scheduler() = default;

  const SchedulerConfig& config() const { return config_; }
  virtual void set_timesteps(std::int64_t num_inference_steps) = 0;
  const std::vector<std::int64_t>& timesteps() const { return timesteps_; }
  std::int64_t num_inference_steps() const { return num_inference_steps_; }
  std::int64_t order() const { return 1; }  // all three classes here

  // One denoising step from `sample` at timestep t with the model's prediction. Stateful for
  // PNDM and DPM-Solver: call once per entry of timesteps() (or of a suffix, for img2img).
  virtual at::Tensor step(const at::Tensor& model_output, std::int64_t t, const at::Tensor& sample) = 0;
  at::Tensor scale_model_input(const at::Tensor& sample, std::int64_t) const { return sample; }
  // sqrt(acp[t]) * x0 + sqrt(1 - acp[t]) * noise, one timestep per batch row (or one for all).
  at::Tensor add_noise(const at::Tensor& original, const at::Tensor& noise, const at::Tensor& timesteps) const;
  at::Tensor add_noise(const at::Tensor& original, const at::Tensor& noise, std::int64_t t) const;

  const at::Tensor& betas() const { return betas_; }                    // float32 [T]
  const at::Tensor& alphas_cumprod() const { return alphas_cumprod_; }  // float32 [T]
  const at::Tensor& final_alpha_cumprod() const { return final_alpha_cumprod_; }

 protected:
  at::Tensor alpha_prod(std::int64_t t) const;  // acp[t], or final_alpha_cumprod for t < 0
  SchedulerConfig config_;
  at::Tensor betas_, alphas_cumprod_, final_alpha_cumprod_;
  std::vector<std::int64_t> timesteps_;
  std::int64_t num_inference_steps_ = 0;
};

std::unique_ptr<Scheduler> make_scheduler(const SchedulerConfig& config);

// The DPM-Solver scheduler's sigmas after set_timesteps (float32, K+1 entries); exposed for
// the fixture check. Error for another class.
at::Tensor scheduler_sigmas(const Scheduler& s);

// img2img / depth2img get_timesteps: init_timestep = min(int(n * strength), n), t_start =
// max(n - init_timestep, 0), timesteps[t_start * order:].
struct Img2ImgTimesteps {
  std::int64_t init_timestep = 0;
  std::int64_t t_start = 0;
  std::vector<std::int64_t> timesteps;  // those actually denoised; timesteps[0] = start noise level
};
Img2ImgTimesteps img2img_timesteps(const Scheduler& s, double strength);
// A float config value (0.8f) as the decimal the user wrote (0.8), so that int(n * strength)
// truncates as Python does with the double 0.8 (0.7f * 10 would truncate to 6).
double strength_from_float(float strength);

}  // namespace texture::diffusion
