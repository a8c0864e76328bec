// A batch folder OUT: OUT/batch.json (the manifest's items, so every worker and `batch status`
// agree on the list), OUT/items/ID/ (an ordinary run folder per item, with its attempts,
// error.json and done.json), OUT/index.html (the gallery, gallery.h).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "batch/claims.h"
#include "batch/manifest.h"

namespace texture::batch {

std::filesystem::path item_dir(const std::filesystem::path& out, const std::string& id);

// Writes OUT/batch.json for a new folder; a folder that holds another manifest's items is an
// error (two batches in one folder would mix their items).
void record_batch(const std::filesystem::path& out, const BatchManifest& manifest);

struct BatchRecord {
  std::string manifest;
  std::vector<nlohmann::json> items;  // item_to_json
};
std::optional<BatchRecord> load_batch_record(const std::filesystem::path& out);

// Seconds a worker may miss its heartbeat before another host takes its item over.
inline constexpr double kDefaultStaleAfter = 120;

struct ItemStatus {
  std::string id, prompt;
  std::string state;  // pending | running | done | failed
  int attempts = 0;
  int failures = 0;                      // attempts that failed or whose worker died
  double seconds = 0;                    // painting time over all attempts
  std::string error;                     // the last failure's message
  std::optional<AttemptRecord> running;  // the live attempt
};
ItemStatus item_status(const std::filesystem::path& out, const nlohmann::json& item,
                       double stale_after = kDefaultStaleAfter);

// error.json: {message, exit_status (null: the worker died), attempts, final (no retry left)}.
void write_item_error(const std::filesystem::path& dir, const std::string& message,
                      const std::optional<int>& exit_status, int attempts, bool final);
// done.json: {seconds, attempts, host}.
void write_item_done(const std::filesystem::path& dir, double seconds, int attempts);

struct BatchStatus {
  std::vector<ItemStatus> items;
  int count(const std::string& state) const;
};
BatchStatus batch_status(const std::filesystem::path& out, double stale_after = kDefaultStaleAfter);
nlohmann::json status_to_json(const BatchStatus& status);
std::string status_text(const BatchStatus& status);

}  // namespace texture::batch
