// Painting onto the mesh's vertices instead of an atlas (`--colors vertex`, issue 28; the paper:
// "projects it back to the mesh vertices or atlas"). A pixel of a view shows its face's three
// vertex colours mixed by its barycentric weights, so -- as with the atlas's bilinear taps -- the
// render is linear in the unknowns and the projection is the same weighted least-squares fit
// (paint/projection.h). No UVs are needed: the natural output for dense scans.
//
// The colours live in an Image so that the painting state, its checkpoints and its image tools
// stay those of the atlas: vertex i is texel i in row-major order of a near-square image (the
// rest of the image is never read). The meta-texture (best z-normal so far, edit marks) is an
// image of the same layout.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image.h"
#include "render/raster_frame.h"
#include "render/texture_sampling.h"

namespace texture {

// What painting writes into: the atlas (the paper's default) or the vertices.
enum class ColorTarget { atlas, vertex };
ColorTarget parse_color_target(const std::string& name);  // "atlas" | "vertex"
// Error unless projection.solver can fit projection.target: the reference's Adam fits an atlas.
void require_solver_for_target(const ProjectionConfig& config);
const char* color_target_name(ColorTarget target);

// An image with one texel per vertex, every texel `fill`: width ceil(sqrt(n)), enough rows.
Image vertex_color_image(std::size_t vertices, int channels, const std::array<float, 3>& fill);
// The mesh's own per-vertex colours (Mesh::colors) in that layout.
Image vertex_color_image(const Mesh& mesh);
// Error unless `colors` has room for the mesh's vertices (a checkpoint of another mesh).
void require_vertex_image(const Image& colors, const Mesh& mesh, const char* what);

// render_vertex_colors (render/texture_sampling.h) draws them on a frame.

// Vertices no view painted (`painted` 0) take the harmonic interpolation of the painted ones
// around them over the mesh's edges (each the mean of its neighbours, painted ones fixed), so a
// hole continues its border's colours. Solved coarse to fine over clusters of vertices (a grid
// over their positions, 2x coarser per level), the sweeps on all cores. Returns one flag per
// vertex, 1 where the fill wrote a colour; vertices with no path to a painted one keep theirs.
std::vector<std::uint8_t> fill_vertices_from_surface(const Mesh& mesh, Image& colors,
                                                     const std::vector<std::uint8_t>& painted);

// The colours as the mesh's per-vertex RGB (for the exports).
std::vector<Eigen::Vector3f> vertex_colors_of(const Image& colors, std::size_t vertices);

}  // namespace texture
