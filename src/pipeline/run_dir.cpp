#include "pipeline/run_dir.h"

#include <cstdio>
#include <cstring>

#include "core/error.h"
#include "image/image_io.h"
#include "io/safetensors.h"
#include "pipeline/visuals.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

void add_image(SafetensorsWriter& w, const std::string& name, const Image& image) {
  w.add_f32(name, {image.height, image.width, image.channels}, image.data);
}

Image read_image(const SafetensorsFile& f, const std::string& name, int channels) {
  const TensorView& t = f.get(name);
  if (t.dtype != DType::F32 || t.shape.size() != 3 || t.shape[2] != channels || t.shape[0] <= 0 || t.shape[1] <= 0 ||
      t.shape[0] > 65536 || t.shape[1] > 65536)
    fail_file(f.path(), "tensor '" + name + "' is not an F32 [H, W, " + std::to_string(channels) + "] image");
  Image image(static_cast<int>(t.shape[1]), static_cast<int>(t.shape[0]), channels);
  image.data = t.to_f32();
  return image;
}

std::int64_t read_scalar(const SafetensorsFile& f, const std::string& name) {
  const auto values = f.get(name).to_i64();
  if (values.size() != 1) fail_file(f.path(), "tensor '" + name + "' is not a scalar");
  return values[0];
}

}  // namespace

std::uint64_t mesh_fingerprint(const Mesh& mesh) {
  // FNV-1a over the raw position, face and UV bytes: cheap, and any edit of the geometry or
  // its UVs changes it.
  std::uint64_t h = 1469598103934665603ull;
  auto feed = [&h](const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  feed(mesh.positions.data(), mesh.positions.size() * sizeof(mesh.positions[0]));
  feed(mesh.faces.data(), mesh.faces.size() * sizeof(mesh.faces[0]));
  feed(mesh.uvs.data(), mesh.uvs.size() * sizeof(mesh.uvs[0]));
  feed(mesh.uv_faces.data(), mesh.uv_faces.size() * sizeof(mesh.uv_faces[0]));
  return h;
}

fs::path checkpoint_path(const fs::path& run_dir) { return run_dir / "checkpoint.safetensors"; }

void save_checkpoint(const fs::path& run_dir, const Checkpoint& c) {
  SafetensorsWriter w;
  add_image(w, "texture", c.state.texture);
  add_image(w, "meta", c.state.meta);
  w.add_i64("next_view", {1}, {c.state.next_view});
  w.add_i64("seed", {1}, {c.seed});
  // The fingerprint is stored bit for bit in an I64.
  std::int64_t fp;
  std::memcpy(&fp, &c.mesh_fingerprint, sizeof fp);
  w.add_i64("mesh_fingerprint", {1}, {fp});
  w.set_metadata("format", "texture.cpp paint checkpoint v1");
  w.write(checkpoint_path(run_dir).string());
}

std::optional<Checkpoint> load_checkpoint(const fs::path& run_dir) {
  const fs::path path = checkpoint_path(run_dir);
  if (!fs::exists(path)) return std::nullopt;
  const auto file = SafetensorsFile::open(path.string());
  Checkpoint c;
  c.state.texture = read_image(*file, "texture", 3);
  c.state.meta = read_image(*file, "meta", 3);
  if (c.state.meta.width != c.state.texture.width || c.state.meta.height != c.state.texture.height)
    fail_file(path.string(), "texture and meta-texture differ in size");
  c.state.next_view = static_cast<int>(read_scalar(*file, "next_view"));
  c.seed = read_scalar(*file, "seed");
  const std::int64_t fp = read_scalar(*file, "mesh_fingerprint");
  std::memcpy(&c.mesh_fingerprint, &fp, sizeof fp);
  if (c.state.next_view < 0) fail_file(path.string(), "negative view index");
  return c;
}

fs::path view_image_dir(const fs::path& run_dir, int view_index) {
  char name[16];
  std::snprintf(name, sizeof name, "%02d", view_index + 1);
  return run_dir / "views" / name;
}

void save_view_images(const fs::path& run_dir, const ViewResult& view, const Image& atlas_after) {
  const fs::path dir = view_image_dir(run_dir, view.view_index);
  fs::create_directories(dir);
  save_png((dir / "render.png").string(), view.render);
  save_png((dir / "depth.png").string(), grey_image(view.depth.data, view.depth.width, view.depth.height));
  if (!view.trimap.update.empty()) save_png((dir / "trimap.png").string(), trimap_overlay(view.trimap, view.render));
  if (view.skipped) return;
  save_png((dir / "input.png").string(), view.diffusion_input);
  save_png((dir / "output.png").string(), view.diffusion_output);
  save_png((dir / "mask.png").string(),
           grey_image(view.projection_weights.data, view.projection_weights.width, view.projection_weights.height));
  if (!atlas_after.empty()) save_png((dir / "atlas.png").string(), atlas_after);  // none for vertex colours
}

}  // namespace texture
