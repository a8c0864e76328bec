// RUN/summary.json: where a painting run's time and memory went. Written after
// every view (so an interrupted run has one) and at the end:
//   {"kind": "paint" | "edit", "complete", "views_painted", "seconds",
//   "seconds_by_stage": {diffusion, projection, other},
//    "diffusion_parts": {unet_loop, vae, text_encoder, sampling_other, load,
//    ...}, "peak_rss_bytes", "views": [{"view": N (1-based, as views/NN/),
//    "seconds", "diffusion_s", "projection_s", "fit_psnr_db", "skipped"}]}
// Times are of this process; views painted by an earlier call (before --resume)
// keep their entries from the previous summary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace texture::report {

struct ViewTiming {
  int view = 0;  // 1-based
  double seconds = 0, diffusion_s = 0, projection_s = 0;
  double fit_psnr_db = 0;  // the projection's render against the view where it was used (paint/projection.h)
  bool skipped = false;
};

struct RunSummary {
  std::string kind = "paint";  // paint | edit
  bool complete = false;
  int views_painted = 0;
  double seconds = 0;
  std::map<std::string, double> seconds_by_stage;
  std::map<std::string, double> diffusion_parts;
  std::vector<ViewTiming> views;
};

// The process's peak resident set size so far (getrusage), in bytes.
std::uint64_t peak_rss_bytes();

// Views of an earlier summary.json in run_dir with index < first_view
// (1-based), for --resume.
std::vector<ViewTiming> earlier_view_timings(const std::filesystem::path& run_dir, int first_view);

void write_run_summary(const std::filesystem::path& run_dir, const RunSummary& summary);

}  // namespace texture::report
