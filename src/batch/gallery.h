// OUT/index.html: one card per item (turntable thumbnail, prompt, state, time, a link to its
// report.html). Self-contained but for the links (thumbnails are embedded, report/embed.h),
// rewritten atomically as items finish.
#pragma once

#include <filesystem>

#include "batch/batch_folder.h"

namespace texture::batch {

void write_gallery(const std::filesystem::path& out, const BatchStatus& status);

}  // namespace texture::batch
