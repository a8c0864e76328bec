#include "report/web_assets.h"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/error.h"
#include "core/file_util.h"

namespace fs = std::filesystem;

#ifndef TEXTURE_THREE_DIR
#define TEXTURE_THREE_DIR "/usr/share/javascript/three"
#endif
#ifndef TEXTURE_CHARTJS_DIR
#define TEXTURE_CHARTJS_DIR "/usr/share/javascript/chart.js"
#endif

namespace texture::report {
namespace {

// The first folder (environment, then build-time) holding every one of `files`.
fs::path find_library_dir(const char* env_name, const char* built_in, const std::vector<std::string>& files,
                          const std::string& package) {
  // An explicit override is authoritative: a wrong $TEXTURE_THREE_DIR is an
  // error, not a fallback.
  const char* env = std::getenv(env_name);
  const fs::path dir = env && *env ? fs::path(env) : fs::path(built_in);
  for (const auto& f : files)
    if (!fs::is_regular_file(dir / f))
      fail((dir / f).string() + " not found: install " + package + " (scripts/install-deps.sh)" +
           (env && *env ? " or fix $" : " or set $") + env_name);
  return dir;
}

std::string read_all(const fs::path& dir, const std::vector<std::string>& files) {
  std::string out;
  for (const auto& f : files) {
    out += read_file_text(dir / f);
    out += "\n";
  }
  return out;
}

}  // namespace

std::string three_js_source() {
  const std::vector<std::string> files = {"three.min.js", "examples/js/controls/OrbitControls.js"};
  return read_all(find_library_dir("TEXTURE_THREE_DIR", TEXTURE_THREE_DIR, files, "Debian's libjs-three"), files);
}

std::string chart_js_source() {
  const std::vector<std::string> files = {"chart.min.js"};
  return read_all(find_library_dir("TEXTURE_CHARTJS_DIR", TEXTURE_CHARTJS_DIR, files, "Debian's libjs-chart.js"),
                  files);
}

}  // namespace texture::report
