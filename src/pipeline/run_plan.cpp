#include "pipeline/run_plan.h"

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/content_hash.h"
#include "core/error.h"
#include "core/file_util.h"
#include "models/model_folder.h"
#include "models/model_identity.h"
#include "pipeline/run_dir.h"
#include "pipeline/run_models.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture {
namespace {

using models::ModelIdentity;

ModelIdentity identity_of(const RecordedModel& m) { return {m.spec, m.folder, m.weights_hash}; }

// "white", "#RRGGBB" and "R,G,B" stay as typed; anything else is an image,
// recorded absolute.
std::string background_record(const std::string& background) {
  std::array<float, 3> rgb;
  if (background.empty() || parse_color(background, rgb)) return background;
  return absolute_path(background);
}

const char* const kConfigFlags[] = {"config",    "prompt", "negative-prompt", "mode",     "dtype",        "solver",
                                    "scheduler", "seed",   "steps",           "guidance", "texture-size", "render-size",
                                    "views",     "fast",   "tiny-vae",        "colors"};

// The first leaf where two JSON values differ, as "section.key".
std::string first_difference(const json& a, const json& b, const std::string& prefix = "") {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
      if (!b.contains(it.key())) return key;
      const std::string d = first_difference(*it, b[it.key()], key);
      if (!d.empty()) return d;
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) return prefix.empty() ? it.key() : prefix + "." + it.key();
    return "";
  }
  return a == b ? "" : prefix;
}

json at_path(const json& j, const std::string& dotted) {
  const json* p = &j;
  std::size_t start = 0;
  while (start <= dotted.size()) {
    const std::size_t dot = dotted.find('.', start);
    const std::string key = dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!p->is_object() || !p->contains(key)) return nullptr;
    p = &(*p)[key];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return *p;
}

struct Resumer {
  const GivenSettings& given;
  const RunManifest& m;
  std::string record;  // RUN/run.json, for messages

  bool has(const std::string& flag) const { return given.count(flag) != 0; }
  [[noreturn]] void conflict(const std::string& what) const {
    fail_file(record, what +
                          "; resume with no flags (or with the recorded "
                          "ones), or start a new run");
  }

  // A file recorded with its hash: the given path must hold the same bytes;
  // without one the recorded file must still be there, unchanged.
  std::string file(const std::string& given_path, bool given_flag, const std::string& recorded,
                   const std::string& recorded_hash, const std::string& what) const {
    if (given_flag) {
      if (file_content_hash(given_path) != recorded_hash)
        conflict(what + " " + given_path + " is not the run's (" + recorded + ")");
      return absolute_path(given_path);
    }
    std::error_code ec;
    if (!fs::is_regular_file(recorded, ec))
      fail_file(recorded, "the run's " + what + " is missing (" + record + "); give it on the command line");
    if (file_content_hash(recorded) != recorded_hash)
      fail_file(recorded, "has changed since the run started (" + record + " records another hash)");
    return recorded;
  }

  std::string model(const std::string& value, const std::string& flag, const RecordedModel& rec) const {
    if (rec.spec.empty() && rec.folder.empty()) {
      if (has(flag) && !value.empty()) conflict("--" + flag + " " + value + ": the run used none");
      return "";
    }
    if (has(flag)) {
      const ModelIdentity now = models::identify_model(value);
      if (!models::same_model(now, identity_of(rec)))
        conflict("--" + flag + " " + value + " holds other weights than the run's '" + rec.spec + "' (" + rec.folder +
                 ")");
      return now.folder;
    }
    const auto found = models::locate_recorded_model(identity_of(rec));
    if (!found)
      fail_file(record, "the run's " + flag + " '" + rec.spec + "' (" + rec.folder +
                            ") is not on this machine (or has changed); give --" + flag + " with the same model");
    return found->folder;
  }

  template <typename T>
  T option(const std::string& flag, const T& value, const T& recorded) const {
    if (has(flag) && !(value == recorded)) conflict("--" + flag + " differs from the run's");
    return recorded;
  }

  MethodConfig config(const PaintRequest& o) const {
    bool any = false;
    for (const char* f : kConfigFlags) any = any || has(f);
    if (!any) return m.config;
    MethodConfig candidate = resolve_paint_config(o, &m.config);
    if (!has("texture-size")) candidate.atlas.texture_size = m.config.atlas.texture_size;  // edit: the atlas's
    json a, b;
    to_json(a, candidate);
    to_json(b, m.config);
    const std::string key = first_difference(a, b);
    if (!key.empty())
      conflict("the flags give " + key + " = " + at_path(a, key).dump() + ", the run has " + at_path(b, key).dump());
    return m.config;
  }
};

RunPlan plan_resume(PaintRequest& o, const GivenSettings& given, const std::string& command, EditInputs* edit,
                    const RunManifest& m) {
  const std::string dir = o.resume_dir;
  if (m.command != command)
    fail_file(
        dir, "is a `texture " + m.command + "` run; continue it with `texture " + m.command + " --resume " + dir + "`");
  const Resumer r{given, m, run_manifest_path(dir).string()};
  o.mesh = r.file(o.mesh, given.count("mesh") != 0, m.mesh, m.mesh_hash, "mesh");
  o.depth_model = r.model(o.depth_model, "depth-model", m.depth_model);
  o.inpaint_model = r.model(o.inpaint_model, "inpaint-model", m.inpaint_model);
  o.tiny_vae = r.model(o.tiny_vae, "tiny-vae", m.tiny_vae);
  if (r.has("concept") && absolute_path(o.concept_dir) != m.concept_dir)
    r.conflict("--concept " + o.concept_dir + " is not the run's concept '" + m.concept_dir + "'");
  o.concept_dir = m.concept_dir;
  o.up = r.option("up", o.up, m.options.up);
  o.unwrap = r.option("unwrap", o.unwrap, m.options.unwrap);
  o.background = r.option("background", background_record(o.background), m.options.background);
  o.turntable_frames = r.option("turntable-frames", o.turntable_frames, m.options.turntable_frames);
  o.no_view_images = !r.option("no-view-images", !o.no_view_images, m.options.save_view_images);
  // The trust the first call gave the mesh's external glTF files holds for the
  // run (its mesh is checked by hash above); giving the flag again to a run
  // that did not record it changes nothing, since that mesh loaded without it.
  o.allow_external_files = o.allow_external_files || m.options.allow_external_files;
  if (edit && m.edit.texture.empty() && given.count("texture"))
    r.conflict("--texture: the run refines the mesh's own vertex colours");
  if (edit && !m.edit.texture.empty()) {
    edit->texture = r.file(edit->texture, given.count("texture") != 0, m.edit.texture, m.edit.texture_hash, "texture");
    if (m.edit.scribble.empty() && given.count("scribble")) r.conflict("--scribble: the run is a text refinement");
    if (!m.edit.scribble.empty())
      edit->scribble =
          r.file(edit->scribble, given.count("scribble") != 0, m.edit.scribble, m.edit.scribble_hash, "scribble");
  }
  RunPlan plan;
  plan.manifest = m;
  plan.source_run = m.edit.source_run;
  plan.run.dir = dir;
  plan.run.config = r.config(o);
  // Killed before its first view was checkpointed: start it again, in the same
  // folder.
  plan.run.resume = fs::exists(checkpoint_path(dir));
  return plan;
}

// The run folder `texture edit` finds beside the mesh or the texture it is
// given.
std::optional<std::pair<std::string, RunManifest>> source_run_of(const std::string& mesh, const std::string& texture) {
  for (const std::string& file : {mesh, texture}) {
    if (file.empty()) continue;
    const fs::path dir = fs::path(absolute_path(file)).parent_path();
    if (auto m = load_run_manifest(dir)) return std::make_pair(dir.string(), std::move(*m));
  }
  return std::nullopt;
}

}  // namespace

RunPlan plan_run(PaintRequest& o, const GivenSettings& given, const std::vector<std::string>& command_line,
                 const std::string& command, EditInputs* edit) {
  if (!o.resume_dir.empty()) {
    if (auto m = load_run_manifest(o.resume_dir)) return plan_resume(o, given, command, edit, *m);
    // A folder from before run.json: every flag of the first run must be given
    // again.
    if (o.mesh.empty())
      fail_file(o.resume_dir,
                "has no run.json (a run from an older version): "
                "give MESH and the first run's flags again");
    if (!o.concept_dir.empty())
      o.depth_model = models::depth_model_for_concept(
          o.concept_dir, given.count("depth-model") ? std::optional<std::string>(o.depth_model) : std::nullopt,
          o.depth_model);
    RunPlan plan;
    plan.legacy_resume = true;
    plan.run = resolve_run_folder(o, command);
    return plan;
  }

  if (o.mesh.empty()) fail(command + ": give the MESH (or --resume RUN_DIR)");
  if (o.run_dir.empty()) fail(command + ": give the run folder with -o RUN_DIR (or --resume RUN_DIR)");
  if (fs::exists(run_manifest_path(o.run_dir)) || fs::exists(checkpoint_path(o.run_dir)))
    fail_file(o.run_dir, "already holds a run (use --resume to continue it, or another folder)");

  RunPlan plan;
  const MethodConfig* base = nullptr;
  std::optional<std::pair<std::string, RunManifest>> source;
  if (edit) source = source_run_of(o.mesh, edit->texture);
  if (source) {
    // Edit the texture with the models and the config of the run that painted
    // it.
    const RunManifest& s = source->second;
    plan.source_run = source->first;
    const std::string record = run_manifest_path(source->first).string();
    auto locate = [&](const RecordedModel& rec, const char* flag) {
      if (rec.spec.empty() && rec.folder.empty()) return std::string();
      const auto found = models::locate_recorded_model(identity_of(rec));
      if (!found)
        fail_file(record, std::string("the ") + flag + " of the run that painted the texture ('" + rec.spec +
                              "') is not on this machine; give --" + flag);
      return found->folder;
    };
    if (!given.count("depth-model")) o.depth_model = locate(s.depth_model, "depth-model");
    if (!given.count("inpaint-model")) o.inpaint_model = locate(s.inpaint_model, "inpaint-model");
    if (!given.count("concept")) o.concept_dir = s.concept_dir;
    if (!given.count("up")) o.up = s.options.up;  // its mesh.obj is in the frame the mesh was read in
    base = &s.config;
  }
  if (!o.concept_dir.empty())
    o.depth_model = models::depth_model_for_concept(
        o.concept_dir,
        given.count("depth-model") || (source && !source->second.depth_model.spec.empty())
            ? std::optional<std::string>(o.depth_model)
            : std::nullopt,
        o.depth_model);

  plan.run.dir = o.run_dir;
  plan.run.config = resolve_paint_config(o, base);
  if (plan.run.config.guide.prompt.empty()) fail(command + ": --prompt is required");

  RunManifest& m = plan.manifest;
  m.command = command;
  m.command_line = command_line;
  m.mesh = absolute_path(o.mesh);
  m.mesh_hash = file_content_hash(o.mesh);
  record_models(m, diffusion_model_paths(o), plan.run.config);
  m.concept_dir = o.concept_dir.empty() ? "" : absolute_path(o.concept_dir);
  m.options = {
      o.up, o.unwrap, background_record(o.background), o.turntable_frames, !o.no_view_images, o.allow_external_files};
  if (edit && !edit->texture.empty()) {  // none: `--colors vertex` refines the mesh's own colours
    m.edit.texture = absolute_path(edit->texture);
    m.edit.texture_hash = file_content_hash(edit->texture);
    if (!edit->scribble.empty()) {
      m.edit.scribble = absolute_path(edit->scribble);
      m.edit.scribble_hash = file_content_hash(edit->scribble);
    }
    m.edit.source_run = plan.source_run;
  }
  plan.write_manifest = true;
  return plan;
}

void record_run(RunPlan& plan) {
  if (!plan.write_manifest) return;
  plan.manifest.config = plan.run.config;
  save_run_manifest(plan.run.dir, plan.manifest);
  plan.write_manifest = false;
}

}  // namespace texture
