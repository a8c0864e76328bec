#include "geometry/mesh.h"

#include <Eigen/Geometry>

#include "core/error.h"

namespace texture {

NormalizeTransform normalize_mesh(Mesh& mesh, float scale, float y_shift) {
  if (mesh.positions.empty()) fail("cannot normalise a mesh without vertices");
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : mesh.positions) mean += p.cast<double>();
  mean /= static_cast<double>(mesh.positions.size());
  double max_norm = 0.0;
  for (const auto& p : mesh.positions) max_norm = std::max(max_norm, (p.cast<double>() - mean).norm());
  if (!(max_norm > 0.0)) fail("cannot normalise a mesh whose vertices all coincide");
  NormalizeTransform t;
  t.center = mean.cast<float>();
  t.scale = static_cast<float>(scale / max_norm);
  t.offset = Eigen::Vector3f(0.f, y_shift, 0.f);
  apply_transform(mesh, t);
  return t;
}

void apply_transform(Mesh& mesh, const NormalizeTransform& t) {
  for (auto& p : mesh.positions) p = t.apply(p);
}

void invert_transform(Mesh& mesh, const NormalizeTransform& t) {
  for (auto& p : mesh.positions) p = t.invert(p);
}

void compute_vertex_normals(Mesh& mesh) {
  mesh.normals.assign(mesh.positions.size(), Eigen::Vector3f::Zero());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f n = (mesh.positions[f[1]] - mesh.positions[f[0]])
                                  .cross(mesh.positions[f[2]] - mesh.positions[f[0]]);
    for (int k = 0; k < 3; ++k) mesh.normals[f[k]] += n;  // |n| = 2 * area: area weighting
  }
  for (auto& n : mesh.normals) {
    const float len = n.norm();
    n = len > 0.f ? Eigen::Vector3f(n / len) : Eigen::Vector3f(0.f, 1.f, 0.f);
  }
}

void convert_z_up_to_y_up(Mesh& mesh) {
  for (auto& p : mesh.positions) p = Eigen::Vector3f(p.x(), p.z(), -p.y());
  for (auto& n : mesh.normals) n = Eigen::Vector3f(n.x(), n.z(), -n.y());
}

}  // namespace texture
