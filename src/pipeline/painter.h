// TEXTure's painting loop (METHOD.md s4): one view at a time, render -> trimap -> crop ->
// diffusion -> paste -> project back into the atlas. The diffusion half sits behind
// ViewGenerator so this file needs no libtorch and the loop reads like the method.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image.h"
#include "image/mask.h"
#include "paint/projection.h"
#include "paint/trimap.h"
#include "paint/vertex_colors.h"
#include "render/raster_frame.h"

namespace texture {

// Ablation modes of the paper's figure (A-D): what the sampling loop may use.
struct PaintMode {
  bool blend_keep = true;    // B: keep regions blended with the noised render
  bool inpainting = true;    // C: inpainting UNet on iterations 11..19 from the second view on
  bool checkerboard = true;  // D: checkerboard mask on refine regions
  bool naive = false;        // A: repaint the whole object every view
};
PaintMode parse_paint_mode(const std::string& name);  // naive | keep | inpaint | full

// What the diffusion half of one view receives, cropped to the object box.
struct ViewDiffusionInput {
  int view_index = 0;     // position in the schedule, 0-based
  std::string direction;  // direction word appended to the prompt ("front", ...)
  Image rgb_crop;         // 3 channels in [0, 1]
  Image depth_crop;       // 1 channel, normalised depth (0 background, object [0.5, 1])
  Mask update_crop;       // trimap update mask at crop resolution
  Mask checker_mask;      // image_size x image_size blend mask for the first iterations; empty = none
  bool use_inpainting = false;
  bool blend_keep = true;
};

class ViewGenerator {
 public:
  virtual ~ViewGenerator() = default;
  // The painted crop, image_size x image_size, 3 channels in [0, 1]. `on_step(i, n)` reports
  // sampling progress.
  virtual Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>& on_step) = 0;
  // Wall seconds so far by part of the generator (summary.json's "diffusion_parts"); empty
  // when the generator does not split its time.
  virtual std::map<std::string, double> seconds_by_part() const { return {}; }
  // One line per loaded model (the CLI prints it before the first view); "" when there is none.
  virtual std::string describe() const { return {}; }
};

// The state that survives between views (and in checkpoints).
struct PaintState {
  int next_view = 0;  // views [0, next_view) are painted
  Image texture;      // atlas, 3 channels; unpainted texels hold trimap.default_color. With
                      // ColorTarget::vertex one texel per vertex (paint/vertex_colors.h), meta too
  Image meta;         // meta-texture: 0 best z-normal so far, 1 edited mask, 2 edited
                      // and not yet refined (scribble editing; paint/edit_tally.h)
};

// Everything one painted view produced, for debug images and tests.
struct ViewResult {
  int view_index = 0;
  bool skipped = false;  // scribble editing: update area empty or below
                         // trimap.min_update_pixels
  std::string direction;
  Image render;  // the render the crop came from
  Image depth;   // normalised depth, 1 channel
  Trimap trimap;
  Image diffusion_input;     // the crop
  Image diffusion_output;    // image_size^2
  Image projection_weights;  // m_s
  ProjectionResult projection;
  Image texture_before;
};

struct PainterOptions {
  std::array<float, 3> background_color{0.f, 0.8f, 0.f};  // reference's use_background_color green
  Image background_image;                                 // if not empty: resized to the render size and used instead
  TrimapMode trimap_mode = TrimapMode::generation;
};

class Painter {
 public:
  // `mesh` must be normalised (geometry/mesh.h normalize_mesh) and, for the atlas, have UVs.
  Painter(const Mesh& mesh, const MethodConfig& config, PaintMode mode, ViewGenerator& generator,
          PainterOptions options = {});

  // Fresh state: sentinel atlas of atlas.texture_size, empty meta-texture. With an initial
  // texture (editing) the atlas starts from it; for scribble editing the initial texture is
  // the scribbled one and the reference texture the original, and meta channel 1 marks the
  // texels where the two differ (L1 > trimap.edit_change_l1), as TexturedMeshModel does.
  PaintState initial_state(const Image* initial_texture = nullptr, const Image* reference_texture = nullptr) const;

  // Paints view state.next_view and advances it.
  ViewResult paint_view(PaintState& state, const std::function<void(int, int)>& on_step = {});

  // After the last view: never-painted texels of the charts are filled from the painted surface
  // around them (paint/surface_fill.h; `filled` receives their mask), painted texels are padded
  // across chart borders by atlas.gutter texels, the rest gets the mean painted colour. Vertex
  // colours: unpainted vertices are filled over the mesh's edges (`filled`: one flag a vertex).
  Image finished_texture(const PaintState& state, std::vector<std::uint8_t>* filled = nullptr) const;
  // projection.target: the atlas, or the mesh's vertices (no UVs needed)
  ColorTarget color_target() const { return colors_; }

  int view_count() const { return static_cast<int>(config_.camera.views.size()); }
  const ViewSpec& view(int v) const { return config_.camera.views.at(v); }
  // Appends a view to the schedule (`--views auto`: pipeline/run_coverage.h).
  void add_view(const ViewSpec& view) { config_.camera.views.push_back(view); }
  // The rasterisation of the last painted view (coverage measurement reuses it).
  const RasterFrame& last_frame() const { return frame_; }
  const MethodConfig& config() const { return config_; }

 private:
  Image background_for(int size) const;
  // The state's colours (atlas or vertices) on a frame; `painted_only`: unpainted parts show the
  // sentinel colour (vertex colours: see render_vertex_colors).
  Image render_state(const RasterFrame& frame, const Image& colors, const Image* background, bool clamp,
                     bool painted_only = false) const;

  const Mesh& mesh_;
  MethodConfig config_;
  PaintMode mode_;
  ViewGenerator& generator_;
  PainterOptions options_;
  ColorTarget colors_;
  // config_.trimap, except that editing turns the sentinel test off (sentinel_l1 = 0): the
  // edited texture is complete, so a texel that merely looks like the sentinel colour is
  // neither generated, nor replaced by the mean, nor filled at the end.
  TrimapConfig trimap_;
  RasterFrame frame_;  // reused across views: saves allocating ~50 MB per 1200^2 view
};

// Texels that hold a painted colour (L1 distance to the sentinel >= trimap.sentinel_l1).
std::vector<std::uint8_t> painted_texels(const Image& texture, const TrimapConfig& config);

}  // namespace texture
