#include "batch/batch_folder.h"

#include <cstdio>

#include "core/error.h"
#include "core/file_util.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture::batch {
namespace {

std::optional<json> read_json(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return std::nullopt;
  try {
    return json::parse(read_file_text(file));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

fs::path item_dir(const fs::path& out, const std::string& id) { return out / "items" / id; }

void record_batch(const fs::path& out, const BatchManifest& manifest) {
  json items = json::array();
  for (const BatchItem& item : manifest.items) items.push_back(item_to_json(item));
  const fs::path file = out / "batch.json";
  if (auto old = read_json(file)) {
    json old_items = old->value("items", json::array());
    for (auto& i : old_items) i.erase("line");  // a comment line added to the manifest changes nothing
    json new_items = items;
    for (auto& i : new_items) i.erase("line");
    if (old_items != new_items)
      fail_file(out.string(), "holds a batch of other items (from " + old->value("manifest", std::string("?")) +
                                  "); use another folder, or the same manifest");
    return;
  }
  fs::create_directories(out / "items");
  write_text_atomically(file, json{{"manifest", manifest.path}, {"items", items}}.dump(2) + "\n");
}

std::optional<BatchRecord> load_batch_record(const fs::path& out) {
  const auto j = read_json(out / "batch.json");
  if (!j || !j->contains("items") || !(*j)["items"].is_array()) return std::nullopt;
  BatchRecord r;
  r.manifest = j->value("manifest", "");
  for (const json& item : (*j)["items"]) r.items.push_back(item);
  return r;
}

ItemStatus item_status(const fs::path& out, const json& item, double stale_after) {
  ItemStatus s;
  s.id = item.value("id", "");
  s.prompt = item.value("prompt", "");
  const fs::path dir = item_dir(out, s.id);
  const auto attempts = read_attempts(dir);
  s.attempts = static_cast<int>(attempts.size());
  for (const AttemptRecord& a : attempts) {
    const bool alive = attempt_alive(a, stale_after);
    if (a.end == "failed" || (a.end.empty() && !alive)) ++s.failures;
    const double until = a.ended > 0 ? a.ended : std::max(a.heartbeat, a.started);
    s.seconds += std::max(0.0, until - a.started);
    if (alive) s.running = a;
  }
  const auto error = read_json(dir / "error.json");
  if (error) s.error = error->value("message", "");
  if (read_json(dir / "done.json")) {
    s.state = "done";
    s.error.clear();
  } else if (s.running) {
    s.state = "running";
  } else if (error && error->value("final", false)) {
    s.state = "failed";
  } else {
    s.state = "pending";
  }
  return s;
}

void write_item_error(const fs::path& dir, const std::string& message, const std::optional<int>& exit_status,
                      int attempts, bool final) {
  json j = {{"message", message}, {"attempts", attempts}, {"final", final}};
  j["exit_status"] = exit_status ? json(*exit_status) : json(nullptr);
  write_text_atomically(dir / "error.json", j.dump(2) + "\n");
}

void write_item_done(const fs::path& dir, double seconds, int attempts) {
  write_text_atomically(dir / "done.json",
                        json{{"seconds", seconds}, {"attempts", attempts}, {"host", this_host()}}.dump(2) + "\n");
}

int BatchStatus::count(const std::string& state) const {
  int n = 0;
  for (const ItemStatus& i : items) n += i.state == state;
  return n;
}

BatchStatus batch_status(const fs::path& out, double stale_after) {
  const auto record = load_batch_record(out);
  if (!record) fail_file(out.string(), "is not a batch folder (no batch.json; `texture batch run` makes one)");
  BatchStatus status;
  for (const json& item : record->items) status.items.push_back(item_status(out, item, stale_after));
  return status;
}

json status_to_json(const BatchStatus& status) {
  json counts = json::object();
  for (const char* state : {"pending", "running", "done", "failed"}) counts[state] = status.count(state);
  json items = json::array();
  for (const ItemStatus& i : status.items) {
    json j = {{"id", i.id}, {"state", i.state}, {"attempts", i.attempts}, {"seconds", i.seconds}};
    j["error"] = i.error.empty() ? json(nullptr) : json(i.error);
    if (i.running) j["worker"] = i.running->host + ":" + std::to_string(i.running->pid);
    items.push_back(j);
  }
  return {{"counts", counts}, {"items", items}};
}

std::string status_text(const BatchStatus& status) {
  std::string text;
  char line[512];
  std::snprintf(line, sizeof line, "%zu items: %d done, %d running, %d pending, %d failed\n", status.items.size(),
                status.count("done"), status.count("running"), status.count("pending"), status.count("failed"));
  text += line;
  for (const ItemStatus& i : status.items) {
    std::snprintf(line, sizeof line, "  %-24s %-8s attempts %d  %7.1f s", i.id.c_str(), i.state.c_str(), i.attempts,
                  i.seconds);
    text += line;
    if (i.running) text += "  (" + i.running->host + " pid " + std::to_string(i.running->pid) + ")";
    if (!i.error.empty()) text += "  error: " + i.error;
    text += "\n";
  }
  return text;
}

}  // namespace texture::batch
