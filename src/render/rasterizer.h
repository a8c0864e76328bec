// The CPU rasteriser: one RasterFrame per view (face id, perspective-correct barycentrics, UV,
// view depth, the reference's normalised depth, camera-space face normal z, mask).
// Why hand-written: the reference uses kaolin's CUDA rasteriser; no packaged CPU library
// (Embree would give ray hits, but not the fill rule, and is not in the dependency set)
// produces these buffers. The method is the standard one: vertices projected once, triangles
// clipped against the near plane (and a wide guard band, to keep fixed-point coordinates in
// range), 8-bit sub-pixel fixed-point edge functions with the top-left fill rule (shared edges
// are covered exactly once), a 1/z z-buffer, row bands processed on std::threads.
#pragma once

#include "geometry/mesh.h"
#include "render/camera.h"
#include "render/raster_frame.h"

namespace texture {

struct RasterOptions {
  // The reference (kaolin) does not cull back faces: the nearest surface wins whichever way it
  // faces (its normal z is then negative). Culling is available for other uses.
  bool cull_back_faces = false;
  int threads = 0;  // 0 = std::thread::hardware_concurrency()
};

// Renders `mesh` as seen by `camera` (camera.width x camera.height pixels). Faces whose
// indices are out of range, non-finite vertices or a camera with a non-positive size are an
// Error. When the mesh has no UVs, frame.uv is left EMPTY (render_color then refuses). A mesh
// entirely out of frame gives an all-background frame; callers that need the object use
// require_object_in_frame.
RasterFrame rasterize(const Mesh& mesh, const Camera& camera);
RasterFrame rasterize(const Mesh& mesh, const Camera& camera, const RasterOptions& options);
// The same into an existing frame, reusing its buffers when the size matches: a painting loop
// that keeps one frame across views saves the allocation and first touch of ~50 MB per view.
// On an Error the frame's contents are unspecified.
void rasterize_into(const Mesh& mesh, const Camera& camera, RasterFrame& frame, const RasterOptions& options = {});

// Number of object pixels.
std::size_t object_pixel_count(const RasterFrame& frame);
// Throws Error("WHAT: the mesh is out of frame (no object pixel)") for an empty mask.
void require_object_in_frame(const RasterFrame& frame, const std::string& what);

}  // namespace texture
