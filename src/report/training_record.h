// What `texture learn` keeps for its report: CONCEPT/training/losses.json
// ({"step": [...], "loss": [...]}, one entry per training step, merged across
// --resume calls) and CONCEPT/training/contact_sheet.png (a grid of training
// images).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "image/image.h"

namespace texture::report {

// Records the losses of steps first_step, first_step + 1, ...; entries of those
// steps from an earlier call (a run resumed from an older checkpoint) are
// replaced.
void append_training_losses(const std::filesystem::path& concept_dir, std::int64_t first_step,
                            const std::vector<float>& losses);

// A grid of `images` (each scaled down to fit a tile x tile cell, its aspect
// kept), at most 8 per row.
Image contact_sheet(const std::vector<Image>& images, int tile = 128);
void save_contact_sheet(const std::filesystem::path& concept_dir, const std::vector<Image>& images);

// `learn --images`: the photos a concept was learnt from, in the contact
// sheet's order, listed on its page: CONCEPT/training/photos.json, [{"file",
// "path", "width", "height" (as displayed), "mask", "direction"}].
struct TrainingPhoto {
  std::string path, mask_source, direction;
  int width = 0, height = 0;
};
void save_training_photos(const std::filesystem::path& concept_dir, const std::vector<TrainingPhoto>& photos);

}  // namespace texture::report
