// `texture dataset --images DIR|IMG... -o DIR --depth-model DIR`: the training samples of
// texture transfer from photos (transfer/photo_dataset.h): samples 0 .. N*K-1 are what the first
// N*K steps of `texture learn --images` with the same seed train on; DIR/masks/ holds the object
// mask used per photo. The depth estimator (and the saliency network) need libtorch, so this half
// of `texture dataset` is texture-nn's; it installs itself into the torch-free command
// (cli/dataset_command.h).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/dataset_command.h"
#include "cli/photo_inputs.h"
#include "core/error.h"
#include "core/file_util.h"
#include "core/interrupt.h"
#include "core/method_config.h"
#include "core/progress.h"
#include "image/image_io.h"
#include "transfer/photo_dataset.h"

namespace texture::cli {
namespace {

namespace fs = std::filesystem;

// Photos: K samples per photo; sample i is of photo i mod N, as in training.
void run_photo_dataset(const DatasetArgs& args, const MethodConfig& config) {
  if (args.depth_model.empty() && args.depth_estimator.empty())
    fail("--images needs --depth-estimator DIR|REPO or --depth-model DIR (its depth_estimator/)");
  std::vector<Photo> photos = load_photo_set(args.photos, config);
  const DepthFunction depth =
      load_depth_function(args.depth_estimator.empty() ? args.depth_model : args.depth_estimator, args.photos);
  PhotoDatasetOptions options;
  options.seed = args.seed;
  const PhotoDataset data(std::move(photos), config, options, depth);
  const fs::path dir(args.out);
  std::error_code ec;
  fs::create_directories(dir / "masks", ec);
  if (!fs::is_directory(dir / "masks")) fail_file(args.out, "cannot create the output folder");

  const int n = data.photo_count(), k = args.samples_per_photo, count = n * k;
  const int columns = std::min(k, kSheetColumns), thumb = std::min(kThumbSize, config.transfer.dataset_image_size);
  Image sheet(kSheetGap + columns * (thumb + kSheetGap), kSheetGap + n * (thumb + kSheetGap), 3, 0.15f);
  nlohmann::json photo_list = nlohmann::json::array();
  for (const Photo& p : data.photos()) {
    const std::string mask = "masks/" + fs::path(p.path).stem().string() + ".png";
    save_png((dir / mask).string(), p.matte);
    photo_list.push_back({{"file", p.path},
                          {"mask_source", p.mask_source},
                          {"mask_file", mask},
                          {"direction", p.direction},
                          {"coverage", p.coverage}});
  }
  nlohmann::json samples = nlohmann::json::array();
  auto write = [&] {
    const nlohmann::json j = {{"images", photo_list},
                              {"seed", args.seed},
                              {"samples_per_photo", k},
                              {"image_size", config.transfer.dataset_image_size},
                              {"depth_size", data.latent_size()},
                              {"samples", samples}};
    write_text_atomically(dir / "index.json", j.dump(1) + "\n");
  };
  Progress progress("dataset", count);
  for (int i = 0; i < count; ++i) {
    if (interrupt_requested()) {
      write();
      fail("interrupted after " + std::to_string(i) + " of " + std::to_string(count) + " samples (" +
           (dir / "index.json").string() + " lists them)");
    }
    const PhotoSample s = data.sample(i);
    const std::string name = fs::path(data.photos()[static_cast<std::size_t>(s.photo)].path).stem().string();
    const std::string stem = sample_stem(i, count, name);
    save_png((dir / (stem + ".png")).string(), s.image);
    Image shown = s.depth;  // [-1, 1] as the UNet sees it, shown as [0, 1]
    for (float& v : shown.data) v = 0.5f * (v + 1.f);
    save_png((dir / (stem + "_depth.png")).string(), shown);
    samples.push_back({{"index", i},
                       {"file", stem + ".png"},
                       {"depth_file", stem + "_depth.png"},
                       {"photo", s.photo},
                       {"direction", s.direction},
                       {"background", s.background},
                       {"scale", s.scale},
                       {"crop", s.crop},
                       {"window", s.window}});
    if (i / n < columns) paste_thumbnail(sheet, s.image, thumb, i / n, s.photo);
    progress.update(i + 1, name + " " + std::to_string(i / n + 1) + "/" + std::to_string(k));
  }
  save_png((dir / "overview.png").string(), sheet);
  write();
  progress.finish();
  std::printf("wrote %d samples (%d per photo, %d photos, %dx%d, depth %dx%d) to %s\n", count, k, n,
              config.transfer.dataset_image_size, config.transfer.dataset_image_size, data.latent_size(),
              data.latent_size(), args.out.c_str());
}

[[maybe_unused]] const bool installed = (photo_dataset_runner() = &run_photo_dataset, true);

}  // namespace
}  // namespace texture::cli
