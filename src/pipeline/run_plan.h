// The state a run folder carries (pipeline/run_manifest.h) and the rules every caller of a
// paint or edit run follows (the CLI, the batch, the library): which settings were given, the
// run a new `paint` / `edit` records in RUN/run.json, and what a resume takes from it. A
// setting given again on resume must name what the run recorded (the same mesh, the same model
// weights, the same config value); anything else is a one-line error, because continuing a run
// with other settings would silently mix two runs.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "pipeline/paint_request.h"
#include "pipeline/run_manifest.h"

namespace texture {

// The settings given by the caller, by the CLI's long flag name without dashes
// ("depth-model", "seed"; the mesh as "mesh", an edit's inputs as "texture" / "scribble").
using GivenSettings = std::set<std::string>;

// `edit` only: the texture being edited and the scribbled copy.
struct EditInputs {
  std::string texture, scribble;
};

struct RunPlan {
  RunFolder run;
  RunManifest manifest;         // what RUN/run.json holds (or will hold)
  bool write_manifest = false;  // a new run: write it before the first view
  bool legacy_resume = false;   // resume of a folder without run.json (settings as before)
  std::string source_run;       // edit: the run folder the edited texture came from, or ""
};

// Resolves everything a `paint` / `edit` run needs and fills `o` (and `edit`) with it: on
// resume (o.resume_dir) from RUN/run.json, checking every setting given against it; for a new
// edit from the run folder of the edited texture; for a concept from its recorded base model.
// `command` is "paint" or "edit"; `command_line` is recorded as it is.
RunPlan plan_run(PaintRequest& o, const GivenSettings& given, const std::vector<std::string>& command_line,
                 const std::string& command, EditInputs* edit = nullptr);

// Writes RUN/run.json for a new run (with plan.run.config, which the caller may have adjusted).
void record_run(RunPlan& plan);

}  // namespace texture
