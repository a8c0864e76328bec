#include "batch/gallery.h"

#include <cstdio>
#include <string>

#include "core/file_util.h"
#include "report/embed.h"

namespace fs = std::filesystem;

namespace texture::batch {
namespace {

std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

void write_gallery(const fs::path& out, const BatchStatus& status) {
  std::string html =
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>texture batch</title>\n<style>"
      "body{font-family:sans-serif;margin:1.5em;background:#fafafa}"
      ".grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(220px,1fr));gap:1em}"
      ".card{background:#fff;border:1px solid #ddd;border-radius:6px;padding:.6em}"
      ".card img{width:100%;aspect-ratio:1;object-fit:contain;background:#fff}"
      ".thumb{width:100%;aspect-ratio:1;background:#eee}"
      ".state{font-weight:bold}.done{color:#2a7a2a}.running{color:#b07000}.failed{color:#b00020}"
      ".pending{color:#666}.prompt{font-size:.9em;margin:.3em 0}.error{color:#b00020;font-size:.8em}"
      "</style></head><body>\n";
  char counts[256];
  std::snprintf(counts, sizeof counts, "%zu items: %d done, %d running, %d pending, %d failed", status.items.size(),
                status.count("done"), status.count("running"), status.count("pending"), status.count("failed"));
  html += "<h1>texture batch</h1><p>" + std::string(counts) + "</p>\n<div class=\"grid\">\n";
  for (const ItemStatus& item : status.items) {
    const fs::path dir = item_dir(out, item.id);
    const std::string link = "items/" + item.id + "/report.html";
    const std::string thumbnail = report::thumbnail_data_uri(dir / "turntable" / "00.png", 256);
    char facts[128];
    std::snprintf(facts, sizeof facts, " &middot; %.1f s &middot; %d attempt%s", item.seconds, item.attempts,
                  item.attempts == 1 ? "" : "s");
    html += "<div class=\"card\">";
    html += thumbnail.empty() ? "<div class=\"thumb\"></div>" : "<img alt=\"\" src=\"" + thumbnail + "\">";
    html += "<div><b>" + escaped(item.id) + "</b> <span class=\"state " + item.state + "\">" + item.state + "</span>" +
            facts + "</div>";
    html += "<div class=\"prompt\">" + escaped(item.prompt) + "</div>";
    if (!item.error.empty()) html += "<div class=\"error\">" + escaped(item.error) + "</div>";
    std::error_code ec;
    if (fs::exists(dir / "report.html", ec)) html += "<a href=\"" + escaped(link) + "\">report</a>";
    html += "</div>\n";
  }
  html += "</div></body></html>\n";
  write_text_atomically(out / "index.html", html);
}

}  // namespace texture::batch
