#include "batch/manifest.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/method_config.h"
#include "core/yaml_json.h"
#include "core/file_util.h"
#include "render/camera.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture::batch {
namespace {

struct LineContext {
  std::string file;
  int line;
  [[noreturn]] void error(const std::string& problem) const {
    throw ManifestError(file + ":" + std::to_string(line) + ": " + problem);
  }
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Letters, digits, '.', '_', '-': the id is a folder name on every file system, never a path.
bool valid_id(const std::string& id) {
  if (id.empty() || id.size() > 200 || id[0] == '.' || id[0] == '-') return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '-';
  });
}

std::string resolve(const fs::path& base, const std::string& path) {
  const fs::path p(path);
  return (p.is_absolute() ? p : base / p).lexically_normal().string();
}

std::string string_field(const LineContext& at, const json& value, const std::string& key) {
  if (!value.is_string()) at.error("'" + key + "' must be a string");
  return value.get<std::string>();
}

// One item from the fields of a line (JSON values; CSV cells arrive as strings and are typed
// here like JSON ones).
BatchItem item_from_fields(const LineContext& at, const json& fields, const fs::path& base, bool from_csv) {
  const auto& keys = manifest_keys();
  for (auto it = fields.begin(); it != fields.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) at.error("unknown key '" + it.key() + "'");
  BatchItem item;
  item.line = at.line;
  if (!fields.contains("mesh")) at.error("missing field 'mesh'");
  if (!fields.contains("prompt")) at.error("missing field 'prompt'");
  item.mesh = resolve(base, string_field(at, fields["mesh"], "mesh"));
  std::error_code ec;
  if (!fs::is_regular_file(item.mesh, ec)) at.error("mesh " + item.mesh + " not found");
  item.prompt = string_field(at, fields["prompt"], "prompt");
  if (item.prompt.empty()) at.error("'prompt' is empty");
  item.id = fields.contains("id") ? string_field(at, fields["id"], "id") : fs::path(item.mesh).stem().string();
  if (!valid_id(item.id))
    at.error("id '" + item.id + "' must be letters, digits, '.', '_' or '-' (it names the item's folder)");
  if (fields.contains("seed")) {
    const json& s = fields["seed"];
    if (s.is_number_integer()) {
      item.seed = s.get<long long>();
    } else if (from_csv && s.is_string()) {
      const std::string text = s.get<std::string>();
      std::size_t used = 0;
      try {
        item.seed = std::stoll(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size()) at.error("'seed' must be an integer, not '" + text + "'");
    } else {
      at.error("'seed' must be an integer");
    }
    if (*item.seed < 0) at.error("'seed' must not be negative");
  }
  if (fields.contains("views")) {
    std::string views = string_field(at, fields["views"], "views");
    if (views != "auto" && views != "fixed") {
      const std::string file = resolve(base, views);
      if (fs::is_regular_file(file, ec)) {
        views = file;
      } else {
        std::stringstream list(views);
        std::string one;
        int count = 0;
        while (std::getline(list, one, ';')) {
          if (one.empty()) continue;
          try {
            parse_view_spec(one);
          } catch (const Error& e) {
            at.error("'views': " + std::string(e.what()));
          }
          ++count;
        }
        if (count == 0) at.error("'views' names no view (AZ,POLAR,R;... or auto, fixed, or a file)");
      }
    }
    item.views = views;
  }
  if (fields.contains("concept")) {
    item.concept_dir = resolve(base, string_field(at, fields["concept"], "concept"));
    if (!fs::is_directory(*item.concept_dir, ec)) at.error("concept folder " + *item.concept_dir + " not found");
  }
  if (fields.contains("negative_prompt"))
    item.negative_prompt = string_field(at, fields["negative_prompt"], "negative_prompt");
  if (fields.contains("fast")) {
    const json& f = fields["fast"];
    if (f.is_boolean())
      item.fast = f.get<bool>();
    else if (from_csv && f.is_string() && (f == "true" || f == "false"))
      item.fast = f == "true";
    else
      at.error("'fast' must be true or false");
  }
  if (fields.contains("config")) {
    json config = fields["config"];
    if (from_csv && config.is_string() && !config.get<std::string>().empty() && config.get<std::string>()[0] == '{') {
      try {
        config = json::parse(config.get<std::string>());
      } catch (const json::parse_error& e) {
        at.error("'config' is not valid JSON: " + std::string(e.what()));
      }
    }
    if (config.is_string()) {  // a config file, relative to the manifest
      const std::string file = resolve(base, config.get<std::string>());
      if (!fs::is_regular_file(file, ec)) at.error("config file " + file + " not found");
      try {
        const std::string text = read_file_text(file);
        config = ends_with(file, ".yaml") || ends_with(file, ".yml") ? yaml_to_json(text, file) : json::parse(text);
      } catch (const std::exception& e) {
        at.error("config file " + file + ": " + e.what());
      }
    }
    if (!config.is_object()) at.error("'config' must be an object of MethodConfig keys or a config file");
    try {
      MethodConfig check;
      from_json(config, check);
    } catch (const Error& e) {
      at.error("'config': " + std::string(e.what()));
    }
    item.config = config;
  }
  return item;
}

// RFC 4180 fields of one line; a quote inside a quoted field is doubled.
std::vector<std::string> csv_fields(const LineContext& at, const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"' && out.back().empty() && !was_quoted) {
      quoted = was_quoted = true;
    } else if (c == ',') {
      out.emplace_back();
      was_quoted = false;
    } else if (was_quoted) {
      at.error("text after a closing quote in a CSV field");
    } else {
      out.back() += c;
    }
  }
  if (quoted) at.error("unterminated quote (a CSV field may not span lines)");
  return out;
}

std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  if (in.bad()) fail_file(path, "cannot be read");
  return lines;
}

bool blank(const std::string& line) { return line.find_first_not_of(" \t") == std::string::npos; }

}  // namespace

const std::vector<std::string>& manifest_keys() {
  static const std::vector<std::string> keys = {
      "id", "mesh", "prompt", "seed", "views", "concept", "negative_prompt", "fast", "config"};
  return keys;
}

BatchManifest load_batch_manifest(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw ManifestError(path + ": manifest not found");
  BatchManifest m;
  m.path = fs::absolute(path).lexically_normal().string();
  const fs::path base = fs::path(m.path).parent_path();
  const std::vector<std::string> lines = read_lines(path);
  const bool csv = ends_with(path, ".csv");
  std::vector<std::string> header;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const LineContext at{path, static_cast<int>(i + 1)};
    if (blank(lines[i])) continue;
    if (csv && header.empty()) {
      header = csv_fields(at, lines[i]);
      for (std::size_t k = 0; k < header.size(); ++k) {
        const auto& keys = manifest_keys();
        if (std::find(keys.begin(), keys.end(), header[k]) == keys.end())
          at.error("unknown column '" + header[k] + "' in the header");
        if (std::find(header.begin(), header.begin() + static_cast<long>(k), header[k]) !=
            header.begin() + static_cast<long>(k))
          at.error("column '" + header[k] + "' twice in the header");
      }
      continue;
    }
    json fields = json::object();
    if (csv) {
      const auto cells = csv_fields(at, lines[i]);
      if (cells.size() != header.size())
        at.error(std::to_string(cells.size()) + " fields, the header has " + std::to_string(header.size()));
      for (std::size_t k = 0; k < cells.size(); ++k)
        if (!cells[k].empty()) fields[header[k]] = cells[k];
    } else {
      try {
        fields = json::parse(lines[i]);
      } catch (const json::parse_error& e) {
        std::string what = e.what();
        const auto colon = what.find(": ");  // "[json.exception.parse_error.101] parse error at ...: ..."
        at.error("bad JSON: " + (colon == std::string::npos ? what : what.substr(colon + 2)));
      }
      if (!fields.is_object()) at.error("a line must be a JSON object");
    }
    BatchItem item = item_from_fields(at, fields, base, csv);
    for (const BatchItem& other : m.items)
      if (other.id == item.id)
        at.error("duplicate id '" + item.id + "' (line " + std::to_string(other.line) + " has it too)");
    m.items.push_back(std::move(item));
  }
  if (m.items.empty()) throw ManifestError(path + ": the manifest has no items");
  return m;
}

json item_to_json(const BatchItem& item) {
  json j = {{"id", item.id}, {"mesh", item.mesh}, {"prompt", item.prompt}, {"line", item.line}};
  if (item.seed) j["seed"] = *item.seed;
  if (item.views) j["views"] = *item.views;
  if (item.concept_dir) j["concept"] = *item.concept_dir;
  if (item.negative_prompt) j["negative_prompt"] = *item.negative_prompt;
  if (item.fast) j["fast"] = true;
  if (!item.config.is_null()) j["config"] = item.config;
  return j;
}

}  // namespace texture::batch
