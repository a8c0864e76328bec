// `texture paint --progress json` (issue 25): the machine-readable progress front ends read
// (the Blender add-on, blender/texture_cpp/): one JSON object a line on stderr, from "start"
// through "step" and "view" to "done", or "stopped" and on over --resume.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/paint_cli_fixtures.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::shell_quote;

// The JSON lines of stderr; every line that starts with '{' must parse as one object.
std::vector<json> json_lines(const std::string& err) {
  std::vector<json> events;
  std::stringstream ss(err);
  std::string line;
  while (std::getline(ss, line)) {
    if (line.empty() || line[0] != '{') continue;
    json j = json::parse(line, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << line;
    if (!j.is_discarded()) events.push_back(j);
  }
  return events;
}

std::vector<json> of_kind(const std::vector<json>& events, const std::string& kind) {
  std::vector<json> out;
  for (const auto& e : events)
    if (e.at("event") == kind) out.push_back(e);
  return out;
}

std::string paint_args(const fs::path& dir) {
  return "paint " + shell_quote((test::cgal_meshes_dir() / "cow.off").string()) + " --prompt 'a cow' -o " +
         shell_quote((dir / "run").string()) + test::tiny_model_args() + " --config " +
         shell_quote(test::fast_paint_config(dir).string()) + " --steps 3 --turntable-frames 0" +
         " --views '0,60,1.5;180,60,1.5'";
}

TEST(ProgressJsonCli, StartStepsViewsAndStoppedThenResumeToDone) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("progress_json_cli");
  const auto first = test::run_cli(paint_args(dir) + " --progress json --stop-after 1", 600);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const auto events = json_lines(first.err);
  ASSERT_FALSE(events.empty()) << first.err;
  EXPECT_EQ(events.front().at("event"), "start");
  EXPECT_EQ(events.front().at("views"), 2);
  EXPECT_EQ(events.front().at("views_done"), 0);
  EXPECT_EQ(events.back().at("event"), "stopped");
  EXPECT_EQ(events.back().at("views_done"), 1);
  EXPECT_EQ(events.back().at("resume"), (dir / "run").string());
  // No text bar in JSON mode: the bar's "paint: N/M ... elapsed" lines are gone.
  EXPECT_FALSE(std::regex_search(first.err, std::regex("paint: [0-9]+/[0-9]+ "))) << first.err;

  const auto steps = of_kind(events, "step");
  ASSERT_GE(steps.size(), 3u);  // PNDM: steps + 1 iterations
  double last_fraction = 0;
  for (const auto& s : steps) {
    EXPECT_EQ(s.at("view"), 1);
    EXPECT_EQ(s.at("views"), 2);
    EXPECT_GE(s.at("fraction").get<double>(), last_fraction);
    last_fraction = s.at("fraction").get<double>();
    EXPECT_GE(s.at("elapsed").get<double>(), 0.0);
  }
  EXPECT_TRUE(steps.back().at("eta").is_number()) << steps.back();
  const auto views = of_kind(events, "view");
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0].at("view"), 1);
  EXPECT_TRUE(fs::is_regular_file(views[0].at("image").get<std::string>())) << views[0];
  EXPECT_TRUE(fs::is_regular_file(views[0].at("atlas").get<std::string>())) << views[0];
  EXPECT_DOUBLE_EQ(views[0].at("fraction").get<double>(), 0.5);

  const auto second = test::run_cli("paint --resume " + shell_quote((dir / "run").string()) + " --progress json", 600);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const auto resumed = json_lines(second.err);
  ASSERT_FALSE(resumed.empty()) << second.err;
  EXPECT_EQ(resumed.front().at("event"), "start");
  EXPECT_EQ(resumed.front().at("views_done"), 1);
  for (const auto& s : of_kind(resumed, "step")) EXPECT_EQ(s.at("view"), 2);
  EXPECT_EQ(resumed.back().at("event"), "done");
  EXPECT_DOUBLE_EQ(resumed.back().at("fraction").get<double>(), 1.0);
  EXPECT_EQ(resumed.back().at("eta").get<double>(), 0.0);
  EXPECT_TRUE(fs::is_regular_file(resumed.back().at("texture").get<std::string>())) << resumed.back();
}

TEST(ProgressJsonCli, TextProgressHasNoJsonAndAnUnknownFormatIsAnError) {
  TEXTURE_REQUIRE(!test::cgal_meshes_dir().empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("progress_json_cli_text");
  const auto text = test::run_cli(paint_args(dir) + " --stop-after 1", 600);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_TRUE(json_lines(text.err).empty()) << text.err;
  EXPECT_TRUE(std::regex_search(text.err, std::regex("paint: [0-9]+/[0-9]+ "))) << text.err;

  const auto bad = test::run_cli(paint_args(test::temp_dir("progress_json_cli_bad")) + " --progress xml");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_EQ(bad.err.rfind("--progress: xml", 0), 0u) << bad.err;  // CLI11's message, first line
}

}  // namespace
}  // namespace texture
