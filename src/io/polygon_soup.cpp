#include "io/polygon_soup.h"

#include <cmath>

#include "core/error.h"
#include "io/exact_weld.h"

namespace texture {
namespace {

// aiVector3D::Normalize: a zero vector is left as it is, otherwise scaled by 1 / length.
Eigen::Vector3f assimp_normalized(Eigen::Vector3f v) {
  const float length = std::sqrt(v.x() * v.x() + v.y() * v.y() + v.z() * v.z());
  if (length == 0.f) return v;
  const float inverse = 1.f / length;
  return {v.x() * inverse, v.y() * inverse, v.z() * inverse};
}

float assimp_dot(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return a.x() * b.x() + a.y() * b.y() + a.z() * b.z();
}

// Assimp's Triangulate for a quad: it has at most one concave corner; fan from it (else from corner
// 0). Reproduced so that both readers cut a quad along the same diagonal.
int quad_fan_start(const Eigen::Vector3f* p) {
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3f left = assimp_normalized(p[(i + 3) % 4] - p[i]);
    const Eigen::Vector3f diag = assimp_normalized(p[(i + 2) % 4] - p[i]);
    const Eigen::Vector3f right = assimp_normalized(p[(i + 1) % 4] - p[i]);
    const float angle = std::acos(assimp_dot(left, diag)) + std::acos(assimp_dot(right, diag));
    if (angle > 3.1415926538f) return i;
  }
  return 0;
}

}  // namespace

std::vector<Eigen::Vector3f> normals_from_sums(const std::vector<Eigen::Vector3f>& sums) {
  std::vector<Eigen::Vector3f> normals(sums.size());
  for (size_t i = 0; i < sums.size(); ++i) {
    const float len = sums[i].norm();
    normals[i] = len > 0.f ? Eigen::Vector3f(sums[i] / len) : Eigen::Vector3f(0.f, 1.f, 0.f);
  }
  return normals;
}

Mesh mesh_from_polygon_soup(const PolygonSoup& soup, const std::string& path) {
  Mesh mesh;
  const size_t corners = soup.corner_position.size();
  const size_t polygons = soup.polygon_start.size();
  const bool with_uvs = corners > 0 && soup.corner_uv[0] >= 0;
  const bool with_normals = corners > 0 && soup.corner_normal[0] >= 0;

  // Output ids in order of first use, as the assimp path numbers its per-corner vertices.
  std::vector<int> position_id(soup.positions.size(), -1), uv_id(soup.uvs.size(), -1);
  std::vector<int> corner_id(corners), corner_uv_id(with_uvs ? corners : 0);
  ExactWeld<3> weld_positions(soup.positions.size());
  ExactWeld<2> weld_uvs(with_uvs ? soup.uvs.size() : 0);
  std::vector<Eigen::Vector3f> normal_sums;
  mesh.positions.reserve(soup.positions.size());
  for (size_t c = 0; c < corners; ++c) {
    int& id = position_id[soup.corner_position[c]];
    if (id < 0) {
      const Eigen::Vector3f& p = soup.positions[soup.corner_position[c]];
      if (!p.allFinite()) fail_file(path, "vertex has a NaN or infinite coordinate");
      id = weld_positions.find_or_add(p, mesh.positions);
    }
    corner_id[c] = id;
    if (with_normals) {
      if (normal_sums.size() < mesh.positions.size())
        normal_sums.resize(mesh.positions.size(), Eigen::Vector3f::Zero());
      const Eigen::Vector3f& n = soup.normals[soup.corner_normal[c]];
      if (n.allFinite()) normal_sums[id] += n.normalized();
    }
    if (with_uvs) {
      int& uid = uv_id[soup.corner_uv[c]];
      if (uid < 0) {
        const Eigen::Vector2f& uv = soup.uvs[soup.corner_uv[c]];
        if (!uv.allFinite()) fail_file(path, "texture coordinate is NaN or infinite");
        uid = weld_uvs.find_or_add(uv, mesh.uvs);
      }
      corner_uv_id[c] = uid;
    }
  }

  size_t triangles = 0;
  for (size_t f = 0; f < polygons; ++f) {
    const size_t end = f + 1 < polygons ? soup.polygon_start[f + 1] : corners;
    triangles += end - soup.polygon_start[f] - 2;
  }
  mesh.faces.reserve(triangles);
  mesh.uv_faces.reserve(triangles);
  if (!soup.polygon_material.empty()) mesh.face_material.reserve(triangles);
  auto emit = [&](size_t a, size_t b, size_t c, size_t polygon) {
    mesh.faces.emplace_back(corner_id[a], corner_id[b], corner_id[c]);
    if (with_uvs) mesh.uv_faces.emplace_back(corner_uv_id[a], corner_uv_id[b], corner_uv_id[c]);
    if (!soup.polygon_material.empty()) mesh.face_material.push_back(soup.polygon_material[polygon]);
  };
  for (size_t f = 0; f < polygons; ++f) {
    const size_t s = soup.polygon_start[f];
    const size_t end = f + 1 < polygons ? soup.polygon_start[f + 1] : corners;
    if (end - s == 3) {
      emit(s, s + 1, s + 2, f);
      continue;
    }
    const Eigen::Vector3f p[4] = {soup.positions[soup.corner_position[s]], soup.positions[soup.corner_position[s + 1]],
                                  soup.positions[soup.corner_position[s + 2]],
                                  soup.positions[soup.corner_position[s + 3]]};
    const size_t k = static_cast<size_t>(quad_fan_start(p));
    emit(s + k, s + (k + 1) % 4, s + (k + 2) % 4, f);
    emit(s + k, s + (k + 2) % 4, s + (k + 3) % 4, f);
  }
  if (with_normals) {
    normal_sums.resize(mesh.positions.size(), Eigen::Vector3f::Zero());
    mesh.normals = normals_from_sums(normal_sums);
  }
  return mesh;
}

}  // namespace texture
