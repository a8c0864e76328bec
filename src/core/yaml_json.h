// YAML config files are read through yaml-cpp and turned into JSON, so that one loader
// (MethodConfig's from_json, with its unknown-key checks) serves both formats.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

namespace texture {

// Parses YAML text; plain scalars become bool / integer / number / string as YAML 1.2's core
// schema reads them. Throws Error("NAME: ...") on a syntax error.
nlohmann::json yaml_to_json(const std::string& text, const std::string& name);

}  // namespace texture
