// The run report in a real browser (issue 17): headless Chromium (Debian's
// `chromium`, WebGL on SwiftShader) opens RUN/report.html of a tiny-model paint
// run from file://, the page logs no errors and reaches "ready"; a screenshot
// of its viewer at #view=AZ,POLAR,R (unlit, the viewer alone) matches `texture
// render` of the same view (silhouette IoU >= 0.98, colour PSNR >= 30 dB inside
// both silhouettes), and the same comparison fails for a V-flipped texture.
// Without chromium the test skips, except under CI=true, where it fails
// (install-deps.sh installs chromium).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include "cli/paint_cli_fixtures.h"
#include "image/image_io.h"
#include "io/mesh_io.h"
#include "io/ply_export.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

std::string chromium_binary() {
  if (const char* c = std::getenv("CHROMIUM"); c && *c) return c;
  return "/usr/bin/chromium";
}

bool require_chromium() {
  if (fs::exists(chromium_binary())) return true;
  const char* ci = std::getenv("CI");
  if (ci && std::string(ci) == "true")
    ADD_FAILURE() << chromium_binary() << " is missing (CI=true): run scripts/install-deps.sh";
  return false;
}

struct BrowserRun {
  int exit_code = -1;
  std::string out, err;
  double seconds = 0;
};

// One headless Chromium call; `what` is e.g. "--dump-dom" or
// "--screenshot=FILE".
BrowserRun chromium(const std::string& what, const std::string& url, const fs::path& work, int size) {
  const fs::path out = work / "chromium.out", err = work / "chromium.err";
  const std::string cmd = "timeout 120 " + shell_quote(chromium_binary()) +
                          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                          "--disable-background-networking"
                          " --disable-component-update --disable-sync --use-angle=swiftshader "
                          "--enable-unsafe-swiftshader"
                          " --hide-scrollbars --force-device-scale-factor=1 "
                          "--enable-logging=stderr --v=0 --virtual-time-budget=20000"
                          " --user-data-dir=" +
                          shell_quote((work / "profile").string()) + " --window-size=" + std::to_string(size) + "," +
                          std::to_string(size) + " " + what + " " + shell_quote(url) + " >" +
                          shell_quote(out.string()) + " 2>" + shell_quote(err.string());
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  BrowserRun r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = test::read_text(out);
  r.err = test::read_text(err);
  return r;
}

std::string file_url(const fs::path& p) { return "file://" + fs::absolute(p).string(); }

// The README's screenshot shows the page's run folder and model folders: the docs paint runs in
// a neutral folder (TMPDIR/texture.cpp, run folder runs/vase), not in this build's test folder.
fs::path paint_in_neutral_folder(const fs::path& config) {
  const fs::path neutral = fs::temp_directory_path() / "texture.cpp";
  fs::remove_all(neutral);
  fs::create_directories(neutral / "models");
  for (const char* f : {"vase.obj", "vase.mtl", "vase_texture.png"})
    fs::copy_file(test::source_dir() / "examples" / f, neutral / f);
  for (const char* m : {"depth", "inpaint"})
    fs::copy(test::cli_tiny_models_dir() / m, neutral / "models" / (std::string("tiny-") + m),
             fs::copy_options::recursive);
  fs::copy_file(config, neutral / "fast.json");
  const std::string cmd =
      "cd " + shell_quote(neutral.string()) + " && timeout 600 " + shell_quote(test::cli_path().string()) +
      " paint vase.obj --prompt 'a blue vase' -o runs/vase --depth-model models/tiny-depth"
      " --inpaint-model models/tiny-inpaint --config fast.json --turntable-frames 0 >paint.log 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << test::read_text(neutral / "paint.log");
  return neutral / "runs" / "vase" / "report.html";
}

// Console errors and uncaught exceptions, as Chromium's stderr log shows them.
std::vector<std::string> console_errors(const std::string& log) {
  std::vector<std::string> out;
  std::regex line(R"([^\n]*(ERROR:CONSOLE|Uncaught)[^\n]*)");
  for (std::sregex_iterator it(log.begin(), log.end(), line), end; it != end; ++it) out.push_back(it->str());
  return out;
}

std::string body_attribute(const std::string& dom, const std::string& name) {
  std::smatch m;
  if (std::regex_search(dom, m, std::regex("<body[^>]*" + name + "=\"([^\"]*)\""))) return m[1];
  return {};
}

struct Match {
  double iou = 0, psnr = 0;
};

// Silhouette of the page: pixels equal (within 1/255) in its white- and
// black-background shots. Reference silhouette: `texture render --what mask`.
// PSNR over pixels inside both.
Match compare(const Image& page_white, const Image& page_black, const Image& ref_color, const Image& ref_mask) {
  Match m;
  long inter = 0, uni = 0;
  double se = 0;
  long n = 0;
  for (int y = 0; y < ref_mask.height; ++y)
    for (int x = 0; x < ref_mask.width; ++x) {
      float d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(page_white.at(x, y, c) - page_black.at(x, y, c)));
      const bool page = d<1.5f / 255.f, ref = ref_mask.at(x, y, 0)> 0.5f;
      inter += page && ref;
      uni += page || ref;
      if (page && ref)
        for (int c = 0; c < 3; ++c) {
          const double e = page_white.at(x, y, c) - ref_color.at(x, y, c);
          se += e * e;
          ++n;
        }
    }
  m.iou = uni ? static_cast<double>(inter) / uni : 0;
  m.psnr = n ? 10 * std::log10(1.0 / std::max(se / n, 1e-12)) : 0;
  return m;
}

class ReportInBrowser : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(test::temp_dir("report_browser"));
    run_ = new fs::path(*dir_ / "run");
    const std::string mesh = (test::source_dir() / "examples" / "vase.obj").string();
    paint_ = new test::CliResult(test::run_cli("paint " + shell_quote(mesh) + " --prompt 'a blue vase' -o " +
                                                   shell_quote(run_->string()) + test::tiny_model_args() +
                                                   " --config " + shell_quote(test::fast_paint_config(*dir_).string()) +
                                                   " --turntable-frames 0",
                                               600));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete run_;
    delete paint_;
  }

  // Screenshots of `page` at `view` on white and black, and the renders of the
  // same view.
  Match screenshot_match(const fs::path& page, const std::string& view, const fs::path& texture,
                         const std::string& tag) {
    constexpr int kSize = 256;
    const fs::path work = *dir_ / tag;
    fs::create_directories(work);
    Image shots[2];
    const char* bgs[2] = {"ffffff", "000000"};
    for (int i = 0; i < 2; ++i) {
      const fs::path shot = work / (std::string("page_") + bgs[i] + ".png");
      const auto r = chromium("--screenshot=" + shell_quote(shot.string()),
                              file_url(page) + "#view=" + view + "&solo&bg=" + bgs[i], work, kSize);
      EXPECT_EQ(r.exit_code, 0) << r.err;
      EXPECT_TRUE(console_errors(r.err).empty()) << r.err;
      shots[i] = load_image_rgb(shot.string());
      EXPECT_EQ(shots[i].width, kSize);
      EXPECT_EQ(shots[i].height, kSize);
    }
    const std::string mesh = shell_quote((*run_ / "mesh.glb").string());
    const std::string common = " --view " + view + " --size " + std::to_string(kSize) + " --texture " +
                               shell_quote((*run_ / "texture.png").string());
    const auto rc = test::run_cli("render " + mesh + common + " --what color -o " +
                                  shell_quote((work / "render_color.png").string()));
    const auto rm = test::run_cli("render " + mesh + common + " --what mask -o " +
                                  shell_quote((work / "render_mask.png").string()));
    EXPECT_EQ(rc.exit_code, 0) << rc.err;
    EXPECT_EQ(rm.exit_code, 0) << rm.err;
    if (shots[0].width != kSize || shots[1].width != kSize || rc.exit_code || rm.exit_code) return {};
    (void)texture;
    return compare(shots[0], shots[1], load_image_rgb((work / "render_color.png").string()),
                   load_image((work / "render_mask.png").string()));
  }

  static fs::path* dir_;
  static fs::path* run_;
  static test::CliResult* paint_;
};
fs::path* ReportInBrowser::dir_ = nullptr;
fs::path* ReportInBrowser::run_ = nullptr;
test::CliResult* ReportInBrowser::paint_ = nullptr;

TEST_F(ReportInBrowser, PageOfATinyRunLoadsWithoutErrors) {
  ASSERT_EQ(paint_->exit_code, 0) << paint_->err;
  if (!require_chromium()) GTEST_SKIP() << "chromium missing (apt install chromium)";
  const fs::path page = *run_ / "report.html";
  ASSERT_TRUE(fs::is_regular_file(page));
  for (const char* f : {"summary.json", "views/mesh.glb"}) EXPECT_TRUE(fs::is_regular_file(*run_ / f)) << f;
  const std::string html = test::read_text(page);
  // Self-contained: no external scripts, styles or images.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);

  const auto r = chromium("--dump-dom", file_url(page), *dir_, 1280);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(body_attribute(r.out, "data-status"), "ready") << r.err;
  EXPECT_EQ(body_attribute(r.out, "data-errors"), "0") << r.out.substr(0, 2000);
  EXPECT_TRUE(console_errors(r.err).empty()) << r.err;
  // Every painted view is listed (10 buttons) and the facts name the prompt.
  const std::regex button("<button");
  EXPECT_EQ(std::distance(std::sregex_iterator(r.out.begin(), r.out.end(), button), std::sregex_iterator()), 10);
  EXPECT_NE(r.out.find("a blue vase"), std::string::npos);
  std::printf("report.html: %.2f MB, chromium --dump-dom %.2f s\n", html.size() / 1e6, r.seconds);

  const fs::path shot = *dir_ / "report.png";
  const auto s = chromium("--screenshot=" + shell_quote(shot.string()), file_url(page), *dir_, 1280);
  EXPECT_EQ(s.exit_code, 0) << s.err;
  EXPECT_TRUE(fs::is_regular_file(shot));
  // TEXTURE_UPDATE_DOCS=1: the README's screenshot (docs/images/report.png), of the same paint in
  // a neutral folder.
  if (const char* u = std::getenv("TEXTURE_UPDATE_DOCS"); u && std::string(u) == "1") {
    const fs::path docs_page = paint_in_neutral_folder(test::fast_paint_config(*dir_));
    const fs::path docs_shot = *dir_ / "docs-report.png";
    const auto d = chromium("--screenshot=" + shell_quote(docs_shot.string()), file_url(docs_page), *dir_, 1280);
    ASSERT_EQ(d.exit_code, 0) << d.err;
    fs::copy_file(docs_shot, test::source_dir() / "docs" / "images" / "report.png",
                  fs::copy_options::overwrite_existing);
  }
}

TEST_F(ReportInBrowser, ViewerScreenshotMatchesTextureRender) {
  ASSERT_EQ(paint_->exit_code, 0) << paint_->err;
  if (!require_chromium()) GTEST_SKIP() << "chromium missing (apt install chromium)";
  // Rebuilt by `texture report` from the finished folder.
  const auto rep = test::run_cli("report " + shell_quote(run_->string()));
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  for (const std::string view : {"45,60,1.5", "200,100,1.3"}) {
    const Match m = screenshot_match(*run_ / "report.html", view, *run_ / "texture.png", "view_" + view.substr(0, 3));
    EXPECT_GE(m.iou, 0.98) << view;
    EXPECT_GE(m.psnr, 30.0) << view;
    std::printf("view %s: IoU %.4f, PSNR %.1f dB\n", view.c_str(), m.iou, m.psnr);
  }
}

TEST_F(ReportInBrowser, VFlippedTextureFailsTheComparison) {
  ASSERT_EQ(paint_->exit_code, 0) << paint_->err;
  if (!require_chromium()) GTEST_SKIP() << "chromium missing (apt install chromium)";
  // `texture view` of the same mesh: with the run's texture it matches,
  // V-flipped it must not.
  Image texture = load_image_rgb((*run_ / "texture.png").string());
  Image flipped = texture;
  for (int y = 0; y < texture.height; ++y)
    for (int x = 0; x < texture.width; ++x)
      for (int c = 0; c < 3; ++c) flipped.at(x, y, c) = texture.at(x, texture.height - 1 - y, c);
  save_png((*dir_ / "flipped.png").string(), flipped);
  const std::string mesh = shell_quote((*run_ / "mesh.glb").string());
  const auto same = test::run_cli("view " + mesh + " --texture " + shell_quote((*run_ / "texture.png").string()) +
                                  " -o " + shell_quote((*dir_ / "view_same.html").string()));
  const auto flip = test::run_cli("view " + mesh + " --texture " + shell_quote((*dir_ / "flipped.png").string()) +
                                  " -o " + shell_quote((*dir_ / "view_flipped.html").string()));
  ASSERT_EQ(same.exit_code, 0) << same.err;
  ASSERT_EQ(flip.exit_code, 0) << flip.err;
  const Match ok = screenshot_match(*dir_ / "view_same.html", "45,60,1.5", *run_ / "texture.png", "same");
  const Match bad = screenshot_match(*dir_ / "view_flipped.html", "45,60,1.5", *run_ / "texture.png", "flipped");
  EXPECT_GE(ok.iou, 0.98);
  EXPECT_GE(ok.psnr, 30.0);
  EXPECT_GE(bad.iou, 0.98);   // the same silhouette ...
  EXPECT_LT(bad.psnr, 30.0);  // ... but the wrong colours
  std::printf("texture view: PSNR %.1f dB; V-flipped: PSNR %.1f dB\n", ok.psnr, bad.psnr);
}

// `texture view` of a mesh with no texture (issue 28): at the page's defaults (white page, no
// &lit) the mesh must show -- lit, in a colour off the background -- where before it was white
// on white. Silhouette: the shot's pixels off pure white; reference: `texture render --what mask`.
TEST(UntexturedViewer, DefaultsShowTheMesh) {
  if (!require_chromium()) GTEST_SKIP() << "chromium missing (apt install chromium)";
  const fs::path meshes = test::cgal_meshes_dir();
  if (meshes.empty()) GTEST_SKIP() << "no CGAL meshes (libcgal-dev's data.tar.gz)";
  const fs::path dir = test::temp_dir("untextured_viewer");
  const std::string mesh = shell_quote((meshes / "elephant.off").string());
  const auto view = test::run_cli("view " + mesh + " -o " + shell_quote((dir / "page.html").string()));
  ASSERT_EQ(view.exit_code, 0) << view.err;
  constexpr int kSize = 256;
  const std::string at = "0,60,1.5";  // the page's default view, named so the render can match it
  const fs::path shot = dir / "page.png";
  const std::string url = file_url(dir / "page.html") + "#solo&view=" + at;
  const auto r = chromium("--screenshot=" + shell_quote(shot.string()), url, dir, kSize);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(console_errors(r.err).empty()) << r.err;
  const auto rm = test::run_cli("render " + mesh + " --view " + at + " --size " + std::to_string(kSize) +
                                " --what mask -o " + shell_quote((dir / "mask.png").string()));
  ASSERT_EQ(rm.exit_code, 0) << rm.err;
  const Image page = load_image_rgb(shot.string()), mask = load_image((dir / "mask.png").string());
  ASSERT_EQ(page.width, mask.width);
  ASSERT_EQ(page.height, mask.height);
  long inter = 0, uni = 0;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) {
      bool shown = false;
      for (int c = 0; c < 3; ++c) shown = shown || page.at(x, y, c) < 250.f / 255.f;
      const bool ref = mask.at(x, y, 0) > 0.5f;
      inter += shown && ref;
      uni += shown || ref;
    }
  const double iou = uni ? static_cast<double>(inter) / uni : 0;
  std::printf("untextured elephant at the page's defaults: silhouette IoU %.4f\n", iou);
  EXPECT_GE(iou, 0.95);
}

// A vertex-coloured mesh (`paint --colors vertex`'s mesh.ply) in `texture view`: the page shows
// the colours as `texture render` draws them (it opens unlit, as a textured mesh does).
TEST(VertexColoredViewer, ShowsTheColoursAsTextureRenderDoes) {
  if (!require_chromium()) GTEST_SKIP() << "chromium missing (apt install chromium)";
  const fs::path dir = test::temp_dir("vertex_colored_viewer");
  Mesh vase = load_mesh((test::source_dir() / "examples" / "vase.obj").string());
  Eigen::Vector3f lo = vase.positions[0], hi = lo;
  for (const auto& p : vase.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  for (const auto& p : vase.positions) {
    const Eigen::Vector3f q = (p - lo).cwiseQuotient(hi - lo);
    vase.colors.emplace_back(0.1f + 0.8f * q.x(), 0.2f + 0.7f * q.y(), 0.9f - 0.8f * q.z());
  }
  vase.materials.clear();
  vase.face_material.clear();
  save_ply((dir / "vase.ply").string(), vase);
  const std::string mesh = shell_quote((dir / "vase.ply").string());
  const auto view = test::run_cli("view " + mesh + " -o " + shell_quote((dir / "page.html").string()));
  ASSERT_EQ(view.exit_code, 0) << view.err;
  constexpr int kSize = 256;
  const std::string at = "30,70,1.4";
  Image shots[2];
  const char* bgs[2] = {"ffffff", "000000"};
  for (int i = 0; i < 2; ++i) {
    const fs::path shot = dir / (std::string("page_") + bgs[i] + ".png");
    const auto r = chromium("--screenshot=" + shell_quote(shot.string()),
                            file_url(dir / "page.html") + "#view=" + at + "&solo&bg=" + bgs[i], dir, kSize);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(console_errors(r.err).empty()) << r.err;
    shots[i] = load_image_rgb(shot.string());
  }
  const std::string common = " --view " + at + " --size " + std::to_string(kSize);
  const auto rc =
      test::run_cli("render " + mesh + common + " --what color -o " + shell_quote((dir / "color.png").string()));
  const auto rm =
      test::run_cli("render " + mesh + common + " --what mask -o " + shell_quote((dir / "mask.png").string()));
  ASSERT_EQ(rc.exit_code, 0) << rc.err;
  ASSERT_EQ(rm.exit_code, 0) << rm.err;
  const Match m = compare(shots[0], shots[1], load_image_rgb((dir / "color.png").string()),
                          load_image((dir / "mask.png").string()));
  std::printf("vertex-coloured vase in texture view: IoU %.4f, PSNR %.1f dB against texture render\n", m.iou, m.psnr);
  EXPECT_GE(m.iou, 0.98);
  EXPECT_GE(m.psnr, 30.0);
}

}  // namespace
}  // namespace texture
