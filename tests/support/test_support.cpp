#include "support/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>

namespace fs = std::filesystem;

namespace texture::test {

fs::path source_dir() { return TEXTURE_SOURCE_DIR; }
fs::path binary_dir() { return TEXTURE_BINARY_DIR; }
fs::path cli_path() { return TEXTURE_CLI; }

double bf16_error_scale() {
#if defined(__x86_64__) || defined(__i386__)
  const bool onednn_bf16 =
      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
#else
  const bool onednn_bf16 = false;
#endif
  return onednn_bf16 ? 1.0 : 2.5;
}

fs::path reference_dir() { return source_dir() / "tests" / "fixtures" / "reference"; }
fs::path tools_dir() { return source_dir() / "tests" / "tools"; }

fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::path(TEXTURE_BINARY_DIR) / "test-tmp" / (name + "-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

static std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CliResult run_cli(const std::string& args, int timeout_s) {
  static int counter = 0;
  const fs::path dir = fs::path(TEXTURE_BINARY_DIR) / "test-tmp" / "cli";
  fs::create_directories(dir);
  const std::string stem = std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const fs::path out = dir / (stem + ".out"), err = dir / (stem + ".err");
  // `timeout` turns a hang into exit code 124, which the tests report as a failure.
  const std::string cmd = "timeout " + std::to_string(timeout_s) + " " + shell_quote(TEXTURE_CLI) + " " + args + " >" +
                          shell_quote(out.string()) + " 2>" + shell_quote(err.string()) + " </dev/null";
  const int status = std::system(cmd.c_str());
  CliResult r;
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
    // The shell reports a child killed by signal N as 128 + N.
    r.signaled = r.exit_code > 128 && r.exit_code < 160;
  } else {
    r.signaled = true;
  }
  r.out = slurp(out);
  r.err = slurp(err);
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  return r;
}

fs::path cgal_meshes_dir() {
  static std::once_flag once;
  static fs::path result;
  std::call_once(once, [] {
    const fs::path tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
    const fs::path dest = fs::path(TEXTURE_BINARY_DIR) / "cgal-data";
    const fs::path meshes = dest / "data" / "meshes";
    if (fs::exists(meshes / "cow.off")) {
      result = meshes;
      return;
    }
    if (!fs::exists(tarball)) return;
    // Extracted into a folder of this process, then renamed into place: the test processes ctest
    // runs at once never read, or extract over, a half-written folder (two extracting into one
    // folder made a test see "missing" meshes). A folder there without cow.off is a partial one
    // of an older build: no rename leaves one.
    std::error_code ec;
    if (fs::exists(dest) && !fs::exists(meshes / "cow.off")) fs::remove_all(dest, ec);
    const fs::path mine = fs::path(TEXTURE_BINARY_DIR) / ("cgal-data.tmp." + std::to_string(::getpid()));
    fs::remove_all(mine, ec);
    fs::create_directories(mine);
    const std::string cmd =
        "tar -xzf " + shell_quote(tarball.string()) + " -C " + shell_quote(mine.string()) + " data/meshes 2>/dev/null";
    if (std::system(cmd.c_str()) == 0) fs::rename(mine, dest, ec);  // fails when another process was first
    fs::remove_all(mine, ec);
    if (fs::exists(meshes / "cow.off")) result = meshes;
  });
  return result;
}

bool running_in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

bool gltf_validator_available() {
  return std::system("command -v node >/dev/null 2>&1") == 0 &&
         fs::exists(source_dir() / ".tools" / "node_modules" / "gltf-validator" / "package.json");
}

}  // namespace texture::test
