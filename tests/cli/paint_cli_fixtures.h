// Shared set-up of the `texture paint` / `texture edit` CLI tests: tiny random-weight models
// made once by the binary itself, a small fast config file, and the Khronos glTF validator.
// No libtorch here: the binary makes the models (`texture make-tiny-model`).
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "support/test_support.h"

namespace texture::test {

// libgomp's default wait policy spins between parallel regions; on a shared, oversubscribed
// CI machine the tiny models' many small ops then cost 5-10x more wall time than they compute
// (measured: 10-view paint of cow 15 s instead of 140 s with load 9 on 2 cores). The child
// processes inherit this; a value set by the user wins.
inline const bool kPassiveOpenMp = [] { return ::setenv("OMP_WAIT_POLICY", "PASSIVE", 0) == 0; }();

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Lines of `text` that are not empty (progress and messages on stderr, one per line).
inline int nonempty_lines(const std::string& text) {
  std::stringstream ss(text);
  std::string line;
  int n = 0;
  while (std::getline(ss, line)) n += !line.empty();
  return n;
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// Tiny depth and inpainting models, made once per build of the binary and shared by the test
// processes (ctest runs each test in its own): made in a private folder, then renamed into
// place, so concurrent tests never see half a model.
inline const std::filesystem::path& cli_tiny_models_dir() {
  static std::once_flag once;
  static std::filesystem::path dir;
  std::call_once(once, [] {
    namespace fs = std::filesystem;
    const auto stamp = fs::last_write_time(test::cli_path()).time_since_epoch().count();
    dir = test::binary_dir() / "test-tmp" / ("cli-tiny-models-" + std::to_string(stamp));
    if (fs::exists(dir / "inpaint" / "model_index.json")) return;
    const fs::path mine = temp_dir("cli-tiny-models-making");
    const auto depth = run_cli("make-tiny-model --kind depth " + shell_quote((mine / "depth").string()));
    const auto inpaint = run_cli("make-tiny-model --kind inpaint --seed 1 " + shell_quote((mine / "inpaint").string()));
    if (depth.exit_code != 0 || inpaint.exit_code != 0) {
      dir = mine / "failed";  // the paint commands then fail with the loader's message
      return;
    }
    std::error_code ec;
    fs::rename(mine, dir, ec);  // fails harmlessly when another process got there first
    if (ec) fs::remove_all(mine, ec);
  });
  return dir;
}

inline std::vector<std::string> tiny_model_argv() {
  return {"--depth-model", (cli_tiny_models_dir() / "depth").string(), "--inpaint-model",
          (cli_tiny_models_dir() / "inpaint").string()};
}
inline std::string tiny_model_args() {
  std::string s;
  for (const auto& a : tiny_model_argv()) s += " " + shell_quote(a);
  return s;
}

// The in-process tests' fast_config (tests/pipeline/pipeline_fixtures.h) as a --config file:
// 128 px renders, 64 px crops, a 64-texel atlas, 20 steps (so the inpainting iterations
// 11..19 still happen), fp32.
inline std::filesystem::path fast_paint_config(const std::filesystem::path& dir) {
  const auto path = dir / "fast.json";
  std::ofstream(path) << R"({"camera": {"render_size": 128}, "crop": {"image_size": 64},)"
                      << R"( "atlas": {"texture_size": 64},)"
                      << R"( "guide": {"num_inference_steps": 20, "dtype": "fp32"}})" << "\n";
  return path;
}

// scripts/validate-gltf.mjs on one file: exit code and report.
inline std::pair<int, std::string> validate_gltf(const std::filesystem::path& file) {
  const auto out = file.parent_path() / "validator-report.txt";
  const std::string cmd = "node " + shell_quote((source_dir() / "scripts" / "validate-gltf.mjs").string()) + " " +
                          shell_quote(file.string()) + " >" + shell_quote(out.string()) + " 2>&1";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out)};
}

// Starts `texture ARGS...` as a child process (stdout/stderr to `log`); returns its pid.
inline pid_t spawn_cli(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> argv_s = {test::cli_path().string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

}  // namespace texture::test
