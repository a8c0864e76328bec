// What `texture learn` keeps for its report: CONCEPT/training/losses.json
// ({"step": [...], "loss": [...]}, one entry per training step, merged across
// --resume calls) and CONCEPT/training/contact_sheet.png (a grid of training
// images).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "image/image.h"

namespace texture::report {

// Records the losses of steps first_step, first_step + 1, ...; entries of those
// steps from an earlier call (a run resumed from an older checkpoint) are
// replaced.
void append_training_losses(const std::filesystem::path& concept_dir, std::int64_t first_step,
                            const std::vector<float>& losses);

// A grid of `images` (each scaled down to tile x tile), at most 8 per row.
Image contact_sheet(const std::vector<Image>& images, int tile = 128);
void save_contact_sheet(const std::filesystem::path& concept_dir, const std::vector<Image>& images);

}  // namespace texture::report
