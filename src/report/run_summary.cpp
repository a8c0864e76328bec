#include "report/run_summary.h"

#include <sys/resource.h>

#include <nlohmann/json.hpp>

#include "core/file_util.h"

namespace fs = std::filesystem;

namespace texture::report {

std::uint64_t peak_rss_bytes() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::uint64_t>(u.ru_maxrss) * 1024;  // Linux reports kilobytes
}

std::vector<ViewTiming> earlier_view_timings(const fs::path& run_dir, int first_view) {
  std::vector<ViewTiming> out;
  std::error_code ec;
  if (!fs::is_regular_file(run_dir / "summary.json", ec)) return out;
  try {
    const auto j = nlohmann::json::parse(read_file_text(run_dir / "summary.json"));
    for (const auto& v : j.at("views")) {
      ViewTiming t;
      t.view = v.at("view").get<int>();
      t.seconds = v.value("seconds", 0.0);
      t.diffusion_s = v.value("diffusion_s", 0.0);
      t.projection_s = v.value("projection_s", 0.0);
      t.fit_psnr_db = v.value("fit_psnr_db", 0.0);
      t.skipped = v.value("skipped", false);
      if (t.view < first_view) out.push_back(t);
    }
  } catch (const std::exception&) {
    // An unreadable summary is rewritten from this call's numbers.
  }
  return out;
}

void write_run_summary(const fs::path& run_dir, const RunSummary& s) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : s.views)
    views.push_back({{"view", v.view},
                     {"seconds", v.seconds},
                     {"diffusion_s", v.diffusion_s},
                     {"projection_s", v.projection_s},
                     {"fit_psnr_db", v.fit_psnr_db},
                     {"skipped", v.skipped}});
  const nlohmann::json j = {{"kind", s.kind},
                            {"complete", s.complete},
                            {"views_painted", s.views_painted},
                            {"seconds", s.seconds},
                            {"seconds_by_stage", s.seconds_by_stage},
                            {"diffusion_parts", s.diffusion_parts},
                            {"peak_rss_bytes", peak_rss_bytes()},
                            {"views", views}};
  write_text_atomically(run_dir / "summary.json", j.dump(2) + "\n");
}

}  // namespace texture::report
