// Subcommand registration. Each src/cli/cmd_*.cpp file defines its subcommands and registers
// them with TEXTURE_COMMAND; main.cpp builds the CLI11 app from the registry, so adding a
// command never touches another command's file.
#pragma once

#include <functional>
#include <string>

namespace CLI {
class App;
}

namespace texture::cli {

// `setup` adds one subcommand (with its callback) to the app.
using CommandSetup = std::function<void(CLI::App& app)>;
bool register_command(const std::string& name, CommandSetup setup);
void setup_all_commands(CLI::App& app);

}  // namespace texture::cli

#define TEXTURE_CONCAT_INNER(a, b) a##b
#define TEXTURE_CONCAT(a, b) TEXTURE_CONCAT_INNER(a, b)
#define TEXTURE_COMMAND(name, setup_fn) \
  static const bool TEXTURE_CONCAT(texture_command_registered_, __LINE__) = \
      ::texture::cli::register_command(name, setup_fn)
