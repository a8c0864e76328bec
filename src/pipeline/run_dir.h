// A painting run's folder: the effective config, a checkpoint after every view, the per-view
// debug images and the final exports. Every file is written atomically, so a run killed at
// any moment leaves the folder consistent (the last complete checkpoint wins).
//
//   RUN_DIR/config.json            effective MethodConfig
//   RUN_DIR/checkpoint.safetensors atlas + meta-texture (F32), next view, seed, mesh fingerprint
//   RUN_DIR/views/NN/              render, depth, trimap, input, output, mask, atlas (.png)
//   RUN_DIR/texture.png mesh.obj mesh.mtl mesh.glb turntable.png turntable/NN.png
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "geometry/mesh.h"
#include "pipeline/painter.h"

namespace texture {

// Identifies the geometry a checkpoint belongs to (resuming with another mesh is an error).
std::uint64_t mesh_fingerprint(const Mesh& mesh);

struct Checkpoint {
  PaintState state;
  long long seed = 0;
  std::uint64_t mesh_fingerprint = 0;
};

std::filesystem::path checkpoint_path(const std::filesystem::path& run_dir);
void save_checkpoint(const std::filesystem::path& run_dir, const Checkpoint& checkpoint);
// Empty when the folder has no checkpoint; Error when it has a damaged one.
std::optional<Checkpoint> load_checkpoint(const std::filesystem::path& run_dir);

// RUN_DIR/views/NN/ of the view at 0-based schedule position `view_index` (NN counts from 01).
std::filesystem::path view_image_dir(const std::filesystem::path& run_dir, int view_index);
// Writes views/NN/*.png for one painted view (atlas.png only when `atlas_after` is not empty).
void save_view_images(const std::filesystem::path& run_dir, const ViewResult& view, const Image& atlas_after);

}  // namespace texture
