// A planned paint or edit run (pipeline/run_plan.h) carried out: the mesh prepared first (a bad
// mesh fails before seconds of model loading), the models loaded, RUN/run.json written before
// the first view, every view painted (pipeline/paint_run.h). `texture paint`, `texture edit`,
// the batch and the library's paint() / edit() all run these, so a run is the same run from each.
// The generator comes from the caller (nn/ loads the diffusion models; a batch reuses them).
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "paint/edit_tally.h"
#include "pipeline/paint_request.h"
#include "pipeline/paint_run.h"
#include "pipeline/run_plan.h"

namespace texture {

// The generator for a run's config and models; it must outlive the run.
using GeneratorLoader = std::function<ViewGenerator&(const MethodConfig&, const DiffusionModelPaths&)>;

struct RunHooks {
  // Once the models are loaded, before RUN/run.json is written (the CLI prints them).
  std::function<void(const ViewGenerator&)> on_models_loaded;
  // Every sampling step (view, views, step, steps; view 0-based) and before each view whether
  // to stop (the run stays resumable), as PaintJob's.
  std::function<void(int, int, int, int)> on_step;
  std::function<bool()> should_stop;
};

// `texture paint`: RUN/mesh.glb (or mesh.ply with vertex colours) once complete.
PaintOutcome run_planned_paint(const PaintRequest& o, RunPlan& plan, const GeneratorLoader& load,
                               const RunHooks& hooks = {});

struct EditOutcome {
  PaintOutcome paint;
  std::string output;               // RUN/texture.png (RUN/mesh.ply for vertex colours), once complete
  bool scribble_unchanged = false;  // the scribble equals the texture: nothing ran, no run.json
  std::optional<EditTally> tally;   // scribble editing, once complete: edited texels refined / pending
};

// `texture edit` (METHOD.md s6): text refinement of `inputs.texture` (the whole texture starts as
// refine), scribble editing when `inputs.scribble` is given (only around the changed texels), or
// with projection.target vertex the refinement of the mesh's own vertex colours.
EditOutcome run_planned_edit(const PaintRequest& o, RunPlan& plan, const EditInputs& inputs,
                             const GeneratorLoader& load, const RunHooks& hooks = {});

}  // namespace texture
