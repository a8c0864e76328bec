// The coverage of a painting run (issue 18): measured after every view, written
// to RUN/coverage.json, printed at the end, and with `--views auto` the source
// of the extra views. A resumed run records its painted views again, which
// re-derives the same extra views (the planner is deterministic), so the
// checkpoint needs no list of them.
#pragma once

#include <filesystem>
#include <string>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "pipeline/painter.h"
#include "render/view_planner.h"

namespace texture {

class RunCoverage {
 public:
  // `edit_region`: scribble editing; selection and stopping look at the edited
  // texels only (meta channel 1 of `state`). Replays the views [0,
  // state.next_view) into the planner, adding the extra ones to `painter`
  // again.
  RunCoverage(const Mesh &mesh, const MethodConfig &config, const PaintState &state, bool edit_region,
              Painter &painter);

  // Whether view state.next_view exists, after asking the planner for one when
  // the schedule is done (auto mode adds it to the painter).
  bool has_next(const PaintState &state, Painter &painter);
  // After painter.paint_view: measures the view from the painter's frame.
  void record(const Painter &painter, int view_index);
  void write(const std::filesystem::path &run_dir) const;
  std::string summary() const;
  const ViewPlanner &planner() const { return planner_; }

 private:
  ViewPlanner planner_;
};

}  // namespace texture
