// report/: base64, the mesh payload (corners, UV seams), summaries and the run
// report page of folders with only some of their files; the missing-library
// error. The browser checks are in tests/report/report_browser_test.cpp.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/method_config.h"
#include "image/image_io.h"
#include "report/embed.h"
#include "report/mesh_payload.h"
#include "report/page.h"
#include "report/run_report.h"
#include "report/run_summary.h"
#include "report/training_record.h"
#include "support/test_support.h"

namespace texture::report {
namespace {
namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A unit square of two triangles; `split` gives the second triangle its own UV
// corners on the shared diagonal (a UV seam there).
Mesh square(bool split) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0.5f}, {0.6f, 0.6f}};
  m.uv_faces =
      split ? std::vector<Eigen::Vector3i>{{0, 1, 2}, {4, 5, 3}} : std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(Base64, MatchesRfc4648Vectors) {
  const char* in[] = {"", "f", "fo", "foo", "foob", "fooba", "foobar"};
  const char* out[] = {"", "Zg==", "Zm8=", "Zm9v", "Zm9vYg==", "Zm9vYmE=", "Zm9vYmFy"};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(base64(in[i], std::strlen(in[i])), out[i]) << in[i];
}

TEST(MeshPayload, OneVertexPerCornerAndSeamsWhereUvsDisagree) {
  MeshPayloadStats shared, split;
  mesh_payload(square(false), &shared);
  const auto j = mesh_payload(square(true), &split);
  EXPECT_EQ(shared.vertices, 4u);
  EXPECT_EQ(shared.triangles, 2u);
  EXPECT_EQ(shared.seam_edges, 4u);  // the square's border only
  EXPECT_EQ(split.vertices, 6u);     // positions 0 and 2 carry two UVs each
  EXPECT_EQ(split.seam_edges, 5u);   // the border and the diagonal
  EXPECT_EQ(j["indices"].get<std::string>().size(), base64(std::vector<std::uint32_t>(6)).size());
}

TEST(Downscale, HalvesByAveragingUntilSmallEnough) {
  Image im(8, 4, 3);
  for (int x = 0; x < 8; ++x)
    for (int c = 0; c < 3; ++c) im.at(x, 0, c) = im.at(x, 1, c) = x % 2;
  const Image d = downscale_to(im, 4);
  EXPECT_EQ(d.width, 4);
  EXPECT_EQ(d.height, 2);
  EXPECT_FLOAT_EQ(d.at(1, 0, 0), 0.5f);
  EXPECT_FLOAT_EQ(d.at(1, 1, 0), 0.f);
}

TEST(RunReport, FolderWithOnlySomeFilesGivesAPageThatShowsThem) {
  const fs::path run = test::temp_dir("report_partial");
  fs::create_directories(run / "views" / "01");
  Image render(32, 32, 3, 0.25f);
  save_png((run / "views" / "01" / "render.png").string(), render);
  std::ofstream(run / "config.json") << R"({"guide": {"prompt": "a red teapot", "seed": 7}})";
  std::ofstream(run / "coverage.json") << R"({"some_new_key": 0.875})";
  std::ofstream(run / "summary.json") << "{not json";
  const std::size_t bytes = write_run_report(run);
  const std::string html = read(run / "report.html");
  EXPECT_EQ(bytes, html.size());
  EXPECT_NE(html.find("a red teapot"), std::string::npos);
  EXPECT_NE(html.find("some_new_key"),
            std::string::npos);  // unknown keys shown generically
  EXPECT_NE(html.find("summary.json could not be read"), std::string::npos);
  EXPECT_NE(html.find("no mesh.glb or views/mesh.glb"), std::string::npos);
  EXPECT_NE(html.find("data:image/jpeg;base64,"),
            std::string::npos);  // view 1's render thumbnail
  EXPECT_NE(html.find("painted 1 of 10 views"), std::string::npos);
  EXPECT_NE(html.find("OrbitControls"),
            std::string::npos);  // three.js is embedded
  EXPECT_EQ(html.find("<script src"), std::string::npos);
}

// The page's data block (page.h), parsed back.
nlohmann::json page_data(const std::string& html) {
  const std::string open = "id=\"report-data\">";
  const auto begin = html.find(open);
  const auto end = html.find("</script>", begin);
  if (begin == std::string::npos || end == std::string::npos) return {};
  return nlohmann::json::parse(html.substr(begin + open.size(), end - begin - open.size()));
}

// Issue 17: with `--views auto` the views after the schedule exist only in
// coverage.json and views/NN/; the page lists them after config.json's ten.
TEST(RunReport, ExtraViewsOfCoverageJsonAreListedAfterTheSchedule) {
  const fs::path run = test::temp_dir("report_extra_views");
  std::ofstream(run / "config.json") << R"({"guide": {"prompt": "a pit"}, "coverage": {"views": "auto"}})";
  nlohmann::json views = nlohmann::json::array();
  const MethodConfig defaults;
  for (std::size_t i = 0; i < defaults.camera.views.size(); ++i)
    views.push_back({{"index", i},
                     {"azimuth_deg", defaults.camera.views[i].azimuth_deg},
                     {"polar_deg", defaults.camera.views[i].polar_deg},
                     {"radius", defaults.camera.views[i].radius},
                     {"extra", false}});
  const int extra_index = static_cast<int>(defaults.camera.views.size());
  views.push_back({{"index", extra_index},
                   {"azimuth_deg", 30.0},
                   {"polar_deg", 165.0},
                   {"radius", 1.25},
                   {"direction", "bottom"},
                   {"extra", true}});
  std::ofstream(run / "coverage.json")
      << nlohmann::json({{"unseen_fraction", 0.001}, {"extra_views", 1}, {"views", views}}).dump();
  const fs::path extra_dir = run / "views" / std::to_string(extra_index + 1);  // "11"
  fs::create_directories(extra_dir);
  save_png((extra_dir / "render.png").string(), Image(32, 32, 3, 0.5f));
  fs::create_directories(run / "views" / "01");
  save_png((run / "views" / "01" / "render.png").string(), Image(32, 32, 3, 0.5f));

  write_run_report(run);
  const auto data = page_data(read(run / "report.html"));
  ASSERT_EQ(data.at("views").size(), defaults.camera.views.size() + 1);
  const auto& v = data["views"].back();
  EXPECT_EQ(v.at("index"), extra_index + 1);
  EXPECT_TRUE(v.value("extra", false));
  EXPECT_FLOAT_EQ(v.at("polar").get<float>(), 165.f);
  EXPECT_FLOAT_EQ(v.at("azimuth").get<float>(), 30.f);
  EXPECT_EQ(v.at("direction"), "bottom");
  EXPECT_TRUE(v.at("painted").get<bool>());
  EXPECT_TRUE(v.at("images").contains("render"));
  EXPECT_FALSE(data["views"][0].value("extra", false));
  EXPECT_NE(data.at("subtitle").get<std::string>().find("painted 2 of 11 views"), std::string::npos);
}

// The run's facts in reading order (not sorted by name).
TEST(RunReport, FactsComeInReadingOrder) {
  const fs::path run = test::temp_dir("report_fact_order");
  std::ofstream(run / "config.json") << R"({"guide": {"prompt": "a red teapot", "seed": 7}})";
  std::ofstream(run / "run.json")
      << R"({"depth_model": {"spec": "sd2-depth", "weights_hash": "fnv1a64:1"}, "inpaint_model": {"spec": "", "folder": ""},)"
      << R"( "concept": "", "command_line": ["texture", "paint", "x.obj"]})";
  std::ofstream(run / "summary.json") << R"({"seconds": 12.5, "peak_rss_bytes": 2e9})";
  std::ofstream(run / "coverage.json") << R"({"unseen_fraction": 0.0125, "grazing_fraction": 0.03, "extra_views": 0})";
  write_run_report(run);
  const auto data = page_data(read(run / "report.html"));
  std::vector<std::string> names;
  for (const auto& kv : data.at("highlights")) names.push_back(kv.at(0).get<std::string>());
  const std::vector<std::string> first = {"prompt",   "seed",        "models", "time (s)", "peak memory (RSS)",
                                          "coverage", "command line"};
  ASSERT_GE(names.size(), first.size());
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + first.size()), first);
  EXPECT_EQ(data["highlights"][2][1],
            nlohmann::json::parse(R"({"depth": {"spec": "sd2-depth", "weights_hash": "fnv1a64:1"}})"));
  EXPECT_EQ(data["highlights"][5][1], "unseen 1.25%, grazing 3.00%, 0 extra view(s)");
  EXPECT_EQ(data["highlights"][6][1], "texture paint x.obj");
}

TEST(RunReport, NotAFolderIsAnError) {
  EXPECT_THROW(write_run_report(test::temp_dir("report_none") / "missing"), Error);
}

TEST(RunReport, DataCannotCloseTheScriptBlock) {
  const std::string html = report_html({{"title", "x"}, {"notes", {"</script><b>"}}});
  const auto data = html.find("id=\"report-data\">");
  ASSERT_NE(data, std::string::npos);
  EXPECT_EQ(html.find("</script><b>", data), std::string::npos);
  EXPECT_NE(html.find("<\\/script><b>", data), std::string::npos);
}

TEST(WebAssets, MissingThreeJsIsAnErrorNamingThePackage) {
  const fs::path empty = test::temp_dir("report_no_three");
  ::setenv("TEXTURE_THREE_DIR", empty.c_str(), 1);
  try {
    report_html({{"title", "x"}});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("libjs-three"), std::string::npos) << e.what();
  }
  ::unsetenv("TEXTURE_THREE_DIR");
}

TEST(RunSummary, KeepsEarlierViewsOnResume) {
  const fs::path run = test::temp_dir("report_summary");
  RunSummary s;
  s.views = {{1, 2.0, 1.5, 0.25, false}, {2, 3.0, 2.5, 0.25, false}, {3, 1.0, 0.5, 0.25, true}};
  s.seconds_by_stage = {{"diffusion", 4.5}};
  write_run_summary(run, s);
  const auto j = nlohmann::json::parse(read(run / "summary.json"));
  EXPECT_EQ(j["views"].size(), 3u);
  EXPECT_GT(j["peak_rss_bytes"].get<double>(), 1e6);
  EXPECT_DOUBLE_EQ(j["seconds_by_stage"]["diffusion"].get<double>(), 4.5);
  const auto earlier = earlier_view_timings(run, 3);  // resuming at view 3 repaints it
  ASSERT_EQ(earlier.size(), 2u);
  EXPECT_EQ(earlier[1].view, 2);
  EXPECT_DOUBLE_EQ(earlier[1].diffusion_s, 2.5);
}

TEST(TrainingRecord, LossesMergeAcrossResumesAndTheConceptPageHasTheChart) {
  const fs::path concept_dir = test::temp_dir("report_concept");
  append_training_losses(concept_dir, 0, {1.f, 0.9f, 0.8f, 0.7f});
  append_training_losses(concept_dir, 2, {0.6f, 0.5f, 0.4f});  // resumed from the step-2 checkpoint
  const auto j = nlohmann::json::parse(read(concept_dir / "training" / "losses.json"));
  EXPECT_EQ(j["step"], nlohmann::json({0, 1, 2, 3, 4}));
  EXPECT_FLOAT_EQ(j["loss"][2].get<float>(), 0.6f);
  save_contact_sheet(concept_dir, std::vector<Image>(10, Image(16, 16, 3, 0.5f)));
  const Image sheet = load_image_rgb((concept_dir / "training" / "contact_sheet.png").string());
  EXPECT_EQ(sheet.width, 8 * 128);
  EXPECT_EQ(sheet.height, 2 * 128);
  write_concept_report(concept_dir);
  const std::string html = read(concept_dir / "report.html");
  EXPECT_NE(html.find("Chart.js"), std::string::npos);
  EXPECT_NE(html.find("\"loss\":[1.0,0.9"), std::string::npos);
}

// `learn --images`: the page lists the photos of training/photos.json; the sheet
// keeps a photo's aspect (fitted on white, not stretched).
TEST(TrainingRecord, PhotoConceptPageListsThePhotosAndTheSheetKeepsTheirAspect) {
  const fs::path concept_dir = test::temp_dir("report_photo_concept");
  save_training_photos(concept_dir,
                       {{"/photos/a.jpg", "alpha", "front", 30, 40}, {"/photos/b.png", "saliency", "", 64, 64}});
  const Image sheet = contact_sheet({Image(64, 32, 3, 0.f)}, 128);
  EXPECT_FLOAT_EQ(sheet.at(64, 8, 0), 1.f);   // white above the landscape photo
  EXPECT_FLOAT_EQ(sheet.at(64, 64, 0), 0.f);  // the photo in the middle
  save_png((concept_dir / "training" / "contact_sheet.png").string(), sheet);
  write_concept_report(concept_dir);
  const auto data = page_data(read(concept_dir / "report.html"));
  const auto& photos = data.at("learn").at("photos");
  ASSERT_EQ(photos.size(), 2u);
  EXPECT_EQ(photos[0]["file"], "a.jpg");
  EXPECT_EQ(photos[0]["height"], 40);
  EXPECT_EQ(photos[0]["direction"], "front");
  EXPECT_EQ(photos[1]["mask"], "saliency");
}

}  // namespace
}  // namespace texture::report
