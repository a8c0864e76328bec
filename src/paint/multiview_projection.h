// Projection of real images onto the atlas (`texture project`, and the round-trip test of the
// projection): every view is rasterised, its trimap taken against the atlas painted so far
// (so each surface part is taken from the first view that sees it, and replaced only by a
// view that sees it clearly better, as in painting), and its image projected back with
// project_back. After the last view the atlas is filled and padded (render/texture_padding.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {

struct ViewImage {
  ViewSpec view;
  Image image;       // 3 channels, render_size x render_size
  std::string name;  // for error messages (the file name)
};

struct ViewProjectionStats {
  ViewSpec view;
  std::size_t object_pixels = 0;
  std::size_t weighted_pixels = 0;  // pixels with m_s > 0
  double loss_rgb = 0, loss_meta = 0;
  int iterations = 0;
  double seconds = 0;  // projection only
};

struct MultiviewProjection {
  // With projection.target "vertex" the colours of the vertices instead (paint/vertex_colors.h
  // layout; `painted` and `filled` one flag per vertex, no padding).
  Image atlas;                        // 3 channels, filled and padded
  Image meta;                         // 3 channels: channel 0 = best z-normal per texel
  std::vector<std::uint8_t> painted;  // texels some view's loss constrained (before filling)
  std::vector<std::uint8_t> filled;   // texels the surface fill coloured (paint/surface_fill.h)
  std::vector<ViewProjectionStats> views;
};

// `mesh`: normalised (METHOD.md s2), with UVs unless projecting onto the vertices. Texture size and solver come from
// cfg.atlas.texture_size and cfg.projection.solver; the render size from the images (all
// must be square, of one size). Errors: no views, a mesh without UVs, an image of another
// size or not RGB, a view with the mesh out of frame.
MultiviewProjection project_views(const Mesh& mesh, const std::vector<ViewImage>& views, const MethodConfig& cfg);

}  // namespace texture
