// The batch manifest (`texture batch run / submit`): one item a line, JSON Lines or CSV with a
// header. Checked whole before any work: the first bad line is a ManifestError naming the file
// and the line, and nothing is written.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"

namespace texture::batch {

// A manifest that cannot be used: "MANIFEST:LINE: problem" (the CLI exits with kExitBadManifest).
class ManifestError : public Error {
 public:
  using Error::Error;
};
inline constexpr int kExitBadManifest = 2;

struct BatchItem {
  int line = 0;      // in the manifest, for messages
  std::string id;    // unique; the folder OUT/items/ID
  std::string mesh;  // absolute
  std::string prompt;
  std::optional<long long> seed;
  // As paint's --views: a list, auto or fixed (a file name is made absolute).
  std::optional<std::string> views;
  std::optional<std::string> concept_dir;  // absolute
  std::optional<std::string> negative_prompt;
  bool fast = false;
  // MethodConfig keys applied over the batch's --config (an object; a file given in the
  // manifest is read into it).
  nlohmann::json config;
};

struct BatchManifest {
  std::string path;  // absolute
  std::vector<BatchItem> items;
};

// Every key a line may have.
const std::vector<std::string>& manifest_keys();

// Reads and checks the manifest: JSON Lines (.jsonl, .ndjson, .json) or CSV (.csv).
BatchManifest load_batch_manifest(const std::string& path);

// The item as JSON (for OUT/batch.json: what a later worker and `batch status` compare).
nlohmann::json item_to_json(const BatchItem& item);

}  // namespace texture::batch
