#include "nn/tools/photo_debug_runners.h"

#include <map>

#include <ATen/ATen.h>

#include "nn/tools/case_file.h"
#include "nn/diffusion/photo_networks.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
namespace {

DepthEstimatorOptions options(const RunnerDevice& rd) {
  init_torch_runtime(rd.threads);
  DepthEstimatorOptions o;
  o.dtype = rd.dtype;
  o.device = rd.device;
  return o;
}

void write(SafetensorsWriter& w, const std::string& path) {
  w.set_metadata("format", "pt");
  w.write(path);
}

}  // namespace

void run_depth_estimator_case(const std::string& model, const std::string& case_path, const std::string& out_path,
                              const RunnerDevice& rd) {
  const auto est = DepthEstimator::Impl::open(model, options(rd));
  CaseFile c(case_path);
  std::map<std::string, at::Tensor> inter;
  est->model->capture_intermediates(&inter);
  const auto pred = est->predicted_depth(c.tensor("pixel_values"));
  est->model->capture_intermediates(nullptr);
  SafetensorsWriter w;
  add_tensor(w, "predicted_depth", pred);
  if (c.has("depth_map_size")) {
    const auto size = c.tensor("depth_map_size");
    add_tensor(w, "depth_map",
               depth2img_depth_map(pred, size[0].item<std::int64_t>(), size[size.numel() - 1].item<std::int64_t>()));
  }
  for (const auto& [name, t] : inter)
    if (c.has("intermediate." + name)) add_tensor(w, "intermediate." + name, t);
  write(w, out_path);
}

void run_saliency_case(const std::string& model, const std::string& case_path, const std::string& out_path,
                       const RunnerDevice& rd) {
  const auto net = SaliencyModel::Impl::open(model, options(rd));
  CaseFile c(case_path);
  const auto input = u2net_preprocess(c.tensor("image"));
  const auto d = net->outputs(input);
  SafetensorsWriter w;
  add_tensor(w, "input", input);
  for (std::size_t i = 0; i < d.size(); ++i) add_tensor(w, "d" + std::to_string(i), d[i]);
  add_tensor(w, "mask", norm_pred(d[0].select(1, 0)));
  write(w, out_path);
}

}  // namespace texture::diffusion
