// Procedural meshes for the coverage tests (issue 18): a cube with known
// visible faces, and a box with a deep narrow pit in its bottom face that the
// fixed 10-view schedule cannot see into. Each quad gets its own cell of a UV
// grid, so the meshes can also be painted.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <vector>

#include "geometry/mesh.h"

namespace texture::test {

using Quad = std::array<Eigen::Vector3f, 4>;  // corners in order around the quad

// Quads as a mesh: 2 triangles each (split into n x n sub-quads), UVs in a grid
// of cells.
inline Mesh mesh_from_quads(const std::vector<Quad> &quads, int n = 4) {
  Mesh m;
  const int grid = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(quads.size()))));
  const float cell = 1.f / grid, margin = 0.1f * cell;
  for (std::size_t q = 0; q < quads.size(); ++q) {
    const Quad &c = quads[q];
    const float u0 = (q % grid) * cell + margin, v0 = (q / grid) * cell + margin, span = cell - 2 * margin;
    const int base = static_cast<int>(m.positions.size());
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const float s = static_cast<float>(i) / n, t = static_cast<float>(j) / n;
        m.positions.push_back((1 - s) * (1 - t) * c[0] + s * (1 - t) * c[1] + s * t * c[2] + (1 - s) * t * c[3]);
        m.uvs.emplace_back(u0 + s * span, v0 + t * span);
      }
    auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        m.faces.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
        m.faces.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
      }
  }
  m.uv_faces = m.faces;
  return m;
}

// The six faces of the axis-aligned box [lo, hi], in the order -x, +x, -y, +y,
// -z, +z.
inline std::vector<Quad> box_quads(const Eigen::Vector3f &lo, const Eigen::Vector3f &hi) {
  auto p = [&](int x, int y, int z) {
    return Eigen::Vector3f(x ? hi.x() : lo.x(), y ? hi.y() : lo.y(), z ? hi.z() : lo.z());
  };
  return {Quad{p(0, 0, 0), p(0, 0, 1), p(0, 1, 1), p(0, 1, 0)}, Quad{p(1, 0, 0), p(1, 1, 0), p(1, 1, 1), p(1, 0, 1)},
          Quad{p(0, 0, 0), p(1, 0, 0), p(1, 0, 1), p(0, 0, 1)}, Quad{p(0, 1, 0), p(0, 1, 1), p(1, 1, 1), p(1, 1, 0)},
          Quad{p(0, 0, 0), p(0, 1, 0), p(1, 1, 0), p(1, 0, 0)}, Quad{p(0, 0, 1), p(1, 0, 1), p(1, 1, 1), p(0, 1, 1)}};
}

inline Mesh cube_mesh(const Eigen::Vector3f &center, float half) {
  return mesh_from_quads(box_quads(center - Eigen::Vector3f::Constant(half), center + Eigen::Vector3f::Constant(half)));
}

// A box of half-size `half` around `center` whose bottom face (-y) has a square
// pit of half-width `pit_half` reaching `pit_depth` up into the box, closed at
// its top (the pit's ceiling): visible only from (nearly) straight below.
inline Mesh pit_box_mesh(const Eigen::Vector3f &center, float half, float pit_half, float pit_depth) {
  const Eigen::Vector3f lo = center - Eigen::Vector3f::Constant(half), hi = center + Eigen::Vector3f::Constant(half);
  std::vector<Quad> quads = box_quads(lo, hi);
  quads.erase(quads.begin() + 2);  // the bottom face, replaced by a frame around the pit
  const float y = lo.y(), x0 = center.x() - pit_half, x1 = center.x() + pit_half;
  const float z0 = center.z() - pit_half, z1 = center.z() + pit_half, top = y + pit_depth;
  auto at = [&](float x, float yy, float z) { return Eigen::Vector3f(x, yy, z); };
  quads.push_back(Quad{at(lo.x(), y, lo.z()), at(x0, y, lo.z()), at(x0, y, hi.z()), at(lo.x(), y, hi.z())});
  quads.push_back(Quad{at(x1, y, lo.z()), at(hi.x(), y, lo.z()), at(hi.x(), y, hi.z()), at(x1, y, hi.z())});
  quads.push_back(Quad{at(x0, y, lo.z()), at(x1, y, lo.z()), at(x1, y, z0), at(x0, y, z0)});
  quads.push_back(Quad{at(x0, y, z1), at(x1, y, z1), at(x1, y, hi.z()), at(x0, y, hi.z())});
  // Walls and ceiling of the pit.
  quads.push_back(Quad{at(x0, y, z0), at(x0, top, z0), at(x0, top, z1), at(x0, y, z1)});
  quads.push_back(Quad{at(x1, y, z0), at(x1, y, z1), at(x1, top, z1), at(x1, top, z0)});
  quads.push_back(Quad{at(x0, y, z0), at(x1, y, z0), at(x1, top, z0), at(x0, top, z0)});
  quads.push_back(Quad{at(x0, y, z1), at(x0, top, z1), at(x1, top, z1), at(x1, y, z1)});
  quads.push_back(Quad{at(x0, top, z0), at(x1, top, z0), at(x1, top, z1), at(x0, top, z1)});
  return mesh_from_quads(quads);
}

// The pit the coverage tests use: a 0.16 x 0.16 opening, 0.35 deep, in a 0.6 box around the
// cameras' look-at point. The fixed schedule's lowest view (polar 150) looks 30 degrees off the
// pit's axis, too steep to see its ceiling (which needs < atan(0.16 / 0.35) = 24.6 degrees).
inline Mesh pit_test_mesh() { return pit_box_mesh(Eigen::Vector3f(0.f, 0.25f, 0.f), 0.3f, 0.08f, 0.35f); }

}  // namespace texture::test
