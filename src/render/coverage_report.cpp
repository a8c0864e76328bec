#include "render/coverage_report.h"

#include <cstdio>

namespace texture {

nlohmann::json coverage_json(const ViewPlanner& planner) {
  nlohmann::json views = nlohmann::json::array();
  int extra = 0;
  for (const CoverageStep& s : planner.steps()) {
    extra += s.extra;
    nlohmann::json v = {{"index", s.index},
                        {"azimuth_deg", s.view.azimuth_deg},
                        {"polar_deg", s.view.polar_deg},
                        {"radius", s.view.radius},
                        {"direction", s.direction},
                        {"new_area_fraction", s.new_area_fraction},
                        {"unseen_fraction", s.unseen_fraction},
                        {"grazing_fraction", s.grazing_fraction},
                        {"extra", s.extra}};
    if (planner.has_region()) {
      v["region_unseen_fraction"] = s.region_unseen_fraction;
      v["region_grazing_fraction"] = s.region_grazing_fraction;
    }
    views.push_back(v);
  }
  nlohmann::json j = {{"unseen_fraction", planner.unseen_fraction()},
                      {"grazing_fraction", planner.grazing_fraction()},
                      {"views_mode", planner.auto_views() ? "auto" : "fixed"},
                      {"extra_views", extra},
                      {"samples", planner.samples().size()},
                      {"method",
                       "area-weighted surface samples tested against "
                       "each view's face-id and depth buffers"},
                      {"enclosed_fraction", planner.enclosed_fraction()},
                      {"fractions_of", "the visible surface (what some camera outside the bounding sphere sees)"},
                      {"enclosure",
                       {{"what", "surface no eye outside the bounding sphere sees (of the whole surface)"},
                        {"directions", planner.outside().directions},
                        {"distances_in_radii", planner.outside().distances},
                        {"cameras", planner.outside().cameras()},
                        {"render_size", planner.outside().render_size},
                        {"seconds", planner.outside().seconds}}},
                      {"measure_seconds", planner.measure_seconds()},
                      {"selection_seconds", planner.selection_seconds()},
                      {"views", views}};
  if (!planner.stop_reason().empty()) j["stop_reason"] = planner.stop_reason();
  if (planner.has_region() && !planner.steps().empty())
    j["region"] = {{"what", "edited texels"},
                   {"area_fraction", planner.region_area_fraction()},
                   {"unseen_fraction", planner.steps().back().region_unseen_fraction},
                   {"grazing_fraction", planner.steps().back().region_grazing_fraction}};
  return j;
}

std::string coverage_summary(const ViewPlanner& planner) {
  int extra = 0;
  for (const CoverageStep& s : planner.steps()) extra += s.extra;
  // What the views saw comes first, as a share of the whole surface: a newcomer reads "unseen
  // 32%" of a vase as a failure, when it is the inside that only its mouth shows.
  const double enclosed = planner.enclosed_fraction();
  const double seen = (1.0 - enclosed) * (1.0 - planner.unseen_fraction());
  char text[512];
  std::snprintf(text, sizeof text,
                "coverage: %zu view(s) (%d extra) saw %.1f%% of the surface (%.2f%% of the visible part only at a "
                "grazing angle); unseen %.2f%% of the visible surface",
                planner.steps().size(), extra, 100.0 * seen, 100.0 * planner.grazing_fraction(),
                100.0 * planner.unseen_fraction());
  std::string out = text;
  if (planner.unseen_fraction() > 0.05 && extra == 0) out += " (--views auto adds views for it)";
  if (enclosed > 0) {
    std::snprintf(text, sizeof text, "; %.2f%% of the surface enclosed (no outside camera sees it)", 100.0 * enclosed);
    out += text;
  }
  // The inside of a vase is no failure of the views: say what happens to it.
  if (enclosed > 0 || planner.unseen_fraction() > 0)
    out += "; what no view saw is filled from the painted surface around it";
  if (planner.has_region() && !planner.steps().empty()) {
    std::snprintf(text, sizeof text, "; edited area: unseen %.2f%%, grazing %.2f%%",
                  100.0 * planner.steps().back().region_unseen_fraction,
                  100.0 * planner.steps().back().region_grazing_fraction);
    out += text;
  }
  return out;
}

}  // namespace texture
