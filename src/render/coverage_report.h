// The coverage of a set of views as JSON (RUN/coverage.json, `texture views
// --json`) and as a summary line. Keys: "unseen_fraction", "grazing_fraction"
// (of the visible surface, after the last view), "enclosed_fraction" (of the whole
// surface: what no outside camera sees, render/enclosure.h; "enclosure" says how it was
// sampled), "views": [{"index", "azimuth_deg",
// "polar_deg", "radius", "direction", "new_area_fraction", "unseen_fraction",
// "grazing_fraction", "extra"}], the settings used and, when the planner has a
// region (editing), "region" with its own fractions.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "render/view_planner.h"

namespace texture {

nlohmann::json coverage_json(const ViewPlanner &planner);
// "coverage: unseen 1.23%, grazing 4.56% of the visible surface after 10 views (3
// extra)".
std::string coverage_summary(const ViewPlanner &planner);

}  // namespace texture
