// The state a run folder carries (pipeline/run_manifest.h) on the command
// line's side: which flags the user typed, the run a new `paint` / `edit`
// records in RUN/run.json, and what a
// `--resume RUN` takes from it. A flag given again on --resume must name what
// the run recorded (the same mesh, the same model weights, the same config
// value); anything else is a one-line error, because continuing a run with
// other settings would silently mix two runs.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "cli/paint_options.h"
#include "pipeline/run_manifest.h"

namespace CLI {
class App;
}

namespace texture::cli {

// `texture edit` exits with this code when it could apply no edit at all (the
// scribble equals the texture, or no view sees an edited texel at z-normal >=
// trimap.edit_min_z): the output, if any, equals the input.
inline constexpr int kExitNothingEdited = 3;

// The options the user typed, by long name without dashes ("depth-model",
// "seed"), positional ones by name ("mesh").
using GivenFlags = std::set<std::string>;
GivenFlags flags_given(const CLI::App& cmd);
// "texture CMD ARGS..." as parsed (for the record; values of list options keep
// their text).
std::vector<std::string> command_line_of(const CLI::App& cmd);

// `texture edit` only: the texture being edited and the scribbled copy.
struct EditInputs {
  std::string texture, scribble;
};

struct RunPlan {
  RunFolder run;
  RunManifest manifest;         // what RUN/run.json holds (or will hold)
  bool write_manifest = false;  // a new run: write it before the first view
  bool legacy_resume = false;   // --resume of a folder without run.json (flags as before)
  std::string source_run;       // edit: the run folder the edited texture came from, or ""
};

// Resolves everything a `paint` / `edit` run needs and fills `o` (and `edit`)
// with it: on
// --resume from RUN/run.json (checking every flag given against it), for a new
// edit from the run folder of the edited texture, for a concept from its
// recorded base model.
RunPlan plan_run(PaintCliOptions& o, const GivenFlags& given, const std::vector<std::string>& command_line,
                 const std::string& command, EditInputs* edit = nullptr);

// Writes RUN/run.json for a new run (with plan.run.config, which the caller may
// have adjusted).
void record_run(RunPlan& plan);

}  // namespace texture::cli
