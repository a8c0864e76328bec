// One whole painting (or editing) run: prepare the mesh, paint every view with checkpoints,
// resume, write the outputs. `texture paint`, `texture edit` and `texture demo` call this.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "io/mesh_io.h"
#include "pipeline/painter.h"

namespace texture {

// Loads a mesh for painting: unwraps it when it has no UVs (or when asked), normalises it
// (METHOD.md s2) and returns the transform so exports can go back to the original frame.
struct PreparedMesh {
  Mesh mesh;  // normalised, with UVs
  NormalizeTransform transform;
  bool unwrapped = false;
};
enum class UvPolicy {
  keep_or_unwrap,  // the mesh's own UVs, else a new atlas
  unwrap,          // always a new atlas
  require,         // the mesh must have UVs (editing: the texture belongs to them)
  none,            // no atlas: vertex colours (`--colors vertex`); the mesh's UVs are kept if it has them
};
// What painting with `config` needs of the mesh's UVs: none for vertex colours, else the mesh's
// own (or a new atlas when it has none, or when `unwrap`).
UvPolicy paint_uv_policy(const MethodConfig& config, bool unwrap);
PreparedMesh prepare_mesh(const std::string& path, const MeshLoadOptions& load, const MethodConfig& config,
                          UvPolicy uvs = UvPolicy::keep_or_unwrap);

struct PaintJob {
  std::filesystem::path run_dir;
  bool resume = false;
  int stop_after_views = -1;  // stop (as if interrupted) once this many views are painted
  PaintMode mode;
  PainterOptions painter;
  const Image* initial_texture = nullptr;    // editing
  const Image* reference_texture = nullptr;  // scribble editing: the original texture
  int turntable_frames = 8;
  int turntable_size = 512;
  bool save_view_images = true;
  bool quiet = false;
  bool progress_json = false;  // --progress json: JSON lines on stderr (core/json_progress.h) instead of the bar
  // For library callers (<texture/texture.h>): told of every sampling step, (view, views, step,
  // steps) with view 0-based; asked before each view whether to stop, which leaves the run
  // resumable as Ctrl-C does.
  std::function<void(int, int, int, int)> on_step;
  std::function<bool()> should_stop;
};

struct PaintOutcome {
  bool complete = false;
  int views_painted = 0;  // by this call
  double seconds = 0;
  // "diffusion" (the generator), "projection", "other" (render, trimap, crops, images, checkpoints, exports)
  std::map<std::string, double> seconds_by_stage;
};

PaintOutcome run_paint_job(const PreparedMesh& prepared, const MethodConfig& config, const PaintJob& job,
                           ViewGenerator& generator);

// Turntable frames on white at polar 60, radius 1.5 (the reference's evaluation views).
// `texture` is the atlas, or with ColorTarget::vertex the vertex colours (paint/vertex_colors.h).
std::vector<Image> render_turntable(const Mesh& mesh, const Image& texture, const MethodConfig& config, int frames,
                                    int size, ColorTarget colors = ColorTarget::atlas);

}  // namespace texture
