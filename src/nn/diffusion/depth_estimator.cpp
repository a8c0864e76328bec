#include "nn/diffusion/depth_estimator.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "core/error.h"
#include "nn/diffusion/image_tensor.h"
#include "models/model_folder.h"
#include "nn/diffusion/photo_networks.h"
#include "nn/diffusion/runtime.h"
#include "nn/diffusion/weights.h"

namespace texture::diffusion {
using models::resolve_model_location;
namespace fs = std::filesystem;
using json = nlohmann::json;

at::Tensor rgb_tensor(const Image& image) {
  if (image.empty() || image.width <= 0 || image.height <= 0) fail("image: empty");
  auto t = image_to_tensor(image);
  if (image.channels == 1 || image.channels == 2) return t.narrow(1, 0, 1).expand({1, 3, -1, -1}).contiguous();
  if (image.channels >= 3) return t.narrow(1, 0, 3).contiguous();
  fail("image: no channels");
}

DPTPreprocessor DPTPreprocessor::from_json(const json& j, const std::string& path, std::int64_t image_size) {
  DPTPreprocessor p;
  p.height = p.width = image_size;
  if (j.is_null()) return p;
  if (!j.is_object()) fail_file(path, "is not a JSON object");
  auto boolean = [&](const char* key, bool def) {
    if (!j.contains(key) || j[key].is_null()) return def;
    if (!j[key].is_boolean()) fail_file(path, std::string(key) + " must be true or false");
    return j[key].get<bool>();
  };
  p.do_resize = boolean("do_resize", true);
  p.keep_aspect_ratio = boolean("keep_aspect_ratio", false);
  p.do_normalize = boolean("do_normalize", true);
  if (j.contains("size") && !j["size"].is_null()) {
    const auto& s = j["size"];
    if (s.is_number_integer()) {
      p.height = p.width = s.get<std::int64_t>();
    } else if (s.is_object() && s.contains("height") && s.contains("width")) {
      p.height = s["height"].get<std::int64_t>();
      p.width = s["width"].get<std::int64_t>();
    } else {
      fail_file(path, "size must be an integer or {height, width}");
    }
    if (p.height <= 0 || p.width <= 0) fail_file(path, "size must be positive");
  }
  if (j.contains("ensure_multiple_of") && j["ensure_multiple_of"].is_number_integer())
    p.ensure_multiple_of = std::max<std::int64_t>(1, j["ensure_multiple_of"].get<std::int64_t>());
  const bool do_rescale = boolean("do_rescale", true);
  const double factor = j.contains("rescale_factor") && j["rescale_factor"].is_number()
                            ? j["rescale_factor"].get<double>()
                            : 1.0 / 255.0;
  p.scale = do_rescale ? 255.0 * factor : 255.0;
  for (const char* key : {"image_mean", "image_std"}) {
    if (!j.contains(key) || j[key].is_null()) continue;
    std::vector<double> v;
    if (j[key].is_number()) v.assign(3, j[key].get<double>());
    else if (j[key].is_array() && j[key].size() == 3)
      for (const auto& x : j[key]) v.push_back(x.get<double>());
    else fail_file(path, std::string(key) + " must be a number or a list of 3");
    (std::string(key) == "image_mean" ? p.mean : p.std) = v;
  }
  for (double s : p.std)
    if (s == 0) fail_file(path, "image_std must not be 0");
  return p;
}

std::pair<std::int64_t, std::int64_t> DPTPreprocessor::output_size(std::int64_t h, std::int64_t w,
                                                                   std::int64_t multiple) const {
  if (!do_resize) return {h / multiple * multiple, w / multiple * multiple};
  double sh = double(height) / double(h), sw = double(width) / double(w);
  if (keep_aspect_ratio) {  // the scale closer to 1, as DPTImageProcessor
    if (std::abs(1 - sw) < std::abs(1 - sh)) sh = sw;
    else sw = sh;
  }
  const auto m = std::max(multiple, ensure_multiple_of);
  auto constrain = [&](double v) {
    auto y = static_cast<std::int64_t>(std::llround(v / double(m))) * m;
    return std::max(y, m);
  };
  return {constrain(sh * double(h)), constrain(sw * double(w))};
}

at::Tensor DPTPreprocessor::operator()(const at::Tensor& rgb, std::int64_t multiple, bool fixed_size) const {
  auto x = rgb.to(at::kFloat);
  auto [h, w] = fixed_size ? std::pair<std::int64_t, std::int64_t>{height, width}
                           : output_size(x.size(2), x.size(3), multiple);
  if (h != x.size(2) || w != x.size(3)) {
    // PIL's bicubic (resample=3) filters when shrinking; the antialiased kernel does the same.
    const bool shrink = h < x.size(2) || w < x.size(3);
    x = shrink ? at::_upsample_bicubic2d_aa(x, {h, w}, false) : at::upsample_bicubic2d(x, {h, w}, false);
    x = x.clamp(0, 1);
  }
  if (scale != 1.0) x = x * scale;
  if (do_normalize) {
    const auto m = at::tensor(std::vector<float>(mean.begin(), mean.end())).view({1, 3, 1, 1});
    const auto s = at::tensor(std::vector<float>(std.begin(), std.end())).view({1, 3, 1, 1});
    x = (x - m) / s;
  }
  return x;
}

at::Tensor depth2img_depth_map(const at::Tensor& predicted_depth, std::int64_t h, std::int64_t w) {
  auto d = at::upsample_bicubic2d(predicted_depth.to(at::kFloat).unsqueeze(1), {h, w}, false);
  const auto B = d.size(0);
  const auto flat = d.reshape({B, -1});
  const auto mn = flat.amin(1).view({B, 1, 1, 1});
  const auto range = (flat.amax(1).view({B, 1, 1, 1}) - mn);
  // diffusers divides by the range unguarded (NaN for a flat map); a flat map means "no depth".
  const auto safe = at::where(range > 0, range, at::ones_like(range));
  return at::where(range > 0, 2.0 * (d - mn) / safe - 1.0, at::zeros_like(d));
}

std::unique_ptr<DepthEstimator::Impl> DepthEstimator::Impl::open(const std::string& spec,
                                                                 const DepthEstimatorOptions& o) {
  const fs::path root = resolve_model_location(spec);
  fs::path model_dir, preprocessor;
  std::error_code ec;
  if (fs::exists(root / "model_index.json", ec) || fs::is_directory(root / "depth_estimator", ec)) {
    model_dir = root / "depth_estimator";
    if (!fs::is_directory(model_dir, ec))
      fail_file(root.string(), "is a diffusers pipeline without depth_estimator/ (use stabilityai/stable-diffusion-2-depth "
                               "or a DPTForDepthEstimation folder)");
    preprocessor = root / "feature_extractor" / "preprocessor_config.json";
  } else if (fs::exists(root / "config.json", ec)) {
    model_dir = root;
    preprocessor = root / "preprocessor_config.json";
  } else {
    fail_file(root.string(), "is not a depth estimator (expected config.json + model.safetensors of a "
                             "DPTForDepthEstimation, or an SD2-depth pipeline folder with depth_estimator/)");
  }
  auto impl = std::make_unique<Impl>();
  impl->root = root.string();
  init_torch_runtime();
  impl->device = choose_device(o.device);
  impl->dtype = parse_dtype(o.dtype, impl->device);
  impl->model = load_dpt(model_dir.string(), impl->dtype, impl->device);
  json pj;
  if (fs::exists(preprocessor, ec)) {
    std::ifstream in(preprocessor);
    try {
      pj = json::parse(in);
    } catch (const std::exception& e) {
      fail_file(preprocessor.string(), std::string("invalid JSON: ") + e.what());
    }
  }
  impl->preprocessor = DPTPreprocessor::from_json(pj, preprocessor.string(), impl->model->config().image_size);
  return impl;
}

at::Tensor DepthEstimator::Impl::pixel_values(const at::Tensor& rgb) const {
  const auto& c = model->config();
  return preprocessor(rgb, c.patch_size, /*fixed_size=*/c.is_hybrid);
}

at::Tensor DepthEstimator::Impl::predicted_depth(const at::Tensor& pixel_values) const {
  torch::NoGradGuard no_grad;
  return model->forward(pixel_values.to(device, dtype)).to(at::kCPU, at::kFloat);
}

DepthEstimator::DepthEstimator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DepthEstimator::~DepthEstimator() = default;

std::unique_ptr<DepthEstimator> DepthEstimator::load(const std::string& dir_or_repo, const DepthEstimatorOptions& o) {
  return std::unique_ptr<DepthEstimator>(new DepthEstimator(Impl::open(dir_or_repo, o)));
}

Image DepthEstimator::predict_depth(const Image& rgb) const {
  const auto d = impl_->predicted_depth(impl_->pixel_values(rgb_tensor(rgb)));
  return tensor_to_image(d.unsqueeze(1));
}

Image DepthEstimator::depth_map(const Image& rgb, int latent_size) const {
  if (latent_size <= 0) fail("depth map: the latent size must be positive");
  const auto d = impl_->predicted_depth(impl_->pixel_values(rgb_tensor(rgb)));
  return tensor_to_image(depth2img_depth_map(d, latent_size, latent_size));
}

}  // namespace texture::diffusion
