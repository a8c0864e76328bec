// The triangle mesh every layer shares. Positions and faces are always present; UVs use their
// own index buffer (seams split UV vertices but not positions), as OBJ and xatlas do.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "image/image.h"

namespace texture {

struct Material {
  std::string name;
  std::array<float, 3> diffuse{0.8f, 0.8f, 0.8f};
  std::string diffuse_texture_path;  // as referenced by the file (resolved to an absolute path)
  Image diffuse_texture;             // loaded pixels, empty when there is none
};

struct Mesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3i> faces;     // indices into positions, counter-clockwise
  std::vector<Eigen::Vector2f> uvs;       // optional, OBJ convention (v up, origin bottom-left)
  std::vector<Eigen::Vector3i> uv_faces;  // same size as faces when uvs are present
  std::vector<Eigen::Vector3f> normals;   // optional per-position normals
  std::vector<Eigen::Vector3f> colors;    // optional per-position RGB in [0, 1] (`--colors vertex`)
  std::vector<int> face_material;         // optional, indices into materials
  std::vector<Material> materials;

  bool has_uvs() const { return !uvs.empty() && uv_faces.size() == faces.size(); }
  bool has_normals() const { return !normals.empty() && normals.size() == positions.size(); }
  bool has_colors() const { return !colors.empty() && colors.size() == positions.size(); }
  bool has_texture() const {
    for (const auto& m : materials)
      if (!m.diffuse_texture.empty()) return true;
    return false;
  }
};

// Similarity transform x' = scale * (x - center) + offset, so that exports can map a
// normalised mesh back to the frame it was read in.
struct NormalizeTransform {
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  float scale = 1.f;
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();

  Eigen::Vector3f apply(const Eigen::Vector3f& p) const { return scale * (p - center) + offset; }
  Eigen::Vector3f invert(const Eigen::Vector3f& p) const { return (p - offset) / scale + center; }
};

// METHOD.md section 2: subtract the vertex mean, divide by the largest vertex norm, multiply
// by `scale` (0.6), add `y_shift` (0.25) to y. Returns the transform it applied.
NormalizeTransform normalize_mesh(Mesh& mesh, float scale, float y_shift);
void apply_transform(Mesh& mesh, const NormalizeTransform& t);
void invert_transform(Mesh& mesh, const NormalizeTransform& t);

// Per-vertex area-weighted normals (replaces mesh.normals).
void compute_vertex_normals(Mesh& mesh);

// Z-up assets: rotate so that +Z becomes +Y (x, y, z) -> (x, z, -y).
void convert_z_up_to_y_up(Mesh& mesh);

}  // namespace texture
