// Assembles the self-contained report page: style, the embedded libraries, the
// data as one JSON block, the page script (page_template.cpp). The data's keys
// (all optional):
//   title, subtitle, highlights [[name, value]] (shown in this order; the row
//   "command line" as code), files {file name: JSON}, notes [text], camera
//   {fov_deg, look_at}, mesh (mesh_payload.h), texture (data: URI), views
//   [{index, azimuth, polar, radius, direction, extra (a `--views auto` view),
//   painted, seconds, images {render, trimap, input, output, atlas}: data:
//   URIs}], learn {images [data: URI], photos [{file, path, width, height, mask,
//   direction}], losses {step [], loss []}}.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace texture::report {

// The page's HTML. Reads three.js (and Chart.js when data has "learn") from
// their packages (web_assets.h): an Error when they are not installed.
std::string report_html(const nlohmann::json& data);

// Writes report_html(data) atomically (a reader never sees half a page).
void write_report_html(const std::filesystem::path& path, const nlohmann::json& data);

}  // namespace texture::report
