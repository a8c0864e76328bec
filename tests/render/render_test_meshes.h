// Procedural meshes with known geometry for the render tests (analytic silhouettes, depths
// and UVs), so expected values come from geometry, not from the renderer.
#pragma once

#include <cmath>
#include <functional>

#include <Eigen/Core>

#include "geometry/mesh.h"

namespace texture::test {

// A (nu x nv)-quad grid over corner + s * edge_u + t * edge_v, s, t in [0, 1], counter-clockwise
// seen from the side edge_u x edge_v points to. `jitter(i, j)` moves interior vertices within
// the plane (in (s, t) units); UVs are (s, t) unless `uv_of` maps the 3-D point.
inline Mesh make_grid(const Eigen::Vector3f& corner, const Eigen::Vector3f& edge_u, const Eigen::Vector3f& edge_v,
                      int nu, int nv, const std::function<Eigen::Vector2f(int, int)>& jitter = nullptr,
                      const std::function<Eigen::Vector2f(const Eigen::Vector3f&)>& uv_of = nullptr) {
  Mesh m;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      float s = static_cast<float>(i) / nu, t = static_cast<float>(j) / nv;
      if (jitter && i > 0 && i < nu && j > 0 && j < nv) {
        const Eigen::Vector2f d = jitter(i, j);
        s += d.x();
        t += d.y();
      }
      const Eigen::Vector3f p = corner + s * edge_u + t * edge_v;
      m.positions.push_back(p);
      m.uvs.push_back(uv_of ? uv_of(p) : Eigen::Vector2f(s, t));
    }
  auto id = [&](int i, int j) { return j * (nu + 1) + i; };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      // Alternate the diagonal so both diagonal directions are exercised.
      if ((i + j) % 2 == 0) {
        m.faces.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
        m.faces.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
      } else {
        m.faces.emplace_back(id(i, j), id(i + 1, j), id(i, j + 1));
        m.faces.emplace_back(id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
      }
    }
  m.uv_faces = m.faces;
  return m;
}

// A UV sphere (outward-facing, counter-clockwise from outside).
inline Mesh make_sphere(const Eigen::Vector3f& center, float radius, int segments, int rings) {
  Mesh m;
  const float pi = 3.14159265358979f;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= segments; ++s) {
      const float theta = pi * r / rings, phi = 2.f * pi * s / segments;
      m.positions.push_back(center + radius * Eigen::Vector3f(std::sin(theta) * std::sin(phi), std::cos(theta),
                                                              std::sin(theta) * std::cos(phi)));
      m.uvs.emplace_back(static_cast<float>(s) / segments, 1.f - static_cast<float>(r) / rings);
    }
  auto id = [&](int r, int s) { return r * (segments + 1) + s; };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      if (r > 0) m.faces.emplace_back(id(r, s), id(r + 1, s), id(r, s + 1));
      if (r + 1 < rings) m.faces.emplace_back(id(r, s + 1), id(r + 1, s), id(r + 1, s + 1));
    }
  m.uv_faces = m.faces;
  return m;
}

// An axis-aligned box, 12 outward-facing triangles, no UVs.
inline Mesh make_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k)
    m.positions.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.emplace_back(q[0], q[1], q[2]);
    m.faces.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

}  // namespace texture::test
