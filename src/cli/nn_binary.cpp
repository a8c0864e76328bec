// texture-nn's part (docs/ARCHITECTURE.md, "Two binaries"): every command, with
// libtorch. The `texture` front end execs this binary for the commands it does
// not hold; at build time this binary writes the table of its commands that the
// front end's --help lists.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "cli/registry.h"
#include "paint_adam/projection_adam.h"

namespace texture::cli {
namespace {

std::string cpp_string(const std::string &s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// `texture-nn --write-command-table FILE`: {"name", "description"}, lines for
// front_end.cpp. FILE is left alone when unchanged, so the front end is not
// recompiled for nothing.
void write_command_table(const std::string &path) {
  CLI::App app;
  setup_all_commands(app);
  std::ostringstream table;
  for (const CLI::App *sub : app.get_subcommands([](CLI::App *) { return true; }))
    table << "{" << cpp_string(sub->get_name()) << ", " << cpp_string(sub->get_description()) << "},\n";
  std::ifstream old(path);
  std::stringstream old_text;
  old_text << old.rdbuf();
  if (old && old_text.str() == table.str()) return;
  std::ofstream out(path, std::ios::trunc);
  out << table.str();
  if (!out.flush()) {
    std::fprintf(stderr, "error: cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

}  // namespace

void prepare_binary(int argc, char **argv) {
  install_adam_projection();
  if (argc == 3 && std::string(argv[1]) == "--write-command-table") {
    write_command_table(argv[2]);
    std::exit(0);
  }
}

void run_in_network_binary() {
  std::fprintf(stderr, "error: internal: this command cannot run in texture-nn either\n");
  std::exit(1);
}

}  // namespace texture::cli
