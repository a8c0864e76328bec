// `texture dataset MESH -o DIR [--images-per-direction K] [--seed N]`: writes the training data
// set of texture transfer (transfer/dataset.h) as files, exactly the samples `texture learn`
// trains on with the same seed, so users can look at what the model learns from:
//   DIR/NNNN_DIRECTION.png        the training image (the crop, dataset_image_size square)
//   DIR/NNNN_DIRECTION_depth.png  the depth conditioning at latent size, [-1, 1] shown as [0, 1]
//   DIR/index.json                per sample: files, direction, view, background, augmentations
//   DIR/overview.png              a contact sheet, one row per direction
// `texture dataset --images DIR|IMG... -o DIR --depth-model DIR`: the same for photos, in
// cmd_dataset_photos.cpp (it needs the networks). This file is torch-free.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/dataset_command.h"
#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/file_util.h"
#include "core/interrupt.h"
#include "core/method_config.h"
#include "core/progress.h"
#include "image/image_io.h"
#include "io/mesh_io.h"
#include "transfer/dataset.h"

namespace texture::cli {

PhotoDatasetRunner& photo_dataset_runner() {
  static PhotoDatasetRunner runner = nullptr;
  return runner;
}

namespace {

namespace fs = std::filesystem;

// Area-average downscale (each output pixel is the mean of the source pixels whose centres fall
// in its footprint). image/ops has only the reference's non-antialiased resizes, which alias
// badly at a 4x reduction; this is only for the picture users look at.
Image downscale_area(const Image& in, int size) {
  if (in.width <= size && in.height <= size) return in;
  Image out(size, size, in.channels);
  for (int y = 0; y < size; ++y) {
    const int y0 = y * in.height / size, y1 = std::max(y0 + 1, (y + 1) * in.height / size);
    for (int x = 0; x < size; ++x) {
      const int x0 = x * in.width / size, x1 = std::max(x0 + 1, (x + 1) * in.width / size);
      for (int c = 0; c < in.channels; ++c) {
        double sum = 0;
        for (int sy = y0; sy < y1; ++sy)
          for (int sx = x0; sx < x1; ++sx) sum += in.at(sx, sy, c);
        out.at(x, y, c) = static_cast<float>(sum / ((y1 - y0) * (x1 - x0)));
      }
    }
  }
  return out;
}

}  // namespace

std::string sample_stem(int index, int count, const std::string& name) {
  const int digits = std::max(4, static_cast<int>(std::to_string(count - 1).size()));
  std::string n = std::to_string(index);
  return std::string(static_cast<std::size_t>(digits) - n.size(), '0') + n + "_" + name;
}

void paste_thumbnail(Image& sheet, const Image& image, int thumb, int column, int row) {
  const Image t = downscale_area(image, thumb);
  const int ox = kSheetGap + column * (thumb + kSheetGap), oy = kSheetGap + row * (thumb + kSheetGap);
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x)
      for (int c = 0; c < 3; ++c) sheet.at(ox + x, oy + y, c) = t.at(x, y, c);
}

namespace {

nlohmann::json sample_json(const TrainingSample& s, const std::string& stem) {
  return {{"index", s.index},
          {"file", stem + ".png"},
          {"depth_file", stem + "_depth.png"},
          {"direction", s.direction_word},
          {"view", {{"azimuth_deg", s.azimuth_deg}, {"polar_deg", s.polar_deg}, {"radius", s.radius}}},
          {"background", s.background},
          {"augmentations", s.augmentations}};
}

void write_index(const fs::path& dir, const DatasetArgs& args, const ConceptDataset& data, const MethodConfig& config,
                 const nlohmann::json& samples) {
  nlohmann::json j = {{"mesh", args.mesh},
                      {"seed", args.seed},
                      {"images_per_direction", data.images_per_direction()},
                      {"image_size", config.transfer.dataset_image_size},
                      {"depth_size", data.latent_size()},
                      {"directions", std::vector<std::string>(kConceptDirections, kConceptDirections + kConceptDirectionCount)},
                      {"samples", samples}};
  write_text_atomically(dir / "index.json", j.dump(1) + "\n");
}

void run_dataset(const DatasetArgs& args) {
  install_interrupt_handler();  // Ctrl-C: stop after the current sample, keep what was written
  const MethodConfig config = args.config.empty() ? MethodConfig() : load_method_config(args.config);
  if (args.mesh.empty() == args.photos.images.empty()) fail("texture dataset: give either a textured MESH or --images PHOTOS");
  if (!args.mesh.empty() && (!args.photos.masks_dir.empty() || !args.photos.saliency_model.empty() ||
                             !args.photos.directions.empty() || !args.depth_model.empty() || !args.depth_estimator.empty()))
    fail("--masks, --saliency-model, --direction, --depth-model and --depth-estimator are for --images");
  if (args.mesh.empty()) {
    if (!photo_dataset_runner()) run_in_network_binary();  // the networks: texture-nn
    return photo_dataset_runner()(args, config);
  }
  MeshLoadOptions load;
  load.up = args.up;
  load.allow_external_files = args.allow_external_files;
  TexturedMesh source = load_textured_mesh(args.mesh, load);
  const std::size_t vertices = source.mesh.positions.size();
  DatasetOptions options;
  options.images_per_direction =
      args.images_per_direction > 0 ? args.images_per_direction : config.transfer.dataset_images_per_direction;
  options.seed = args.seed;
  const ConceptDataset data(std::move(source), config, options);
  std::printf("eigen solve: %d eigenfunctions of %zu vertices in %.2f s\n",
              static_cast<int>(data.spectral_basis().functions.cols()) + 1, vertices,
              data.spectral_basis().solve_seconds);

  const fs::path dir(args.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) fail_file(args.out, "cannot create the output folder");

  const int k = data.images_per_direction(), count = data.size(), columns = std::min(k, kSheetColumns);
  const int thumb = std::min(kThumbSize, config.transfer.dataset_image_size);
  Image sheet(kSheetGap + columns * (thumb + kSheetGap), kSheetGap + kConceptDirectionCount * (thumb + kSheetGap), 3,
              0.15f);
  nlohmann::json samples = nlohmann::json::array();
  Progress progress("dataset", count);
  for (int i = 0; i < count; ++i) {
    if (interrupt_requested()) {
      write_index(dir, args, data, config, samples);
      fail("interrupted after " + std::to_string(i) + " of " + std::to_string(count) + " samples (" +
           (dir / "index.json").string() + " lists them)");
    }
    const TrainingSample s = data.sample(i);
    const std::string stem = sample_stem(i, count, s.direction_word);
    save_png((dir / (stem + ".png")).string(), s.image);
    Image shown = s.depth;  // [-1, 1] as the UNet sees it, shown as [0, 1]
    for (float& v : shown.data) v = 0.5f * (v + 1.f);
    save_png((dir / (stem + "_depth.png")).string(), shown);
    samples.push_back(sample_json(s, stem));

    if (i % k < columns) paste_thumbnail(sheet, s.image, thumb, i % k, s.direction);
    progress.update(i + 1, s.direction_word + " " + std::to_string(i % k + 1) + "/" + std::to_string(k) + ", " +
                               s.augmentations);
  }
  save_png((dir / "overview.png").string(), sheet);
  write_index(dir, args, data, config, samples);
  progress.finish();
  std::printf("wrote %d samples (%d per direction, %dx%d, depth %dx%d) to %s\n", count, k,
              config.transfer.dataset_image_size, config.transfer.dataset_image_size, data.latent_size(),
              data.latent_size(), args.out.c_str());
}

void setup_dataset(CLI::App& app) {
  auto args = std::make_shared<DatasetArgs>();
  auto* cmd = app.add_subcommand(
      "dataset",
      "Write the training images `texture learn` makes from a textured mesh or photos (views, augmentations, depth)");
  cmd->add_option("MESH", args->mesh, "Textured mesh: OBJ + MTL with map_Kd, or GLB / glTF with a base-colour texture");
  cmd->add_option("--images", args->photos.images, "Photos instead of a mesh: folders (PNG / JPEG files) or image files");
  cmd->add_option("--masks", args->photos.masks_dir, "Folder with one object mask per photo, matched by file stem");
  cmd->add_option("--saliency-model", args->photos.saliency_model,
                  "U2-Net folder that finds the object in photos without alpha or mask");
  cmd->add_option("--depth-model", args->depth_model, "Depth model whose depth_estimator/ gives the photos' depth");
  cmd->add_option("--depth-estimator", args->depth_estimator, "DPT depth estimator: folder or repo id");
  cmd->add_option("--direction", args->photos.directions, "WORD=PHOTO: label a photo's view direction");
  cmd->add_option("--samples-per-photo", args->samples_per_photo, "Samples written per photo (photos)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("-o,--output", args->out, "Output folder (images, depth maps, index.json, overview.png)")->required();
  cmd->add_option("--images-per-direction", args->images_per_direction,
                  "Samples per direction word (default: transfer.dataset_images_per_direction, 256)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", args->seed, "Random seed (the same seed gives the same data set as `texture learn`)");
  cmd->add_option("--config", args->config, "Method config JSON / YAML (transfer, camera, crop, geometry sections)");
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->callback([args] { run_dataset(*args); });
}

}  // namespace

TEXTURE_COMMAND("dataset", setup_dataset);

}  // namespace texture::cli
