#include "cli/photo_inputs.h"

#include <cstdio>

#include "core/error.h"
#include "nn/diffusion/depth_estimator.h"
#include "nn/diffusion/saliency.h"

namespace texture::cli {
namespace {

diffusion::DepthEstimatorOptions network_options(const PhotoArgs& args) {
  diffusion::DepthEstimatorOptions o;
  o.dtype = args.dtype == "fp16" ? "auto" : args.dtype;  // the estimators run fp32 | bf16 | auto
  o.device = args.device;
  return o;
}

}  // namespace

std::vector<Photo> load_photo_set(const PhotoArgs& args, const MethodConfig& config) {
  std::vector<std::string> notes;
  const std::vector<std::string> paths = collect_photo_paths(args.images, &notes);
  for (const auto& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  PhotoLoadOptions o;
  o.masks_dir = args.masks_dir;
  o.directions = args.directions;
  // Loaded when given, so a wrong folder fails first; run only on photos
  // without a mask file or alpha.
  std::shared_ptr<diffusion::SaliencyModel> saliency;
  if (!args.saliency_model.empty()) {
    saliency = diffusion::SaliencyModel::load(args.saliency_model, network_options(args));
    o.saliency = [saliency](const Image& rgb) { return saliency->predict_mask(rgb); };
  }
  std::vector<std::string> warnings;
  std::vector<Photo> photos;
  try {
    photos = load_photos(paths, config, o, &warnings);
  } catch (const Error&) {
    // "no usable photo" says why only with the skipped photos' warnings before it.
    for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    throw;
  }
  for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (!args.quiet) {
    int labelled = 0;
    for (const auto& p : photos) labelled += !p.direction.empty();
    std::fprintf(stderr, "photos: %zu of %zu usable", photos.size(), paths.size());
    if (labelled) std::fprintf(stderr, ", %d labelled with a direction", labelled);
    std::fprintf(stderr, "\n");
  }
  return photos;
}

DepthFunction load_depth_function(const std::string& estimator, const PhotoArgs& args) {
  std::shared_ptr<diffusion::DepthEstimator> net = diffusion::DepthEstimator::load(estimator, network_options(args));
  return [net](const Image& rgb, int latent) { return net->depth_map(rgb, latent); };
}

}  // namespace texture::cli
