#include "pipeline/run_record.h"

#include <cstdio>

#include "io/glb_export.h"
#include "paint/vertex_colors.h"
#include "report/run_report.h"

namespace fs = std::filesystem;

namespace texture {

RunRecorder::RunRecorder(const fs::path& run_dir, const Mesh& mesh, int first_view, bool quiet, const std::string& kind)
    : run_dir_(run_dir), mesh_(mesh), quiet_(quiet) {
  summary_.kind = kind;
  summary_.views = report::earlier_view_timings(run_dir, first_view + 1);
  summary_.views_painted = static_cast<int>(summary_.views.size());
  const fs::path prepared = report::prepared_mesh_path(run_dir);
  std::error_code ec;
  try {
    if (!fs::exists(prepared, ec)) {
      fs::create_directories(prepared.parent_path());
      save_glb(prepared.string(), mesh, nullptr);
    }
  } catch (const std::exception& e) {
    if (!quiet_) std::fprintf(stderr, "report: warning: %s\n", e.what());
  }
}

void RunRecorder::view_done(int view_index, double seconds, double diffusion_s, double projection_s, double fit_psnr_db,
                            bool skipped) {
  summary_.views.push_back({view_index + 1, seconds, diffusion_s, projection_s, fit_psnr_db, skipped});
  ++summary_.views_painted;
}

void RunRecorder::show_vertex_colors(const Image& colors) {
  if (!coloured_) coloured_ = mesh_;
  coloured_->colors = vertex_colors_of(colors, mesh_.positions.size());
}

void RunRecorder::write(bool complete, double seconds, const std::map<std::string, double>& seconds_by_stage,
                        const std::map<std::string, double>& diffusion_parts, const Image* atlas) {
  summary_.complete = complete;
  summary_.seconds = seconds;
  summary_.seconds_by_stage = seconds_by_stage;
  summary_.diffusion_parts = diffusion_parts;
  try {
    report::write_run_summary(run_dir_, summary_);
    report::write_run_report(run_dir_, coloured_ ? &*coloured_ : &mesh_, atlas);
  } catch (const std::exception& e) {
    if (!quiet_ && !warned_)
      std::fprintf(stderr,
                   "report: warning: %s (the run goes on; rebuild the page "
                   "with `texture report %s`)\n",
                   e.what(), run_dir_.string().c_str());
    warned_ = true;
  }
}

}  // namespace texture
