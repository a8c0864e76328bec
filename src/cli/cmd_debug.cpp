// `texture debug`: verification tools (fixture runners, file inspection). The components
// themselves live beside the code they exercise; this file only builds the command tree.
#include <CLI/CLI.hpp>

#include <map>

#include "cli/debug_registry.h"
#include "cli/network_commands.h"
#include "cli/registry.h"

namespace texture::cli {
namespace {

using Setup = std::function<void(CLI::App&)>;
std::map<std::string, Setup>& components() {
  static std::map<std::string, Setup> c;
  return c;
}
std::map<std::string, Setup>& debug_commands() {
  static std::map<std::string, Setup> c;
  return c;
}

void setup_debug(CLI::App& app) {
  auto* debug = app.add_subcommand("debug", network_command_description("debug"));
  debug->require_subcommand(1);
  auto* run = debug->add_subcommand(
      "run", "Run one component on a reference case file and write its outputs (safetensors)");
  run->require_subcommand(1);
  for (auto& [name, setup] : components()) setup(*run);
  for (auto& [name, setup] : debug_commands()) setup(*debug);
}

}  // namespace

bool register_debug_component(const std::string& name, Setup setup) {
  components()[name] = std::move(setup);
  return true;
}
bool register_debug_command(const std::string& name, Setup setup) {
  debug_commands()[name] = std::move(setup);
  return true;
}

TEXTURE_COMMAND("debug", setup_debug);

}  // namespace texture::cli
