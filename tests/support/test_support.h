// Shared test helpers: where things are, and running the CLI.
#pragma once

#include <filesystem>
#include <string>

namespace texture::test {

std::filesystem::path source_dir();
std::filesystem::path binary_dir();  // the build folder
std::filesystem::path cli_path();    // the built `texture` front end
// The reference fixtures in the repository (tests/fixtures/reference, README.md there).
std::filesystem::path reference_dir();
// The project's independent checkers (tests/tools/*.py: Python 3 with numpy and Pillow).
std::filesystem::path tools_dir();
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

// CI=true in the environment (.ci/run under CI). There every tool and data package that
// scripts/install-deps.sh installs must be present, so TEXTURE_REQUIRE fails instead of skipping.
bool running_in_ci();
// The tests' bf16 bounds were measured where libtorch runs bf16 through oneDNN (x86 with
// AVX-512 BW/VL/DQ). Without it (AVX2-only CPUs, most laptops) libtorch 1.13 uses its own bf16
// kernels, whose errors were measured up to 2.1x those bounds (AMD EPYC, AVX2, 2026-12-22):
// this returns 1 there and 2.5 elsewhere, the factor the bf16 bounds are multiplied by.
double bf16_error_scale();
// node and the Khronos glTF validator (scripts/install-deps.sh puts it in .tools/).
bool gltf_validator_available();

}  // namespace texture::test

// At the top of a test: without `available`, skip on a developer's machine (saying what is
// missing) and fail under CI, so a test never passes by quietly checking nothing there.
#define TEXTURE_REQUIRE(available, what)                                                                  \
  do {                                                                                                    \
    if (!(available)) {                                                                                   \
      if (::texture::test::running_in_ci()) FAIL() << (what) << " is missing, and CI=true requires it";   \
      GTEST_SKIP() << (what) << " is missing (scripts/install-deps.sh installs it)";                      \
    }                                                                                                     \
  } while (0)
