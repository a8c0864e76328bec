// Texture lookups, exactly as the reference renders a textured mesh: kaolin's texture_mapping
// clamps uv to [0, 1], maps it to the grid (2u - 1, -(2v - 1)) (OBJ's v points up, image rows
// go down) and calls torch grid_sample(mode='bilinear', align_corners=False,
// padding_mode='border'). In texel coordinates that is x = u W - 0.5, y = (1 - v) H - 0.5,
// clamped to [0, W - 1] x [0, H - 1], then bilinear between the four neighbours.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "image/image.h"
#include "render/raster_frame.h"

namespace texture {

// out[c] for every channel of `texture` (out must hold texture.channels floats). A non-finite
// u or v is read as 0 (no out-of-range access is possible).
void sample_texture(const Image& texture, float u, float v, float* out);

// The colour render: first three channels of the texture at each object pixel, `background`
// elsewhere. Error when the frame has no UVs or the texture has fewer than 3 channels.
Image render_color(const RasterFrame& frame, const Image& texture, const float background[3]);

// The same lookup for a meta texture (z-normal cache, edit mask): all channels, 0 on the
// background, not clamped.
Image render_texture_values(const RasterFrame& frame, const Image& texture);

// A geometric channel of the frame as a one-channel image (`texture render --what`): depth the
// reference's normalised depth (0 background, object in [0.5, 1], 1 nearest), normal the
// camera-space normal's z clamped to [0, 1] (0 background), mask 1 on the object.
enum class FrameChannel { depth, normal, mask };
Image frame_channel_image(const RasterFrame& frame, FrameChannel channel);

// Vertex colours on a fixed frame (`--colors vertex`; `colors` holds vertex i at texel i, as
// paint/vertex_colors.h lays them out): each object pixel mixes its face's corner
// values by the barycentric weights; `background` (same size; nullptr = black) elsewhere;
// clamped to [0, 1] when `clamp`. With `unpainted` (one flag per vertex), a pixel whose
// barycentric weight on painted corners is below one half shows `unpainted_color`, and the
// others mix only their painted corners -- so the trimap sees a face's unpainted part as
// unpainted instead of a blend with the sentinel colour.
Image render_vertex_colors(const RasterFrame& frame, const Mesh& mesh, const Image& colors, const Image* background,
                           bool clamp, const std::vector<std::uint8_t>* painted = nullptr,
                           const std::array<float, 3>& unpainted_color = {0.f, 0.f, 0.f});

// Throws Error("WHAT: ...") unless the texture is square with a power-of-two side (what the
// atlas, its mip-maps and the reference's texture_resolution expect).
void require_square_power_of_two(const Image& texture, const std::string& what);

}  // namespace texture
