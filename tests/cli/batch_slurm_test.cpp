// `texture batch submit` against a real one-node Slurm (issue 24; scripts/slurm/start.sh, which
// CI starts before ctest): 6 tiny-model items over an array of 3, one task cancelled mid-item,
// the job submitted again; every item ends done, bit-identical to `texture paint` alone.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "cli/paint_cli_fixtures.h"
#include "core/error.h"
#include "pipeline/run_dir.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using texture::test::shell_quote;

namespace texture {
namespace {

// stdout of a shell command, and its exit status.
std::pair<int, std::string> shell(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen((command + " 2>/dev/null").c_str(), "r");
  if (!pipe) return {-1, ""};
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

bool slurm_running() {
  const auto [code, out] = shell("scontrol ping");
  return code == 0 && out.find("UP") != std::string::npos;
}

bool job_finished(const std::string& job) { return shell("squeue -h -j " + job).second.empty(); }

void wait_for_job(const std::string& job) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(30);
  while (!job_finished(job) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(job_finished(job)) << "job " << job << " still queued";
}

TEST(BatchSlurm, ArrayJobWithACancelledTaskEndsEveryItemAsPaintAlone) {
  TEXTURE_REQUIRE(slurm_running(), "a running Slurm (eval \"$(scripts/slurm/start.sh)\")");
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("batch_slurm");
  fs::remove_all(dir / "out");
  const fs::path out = dir / "out";
  const std::string mesh = (test::cgal_meshes_dir() / "cow.off").string();
  const std::string views = "0,60,1.5;120,60,1.5;240,60,1.5";
  const char* prompts[] = {"a red cow", "a blue cow", "a wooden cow"};
  std::string manifest;
  for (int i = 0; i < 6; ++i)
    manifest +=
        json{{"id", "cow" + std::to_string(i)}, {"mesh", mesh}, {"prompt", prompts[i % 3]}, {"seed", i}}.dump() + "\n";
  test::write_text(dir / "m.jsonl", manifest);
  std::string flags = " --config " + shell_quote(test::fast_paint_config(dir).string()) + " --views " +
                      shell_quote(views) + " --turntable-frames 2 --no-view-images" + test::tiny_model_args();
  const std::string submit = "batch submit " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                             shell_quote(out.string()) + " --array 3" + flags + " -- --cpus-per-task=1";

  const auto first = test::run_cli(submit);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const std::string job = first.out.substr(0, first.out.find('\n'));
  ASSERT_TRUE(std::regex_match(job, std::regex("[0-9]+"))) << first.out;

  // Cancel task 0 as soon as its item has a checkpoint and is not done.
  const fs::path log = out / "slurm" / ("task-" + job + "_0.log");
  const std::regex claimed("batch: (cow[0-9]): attempt [0-9]+ on");
  std::string cancelled_item;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(20);
  while (cancelled_item.empty() && std::chrono::steady_clock::now() < deadline && !job_finished(job)) {
    const std::string text = test::read_text(log);
    std::string current;
    for (std::sregex_iterator it(text.begin(), text.end(), claimed), end; it != end; ++it) current = (*it)[1];
    if (!current.empty()) {
      const fs::path item = out / "items" / current;
      try {
        const auto c = load_checkpoint(item);
        if (c && c->state.next_view >= 1 && !fs::exists(item / "done.json")) {
          ASSERT_EQ(shell("scancel " + job + "_0").first, 0);
          cancelled_item = current;
        }
      } catch (const Error&) {
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_FALSE(cancelled_item.empty()) << "task 0 never was mid-item: " << test::read_text(log);
  wait_for_job(job);

  // Submitted again, the job finishes what is left.
  const auto second = test::run_cli(submit);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const std::string job2 = second.out.substr(0, second.out.find('\n'));
  wait_for_job(job2);

  const auto status = test::run_cli("batch status --json " + shell_quote(out.string()));
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const json s = json::parse(status.out);
  EXPECT_EQ(s["counts"]["done"], 6) << s.dump(2);
  for (const json& item : s["items"])
    if (item["id"] == cancelled_item) EXPECT_GE(item["attempts"], 2) << "the cancelled item was painted again";
  for (int i = 0; i < 6; ++i) {
    const std::string id = "cow" + std::to_string(i);
    const fs::path alone = dir / ("alone-" + id);
    const auto r =
        test::run_cli("paint " + shell_quote(mesh) + " --prompt " + shell_quote(prompts[i % 3]) + " --seed " +
                          std::to_string(i) + " -o " + shell_quote(alone.string()) + flags + " --quiet",
                      900);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(test::read_text(alone / "texture.png") == test::read_text(out / "items" / id / "texture.png"))
        << id << ": the batch's texture differs from paint's";
  }
}

}  // namespace
}  // namespace texture
