// <texture/texture.h>: meshes and images (io, atlas).
#include <texture/texture.h>

#include "api/convert.h"
#include "atlas/unwrap.h"
#include "core/method_config.h"
#include "image/image_io.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"

namespace texture::api {

std::string version() { return TEXTURE_VERSION; }

Image Image::load(const std::string& path) { return to_public(load_image(path)); }

void Image::save_png(const std::string& path) const { texture::save_png(path, to_internal(*this)); }

Mesh::Mesh() : impl_(std::make_unique<Impl>()) {}
Mesh::Mesh(const Mesh& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Mesh::Mesh(Mesh&& other) noexcept = default;
Mesh& Mesh::operator=(const Mesh& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
Mesh& Mesh::operator=(Mesh&& other) noexcept = default;
Mesh::~Mesh() = default;

Mesh Mesh::load(const std::string& path, const MeshLoadSettings& settings) {
  MeshLoadOptions options;
  options.up = settings.up;
  options.load_textures = settings.load_textures;
  options.allow_external_files = settings.allow_external_files;
  Mesh m;
  m.impl_->mesh = load_mesh(path, options);
  return m;
}

std::size_t Mesh::vertex_count() const { return impl_->mesh.positions.size(); }
std::size_t Mesh::face_count() const { return impl_->mesh.faces.size(); }
bool Mesh::has_uvs() const { return impl_->mesh.has_uvs(); }
bool Mesh::has_texture() const { return impl_->mesh.has_texture(); }

std::vector<float> Mesh::positions() const {
  std::vector<float> out;
  out.reserve(3 * vertex_count());
  for (const auto& p : impl_->mesh.positions) out.insert(out.end(), {p.x(), p.y(), p.z()});
  return out;
}

std::vector<std::int32_t> Mesh::faces() const {
  std::vector<std::int32_t> out;
  out.reserve(3 * face_count());
  for (const auto& f : impl_->mesh.faces) out.insert(out.end(), {f.x(), f.y(), f.z()});
  return out;
}

std::vector<float> Mesh::uvs() const {
  std::vector<float> out;
  if (!has_uvs()) return out;
  out.reserve(2 * impl_->mesh.uvs.size());
  for (const auto& uv : impl_->mesh.uvs) out.insert(out.end(), {uv.x(), uv.y()});
  return out;
}

Image Mesh::texture() const {
  for (const auto& material : impl_->mesh.materials)
    if (!material.diffuse_texture.empty()) return to_public(material.diffuse_texture);
  return {};
}

UnwrapStats Mesh::unwrap(int texture_size) {
  UnwrapOptions options;
  options.resolution = texture_size;
  options.gutter = MethodConfig().atlas.gutter;  // as `texture paint` unwraps
  const texture::UnwrapStats s = texture::unwrap(impl_->mesh, options);
  return UnwrapStats{s.charts, s.utilization, s.seconds};
}

void Mesh::save(const std::string& path, const Image* texture) const {
  if (texture) {
    const texture::Image t = to_internal(*texture);
    save_mesh(path, impl_->mesh, &t);
  } else {
    save_mesh(path, impl_->mesh, nullptr);
  }
}

}  // namespace texture::api
