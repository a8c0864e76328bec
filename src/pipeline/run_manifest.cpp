#include "pipeline/run_manifest.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture {
namespace {

json model_json(const RecordedModel& m) {
  return {{"spec", m.spec}, {"folder", m.folder}, {"weights_hash", m.weights_hash}};
}

template <typename T>
T field(const json& j, const char* key, const std::string& path, T fallback) {
  const auto it = j.find(key);
  if (it == j.end()) return fallback;
  try {
    return it->get<T>();
  } catch (const json::exception&) {
    fail_file(path, std::string("'") + key + "' has the wrong type");
  }
}

RecordedModel model_from(const json& j, const char* key, const std::string& path) {
  RecordedModel m;
  const auto it = j.find(key);
  if (it == j.end()) return m;
  if (!it->is_object()) fail_file(path, std::string("'") + key + "' is not an object");
  m.spec = field<std::string>(*it, "spec", path, "");
  m.folder = field<std::string>(*it, "folder", path, "");
  m.weights_hash = field<std::string>(*it, "weights_hash", path, "");
  return m;
}

}  // namespace

fs::path run_manifest_path(const fs::path& run_dir) { return run_dir / "run.json"; }

void save_run_manifest(const fs::path& run_dir, const RunManifest& m) {
  json config;
  to_json(config, m.config);
  json j = {{"format", kRunManifestFormat},
            {"version", kRunManifestVersion},
            {"command", m.command},
            {"command_line", m.command_line},
            {"mesh", {{"path", m.mesh}, {"hash", m.mesh_hash}}},
            {"depth_model", model_json(m.depth_model)},
            {"inpaint_model", model_json(m.inpaint_model)},
            {"concept", m.concept_dir},
            {"options",
             {{"up", m.options.up},
              {"unwrap", m.options.unwrap},
              {"background", m.options.background},
              {"turntable_frames", m.options.turntable_frames},
              {"save_view_images", m.options.save_view_images},
              {"allow_external_files", m.options.allow_external_files}}},
            {"config", config}};
  if (!m.tiny_vae.spec.empty() || !m.tiny_vae.folder.empty()) j["tiny_vae"] = model_json(m.tiny_vae);
  if (m.command == "edit")
    j["edit"] = {{"texture", m.edit.texture},
                 {"texture_hash", m.edit.texture_hash},
                 {"scribble", m.edit.scribble},
                 {"scribble_hash", m.edit.scribble_hash},
                 {"source_run", m.edit.source_run}};
  fs::create_directories(run_dir);
  write_text_atomically(run_manifest_path(run_dir), j.dump(2) + "\n");
}

std::optional<RunManifest> load_run_manifest(const fs::path& run_dir) {
  const fs::path file = run_manifest_path(run_dir);
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  const std::string path = file.string();
  json j;
  try {
    j = json::parse(read_file_text(file));
  } catch (const json::exception& e) {
    fail_file(path, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || field<std::string>(j, "format", path, "") != kRunManifestFormat)
    fail_file(path, std::string("not a run manifest (format is not '") + kRunManifestFormat + "')");
  const int version = field<int>(j, "version", path, 0);
  if (version < 1 || version > kRunManifestVersion)
    fail_file(path, "version " + std::to_string(version) + " is not supported (this build reads " +
                        std::to_string(kRunManifestVersion) + ")");
  RunManifest m;
  m.command = field<std::string>(j, "command", path, "");
  if (m.command != "paint" && m.command != "edit") fail_file(path, "'command' must be paint or edit");
  m.command_line = field<std::vector<std::string>>(j, "command_line", path, {});
  const json mesh = field<json>(j, "mesh", path, json::object());
  m.mesh = field<std::string>(mesh, "path", path, "");
  m.mesh_hash = field<std::string>(mesh, "hash", path, "");
  if (m.mesh.empty()) fail_file(path, "no mesh path");
  m.depth_model = model_from(j, "depth_model", path);
  m.inpaint_model = model_from(j, "inpaint_model", path);
  m.tiny_vae = model_from(j, "tiny_vae", path);
  m.concept_dir = field<std::string>(j, "concept", path, "");
  const json o = field<json>(j, "options", path, json::object());
  m.options.up = field<std::string>(o, "up", path, "y");
  m.options.unwrap = field<bool>(o, "unwrap", path, false);
  m.options.background = field<std::string>(o, "background", path, "");
  m.options.turntable_frames = field<int>(o, "turntable_frames", path, 8);
  m.options.save_view_images = field<bool>(o, "save_view_images", path, true);
  m.options.allow_external_files = field<bool>(o, "allow_external_files", path, false);
  const auto config = j.find("config");
  if (config == j.end()) fail_file(path, "no 'config'");
  try {
    from_json(*config, m.config);
  } catch (const Error& e) {
    fail_file(path, e.what());
  } catch (const json::exception& e) {
    fail_file(path, std::string("config: ") + e.what());
  }
  const json e = field<json>(j, "edit", path, json::object());
  m.edit.texture = field<std::string>(e, "texture", path, "");
  m.edit.texture_hash = field<std::string>(e, "texture_hash", path, "");
  m.edit.scribble = field<std::string>(e, "scribble", path, "");
  m.edit.scribble_hash = field<std::string>(e, "scribble_hash", path, "");
  m.edit.source_run = field<std::string>(e, "source_run", path, "");
  if (m.command == "edit" && m.edit.texture.empty()) fail_file(path, "an edit run without 'edit.texture'");
  return m;
}

}  // namespace texture
