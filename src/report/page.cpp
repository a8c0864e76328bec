#include "report/page.h"

#include "core/file_util.h"
#include "report/page_template.h"
#include "report/web_assets.h"

namespace texture::report {
namespace {

// Inside <script> only "</" can end the block early; JSON allows the escaped
// slash.
std::string script_safe(std::string text) {
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  return text;
}

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::string report_html(const nlohmann::json& data) {
  const std::string three = three_js_source();
  const std::string chart = data.contains("learn") ? chart_js_source() : std::string();
  std::string html;
  html.reserve(three.size() + chart.size() + 1024 * 1024);
  html +=
      "<!doctype html>\n<html lang=\"en\"><head><meta "
      "charset=\"utf-8\">\n<title>";
  html += html_escape(data.value("title", std::string("texture.cpp report")));
  html += "</title>\n<meta name=\"generator\" content=\"texture.cpp\">\n<style>";
  html += page_style();
  html += "</style>\n</head><body>\n";
  html += page_body();
  html += "<script>/* three.js r111 + OrbitControls (Debian libjs-three) */\n" + three + "</script>\n";
  if (!chart.empty()) html += "<script>/* Chart.js (Debian libjs-chart.js) */\n" + chart + "</script>\n";
  html += "<script type=\"application/json\" id=\"report-data\">";
  html += script_safe(data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  html += "</script>\n<script>";
  html += page_script();
  html += "</script>\n</body></html>\n";
  return html;
}

void write_report_html(const std::filesystem::path& path, const nlohmann::json& data) {
  write_text_atomically(path, report_html(data));
}

}  // namespace texture::report
