#include "report/training_record.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "image/image_io.h"
#include "image/ops.h"
#include "report/embed.h"

namespace fs = std::filesystem;

namespace texture::report {

void append_training_losses(const fs::path& concept_dir, std::int64_t first_step, const std::vector<float>& losses) {
  const fs::path path = concept_dir / "training" / "losses.json";
  std::vector<std::int64_t> steps;
  std::vector<double> values;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    try {
      const auto j = nlohmann::json::parse(read_file_text(path));
      const auto& s = j.at("step");
      const auto& l = j.at("loss");
      for (size_t i = 0; i < s.size() && i < l.size(); ++i)
        if (s[i].get<std::int64_t>() < first_step) {
          steps.push_back(s[i].get<std::int64_t>());
          values.push_back(l[i].is_number() ? l[i].get<double>() : 0.0);
        }
    } catch (const std::exception&) {
      // A damaged record is replaced by this call's losses.
    }
  }
  for (size_t i = 0; i < losses.size(); ++i) {
    steps.push_back(first_step + static_cast<std::int64_t>(i));
    char text[32];  // a float's digits, not its double expansion (0.9, not
                    // 0.8999999761581421)
    std::snprintf(text, sizeof text, "%.7g", static_cast<double>(losses[i]));
    values.push_back(std::strtod(text, nullptr));
  }
  fs::create_directories(path.parent_path());
  write_text_atomically(path, nlohmann::json{{"step", steps}, {"loss", values}}.dump() + "\n");
}

Image contact_sheet(const std::vector<Image>& images, int tile) {
  const int n = static_cast<int>(images.size());
  const int cols = std::max(1, std::min(n, 8)), rows = std::max(1, (n + cols - 1) / cols);
  Image sheet(cols * tile, rows * tile, 3, 1.f);
  for (int i = 0; i < n; ++i) {
    // Photos are rarely square: fit, centred on white. Halving first
    // (downscale_to averages) keeps a 4000 px photo from aliasing.
    const Image& im = images[i];
    const float scale = static_cast<float>(tile) / std::max(im.width, im.height);
    const int w = std::max(1, static_cast<int>(im.width * scale + 0.5f));
    const int h = std::max(1, static_cast<int>(im.height * scale + 0.5f));
    const Image small = resize_bilinear(downscale_to(im, 2 * tile), w, h);
    const int ox = (i % cols) * tile + (tile - w) / 2, oy = (i / cols) * tile + (tile - h) / 2;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) sheet.at(ox + x, oy + y, c) = small.at(x, y, std::min(c, small.channels - 1));
  }
  return sheet;
}

void save_contact_sheet(const fs::path& concept_dir, const std::vector<Image>& images) {
  if (images.empty()) return;
  fs::create_directories(concept_dir / "training");
  save_png((concept_dir / "training" / "contact_sheet.png").string(), contact_sheet(images));
}

void save_training_photos(const fs::path& concept_dir, const std::vector<TrainingPhoto>& photos) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& p : photos)
    list.push_back({{"file", fs::path(p.path).filename().string()},
                    {"path", p.path},
                    {"width", p.width},
                    {"height", p.height},
                    {"mask", p.mask_source},
                    {"direction", p.direction}});
  fs::create_directories(concept_dir / "training");
  write_text_atomically(concept_dir / "training" / "photos.json", list.dump(2) + "\n");
}

}  // namespace texture::report
