// Procedural meshes for the geometry tests (tests/geometry does not link the io layer).
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

#include "geometry/mesh.h"

namespace texture::test {

// Unit icosphere: an icosahedron whose triangles are split in four `subdivisions` times, every
// new vertex projected onto the sphere. 10 * 4^s + 2 vertices (s = 4: 2562).
inline Mesh icosphere(int subdivisions, float radius = 1.f, Eigen::Vector3f centre = Eigen::Vector3f::Zero()) {
  Mesh m;
  const float t = (1.f + std::sqrt(5.f)) / 2.f;
  const float raw[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                            {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& p : raw) m.positions.push_back(Eigen::Vector3f(p[0], p[1], p[2]).normalized());
  const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                            {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                            {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (const auto& f : faces) m.faces.emplace_back(f[0], f[1], f[2]);
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      m.positions.push_back((m.positions[a] + m.positions[b]).normalized());
      const int id = static_cast<int>(m.positions.size()) - 1;
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& f : m.faces) {
      const int a = mid(f[0], f[1]), b = mid(f[1], f[2]), c = mid(f[2], f[0]);
      next.emplace_back(f[0], a, c);
      next.emplace_back(f[1], b, a);
      next.emplace_back(f[2], c, b);
      next.emplace_back(a, b, c);
    }
    m.faces = std::move(next);
  }
  for (auto& p : m.positions) p = centre + radius * p;
  return m;
}

// Appends `b` to `a` as a separate component.
inline void append_mesh(Mesh& a, const Mesh& b) {
  const int base = static_cast<int>(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (const auto& f : b.faces) a.faces.emplace_back(f[0] + base, f[1] + base, f[2] + base);
}

// A small deterministic pseudo-random generator for jitter (splitmix64), so test meshes do not
// depend on the standard library's distributions.
struct TestRandom {
  std::uint64_t state;
  explicit TestRandom(std::uint64_t seed) : state(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

// An irregular open grid on [0, w] x [0, h] in the xz plane with a jittered height, jittered
// interior vertices and random diagonals: many obtuse triangles, boundary edges.
inline Mesh irregular_grid(int cells_x, int cells_z, std::uint64_t seed) {
  Mesh m;
  TestRandom rng(seed);
  for (int j = 0; j <= cells_z; ++j)
    for (int i = 0; i <= cells_x; ++i) {
      const bool interior = i > 0 && j > 0 && i < cells_x && j < cells_z;
      const float jx = interior ? static_cast<float>(rng.uniform(-0.35, 0.35)) : 0.f;
      const float jz = interior ? static_cast<float>(rng.uniform(-0.35, 0.35)) : 0.f;
      m.positions.emplace_back(i + jx, static_cast<float>(rng.uniform(-0.3, 0.3)), j + jz);
    }
  auto id = [&](int i, int j) { return j * (cells_x + 1) + i; };
  for (int j = 0; j < cells_z; ++j)
    for (int i = 0; i < cells_x; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (rng.next() & 1) {
        m.faces.emplace_back(a, b, c);
        m.faces.emplace_back(a, c, d);
      } else {
        m.faces.emplace_back(a, b, d);
        m.faces.emplace_back(b, c, d);
      }
    }
  return m;
}

// An axis-aligned box surface with extents (sx, sy, sz), each face split into n x n quads.
inline Mesh box(float sx, float sy, float sz, int n) {
  Mesh m;
  auto add_face = [&](Eigen::Vector3f origin, Eigen::Vector3f u, Eigen::Vector3f v) {
    const int base = static_cast<int>(m.positions.size());
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.positions.push_back(origin + u * (float(i) / n) + v * (float(j) / n));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = base + j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
        m.faces.emplace_back(a, b, c);
        m.faces.emplace_back(a, c, d);
      }
  };
  const Eigen::Vector3f o(-sx / 2, -sy / 2, -sz / 2), X(sx, 0, 0), Y(0, sy, 0), Z(0, 0, sz);
  add_face(o, Y, X);
  add_face(o + Z, X, Y);
  add_face(o, Z, Y);
  add_face(o + X, Y, Z);
  add_face(o, X, Z);
  add_face(o + Y, Z, X);
  return m;  // corners are duplicated per side (a "triangle soup" of six grids), as many files are
}

// A latitude-longitude sphere (radius 1, then normalised as the pipeline does) with its
// natural UVs: u = longitude, v = latitude; the seam column has its own UV vertices.
inline Mesh uv_sphere(int rings = 24, int segments = 48) {
  Mesh m;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const float theta = static_cast<float>(M_PI) * r / rings, phi = 2.f * static_cast<float>(M_PI) * s / segments;
      m.positions.emplace_back(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    }
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= segments; ++s)
      m.uvs.emplace_back(static_cast<float>(s) / segments, 1.f - static_cast<float>(r) / rings);
  auto p = [&](int r, int s) { return r * segments + (s % segments); };
  auto t = [&](int r, int s) { return r * (segments + 1) + s; };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      // Counter-clockwise seen from outside.
      if (r > 0) {
        m.faces.emplace_back(p(r, s), p(r, s + 1), p(r + 1, s));
        m.uv_faces.emplace_back(t(r, s), t(r, s + 1), t(r + 1, s));
      }
      if (r < rings - 1) {
        m.faces.emplace_back(p(r, s + 1), p(r + 1, s + 1), p(r + 1, s));
        m.uv_faces.emplace_back(t(r, s + 1), t(r + 1, s + 1), t(r + 1, s));
      }
    }
  return m;
}

// Size of the axis-aligned bounding box of the positions.
inline Eigen::Vector3d extents(const Mesh& m) {
  Eigen::Vector3f lo = m.positions[0], hi = m.positions[0];
  for (const auto& p : m.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).cast<double>();
}

}  // namespace texture::test
