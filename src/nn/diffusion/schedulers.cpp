#include "nn/diffusion/schedulers.h"

#include <cfenv>
#include <cmath>
#include <filesystem>

#include <ATen/ATen.h>

#include "core/error.h"
#include "core/file_util.h"

namespace texture::diffusion {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// diffusers writes configs with Python's json module, which emits the bare tokens Infinity,
// -Infinity and NaN (DPM-Solver's lambda_min_clipped is -Infinity); standard JSON parsers
// reject them, so they are quoted before parsing and read back as numbers where expected.
json parse_python_json(const std::string& text, const std::string& path) {
  std::string fixed;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      fixed += c;
      if (c == '\\' && i + 1 < text.size())
        fixed += text[++i];
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    bool replaced = false;
    for (const char* token : {"-Infinity", "Infinity", "NaN"}) {
      const std::size_t n = std::char_traits<char>::length(token);
      if (text.compare(i, n, token) == 0) {
        fixed += std::string("\"") + token + "\"";
        i += n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) fixed += c;
  }
  json j = json::parse(fixed, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) fail_file(path, "not valid JSON");
  if (!j.is_object()) fail_file(path, "not a JSON object");
  return j;
}

template <typename T>
void read_opt(const json& j, const char* key, T& out, const std::string& path) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return;
  try {
    out = it->get<T>();
  } catch (const json::exception&) {
    fail_file(path, std::string("'") + key + "' has the wrong type");
  }
}

double json_number(const json& v) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const auto s = v.get<std::string>();
    if (s == "-Infinity") return -INFINITY;
    if (s == "Infinity") return INFINITY;
  }
  return NAN;
}

// numpy's round (half to even) of a double.
std::int64_t round_half_even(double x) {
  const int saved = std::fegetround();
  std::fesetround(FE_TONEAREST);
  const double r = std::nearbyint(x);
  std::fesetround(saved);
  return static_cast<std::int64_t>(r);
}

// np.linspace(0, stop, num) (numpy: i * step + start, the last value exactly `stop`), rounded.
std::vector<std::int64_t> linspace_rounded(double stop, std::int64_t num) {
  std::vector<std::int64_t> v;
  const double step = num > 1 ? stop / static_cast<double>(num - 1) : 0.0;
  for (std::int64_t i = 0; i < num; ++i) v.push_back(round_half_even(i == num - 1 && num > 1 ? stop : i * step));
  return v;
}

// np.round(np.arange(start, 0, -step)): start + i * (-step) while > 0.
std::vector<std::int64_t> arange_down_rounded(double start, double step) {
  std::vector<std::int64_t> v;
  const auto n = static_cast<std::int64_t>(std::ceil(start / step));
  for (std::int64_t i = 0; i < n; ++i) v.push_back(round_half_even(start + static_cast<double>(i) * -step));
  return v;
}

std::string spacing_of(const SchedulerConfig& c, const char* class_default) {
  return c.timestep_spacing.empty() ? class_default : c.timestep_spacing;
}

void check_steps(const SchedulerConfig& c, std::int64_t n) {
  if (n < 1 || n > c.num_train_timesteps)
    fail("scheduler: num_inference_steps " + std::to_string(n) + " outside 1.." +
         std::to_string(c.num_train_timesteps));
}

class DDIMScheduler final : public Scheduler {
 public:
  using Scheduler::Scheduler;
  void set_timesteps(std::int64_t n) override {
    check_steps(config_, n);
    num_inference_steps_ = n;
    const auto T = config_.num_train_timesteps;
    const auto spacing = spacing_of(config_, "leading");
    std::vector<std::int64_t> ts;
    if (spacing == "linspace") {
      ts = linspace_rounded(static_cast<double>(T - 1), n);
      std::reverse(ts.begin(), ts.end());
    } else if (spacing == "leading") {
      const auto ratio = T / n;
      for (std::int64_t i = n - 1; i >= 0; --i) ts.push_back(i * ratio + config_.steps_offset);
    } else {  // trailing
      for (auto t : arange_down_rounded(static_cast<double>(T), static_cast<double>(T) / n)) ts.push_back(t - 1);
    }
    timesteps_ = ts;
  }

  at::Tensor step(const at::Tensor& model_output, std::int64_t t, const at::Tensor& sample) override {
    if (num_inference_steps_ == 0) fail("DDIM scheduler: set_timesteps was not called");
    const std::int64_t prev_t = t - config_.num_train_timesteps / num_inference_steps_;
    const at::Tensor alpha_prod_t = alpha_prod(t);
    const at::Tensor alpha_prod_t_prev = alpha_prod(prev_t);
    const at::Tensor beta_prod_t = 1 - alpha_prod_t;
    at::Tensor pred_original, pred_epsilon;
    if (config_.prediction_type == "epsilon") {
      pred_original = (sample - beta_prod_t.pow(0.5) * model_output) / alpha_prod_t.pow(0.5);
      pred_epsilon = model_output;
    } else {  // v_prediction
      pred_original = alpha_prod_t.pow(0.5) * sample - beta_prod_t.pow(0.5) * model_output;
      pred_epsilon = alpha_prod_t.pow(0.5) * model_output + beta_prod_t.pow(0.5) * sample;
    }
    // eta = 0: no variance term (std_dev_t = 0).
    const at::Tensor direction = (1 - alpha_prod_t_prev).pow(0.5) * pred_epsilon;
    return alpha_prod_t_prev.pow(0.5) * pred_original + direction;
  }
};

class PNDMScheduler final : public Scheduler {
 public:
  explicit PNDMScheduler(const SchedulerConfig& c) : Scheduler(c) {
    if (!c.skip_prk_steps) fail("PNDM scheduler: only skip_prk_steps = true (Stable Diffusion's setting) is supported");
  }
  void set_timesteps(std::int64_t n) override {
    check_steps(config_, n);
    num_inference_steps_ = n;
    const auto T = config_.num_train_timesteps;
    const auto spacing = spacing_of(config_, "leading");
    std::vector<std::int64_t> base;  // ascending
    if (spacing == "linspace") {
      base = linspace_rounded(static_cast<double>(T - 1), n);
    } else if (spacing == "leading") {
      const auto ratio = T / n;
      for (std::int64_t i = 0; i < n; ++i) base.push_back(i * ratio + config_.steps_offset);
    } else {
      base = arange_down_rounded(static_cast<double>(T), static_cast<double>(T) / n);
      std::reverse(base.begin(), base.end());
      for (auto& t : base) t -= 1;
    }
    // plms_timesteps = concat(base[:-1], base[-2:-1], base[-1:])[::-1]: the second-to-last
    // (after reversal: the second) timestep repeated, n + 1 entries.
    std::vector<std::int64_t> plms(base.begin(), base.end() - 1);
    if (base.size() >= 2) plms.push_back(base[base.size() - 2]);
    plms.push_back(base.back());
    std::reverse(plms.begin(), plms.end());
    timesteps_ = plms;
    ets_.clear();
    counter_ = 0;
    cur_sample_ = at::Tensor();
  }

  at::Tensor step(const at::Tensor& model_output_in, std::int64_t t, const at::Tensor& sample_in) override {
    if (num_inference_steps_ == 0) fail("PNDM scheduler: set_timesteps was not called");
    const std::int64_t ratio = config_.num_train_timesteps / num_inference_steps_;
    std::int64_t timestep = t, prev_t = t - ratio;
    if (counter_ != 1) {
      if (ets_.size() > 3) ets_.erase(ets_.begin(), ets_.end() - 3);
      ets_.push_back(model_output_in);
    } else {
      prev_t = t;
      timestep = t + ratio;
    }
    at::Tensor model_output = model_output_in, sample = sample_in;
    const auto n = ets_.size();
    if (n == 1 && counter_ == 0) {
      cur_sample_ = sample;
    } else if (n == 1 && counter_ == 1) {
      model_output = (model_output + ets_.back()) / 2;
      sample = cur_sample_;
      cur_sample_ = at::Tensor();
    } else if (n == 2) {
      model_output = (3 * ets_[n - 1] - ets_[n - 2]) / 2;
    } else if (n == 3) {
      model_output = (23 * ets_[n - 1] - 16 * ets_[n - 2] + 5 * ets_[n - 3]) / 12;
    } else {
      model_output = (1.0 / 24) * (55 * ets_[n - 1] - 59 * ets_[n - 2] + 37 * ets_[n - 3] - 9 * ets_[n - 4]);
    }
    auto prev = prev_sample(sample, timestep, prev_t, model_output);
    ++counter_;
    return prev;
  }

 private:
  at::Tensor prev_sample(const at::Tensor& sample, std::int64_t t, std::int64_t prev_t, at::Tensor model_output) const {
    const at::Tensor alpha_prod_t = alpha_prod(t);
    const at::Tensor alpha_prod_t_prev = alpha_prod(prev_t);
    const at::Tensor beta_prod_t = 1 - alpha_prod_t;
    const at::Tensor beta_prod_t_prev = 1 - alpha_prod_t_prev;
    if (config_.prediction_type == "v_prediction")
      model_output = alpha_prod_t.pow(0.5) * model_output + beta_prod_t.pow(0.5) * sample;
    const at::Tensor sample_coeff = (alpha_prod_t_prev / alpha_prod_t).pow(0.5);
    const at::Tensor denom =
        alpha_prod_t * beta_prod_t_prev.pow(0.5) + (alpha_prod_t * beta_prod_t * alpha_prod_t_prev).pow(0.5);
    return sample_coeff * sample - (alpha_prod_t_prev - alpha_prod_t) * model_output / denom;
  }

  std::vector<at::Tensor> ets_;
  int counter_ = 0;
  at::Tensor cur_sample_;
};

class DPMSolverMultistepScheduler final : public Scheduler {
 public:
  explicit DPMSolverMultistepScheduler(const SchedulerConfig& c) : Scheduler(c) {
    if (c.algorithm_type != "dpmsolver++")
      fail("DPM-Solver scheduler: algorithm_type '" + c.algorithm_type + "' is not supported (dpmsolver++)");
    if (c.solver_type != "midpoint")
      fail("DPM-Solver scheduler: solver_type '" + c.solver_type + "' is not supported (midpoint)");
    if (c.solver_order != 1 && c.solver_order != 2)
      fail("DPM-Solver scheduler: solver_order " + std::to_string(c.solver_order) + " is not supported (1 or 2)");
    all_sigmas_ = ((1 - alphas_cumprod_) / alphas_cumprod_).pow(0.5);
  }

  void set_timesteps(std::int64_t n) override {
    check_steps(config_, n);
    num_inference_steps_ = n;
    const auto last = config_.num_train_timesteps;  // lambda_min_clipped = -inf clips nothing
    const auto spacing = spacing_of(config_, "linspace");
    std::vector<std::int64_t> ts;
    if (spacing == "linspace") {
      ts = linspace_rounded(static_cast<double>(last - 1), n + 1);
      std::reverse(ts.begin(), ts.end());
      ts.pop_back();
    } else if (spacing == "leading") {
      const auto ratio = last / (n + 1);
      for (std::int64_t i = n; i >= 1; --i) ts.push_back(i * ratio + config_.steps_offset);
    } else {
      for (auto t :
           arange_down_rounded(static_cast<double>(last), static_cast<double>(config_.num_train_timesteps) / n))
        ts.push_back(t - 1);
    }
    timesteps_ = ts;
    // sigmas at the timesteps (np.interp at integers is exact), then sigma(t = 0) last.
    std::vector<at::Tensor> s;
    for (auto t : ts) s.push_back(all_sigmas_[t]);
    s.push_back(all_sigmas_[0]);
    sigmas_ = at::stack(s);
    model_outputs_.assign(static_cast<std::size_t>(config_.solver_order), at::Tensor());
    lower_order_nums_ = 0;
    step_index_ = -1;
  }

  at::Tensor step(const at::Tensor& model_output_in, std::int64_t t, const at::Tensor& sample) override {
    if (num_inference_steps_ == 0) fail("DPM-Solver scheduler: set_timesteps was not called");
    if (step_index_ < 0) {  // the first timestep given (img2img may start mid-way)
      std::vector<std::int64_t> hits;
      for (std::size_t i = 0; i < timesteps_.size(); ++i)
        if (timesteps_[i] == t) hits.push_back(static_cast<std::int64_t>(i));
      step_index_ = hits.empty()      ? static_cast<std::int64_t>(timesteps_.size()) - 1
                    : hits.size() > 1 ? hits[1]
                                      : hits[0];
    }
    if (step_index_ >= static_cast<std::int64_t>(timesteps_.size()))
      fail("DPM-Solver scheduler: more steps than timesteps");
    const auto K = static_cast<std::int64_t>(timesteps_.size());
    const bool lower_order_final =
        step_index_ == K - 1 && (config_.euler_at_final || (config_.lower_order_final && K < 15));
    const bool lower_order_second = step_index_ == K - 2 && config_.lower_order_final && K < 15;
    (void)lower_order_second;  // only selects between orders 2 and 3; order 3 is not supported

    // convert_model_output (dpmsolver++): the x0 prediction.
    const auto [alpha_s0, sigma_s0] = alpha_sigma(sigmas_[step_index_]);
    at::Tensor x0 = config_.prediction_type == "epsilon" ? (sample - sigma_s0 * model_output_in) / alpha_s0
                                                         : alpha_s0 * sample - sigma_s0 * model_output_in;
    for (std::size_t i = 0; i + 1 < model_outputs_.size(); ++i) model_outputs_[i] = model_outputs_[i + 1];
    model_outputs_.back() = x0;

    at::Tensor prev;
    const auto [alpha_t, sigma_t] = alpha_sigma(sigmas_[step_index_ + 1]);
    const at::Tensor lambda_t = at::log(alpha_t) - at::log(sigma_t);
    const at::Tensor lambda_s0 = at::log(alpha_s0) - at::log(sigma_s0);
    const at::Tensor h = lambda_t - lambda_s0;
    if (config_.solver_order == 1 || lower_order_nums_ < 1 || lower_order_final) {
      prev = (sigma_t / sigma_s0) * sample - (alpha_t * (at::exp(-h) - 1.0)) * x0;
    } else {
      const auto [alpha_s1, sigma_s1] = alpha_sigma(sigmas_[step_index_ - 1]);
      const at::Tensor lambda_s1 = at::log(alpha_s1) - at::log(sigma_s1);
      const at::Tensor& m0 = model_outputs_[model_outputs_.size() - 1];
      const at::Tensor& m1 = model_outputs_[model_outputs_.size() - 2];
      const at::Tensor h_0 = lambda_s0 - lambda_s1;
      const at::Tensor r0 = h_0 / h;
      const at::Tensor D0 = m0;
      const at::Tensor D1 = (1.0 / r0) * (m0 - m1);
      prev = (sigma_t / sigma_s0) * sample - (alpha_t * (at::exp(-h) - 1.0)) * D0 -
             0.5 * (alpha_t * (at::exp(-h) - 1.0)) * D1;
    }
    if (lower_order_nums_ < config_.solver_order) ++lower_order_nums_;
    ++step_index_;
    return prev;
  }

  const at::Tensor& sigmas() const { return sigmas_; }

 private:
  static std::pair<at::Tensor, at::Tensor> alpha_sigma(const at::Tensor& sigma) {
    const at::Tensor alpha = 1 / (sigma.pow(2) + 1).pow(0.5);
    return {alpha, sigma * alpha};
  }

  at::Tensor all_sigmas_, sigmas_;
  std::vector<at::Tensor> model_outputs_;
  std::int64_t lower_order_nums_ = 0;
  std::int64_t step_index_ = -1;
};

}  // namespace

SchedulerConfig SchedulerConfig::from_json(const json& j, const std::string& path) {
  if (!j.is_object()) fail_file(path, "not a JSON object");
  SchedulerConfig c;
  if (!j.contains("_class_name") || !j["_class_name"].is_string()) fail_file(path, "missing '_class_name'");
  c.class_name = j["_class_name"].get<std::string>();
  if (c.class_name != "DDIMScheduler" && c.class_name != "PNDMScheduler" &&
      c.class_name != "DPMSolverMultistepScheduler")
    fail_file(path, "scheduler class '" + c.class_name +
                        "' is not supported (DDIMScheduler, PNDMScheduler, DPMSolverMultistepScheduler)");
  // The class defaults (diffusers 0.25) for keys the file leaves out.
  c.set_alpha_to_one = c.class_name == "DDIMScheduler";  // PNDM defaults to false; DPM has no such option
  read_opt(j, "num_train_timesteps", c.num_train_timesteps, path);
  read_opt(j, "beta_start", c.beta_start, path);
  read_opt(j, "beta_end", c.beta_end, path);
  read_opt(j, "beta_schedule", c.beta_schedule, path);
  read_opt(j, "steps_offset", c.steps_offset, path);
  read_opt(j, "set_alpha_to_one", c.set_alpha_to_one, path);
  read_opt(j, "skip_prk_steps", c.skip_prk_steps, path);
  read_opt(j, "prediction_type", c.prediction_type, path);
  read_opt(j, "timestep_spacing", c.timestep_spacing, path);
  read_opt(j, "solver_order", c.solver_order, path);
  read_opt(j, "algorithm_type", c.algorithm_type, path);
  read_opt(j, "solver_type", c.solver_type, path);
  read_opt(j, "lower_order_final", c.lower_order_final, path);
  read_opt(j, "euler_at_final", c.euler_at_final, path);
  if (c.num_train_timesteps < 2 || c.num_train_timesteps > 100000) fail_file(path, "num_train_timesteps out of range");
  if (c.beta_schedule != "linear" && c.beta_schedule != "scaled_linear")
    fail_file(path, "beta_schedule '" + c.beta_schedule + "' is not supported (linear, scaled_linear)");
  if (!(c.beta_start > 0 && c.beta_end > 0 && c.beta_start < 1 && c.beta_end < 1))
    fail_file(path, "beta_start / beta_end must lie in (0, 1)");
  if (c.prediction_type != "epsilon" && c.prediction_type != "v_prediction")
    fail_file(path, "prediction_type '" + c.prediction_type + "' is not supported (epsilon, v_prediction)");
  if (!c.timestep_spacing.empty() && c.timestep_spacing != "leading" && c.timestep_spacing != "linspace" &&
      c.timestep_spacing != "trailing")
    fail_file(path, "timestep_spacing '" + c.timestep_spacing + "' is not one of leading, linspace, trailing");
  auto require_false = [&](const char* key) {
    if (j.contains(key) && j[key].is_boolean() && j[key].get<bool>())
      fail_file(path, std::string("'") + key + "': true is not supported");
  };
  require_false("clip_sample");
  require_false("thresholding");
  require_false("use_karras_sigmas");
  require_false("use_lu_lambdas");
  require_false("rescale_betas_zero_snr");
  if (j.contains("trained_betas") && !j["trained_betas"].is_null()) fail_file(path, "trained_betas is not supported");
  if (j.contains("lambda_min_clipped") && !(json_number(j["lambda_min_clipped"]) == -INFINITY))
    fail_file(path, "lambda_min_clipped other than -Infinity is not supported");
  return c;
}

SchedulerConfig SchedulerConfig::load(const std::string& dir_or_file) {
  std::error_code ec;
  const std::string path =
      fs::is_directory(dir_or_file, ec) ? (fs::path(dir_or_file) / "scheduler_config.json").string() : dir_or_file;
  if (fs::is_directory(dir_or_file, ec) && !fs::exists(path) && fs::is_directory(fs::path(dir_or_file) / "scheduler"))
    return load((fs::path(dir_or_file) / "scheduler").string());
  return from_json(parse_python_json(read_file_text(path), path), path);
}

SchedulerConfig SchedulerConfig::with_class(const std::string& name) const {
  SchedulerConfig c = *this;
  if (name == "ddim" || name == "DDIMScheduler")
    c.class_name = "DDIMScheduler";
  else if (name == "pndm" || name == "PNDMScheduler")
    c.class_name = "PNDMScheduler", c.skip_prk_steps = true;
  else if (name == "dpmsolver++" || name == "dpm" || name == "DPMSolverMultistepScheduler")
    c.class_name = "DPMSolverMultistepScheduler";
  else
    fail("scheduler '" + name + "': expected pndm, ddim or dpmsolver++");
  return c;
}

// torch.linspace(start, end, steps, dtype=float32) as the reference computed it (PyTorch 1.13's
// CPU kernel with AVX2, docs/METHOD.md's fixtures): pairs of 8-lane blocks, each block's first
// value from the nearer end (a fused multiply-add), lane l at first + l * step, and the last
// steps % 16 values one by one. at::linspace itself differs from it in the last bit for about a
// fifth of the 1000 betas in libtorch 2.x (another kernel), so the schedule is written out here:
// every libtorch gives the same betas, alphas_cumprod and sigmas, bit for bit.
at::Tensor reference_linspace_f32(double start_value, double end_value, std::int64_t steps) {
  const auto start = static_cast<float>(start_value);
  const auto end = static_cast<float>(end_value);
  if (steps == 1) return at::full({1}, start, at::kFloat);
  const float step = (end - start) / static_cast<float>(steps - 1);
  const std::int64_t halfway = steps / 2;
  const auto from_nearer_end = [&](std::int64_t i) {
    return i < halfway ? std::fma(step, static_cast<float>(i), start)
                       : std::fma(-step, static_cast<float>(steps - i - 1), end);
  };
  constexpr std::int64_t kLanes = 8;
  std::vector<float> values(static_cast<std::size_t>(steps));
  std::int64_t i = 0;
  for (; i + 2 * kLanes <= steps; i += 2 * kLanes) {
    for (const std::int64_t block : {i, i + kLanes}) {
      const float first = from_nearer_end(block);
      for (std::int64_t lane = 0; lane < kLanes; ++lane)
        values[static_cast<std::size_t>(block + lane)] = std::fma(static_cast<float>(lane), step, first);
    }
  }
  for (; i < steps; ++i) values[static_cast<std::size_t>(i)] = from_nearer_end(i);
  return at::tensor(values, at::kFloat);
}

Scheduler::Scheduler(const SchedulerConfig& c) : config_(c) {
  const auto T = c.num_train_timesteps;
  if (c.beta_schedule == "scaled_linear")
    betas_ = reference_linspace_f32(std::sqrt(c.beta_start), std::sqrt(c.beta_end), T).pow(2);
  else
    betas_ = reference_linspace_f32(c.beta_start, c.beta_end, T);
  alphas_cumprod_ = at::cumprod(1.0 - betas_, 0);
  final_alpha_cumprod_ = c.set_alpha_to_one ? at::scalar_tensor(1.0, at::kFloat) : alphas_cumprod_[0].clone();
}

at::Tensor Scheduler::alpha_prod(std::int64_t t) const {
  if (t < 0) return final_alpha_cumprod_;
  if (t >= config_.num_train_timesteps) fail("scheduler: timestep " + std::to_string(t) + " out of range");
  return alphas_cumprod_[t];
}

at::Tensor Scheduler::add_noise(const at::Tensor& original, const at::Tensor& noise,
                                const at::Tensor& timesteps) const {
  const auto ts = timesteps.to(at::kLong).flatten();
  if (ts.numel() == 0) fail("scheduler: add_noise without timesteps");
  if (ts.min().item<std::int64_t>() < 0 || ts.max().item<std::int64_t>() >= config_.num_train_timesteps)
    fail("scheduler: add_noise timestep out of range");
  const auto acp = alphas_cumprod_.to(original.device(), original.scalar_type());
  auto sqrt_alpha = acp.index_select(0, ts.to(original.device())).pow(0.5).flatten();
  auto sqrt_one_minus = (1 - acp.index_select(0, ts.to(original.device()))).pow(0.5).flatten();
  while (sqrt_alpha.dim() < original.dim()) {
    sqrt_alpha = sqrt_alpha.unsqueeze(-1);
    sqrt_one_minus = sqrt_one_minus.unsqueeze(-1);
  }
  return sqrt_alpha * original + sqrt_one_minus * noise;
}

at::Tensor Scheduler::add_noise(const at::Tensor& original, const at::Tensor& noise, std::int64_t t) const {
  return add_noise(original, noise, at::full({1}, t, at::kLong));
}

std::unique_ptr<Scheduler> make_scheduler(const SchedulerConfig& c) {
  if (c.class_name == "DDIMScheduler") return std::make_unique<DDIMScheduler>(c);
  if (c.class_name == "PNDMScheduler") return std::make_unique<PNDMScheduler>(c);
  if (c.class_name == "DPMSolverMultistepScheduler") return std::make_unique<DPMSolverMultistepScheduler>(c);
  fail("scheduler class '" + c.class_name + "' is not supported");
}

at::Tensor scheduler_sigmas(const Scheduler& s) {
  const auto* dpm = dynamic_cast<const DPMSolverMultistepScheduler*>(&s);
  if (!dpm) fail("scheduler: only DPM-Solver has sigmas");
  return dpm->sigmas();
}

Img2ImgTimesteps img2img_timesteps(const Scheduler& s, double strength) {
  if (!(strength >= 0.0 && strength <= 1.0)) fail("img2img strength must lie in [0, 1]");
  const auto n = s.num_inference_steps();
  if (n == 0) fail("scheduler: set_timesteps was not called");
  Img2ImgTimesteps r;
  r.init_timestep = std::min(static_cast<std::int64_t>(static_cast<double>(n) * strength), n);
  r.t_start = std::max<std::int64_t>(n - r.init_timestep, 0);
  const auto& all = s.timesteps();
  const auto from = std::min<std::size_t>(static_cast<std::size_t>(r.t_start * s.order()), all.size());
  r.timesteps.assign(all.begin() + static_cast<std::ptrdiff_t>(from), all.end());
  return r;
}

double strength_from_float(float strength) { return std::round(static_cast<double>(strength) * 1e6) / 1e6; }

}  // namespace texture::diffusion
