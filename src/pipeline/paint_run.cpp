#include "pipeline/paint_run.h"

#include <algorithm>
#include <cstdio>
#include <optional>

#include "atlas/unwrap.h"
#include "core/error.h"
#include "core/file_util.h"
#include "core/interrupt.h"
#include "core/json_progress.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "image/image_io.h"
#include "io/glb_export.h"
#include "io/obj_export.h"
#include "io/ply_export.h"
#include "paint/vertex_colors.h"
#include "paint/surface_fill.h"
#include "pipeline/run_coverage.h"
#include "pipeline/run_dir.h"
#include "pipeline/run_record.h"
#include "pipeline/visuals.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "render/texture_sampling.h"

namespace fs = std::filesystem;

namespace texture {
namespace {

void write_outputs(const PreparedMesh& prepared, const MethodConfig& config, const Image& texture,
                   const PaintJob& job) {
  const ColorTarget target = parse_color_target(config.projection.target);
  Mesh original = prepared.mesh;  // exports go back to the frame the mesh was read in
  invert_transform(original, prepared.transform);
  compute_vertex_normals(original);
  if (target == ColorTarget::vertex) {
    // mesh.ply and mesh.glb carry the colours per vertex (PLY red / green / blue, glTF COLOR_0).
    original.colors = vertex_colors_of(texture, original.positions.size());
    original.materials.clear();
    original.face_material.clear();
    save_ply((job.run_dir / "mesh.ply").string(), original);
    save_glb((job.run_dir / "mesh.glb").string(), original, nullptr);
  } else {
    original.colors.clear();  // an input's vertex colours would tint the painted texture in viewers
    save_png((job.run_dir / "texture.png").string(), texture);
    save_obj((job.run_dir / "mesh.obj").string(), original, &texture);
    save_glb((job.run_dir / "mesh.glb").string(), original, &texture);
  }
  if (job.turntable_frames > 0) {
    const auto frames =
        render_turntable(prepared.mesh, texture, config, job.turntable_frames, job.turntable_size, target);
    fs::create_directories(job.run_dir / "turntable");
    for (size_t i = 0; i < frames.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%02zu.png", i);
      save_png((job.run_dir / "turntable" / name).string(), frames[i]);
    }
    save_png((job.run_dir / "turntable.png").string(), horizontal_strip(frames));
  }
}

// Times the generator's calls, so that "diffusion" is the generator alone and the painter's
// render, trimap and crops land in "other".
class TimedGenerator : public ViewGenerator {
 public:
  explicit TimedGenerator(ViewGenerator& inner) : inner_(inner) {}
  Image generate(const ViewDiffusionInput& input, const std::function<void(int, int)>& on_step) override {
    const auto t0 = SteadyClock::now();
    Image out = inner_.generate(input, on_step);
    seconds += seconds_since(t0);
    return out;
  }
  std::map<std::string, double> seconds_by_part() const override { return inner_.seconds_by_part(); }
  double seconds = 0;

 private:
  ViewGenerator& inner_;
};

// --progress json after a view: the latest view image (its diffusion output; the render when
// the view was skipped) and the atlas after it, when view images are written.
nlohmann::json view_event(const PaintJob& job, const ViewResult& result, int views, bool atlas) {
  nlohmann::json event = {{"view", result.view_index + 1}, {"views", views}, {"skipped", result.skipped}};
  const fs::path dir = view_image_dir(job.run_dir, result.view_index);
  event["image"] = job.save_view_images
                       ? nlohmann::json((dir / (result.skipped ? "render.png" : "output.png")).string())
                       : nlohmann::json(nullptr);
  event["atlas"] = job.save_view_images && !result.skipped && atlas ? nlohmann::json((dir / "atlas.png").string())
                                                                    : nlohmann::json(nullptr);
  return event;
}

}  // namespace

UvPolicy paint_uv_policy(const MethodConfig& config, bool unwrap) {
  if (parse_color_target(config.projection.target) == ColorTarget::vertex) return UvPolicy::none;
  return unwrap ? UvPolicy::unwrap : UvPolicy::keep_or_unwrap;
}

PreparedMesh prepare_mesh(const std::string& path, const MeshLoadOptions& load, const MethodConfig& config,
                          UvPolicy uvs) {
  PreparedMesh p;
  p.mesh = load_mesh(path, load);
  if (uvs == UvPolicy::require && !p.mesh.has_uvs())
    fail_file(path, "has no UVs, so no texture atlas can belong to it (export the mesh with its UVs)");
  if (uvs != UvPolicy::none && (!p.mesh.has_uvs() || uvs == UvPolicy::unwrap)) {
    UnwrapOptions options;
    options.resolution = config.atlas.texture_size;
    options.gutter = config.atlas.gutter;
    unwrap(p.mesh, options);
    p.unwrapped = true;
  }
  p.transform = normalize_mesh(p.mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
  return p;
}

std::vector<Image> render_turntable(const Mesh& mesh, const Image& texture, const MethodConfig& config, int frames,
                                    int size, ColorTarget colors) {
  std::vector<Image> out;
  const float white[3] = {1.f, 1.f, 1.f};
  const Image white_background(size, size, 3, 1.f);
  for (int i = 0; i < frames; ++i) {
    const ViewSpec view{360.f * static_cast<float>(i) / static_cast<float>(frames), 60.f, 1.5f};
    const RasterFrame frame = rasterize(mesh, orbit_camera(view, config.camera, size));
    out.push_back(colors == ColorTarget::vertex ? render_vertex_colors(frame, mesh, texture, &white_background, true)
                                                : render_color(frame, texture, white));
  }
  return out;
}

PaintOutcome run_paint_job(const PreparedMesh& prepared, const MethodConfig& config, const PaintJob& job,
                           ViewGenerator& generator) {
  const auto start = SteadyClock::now();
  PaintOutcome outcome;
  TimedGenerator timed(generator);
  Painter painter(prepared.mesh, config, job.mode, timed, job.painter);
  const std::uint64_t fingerprint = mesh_fingerprint(prepared.mesh);

  PaintState state;
  if (job.resume) {
    auto checkpoint = load_checkpoint(job.run_dir);
    if (!checkpoint) fail_file(job.run_dir.string(), "no checkpoint to resume from");
    if (checkpoint->mesh_fingerprint != fingerprint)
      fail_file(job.run_dir.string(), "the checkpoint belongs to another mesh (or other UVs)");
    if (checkpoint->seed != config.guide.seed) fail_file(job.run_dir.string(), "the checkpoint has another seed");
    const Image expected = painter.initial_state().texture;  // the atlas's or the vertex colours' layout
    if (checkpoint->state.texture.width != expected.width || checkpoint->state.texture.height != expected.height)
      fail_file(job.run_dir.string(), painter.color_target() == ColorTarget::vertex
                                          ? "the checkpoint holds no vertex colours of this mesh (another --colors?)"
                                          : "the checkpoint has another texture size (or holds vertex colours)");
    state = std::move(checkpoint->state);
  } else {
    if (fs::exists(checkpoint_path(job.run_dir)))
      fail_file(job.run_dir.string(), "already holds a run (use --resume to continue it, or another folder)");
    fs::create_directories(job.run_dir);
    state = painter.initial_state(job.initial_texture, job.reference_texture);
  }
  write_text_atomically(job.run_dir / "config.json", method_config_to_string(config) + "\n");

  // Coverage of the views (RUN/coverage.json); with --views auto it adds views after the schedule.
  RunCoverage coverage(prepared.mesh, config, state, job.reference_texture != nullptr, painter);
  const int planned = static_cast<int>(config.camera.views.size()) +
                      (coverage.planner().auto_views() ? config.coverage.max_extra_views : 0);
  const int steps = config.guide.num_inference_steps + 1;
  const long total_steps = static_cast<long>(std::max(planned, painter.view_count())) * steps;
  Progress progress("paint", total_steps, job.quiet || job.progress_json);
  std::optional<JsonProgress> json;
  if (job.progress_json) {
    json.emplace(total_steps, static_cast<long>(state.next_view) * steps);
    json->emit("start", static_cast<long>(state.next_view) * steps,
               {{"run", job.run_dir.string()},
                {"views_done", state.next_view},
                {"views", painter.view_count()},
                {"steps", steps}});
  }
  double projection_s = 0;
  auto stages = [&] {
    const double total = seconds_since(start);
    return std::map<std::string, double>{
        {"diffusion", timed.seconds}, {"projection", projection_s}, {"other", total - timed.seconds - projection_s}};
  };
  RunRecorder recorder(job.run_dir, prepared.mesh, state.next_view, job.quiet,  // summary.json, report.html
                       job.painter.trimap_mode == TrimapMode::generation ? "paint" : "edit");
  while (coverage.has_next(state, painter)) {
    const int views = painter.view_count();
    if (interrupt_requested() || (job.should_stop && job.should_stop())) break;
    if (job.stop_after_views >= 0 && state.next_view >= job.stop_after_views) break;
    const int v = state.next_view;
    auto on_step = [&](int i, int n) {
      if (job.on_step) job.on_step(v, views, i, n);
      if (json)
        json->emit("step", static_cast<long>(v) * steps + i,
                   {{"view", v + 1}, {"views", views}, {"step", i}, {"steps", n}});
      progress.update(static_cast<long>(v) * steps + i, "view " + std::to_string(v + 1) + "/" + std::to_string(views) +
                                                            " step " + std::to_string(i) + "/" + std::to_string(n));
    };
    const auto view_start = SteadyClock::now();
    const double diffusion_before = timed.seconds;
    ViewResult result = painter.paint_view(state, on_step);
    projection_s += result.projection.seconds;
    if (job.save_view_images)
      save_view_images(job.run_dir, result, painter.color_target() == ColorTarget::atlas ? state.texture : Image{});
    coverage.record(painter, result.view_index);
    save_checkpoint(job.run_dir, Checkpoint{state, config.guide.seed, fingerprint});
    coverage.write(job.run_dir);
    recorder.view_done(v, seconds_since(view_start), timed.seconds - diffusion_before, result.projection.seconds,
                       result.projection.loss.fit_psnr_db, result.skipped);
    if (painter.color_target() == ColorTarget::vertex) recorder.show_vertex_colors(state.texture);
    recorder.write(false, seconds_since(start), stages(), timed.seconds_by_part(),
                   painter.color_target() == ColorTarget::atlas ? &state.texture : nullptr);
    ++outcome.views_painted;
    if (json)
      json->emit("view", static_cast<long>(state.next_view) * steps,
                 view_event(job, result, views, painter.color_target() == ColorTarget::atlas));
    progress.update(static_cast<long>(state.next_view) * steps,
                    "view " + std::to_string(state.next_view) + "/" + std::to_string(views) +
                        (result.skipped ? " (skipped: nothing to edit)" : ""));
  }
  outcome.complete = state.next_view >= painter.view_count();
  coverage.write(job.run_dir);
  if (outcome.complete) {
    std::vector<std::uint8_t> filled;
    const Image texture = painter.finished_texture(state, &filled);
    const bool vertex = painter.color_target() == ColorTarget::vertex;
    if (vertex) {
      // RUN/filled.ply: the vertices no view painted (white), coloured from the surface around them.
      Mesh marks = prepared.mesh;
      invert_transform(marks, prepared.transform);
      marks.colors.assign(marks.positions.size(), Eigen::Vector3f::Zero());
      for (std::size_t i = 0; i < marks.positions.size() && i < filled.size(); ++i)
        if (filled[i]) marks.colors[i] = Eigen::Vector3f::Ones();
      save_ply((job.run_dir / "filled.ply").string(), marks);
    } else {
      // RUN/filled.png: the texels no view painted, coloured from the surface around them.
      save_png((job.run_dir / "filled.png").string(), fill_mask_image(filled, texture.width, texture.height));
    }
    write_outputs(prepared, config, texture, job);
    if (vertex) recorder.show_vertex_colors(texture);  // filled
    progress.finish();
    if (json)
      json->emit("done", total_steps,
                 vertex ? nlohmann::json{{"texture", nullptr}, {"mesh", (job.run_dir / "mesh.ply").string()}}
                        : nlohmann::json{{"texture", (job.run_dir / "texture.png").string()},
                                         {"mesh", (job.run_dir / "mesh.obj").string()}});
  } else {
    if (json)
      json->emit("stopped", static_cast<long>(state.next_view) * steps,
                 {{"views_done", state.next_view}, {"views", painter.view_count()}, {"resume", job.run_dir.string()}});
    if (!job.quiet)
      std::fprintf(stderr, "paint: stopped after view %d of %d; continue with --resume %s\n", state.next_view,
                   painter.view_count(), job.run_dir.string().c_str());
  }
  if (!job.quiet) std::fprintf(stderr, "paint: %s\n", coverage.summary().c_str());
  outcome.seconds = seconds_since(start);
  outcome.seconds_by_stage = stages();
  recorder.write(outcome.complete, outcome.seconds, outcome.seconds_by_stage, timed.seconds_by_part(),
                 outcome.complete || painter.color_target() == ColorTarget::vertex ? nullptr : &state.texture);
  return outcome;
}

}  // namespace texture
