#include "pipeline/run_coverage.h"

#include "core/error.h"
#include "core/file_util.h"
#include "render/coverage_report.h"

namespace texture {

RunCoverage::RunCoverage(const Mesh &mesh, const MethodConfig &config, const PaintState &state, bool edit_region,
                         Painter &painter)
    : planner_(mesh, config) {
  if (edit_region) planner_.set_region(region_from_texel_mask(planner_.samples(), state.meta, 1));
  for (int v = 0; v < state.next_view; ++v) {
    if (v >= painter.view_count()) {
      const auto extra = planner_.next_extra_view();
      if (!extra)
        fail("resume: the checkpoint has " + std::to_string(state.next_view) +
             " painted views but the view planner stops after " + std::to_string(v) + " (" + planner_.stop_reason() +
             "): the mesh or the coverage config changed");
      painter.add_view(*extra);
    }
    planner_.record(painter.view(v));
  }
}

bool RunCoverage::has_next(const PaintState &state, Painter &painter) {
  if (state.next_view < painter.view_count()) return true;
  const auto extra = planner_.next_extra_view();
  if (!extra) return false;
  painter.add_view(*extra);
  return true;
}

void RunCoverage::record(const Painter &painter, int view_index) {
  if (view_index != static_cast<int>(planner_.steps().size())) fail("coverage: views recorded out of order");
  planner_.record(painter.view(view_index), painter.last_frame());
}

void RunCoverage::write(const std::filesystem::path &run_dir) const {
  write_text_atomically(run_dir / "coverage.json", coverage_json(planner_).dump(2) + "\n");
}

std::string RunCoverage::summary() const {
  std::string line = coverage_summary(planner_);
  if (planner_.auto_views() && !planner_.stop_reason().empty()) line += "; auto views: " + planner_.stop_reason();
  return line;
}

}  // namespace texture
