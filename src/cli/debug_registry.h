// `texture debug run COMPONENT ...`: each component (unet, vae-encode, trimap, ...) is a
// subcommand of `debug run`, registered from the file that implements it with
// TEXTURE_DEBUG_COMPONENT, the same way top-level commands are registered.
#pragma once

#include <functional>
#include <string>

#include "cli/registry.h"  // TEXTURE_CONCAT

namespace CLI {
class App;
}

namespace texture::cli {

// `setup(run)` adds one subcommand to the `debug run` app.
bool register_debug_component(const std::string& name, std::function<void(CLI::App& run)> setup);
// `setup(debug)` adds a subcommand to `debug` itself (e.g. `debug inspect`).
bool register_debug_command(const std::string& name, std::function<void(CLI::App& debug)> setup);

}  // namespace texture::cli

#define TEXTURE_DEBUG_COMPONENT(name, setup_fn) \
  static const bool TEXTURE_CONCAT(texture_debug_registered_, __LINE__) = \
      ::texture::cli::register_debug_component(name, setup_fn)
#define TEXTURE_DEBUG_COMMAND(name, setup_fn) \
  static const bool TEXTURE_CONCAT(texture_debug_cmd_registered_, __LINE__) = \
      ::texture::cli::register_debug_command(name, setup_fn)
