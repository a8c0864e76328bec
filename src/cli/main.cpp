// texture / texture-nn: the command line. Each subcommand lives in its own cmd_*.cpp file.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <map>
#include <new>

#include "cli/error_print.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/memory.h"

namespace texture::cli {
namespace {
std::map<std::string, CommandSetup>& registry() {
  static std::map<std::string, CommandSetup> commands;  // sorted: --help lists them by name
  return commands;
}
}  // namespace

bool register_command(const std::string& name, CommandSetup setup) {
  registry()[name] = std::move(setup);
  return true;
}

bool is_command_registered(const std::string& name) { return registry().count(name) != 0; }

void setup_all_commands(CLI::App& app) {
  for (auto& [name, setup] : registry()) setup(app);
}

}  // namespace texture::cli

int main(int argc, char** argv) {
  texture::keep_freed_memory_for_reuse();
  texture::cli::prepare_binary(argc, argv);
  CLI::App app{"texture.cpp: text-guided texturing of 3D meshes (TEXTure) in native C++"};
  app.set_version_flag("--version", std::string("texture ") + TEXTURE_VERSION);
  app.require_subcommand(1);
  bool verbose = false;  // global: `texture --verbose CMD` or `texture CMD ... --verbose`
  app.add_flag("--verbose", verbose, "On an error, print the full message (e.g. libtorch's stack trace)");
  app.fallthrough();
  texture::cli::setup_all_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const texture::Error& e) {
    return texture::cli::print_error(e, verbose);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {  // c10::Error among them: several lines of text
    return texture::cli::print_error(e, verbose);
  }
  return 0;
}
