// fsync for files and folders. A rename is durable across a power cut only once the renamed
// file's data and then its folder's entry are on disk: write_atomically (core/file_util.h) and
// folder swaps (concepts) call these. A kill alone never needed them; a power cut does.
#pragma once

#include <filesystem>

namespace texture {

// fsync of a file or folder; throws Error "PATH: cannot flush to disk: ...".
void sync_to_disk(const std::filesystem::path& path);
// Every file and folder under `dir`, then `dir`: before a staged folder is renamed into place.
void sync_tree_to_disk(const std::filesystem::path& dir);

}  // namespace texture
