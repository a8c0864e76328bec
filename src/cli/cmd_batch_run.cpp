// `texture batch run`'s painting: each item is the run `texture paint` would
// make of it alone (the same plan_run and run_planned_paint), with the models loaded
// once per process (nn/batch_models.h). An item folder that holds run.json resumes as
// `texture paint --resume ITEM` would.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "batch/manifest.h"
#include "batch/worker.h"
#include "cli/batch_command.h"
#include "cli/error_print.h"
#include "cli/paint_options.h"
#include "cli/run_state.h"
#include "core/error.h"
#include "core/file_util.h"
#include "models/model_folder.h"
#include "nn/batch_models.h"
#include "pipeline/planned_runs.h"
#include "pipeline/run_manifest.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace texture::cli {
namespace {

// The `texture paint` line that paints the item alone (recorded in its run.json).
struct ItemRun {
  PaintCliOptions options;
  GivenFlags given;
  std::vector<std::string> command_line;
};

ItemRun item_run(const BatchRunOptions& batch_options, const batch::BatchItem& item, const fs::path& dir) {
  ItemRun r;
  PaintCliOptions& o = r.options;
  o = batch_options.paint;
  if (fs::exists(run_manifest_path(dir))) {  // a run an earlier attempt started: as `paint --resume`
    o.resume_dir = dir.string();
    o.mesh.clear();
    r.command_line = {"texture", "paint", "--resume", dir.string()};
    return r;
  }
  r.given = batch_options.given;
  std::vector<std::string>& line = r.command_line;
  line = {"texture", "paint", item.mesh};
  auto flag = [&](const std::string& name, const std::string& value) {
    r.given.insert(name);
    line.push_back("--" + name);
    line.push_back(value);
  };
  o.mesh = item.mesh;
  o.run_dir = dir.string();
  o.prompt = item.prompt;
  flag("prompt", item.prompt);
  if (item.seed) o.seed = *item.seed, flag("seed", std::to_string(*item.seed));
  if (item.views) o.views = *item.views, flag("views", *item.views);
  if (item.concept_dir) o.concept_dir = *item.concept_dir, flag("concept", *item.concept_dir);
  if (item.negative_prompt) o.negative_prompt = *item.negative_prompt, flag("negative-prompt", *item.negative_prompt);
  if (item.fast) {
    o.fast = true;
    r.given.insert("fast");
    line.push_back("--fast");
  }
  if (!item.config.is_null()) {
    // The batch's --config with the item's keys over it, as a file of the item: `texture paint
    // --config ITEM/item-config.json` is the same run.
    json config;
    to_json(config, o.config_file.empty() ? MethodConfig{} : load_method_config(o.config_file));
    config.merge_patch(item.config);
    const fs::path file = dir / "item-config.json";
    write_text_atomically(file, config.dump(2) + "\n");
    o.config_file = file.string();
  }
  // Batch flags the item did not replace, as typed.
  const std::vector<std::string>& typed = batch_options.paint_flags;
  for (std::size_t i = 0; i < typed.size(); ++i) {
    const std::string name = typed[i].substr(2);
    const bool has_value = i + 1 < typed.size() && typed[i + 1].rfind("--", 0) != 0;
    const bool replaced = (name == "config" && !item.config.is_null()) || (name == "seed" && item.seed) ||
                          (name == "views" && item.views) || (name == "concept" && item.concept_dir) ||
                          (name == "negative-prompt" && item.negative_prompt) || (name == "fast" && item.fast) ||
                          name == "retries" || name == "stale-after" || name == "heartbeat";
    if (!replaced) {
      line.push_back(typed[i]);
      if (has_value) line.push_back(typed[i + 1]);
    }
    if (has_value) ++i;
  }
  if (!item.config.is_null()) line.insert(line.end(), {"--config", o.config_file});
  line.insert(line.end(), {"-o", dir.string()});
  return r;
}

// The batch's model folders, checked once before any item is claimed: a missing or wrong folder
// would otherwise fail every item on its own (an error.json each, then the retries), so it stops
// the batch as a bad manifest does, with one line and nothing written. An item with a concept
// paints with the concept's model; the inpainting model is checked when the batch's config
// needs it (an item's own config that needs it fails that item only).
std::string batch_model_problem(const BatchRunOptions& o, const batch::BatchManifest& manifest,
                                const MethodConfig& config) {
  const bool some_item_uses_depth_model =
      o.paint.concept_dir.empty() && std::any_of(manifest.items.begin(), manifest.items.end(),
                                                 [](const batch::BatchItem& i) { return !i.concept_dir; });
  try {
    if (some_item_uses_depth_model) models::ModelFolder::open(o.paint.depth_model, "", 5);
    if (needs_inpainting_model(config)) models::ModelFolder::open(o.paint.inpaint_model, "", 9);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

int run_batch(const BatchRunOptions& batch_options) {
  batch::install_stop_signals();
  const batch::BatchManifest manifest = batch::load_batch_manifest(batch_options.manifest);
  const MethodConfig config = resolve_paint_config(batch_options.paint);  // a bad flag fails before any item
  if (const std::string problem = batch_model_problem(batch_options, manifest, config); !problem.empty()) {
    std::fprintf(stderr, "error: batch: %s\n", one_line_error(problem).c_str());
    return batch::kExitBadManifest;
  }
  BatchModels models;
  const batch::ItemPainter paint = [&](const batch::BatchItem& item, const fs::path& dir) {
    ItemRun r = item_run(batch_options, item, dir);
    PaintCliOptions& o = r.options;
    RunPlan plan = plan_run(o, r.given, r.command_line, "paint");
    const GeneratorLoader load = [&models](const MethodConfig& config,
                                           const DiffusionModelPaths& paths) -> ViewGenerator& {
      return models.generator_for(config, paths);
    };
    return run_planned_paint(o, plan, load).complete;
  };
  batch::WorkerOptions worker;
  worker.retries = batch_options.retries;
  worker.stale_after = batch_options.stale_after;
  worker.heartbeat_every = batch_options.heartbeat_every;
  worker.quiet = batch_options.paint.quiet;
  const int status = batch::run_worker(batch_options.out, manifest, paint, worker);
  if (!batch_options.paint.quiet)
    std::fprintf(stderr, "batch: models loaded %d time(s) in this process\n", models.loads());
  return status;
}

}  // namespace texture::cli
