// Shared test helpers: where things are, and running the CLI.
#pragma once

#include <filesystem>
#include <string>

namespace texture::test {

std::filesystem::path source_dir();
std::filesystem::path shared_dir();     // ../shared beside the checkout
std::filesystem::path reference_dir();  // shared_dir() / "reference"
// A fresh, empty temporary directory for one test (removed at process exit is not needed).
std::filesystem::path temp_dir(const std::string& name);

struct CliResult {
  int exit_code = -1;  // -1 when killed by a signal
  bool signaled = false;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs `texture ARGS` (ARGS already shell-quoted), with a timeout in seconds.
CliResult run_cli(const std::string& args, int timeout_s = 300);
std::string shell_quote(const std::string& s);

// Debian's libcgal-demo ships real meshes in a tarball; this extracts it once into the build
// directory and returns data/meshes, or an empty path when the package is missing.
std::filesystem::path cgal_meshes_dir();

}  // namespace texture::test
