#include "io/ply_export.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/file_util.h"
#include "io/export_common.h"

namespace texture {
namespace {

template <typename T>
void put(std::vector<std::uint8_t>& out, T value) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));  // little-endian, as is every platform we build for
  out.insert(out.end(), b, b + sizeof(T));
}

std::uint8_t to_byte(float v) {
  if (!std::isfinite(v)) return 0;
  return static_cast<std::uint8_t>(std::lround(std::fmin(1.f, std::fmax(0.f, v)) * 255.f));
}

}  // namespace

void save_ply(const std::string& path, const Mesh& mesh) {
  check_exportable(path, mesh, nullptr);
  Mesh normals_of;
  const std::vector<Eigen::Vector3f>* normals = &mesh.normals;
  if (!mesh.has_normals()) {
    normals_of.positions = mesh.positions;
    normals_of.faces = mesh.faces;
    compute_vertex_normals(normals_of);
    normals = &normals_of.normals;
  }
  const bool colors = mesh.has_colors();
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by texture.cpp\n";
  header += "element vertex " + std::to_string(mesh.positions.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "element face " + std::to_string(mesh.faces.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  std::vector<std::uint8_t> out(header.begin(), header.end());
  out.reserve(out.size() + mesh.positions.size() * (24 + (colors ? 3 : 0)) + mesh.faces.size() * 13);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int c = 0; c < 3; ++c) put<float>(out, mesh.positions[v][c]);
    Eigen::Vector3f n = (*normals)[v];
    const float len = n.norm();
    n = std::isfinite(len) && len > 0.f ? Eigen::Vector3f(n / len) : Eigen::Vector3f(0.f, 1.f, 0.f);
    for (int c = 0; c < 3; ++c) put<float>(out, n[c]);
    if (colors)
      for (int c = 0; c < 3; ++c) put<std::uint8_t>(out, to_byte(mesh.colors[v][c]));
  }
  for (const auto& f : mesh.faces) {
    put<std::uint8_t>(out, 3);
    for (int k = 0; k < 3; ++k) put<std::int32_t>(out, f[k]);
  }
  write_file_atomically(path, out.data(), out.size());
}

}  // namespace texture
