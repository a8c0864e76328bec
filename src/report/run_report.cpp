#include "report/run_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/error.h"
#include "core/file_util.h"
#include "core/method_config.h"
#include "image/image_io.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "report/embed.h"
#include "report/mesh_payload.h"
#include "report/page.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace texture::report {
namespace {

constexpr int kThumbnailSide = 256;  // view images in the page (the renders are 1200 px)
constexpr int kSheetTile = 128;      // learn: contact sheet tiles

struct Notes {
  std::vector<std::string> lines;
  void add(const std::string& s) { lines.push_back(s); }
};

std::optional<json> read_json(const fs::path& path, Notes& notes) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  try {
    return json::parse(read_file_text(path));
  } catch (const std::exception& e) {
    notes.add(path.filename().string() + " could not be read: " + e.what());
    return std::nullopt;
  }
}

std::string file_data_uri(const fs::path& path, const std::string& mime) {
  const auto bytes = read_file_bytes(path);
  return "data:" + mime + ";base64," + base64(bytes.data(), bytes.size());
}

std::string now_text() {
  char buf[64];
  const std::time_t t = std::time(nullptr);
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return buf;
}

json camera_json(const MethodConfig& config) {
  return {{"fov_deg", config.camera.fov_deg},
          {"look_at", {config.camera.look_at[0], config.camera.look_at[1], config.camera.look_at[2]}}};
}

std::string view_folder_name(int index) {
  char name[16];
  std::snprintf(name, sizeof name, "%02d", index);
  return name;
}

// A mesh file normalised as `texture render` normalises it.
Mesh load_normalised(const std::string& path, const std::string& up, const MethodConfig& config, bool textures) {
  Mesh mesh = load_mesh(path, MeshLoadOptions{up, textures});
  normalize_mesh(mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
  return mesh;
}

// Looks a value up under the first of `keys` present (the manifests of other
// commands may name things differently; the page shows every key anyway).
const json* first_key(const std::optional<json>& j, std::initializer_list<const char*> keys) {
  if (!j || !j->is_object()) return nullptr;
  for (const char* k : keys)
    if (auto it = j->find(k); it != j->end()) return &*it;
  return nullptr;
}

std::string command_text(const std::optional<json>& run) {
  const json* c = first_key(run, {"command_line", "command", "argv", "cmdline"});
  if (!c) return {};
  if (c->is_string()) return c->get<std::string>();
  if (c->is_array()) {
    std::string out;
    for (const auto& a : *c) out += (out.empty() ? "" : " ") + (a.is_string() ? a.get<std::string>() : a.dump());
    return out;
  }
  return c->dump();
}

// A float as the page shows it: 172.9, not its double expansion
// 172.89999389648438.
double shown_number(float v) { return std::round(static_cast<double>(v) * 1e4) / 1e4; }

// One view of the camera path: from config.json's schedule, or an extra view of
// coverage.json.
struct PathView {
  ViewSpec spec;
  std::string direction;
  bool extra = false;
};

// coverage.json's views marked "extra" (0-based "index", painted into
// views/NN/ with NN = index + 1) after the schedule. The schedule's views are
// not taken from coverage.json: it only lists views already measured, and the
// page also shows the views still to paint.
void append_extra_views(const std::optional<json>& coverage, std::vector<PathView>& path, Notes& notes) {
  if (!coverage || !coverage->is_object() || !coverage->contains("views") || !(*coverage)["views"].is_array()) return;
  try {
    for (const json& v : (*coverage)["views"]) {
      if (!v.is_object() || !v.value("extra", false)) continue;
      const int index = v.at("index").get<int>();
      PathView p;
      p.spec.azimuth_deg = v.at("azimuth_deg").get<float>();
      p.spec.polar_deg = v.at("polar_deg").get<float>();
      p.spec.radius = v.at("radius").get<float>();
      p.direction = v.value("direction", std::string());
      p.extra = true;
      // The planner numbers extra views right after the schedule; one that
      // does not follow (a coverage.json of another config) has no views/NN/
      // of its own to show.
      if (index != static_cast<int>(path.size())) {
        notes.add("coverage.json: extra view " + std::to_string(index + 1) + " does not follow the " +
                  std::to_string(path.size()) + " views before it (left out)");
        continue;
      }
      path.push_back(p);
    }
  } catch (const std::exception& e) {
    notes.add(std::string("coverage.json's extra views could not be read: ") + e.what());
  }
}

// The models of run.json (pipeline/run_manifest.h: depth_model, inpaint_model,
// concept), with their weight hashes; null when it names none.
json models_of(const std::optional<json>& run) {
  if (const json* m = first_key(run, {"models", "model"})) return *m;
  json models = json::object();
  for (const auto& [key, name] :
       {std::pair{"depth_model", "depth"}, std::pair{"inpaint_model", "inpaint"}, std::pair{"tiny_vae", "tiny VAE"}})
    if (const json* m = first_key(run, {key});
        m && !(m->is_object() && m->value("spec", "").empty() && m->value("folder", "").empty()))
      models[name] = *m;
  if (const json* c = first_key(run, {"concept"}); c && c->is_string() && !c->get<std::string>().empty())
    models["concept"] = *c;
  return models.empty() ? json() : models;
}

// The scheduler and steps, and the speed-ups of `--fast` when on (MethodConfig::diffusion).
std::string sampling_text(const MethodConfig& c) {
  std::string text = c.guide.scheduler + ", " + std::to_string(c.guide.num_inference_steps) + " steps";
  if (c.diffusion.cache_interval > 1)
    text += ", DeepCache: a full UNet pass every " + std::to_string(c.diffusion.cache_interval) + " steps (branch " +
            std::to_string(c.diffusion.cache_branch) + ")";
  if (c.diffusion.vae == "tiny") text += ", tiny VAE (TAESD)";
  return text;
}

// RUN/coverage.json's totals in words ("" when it has none).
std::string coverage_text(const std::optional<json>& coverage) {
  const json* unseen = first_key(coverage, {"unseen_fraction"});
  const json* grazing = first_key(coverage, {"grazing_fraction"});
  if (!unseen || !unseen->is_number()) return {};
  char buf[128];
  std::snprintf(buf, sizeof buf, "unseen %.2f%%", 100.0 * unseen->get<double>());
  std::string out = buf;
  if (grazing && grazing->is_number()) {
    std::snprintf(buf, sizeof buf, ", grazing %.2f%%", 100.0 * grazing->get<double>());
    out += buf;
  }
  if (const json* extra = first_key(coverage, {"extra_views"}); extra && extra->is_number_integer())
    out += ", " + std::to_string(extra->get<int>()) + " extra view(s)";
  return out;
}

std::string megabytes(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f MB", bytes / 1e6);
  return buf;
}

}  // namespace

fs::path prepared_mesh_path(const fs::path& run_dir) { return run_dir / "views" / "mesh.glb"; }

std::size_t write_run_report(const fs::path& run_dir, const Mesh* mesh_in, const Image* texture_in) {
  std::error_code ec;
  if (!fs::is_directory(run_dir, ec)) fail_file(run_dir.string(), "is not a run folder");
  Notes notes;
  const auto config_json = read_json(run_dir / "config.json", notes);
  const auto run_json = read_json(run_dir / "run.json", notes);
  const auto summary = read_json(run_dir / "summary.json", notes);
  const auto coverage = read_json(run_dir / "coverage.json", notes);
  MethodConfig config;
  if (config_json) {
    try {
      config = load_method_config((run_dir / "config.json").string());
    } catch (const std::exception& e) {
      notes.add(std::string("config.json: ") + e.what() + " (defaults shown)");
    }
  } else {
    notes.add("no config.json: camera path from the default views");
  }

  json data;
  // texture.png, or mesh.ply for vertex colours (`--colors vertex`)
  const bool finished =
      fs::is_regular_file(run_dir / "texture.png", ec) || fs::is_regular_file(run_dir / "mesh.ply", ec);
  const json* kind_json = first_key(summary, {"kind"});
  const std::string kind = kind_json && kind_json->is_string() ? kind_json->get<std::string>() : "paint";
  data["title"] =
      "texture.cpp " + kind + ": " + (config.guide.prompt.empty() ? run_dir.filename().string() : config.guide.prompt);

  // Views: the config's camera path, then the extra views `--views auto` chose
  // (recorded only in coverage.json), with what each painted view left in
  // views/NN/.
  std::vector<PathView> path;
  for (const ViewSpec& v : config.camera.views) {
    PathView p{v, {}, false};
    try {
      p.direction = direction_word(v, config.camera);
    } catch (const std::exception&) {
    }
    path.push_back(p);
  }
  append_extra_views(coverage, path, notes);
  json views = json::array();
  int painted = 0;
  std::string latest_atlas;
  for (size_t i = 0; i < path.size(); ++i) {
    const ViewSpec& v = path[i].spec;
    const int index = static_cast<int>(i) + 1;
    const fs::path dir = run_dir / "views" / view_folder_name(index);
    json view = {{"index", index},
                 {"azimuth", shown_number(v.azimuth_deg)},
                 {"polar", shown_number(v.polar_deg)},
                 {"radius", shown_number(v.radius)}};
    if (!path[i].direction.empty()) view["direction"] = path[i].direction;
    if (path[i].extra) view["extra"] = true;
    json images = json::object();
    for (const char* name : {"render", "trimap", "input", "output", "atlas"}) {
      const std::string uri = thumbnail_data_uri(dir / (std::string(name) + ".png"), kThumbnailSide);
      if (!uri.empty()) images[name] = uri;
    }
    view["painted"] = images.contains("render");
    if (images.contains("render")) ++painted;
    if (fs::is_regular_file(dir / "atlas.png", ec)) latest_atlas = (dir / "atlas.png").string();
    view["images"] = std::move(images);
    if (summary && summary->contains("views") && (*summary)["views"].is_array())
      for (const auto& s : (*summary)["views"])
        if (s.is_object() && s.value("view", -1) == index && s.contains("seconds")) view["seconds"] = s["seconds"];
    views.push_back(std::move(view));
  }
  data["views"] = std::move(views);

  // The mesh: the caller's, else the finished export, else the prepared mesh of
  // the run.
  data["camera"] = camera_json(config);
  try {
    if (mesh_in) {
      data["mesh"] = mesh_payload(*mesh_in);
    } else if (fs::is_regular_file(run_dir / "mesh.glb", ec)) {
      data["mesh"] = mesh_payload(load_normalised((run_dir / "mesh.glb").string(), "y", config, false));
    } else if (fs::is_regular_file(prepared_mesh_path(run_dir), ec)) {
      data["mesh"] = mesh_payload(load_normalised(prepared_mesh_path(run_dir).string(), "y", config, false));
    } else {
      notes.add("no mesh.glb or views/mesh.glb: the page has no 3D view");
    }
  } catch (const std::exception& e) {
    notes.add(std::string("the mesh could not be read: ") + e.what());
  }
  if (texture_in)
    data["texture"] = png_data_uri(*texture_in);
  else if (fs::is_regular_file(run_dir / "texture.png", ec))
    data["texture"] = file_data_uri(run_dir / "texture.png", "image/png");
  else if (!latest_atlas.empty())
    data["texture"] = file_data_uri(latest_atlas, "image/png");

  const int total = static_cast<int>(path.size());
  data["subtitle"] = run_dir.string() + " | " +
                     (finished ? "complete"
                               : "painted " + std::to_string(painted) + " of " + std::to_string(total) +
                                     " views (continue with --resume)") +
                     " | page written " + now_text();

  // The facts in the order people look for them (a JSON object would sort
  // them by name): what was asked, what painted it, what it cost, how much it
  // saw, then the rest.
  json highlights = json::array();
  const auto fact = [&highlights](const std::string& name, const json& value) {
    highlights.push_back(json::array({name, value}));
  };
  fact("prompt", config.guide.prompt);
  fact("seed", config.guide.seed);
  if (const json m = models_of(run_json); !m.is_null()) fact("models", m);
  if (const json* s = first_key(summary, {"seconds"})) fact("time (s)", *s);
  if (const json* s = first_key(summary, {"seconds_by_stage"})) fact("time split (s)", *s);
  if (const json* s = first_key(summary, {"diffusion_parts"})) fact("diffusion split (s)", *s);
  if (const json* s = first_key(summary, {"peak_rss_bytes"}); s && s->is_number())
    fact("peak memory (RSS)", megabytes(s->get<double>()));
  if (const json* c = first_key(coverage, {"coverage", "covered_fraction", "fraction", "covered"}))
    fact("coverage", *c);
  else if (const std::string text = coverage_text(coverage); !text.empty())
    fact("coverage", text);
  if (const std::string command = command_text(run_json); !command.empty()) fact("command line", command);
  fact("views painted", std::to_string(painted) + " / " + std::to_string(total));
  fact("texture size", config.atlas.texture_size);
  fact("sampling", sampling_text(config));
  data["highlights"] = std::move(highlights);

  json files = json::object();
  if (config_json) files["config.json"] = *config_json;
  if (run_json) files["run.json"] = *run_json;
  if (summary) files["summary.json"] = *summary;
  if (coverage) files["coverage.json"] = *coverage;
  data["files"] = std::move(files);
  data["notes"] = notes.lines;

  const std::string html = report_html(data);
  write_text_atomically(run_dir / "report.html", html);
  return html.size();
}

std::size_t write_concept_report(const fs::path& concept_dir) {
  std::error_code ec;
  if (!fs::is_directory(concept_dir, ec)) fail_file(concept_dir.string(), "is not a concept folder");
  Notes notes;
  json data;
  data["title"] = "texture.cpp learn: " + concept_dir.filename().string();
  data["subtitle"] = concept_dir.string() + " | page written " + now_text();
  json learn = json::object();
  json images = json::array();
  const fs::path sheet = concept_dir / "training" / "contact_sheet.png";
  if (fs::is_regular_file(sheet, ec))
    images.push_back(file_data_uri(sheet, "image/png"));
  else
    notes.add("no training/contact_sheet.png");
  learn["images"] = std::move(images);
  if (auto photos = read_json(concept_dir / "training" / "photos.json", notes); photos && photos->is_array())
    learn["photos"] = *photos;
  if (auto losses = read_json(concept_dir / "training" / "losses.json", notes))
    learn["losses"] = *losses;
  else
    notes.add("no training/losses.json");
  data["learn"] = std::move(learn);
  json files = json::object();
  for (const auto& entry : fs::directory_iterator(concept_dir, ec))
    if (entry.path().extension() == ".json")
      if (auto j = read_json(entry.path(), notes)) files[entry.path().filename().string()] = *j;
  data["files"] = std::move(files);
  data["notes"] = notes.lines;
  const std::string html = report_html(data);
  write_text_atomically(concept_dir / "report.html", html);
  return html.size();
}

std::size_t write_mesh_viewer(const std::string& mesh_path, const std::string& texture_path, const fs::path& out,
                              const ViewerPageOptions& options) {
  const MethodConfig config = options.config.empty() ? MethodConfig() : load_method_config(options.config);
  const Mesh mesh = load_normalised(mesh_path, options.up, config, texture_path.empty());
  if (!mesh.has_uvs() && !texture_path.empty()) fail_file(mesh_path, "has no UVs, so --texture cannot be shown on it");
  json data;
  data["title"] = "texture.cpp view: " + fs::path(mesh_path).filename().string();
  data["subtitle"] = mesh_path + (texture_path.empty() ? "" : " + " + texture_path);
  data["camera"] = camera_json(config);
  MeshPayloadStats stats;
  data["mesh"] = mesh_payload(mesh, &stats);
  if (!texture_path.empty()) {
    Image t = load_image_rgb(texture_path);  // decodes it: a broken file fails
                                             // here, not in the browser
    data["texture"] = png_data_uri(t);
  } else {
    int textured = 0;
    for (const auto& m : mesh.materials)
      if (!m.diffuse_texture.empty()) {
        if (textured++ == 0) data["texture"] = png_data_uri(m.diffuse_texture);
      }
    if (textured > 1) data["notes"] = {"the mesh has several textures; the page shows the first"};
  }
  data["highlights"] =
      json::array({json::array({"vertices", stats.vertices}), json::array({"triangles", stats.triangles}),
                   json::array({"UV seam edges", stats.seam_edges})});
  const std::string html = report_html(data);
  write_text_atomically(out, html);
  return html.size();
}

}  // namespace texture::report
