// The JavaScript libraries the report page embeds, read from their installed
// packages: three.js r111 (Debian libjs-three: three.min.js +
// examples/js/controls/OrbitControls.js) and Chart.js (Debian libjs-chart.js:
// chart.min.js). The folders are found by CMake at build time
// (TEXTURE_THREE_DIR / TEXTURE_CHARTJS_DIR) and can be overridden at run time
// by the environment variables of the same names. A missing library is an Error
// naming the package.
#pragma once

#include <string>

namespace texture::report {

// three.min.js followed by OrbitControls.js (classic scripts: they define
// window.THREE).
std::string three_js_source();
// chart.min.js (window.Chart) for the learn report's loss curve.
std::string chart_js_source();

}  // namespace texture::report
