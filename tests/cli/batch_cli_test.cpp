// `texture batch` through the binary (issue 24): two workers on one folder never paint the same
// item, a kill -9'ed worker's item is taken over and ends as `texture paint` alone would, a
// truncated mesh fails its own item only, a bad manifest stops everything before any work,
// and `batch submit --dry-run` writes the Slurm array script.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "cli/paint_cli_fixtures.h"
#include "core/error.h"
#include "core/method_config.h"
#include "pipeline/run_dir.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using texture::test::shell_quote;

namespace texture {
namespace {

// Two views, tiny models, the fast config: the smallest paint that still inpaints.
const char* const kViews = "0,60,1.5;180,60,1.5";

std::vector<std::string> common_flags(const fs::path& dir, const std::string& views = kViews) {
  std::vector<std::string> flags = {"--config",
                                    test::fast_paint_config(dir).string(),
                                    "--views",
                                    views,
                                    "--turntable-frames",
                                    "2",
                                    "--no-view-images",
                                    "--quiet"};
  for (const auto& a : test::tiny_model_argv()) flags.push_back(a);
  return flags;
}
std::string joined(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) s += " " + shell_quote(w);
  return s;
}

fs::path cow() { return test::cgal_meshes_dir() / "cow.off"; }

// `texture paint` of one item alone; returns its texture.png's bytes.
std::string paint_alone(const fs::path& dir, const std::string& name, const std::string& prompt, int seed,
                        const std::string& views = kViews) {
  const fs::path run = dir / ("alone-" + name);
  std::vector<std::string> args = {cow().string(),       "--prompt", prompt,      "--seed",
                                   std::to_string(seed), "-o",       run.string()};
  const auto r = test::run_cli("paint" + joined(args) + joined(common_flags(dir, views)), 900);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return test::read_text(run / "texture.png");
}

int wait_for(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// "done ID" lines a worker printed, in order.
std::vector<std::string> done_lines(const std::string& log) {
  std::vector<std::string> ids;
  std::stringstream ss(log);
  std::string line;
  while (std::getline(ss, line))
    if (line.rfind("done ", 0) == 0) ids.push_back(line.substr(5));
  return ids;
}

int attempt_files(const fs::path& item) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(item))
    n += std::regex_match(e.path().filename().string(), std::regex("attempt\\.[0-9]+\\.json"));
  return n;
}

json status_json(const fs::path& out) {
  const auto r = test::run_cli("batch status --json " + shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

TEST(BatchCli, TwoWorkersOnOneFolderNeverPaintTheSameItemAndMatchPaintAlone) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("batch_cli_two_workers");
  fs::remove_all(dir / "out");
  const std::map<std::string, std::pair<std::string, int>> items = {
      {"c1", {"a red cow", 1}}, {"c2", {"a blue cow", 2}}, {"c3", {"a red cow", 3}}, {"c4", {"a green cow", 4}}};
  std::string manifest;
  for (const auto& [id, item] : items)
    manifest += json{{"id", id}, {"mesh", cow().string()}, {"prompt", item.first}, {"seed", item.second}}.dump() + "\n";
  test::write_text(dir / "m.jsonl", manifest);
  std::vector<std::string> args = {"batch", "run", (dir / "m.jsonl").string(), "-o", (dir / "out").string()};
  for (const auto& f : common_flags(dir))
    if (f != "--quiet") args.push_back(f);  // the workers say how often they loaded models
  const pid_t a = test::spawn_cli(args, dir / "a.log");
  const pid_t b = test::spawn_cli(args, dir / "b.log");
  ASSERT_GT(a, 0);
  ASSERT_GT(b, 0);
  EXPECT_EQ(wait_for(a), 0) << test::read_text(dir / "a.log");
  EXPECT_EQ(wait_for(b), 0) << test::read_text(dir / "b.log");

  // Every item painted exactly once, by one of the two, in one attempt.
  const auto by_a = done_lines(test::read_text(dir / "a.log")), by_b = done_lines(test::read_text(dir / "b.log"));
  std::map<std::string, int> count;
  for (const auto& id : by_a) ++count[id];
  for (const auto& id : by_b) ++count[id];
  EXPECT_EQ(by_a.size() + by_b.size(), items.size());
  for (const auto& [id, item] : items) {
    EXPECT_EQ(count[id], 1) << id;
    EXPECT_EQ(attempt_files(dir / "out" / "items" / id), 1) << id;
    EXPECT_TRUE(fs::exists(dir / "out" / "items" / id / "report.html")) << id;
    EXPECT_TRUE(fs::exists(dir / "out" / "items" / id / "run.json")) << id;
  }
  const json status = status_json(dir / "out");
  EXPECT_EQ(status["counts"]["done"], 4) << status.dump();
  const std::string gallery = test::read_text(dir / "out" / "index.html");
  for (const auto& [id, item] : items) EXPECT_NE(gallery.find("items/" + id + "/report.html"), std::string::npos);

  // The first item and one painted after another in the same process (its models reused, its
  // prompt and seed changed) are bit-identical to `texture paint` of each alone.
  std::vector<std::string> compared = {by_a.empty() ? by_b.front() : by_a.front()};
  for (const auto* list : {&by_a, &by_b})
    if (list->size() >= 2) {
      compared.push_back(list->back());
      break;
    }
  ASSERT_EQ(compared.size(), 2u) << "one worker painted every item but one; nothing reused models";
  for (const char* log : {"a.log", "b.log"}) {
    const std::string text = test::read_text(dir / log);
    if (!done_lines(text).empty())
      EXPECT_NE(text.find("models loaded 1 time(s) in this process"), std::string::npos) << log << ":\n" << text;
  }
  for (const std::string& id : compared) {
    const auto& [prompt, seed] = items.at(id);
    EXPECT_TRUE(paint_alone(dir, id, prompt, seed) == test::read_text(dir / "out" / "items" / id / "texture.png"))
        << id << ": the batch's texture differs from paint's";
  }
}

TEST(BatchCli, KilledWorkersItemIsTakenOverAndResumesToPaintsResult) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("batch_cli_kill9");
  fs::remove_all(dir / "out");
  const std::string views = "0,60,1.5;120,60,1.5;240,60,1.5";
  test::write_text(
      dir / "m.jsonl",
      json{{"id", "cow"}, {"mesh", cow().string()}, {"prompt", "a wooden cow"}, {"seed", 5}, {"views", views}}.dump() +
          "\n");
  std::vector<std::string> args = {"batch", "run", (dir / "m.jsonl").string(), "-o", (dir / "out").string()};
  for (const auto& f : common_flags(dir)) args.push_back(f);  // the item's views win over --views
  const fs::path item = dir / "out" / "items" / "cow";

  const pid_t pid = test::spawn_cli(args, dir / "killed.log");
  ASSERT_GT(pid, 0);
  bool killed = false;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(600);
  while (std::chrono::steady_clock::now() < deadline) {
    try {
      if (const auto c = load_checkpoint(item); c && c->state.next_view >= 1) {
        ::kill(pid, SIGKILL);
        killed = true;
        break;
      }
    } catch (const Error&) {
    }
    if (::waitpid(pid, &status, WNOHANG) == pid) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!killed) ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(killed) << test::read_text(dir / "killed.log");
  ASSERT_FALSE(fs::exists(item / "done.json")) << "the kill came too late to test anything";
  EXPECT_EQ(status_json(dir / "out")["items"][0]["state"], "pending") << "a dead worker's item is not running";

  const auto again = test::run_cli(joined(args), 900);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(attempt_files(item), 2);
  EXPECT_NE(again.out.find("done cow"), std::string::npos);
  const json s = status_json(dir / "out");
  EXPECT_EQ(s["items"][0]["state"], "done");
  EXPECT_EQ(s["items"][0]["attempts"], 2);
  EXPECT_TRUE(paint_alone(dir, "cow", "a wooden cow", 5, views) == test::read_text(item / "texture.png"))
      << "the resumed item's texture differs from paint's";
}

// An item with "fast": true paints as `texture paint --fast` of it alone, next to a plain item
// in the same process (the models are shared: both use the full VAE, no tiny one is given).
TEST(BatchCli, FastItemPaintsAsPaintFastAlone) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("batch_cli_fast");
  fs::remove_all(dir / "out");
  test::write_text(
      dir / "m.jsonl",
      json{{"id", "quick"}, {"mesh", cow().string()}, {"prompt", "a cow"}, {"seed", 3}, {"fast", true}}.dump() + "\n" +
          json{{"id", "plain"}, {"mesh", cow().string()}, {"prompt", "a cow"}, {"seed", 3}}.dump() + "\n");
  const auto r = test::run_cli("batch run " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                                   shell_quote((dir / "out").string()) + joined(common_flags(dir)),
                               900);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const MethodConfig quick = load_method_config((dir / "out" / "items" / "quick" / "config.json").string());
  const MethodConfig plain = load_method_config((dir / "out" / "items" / "plain" / "config.json").string());
  EXPECT_EQ(quick.diffusion.cache_interval, 3);
  EXPECT_EQ(quick.guide.num_inference_steps, 15);
  EXPECT_EQ(plain.diffusion.cache_interval, 1);
  const fs::path run = dir / "alone-quick";
  const auto alone = test::run_cli(
      "paint" + joined({cow().string(), "--prompt", "a cow", "--seed", "3", "--fast", "-o", run.string()}) +
          joined(common_flags(dir)),
      900);
  ASSERT_EQ(alone.exit_code, 0) << alone.err;
  EXPECT_TRUE(test::read_text(run / "texture.png") == test::read_text(dir / "out" / "items" / "quick" / "texture.png"))
      << "the fast item differs from `texture paint --fast` alone";
}

TEST(BatchCli, TruncatedMeshFailsOnlyItsItemWithItsErrorInStatus) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("batch_cli_truncated");
  fs::remove_all(dir / "out");
  const std::string whole = test::read_text(cow());
  test::write_text(dir / "broken.off", whole.substr(0, whole.size() / 2));
  test::write_text(dir / "m.jsonl",
                   json{{"id", "broken"}, {"mesh", "broken.off"}, {"prompt", "a cow"}, {"seed", 1}}.dump() + "\n" +
                       json{{"id", "good"},
                            {"mesh", cow().string()},
                            {"prompt", "a cow"},
                            {"seed", 1},
                            {"config", {{"atlas", {{"texture_size", 32}}}}}}
                           .dump() +
                       "\n");
  const auto r = test::run_cli("batch run " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                                   shell_quote((dir / "out").string()) + joined(common_flags(dir)),
                               900);
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json s = status_json(dir / "out");
  EXPECT_EQ(s["counts"]["failed"], 1);
  EXPECT_EQ(s["counts"]["done"], 1);
  EXPECT_EQ(s["items"][0]["state"], "failed");
  EXPECT_EQ(s["items"][0]["attempts"], 2) << "tried once, retried once (--retries 1)";
  EXPECT_NE(s["items"][0]["error"].get<std::string>().find("broken.off"), std::string::npos) << s.dump();
  EXPECT_EQ(s["items"][1]["state"], "done");
  // The item's config keys over the batch's --config: its atlas size, the batch's steps.
  const MethodConfig good = load_method_config((dir / "out" / "items" / "good" / "config.json").string());
  EXPECT_EQ(good.atlas.texture_size, 32);
  EXPECT_EQ(good.guide.num_inference_steps, 20);
  EXPECT_EQ(good.camera.render_size, 128);
  const json error = json::parse(test::read_text(dir / "out" / "items" / "broken" / "error.json"));
  EXPECT_EQ(error["exit_status"], 1);
  EXPECT_EQ(error["attempts"], 2);
  const auto text = test::run_cli("batch status " + shell_quote((dir / "out").string()));
  EXPECT_NE(text.out.find("failed"), std::string::npos);
  EXPECT_NE(text.out.find("broken.off"), std::string::npos) << text.out;
  // A second run finds nothing to do: the failed item stays failed, the done one is skipped.
  const auto again = test::run_cli("batch run " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                                       shell_quote((dir / "out").string()) + joined(common_flags(dir)),
                                   900);
  EXPECT_EQ(again.exit_code, 4);
  EXPECT_EQ(again.out.find("done "), std::string::npos) << again.out;
}

TEST(BatchCli, BadManifestIsOneLineExitTwoAndNothingWritten) {
  const fs::path dir = test::temp_dir("batch_cli_bad_manifest");
  fs::remove_all(dir / "out");
  test::write_text(dir / "mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  test::write_text(dir / "m.jsonl", "{\"mesh\": \"mesh.obj\", \"prompt\": \"x\"}\n{\"mesh\": \"mesh.obj\"}\n");
  for (const std::string command : {"run", "submit --array 2 --dry-run"}) {
    const auto r = test::run_cli("batch " + command + " " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                                 shell_quote((dir / "out").string()));
    EXPECT_EQ(r.exit_code, 2) << command << ": " << r.err;
    EXPECT_EQ(r.err, "error: " + (dir / "m.jsonl").string() + ":2: missing field 'prompt'\n") << command;
    EXPECT_FALSE(fs::exists(dir / "out")) << command;
  }
  const auto status = test::run_cli("batch status " + shell_quote((dir / "out").string()));
  EXPECT_EQ(status.exit_code, 1);
  EXPECT_NE(status.err.find("not a batch folder"), std::string::npos) << status.err;
}

// A model folder that is not there would fail every item on its own: the batch stops before
// any item instead, as for a bad manifest (one line, exit 2, nothing written).
TEST(BatchCli, MissingModelFolderStopsTheBatchBeforeAnyItem) {
  const fs::path dir = test::temp_dir("batch_cli_missing_model");
  fs::remove_all(dir / "out");
  test::write_text(dir / "m.jsonl", "{\"id\": \"a\", \"mesh\": \"" + cow().string() +
                                        "\", \"prompt\": \"a cow\"}\n{\"id\": \"b\", \"mesh\": \"" +
                                        cow().string() + "\", \"prompt\": \"a red cow\"}\n");
  std::vector<std::string> flags = common_flags(dir);
  const auto depth = std::find(flags.begin(), flags.end(), "--depth-model");
  ASSERT_NE(depth, flags.end());
  *(depth + 1) = (dir / "no-such-model").string();
  const auto r = test::run_cli("batch run " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                                   shell_quote((dir / "out").string()) + joined(flags),
                               600);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("error: batch: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("no-such-model"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing is written";
}

TEST(BatchCli, SubmitDryRunWritesTheArrayScript) {
  const fs::path dir = test::temp_dir("batch_cli_submit");
  fs::remove_all(dir / "out");
  test::write_text(dir / "mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  test::write_text(dir / "m.jsonl", "{\"mesh\": \"mesh.obj\", \"prompt\": \"a thing\"}\n");
  const auto r = test::run_cli("batch submit " + shell_quote((dir / "m.jsonl").string()) + " -o " +
                               shell_quote((dir / "out").string()) +
                               " --array 3 --steps 7 --dry-run -- --time=01:00:00 --partition=gpu");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path script = dir / "out" / "slurm" / "batch.sbatch";
  const std::string text = test::read_text(script);
  for (const std::string& expected :
       {std::string("#SBATCH --array=0-2\n"), std::string("#SBATCH --requeue\n"),
        std::string("#SBATCH --signal=B:USR1@"),
        "#SBATCH --output=" + (dir / "out").string() + "/slurm/task-%A_%a.log\n",
        std::string(" batch run ") + (dir / "m.jsonl").string() + " -o " + (dir / "out").string() + " --steps 7",
        std::string("scontrol requeue"), std::string("CUDA_VISIBLE_DEVICES=$gpu")})
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  EXPECT_EQ(r.out, "sbatch --parsable --time=01:00:00 --partition=gpu " + script.string() + "\n");
  EXPECT_EQ(std::system(("bash -n " + shell_quote(script.string())).c_str()), 0) << "the script parses";
  EXPECT_TRUE(fs::exists(dir / "out" / "batch.json"));
}

}  // namespace
}  // namespace texture
