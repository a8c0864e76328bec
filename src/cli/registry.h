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
bool is_command_registered(const std::string& name);
void setup_all_commands(CLI::App& app);

// What differs between the two binaries (docs/ARCHITECTURE.md, "Two binaries"): the torch-free
// `texture` links front_end.cpp, `texture-nn` links nn_binary.cpp. main() calls this first; the
// front end may replace the process with texture-nn here (a network command) and not return.
void prepare_binary(int argc, char** argv);
// Runs this very command line in texture-nn instead (the front end, for a torch-free command
// that turns out to need libtorch, e.g. `project` with projection.solver "adam"). Does not
// return; in texture-nn itself it is an error.
[[noreturn]] void run_in_network_binary();

}  // namespace texture::cli

#define TEXTURE_CONCAT_INNER(a, b) a##b
#define TEXTURE_CONCAT(a, b) TEXTURE_CONCAT_INNER(a, b)
#define TEXTURE_COMMAND(name, setup_fn) \
  static const bool TEXTURE_CONCAT(texture_command_registered_, __LINE__) = \
      ::texture::cli::register_command(name, setup_fn)
