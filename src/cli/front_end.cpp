// The `texture` front end's part (docs/ARCHITECTURE.md, "Two binaries"). This
// binary holds the torch-free commands only, so that `texture --help`, `info`,
// `convert`, `render`, ... start without loading libtorch and its ~280 shared
// libraries. Every other command is listed in
// --help from cli/network_commands.h, and runs by exec'ing
// texture-nn (the file beside this one) with the same argv: the same pid, stdin
// / stdout / stderr, signals and exit status, as if the user had run
// texture-nn.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>

#include "cli/network_commands.h"
#include "cli/registry.h"

namespace texture::cli {
namespace {


char **saved_argv = nullptr;

// texture-nn beside this executable (build folder or installed bin/); from PATH
// if the kernel does not say where this one is.
std::string network_binary() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("texture-nn") : (exe.parent_path() / "texture-nn").string();
}

// The subcommand: the first argument that is not an option (the top level's
// only options,
// --help and --version, take no value).
const char *command_name(int argc, char **argv) {
  for (int i = 1; i < argc; ++i)
    if (argv[i][0] != '-') return argv[i];
  return nullptr;
}

}  // namespace

void run_in_network_binary() {
  const std::string path = network_binary();
  std::fflush(stdout);
  std::fflush(stderr);
  execvp(path.c_str(), saved_argv);  // returns only on failure
  std::fprintf(stderr,
               "error: cannot run %s (this command needs texture-nn, installed "
               "beside texture): %s\n",
               path.c_str(), std::strerror(errno));
  std::exit(1);
}

void prepare_binary(int argc, char **argv) {
  saved_argv = argv;
  std::set<std::string> forwarded;
  for (const CommandEntry &c : kNetworkCommands) {
    if (is_command_registered(c.name)) continue;  // torch-free: it runs in this binary
    forwarded.insert(c.name);
    register_command(c.name, [name = std::string(c.name), description = std::string(c.description)](CLI::App &app) {
      // Only for --help: a command line naming it was handed to texture-nn
      // before parsing.
      app.add_subcommand(name, description)->allow_extras()->callback([] { run_in_network_binary(); });
    });
  }
  const char *command = command_name(argc, argv);
  if (command && forwarded.count(command)) run_in_network_binary();
}

}  // namespace texture::cli
