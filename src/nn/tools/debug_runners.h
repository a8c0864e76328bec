// The fixture runners behind `texture debug run text-encoder | scheduler | depth2img |
// img2img-step`: read a reference case file, run the component, write every expected output
// under the fixture's name (floating tensors as F32, integers as I64). Kept here so the CLI
// file does not include libtorch.
#pragma once

#include <string>

namespace texture::diffusion {

struct RunnerDevice {
  std::string dtype = "fp32";  // fp32 (the fixtures) | bf16 | fp16 | auto
  std::string device = "cpu";  // cpu | cuda | auto
  int threads = 0;             // intra-op threads; 0 = the machine's cores
};

void run_text_encoder_case(const std::string& model_dir, const std::string& case_path, const std::string& out_path,
                           const RunnerDevice& rd);
// `scheduler_dir` holds scheduler_config.json (the class from its _class_name). Handles the
// rollout cases, case_add_noise and alphas_cumprod.
void run_scheduler_case(const std::string& scheduler_dir, const std::string& case_path, const std::string& out_path);

struct Depth2ImgRunnerPaths {
  std::string unet, vae, text_encoder, tokenizer, scheduler;
  std::string prompt;           // "" = the case's metadata "prompt" or the prompt in its title
  std::string negative_prompt;  // the pipeline's default: ""
};
void run_depth2img_case(const Depth2ImgRunnerPaths& paths, const std::string& case_path, const std::string& out_path,
                        const RunnerDevice& rd);

// `scheduler_dir` "" = the reference's PNDMScheduler (SD2 betas, steps_offset 1, skip_prk_steps).
void run_img2img_step_case(const std::string& unet_dir, const std::string& inpaint_unet_dir, const std::string& vae_dir,
                           const std::string& scheduler_dir, const std::string& case_path, const std::string& out_path,
                           const RunnerDevice& rd);

}  // namespace texture::diffusion
