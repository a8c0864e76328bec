// `texture learn --images` and `texture dataset --images` through the binary:
// bad photo inputs are one-line errors with exit 1 and no concept folder;
// photos whose masks are empty are skipped with a warning.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/paint_cli_fixtures.h"
#include "image/exif_test_files.h"
#include "image/image.h"
#include "image/image_io.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::shell_quote;

// A striped disc on plain grey; with alpha = the disc.
Image disc_photo(int size, bool alpha) {
  Image img(size, size, alpha ? 4 : 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float dx = x + 0.5f - 0.5f * size, dy = y + 0.5f - 0.5f * size;
      const bool disc = dx * dx + dy * dy <= 0.1f * size * size;
      img.at(x, y, 0) = disc ? ((x / 4) % 2 ? 0.9f : 0.2f) : 0.5f;
      img.at(x, y, 1) = disc ? 0.3f : 0.5f;
      img.at(x, y, 2) = disc ? ((y / 4) % 2 ? 0.8f : 0.1f) : 0.5f;
      if (alpha) img.at(x, y, 3) = disc ? 1.f : 0.f;
    }
  return img;
}

std::string depth_model_arg() {
  return " --depth-model " + shell_quote((test::cli_tiny_models_dir() / "depth").string());
}

// The last line of stderr: "error: ..." and nothing after it.
std::string last_line(const std::string& err) {
  const std::string trimmed = err.substr(0, err.find_last_not_of('\n') + 1);
  const auto nl = trimmed.rfind('\n');
  return nl == std::string::npos ? trimmed : trimmed.substr(nl + 1);
}

void expect_one_line_error(const test::CliResult& r, const std::string& what, const fs::path& learned) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(learned)) << learned;
}

TEST(LearnPhotosCli, BadPhotoInputsAreOneLineErrors) {
  const auto dir = test::temp_dir("learn_photos_bad");
  const fs::path learned = dir / "concept";
  const std::string learn = "learn -o " + shell_quote(learned.string()) + depth_model_arg() + " --steps 1 --images ";

  fs::create_directories(dir / "no_images");
  std::ofstream(dir / "no_images" / "readme.txt") << "not a photo\n";
  expect_one_line_error(test::run_cli(learn + shell_quote((dir / "no_images").string())), "no PNG or JPEG images",
                        learned);

  std::ofstream(dir / "broken.png") << "definitely not a PNG";
  expect_one_line_error(test::run_cli(learn + shell_quote((dir / "broken.png").string())),
                        "broken.png: not a readable image", learned);

  save_png((dir / "tiny.png").string(), disc_photo(12, true));
  expect_one_line_error(test::run_cli(learn + shell_quote((dir / "tiny.png").string())), "is too small for a photo",
                        learned);

  save_png((dir / "opaque.png").string(), disc_photo(64, false));
  expect_one_line_error(test::run_cli(learn + shell_quote((dir / "opaque.png").string())), "--saliency-model", learned);

  // A mesh and photos at once, or neither.
  expect_one_line_error(test::run_cli("learn mesh.obj --images " + shell_quote((dir / "opaque.png").string()) + " -o " +
                                      shell_quote(learned.string()) + depth_model_arg()),
                        "either a textured MESH or --images", learned);
  expect_one_line_error(test::run_cli("learn -o " + shell_quote(learned.string()) + depth_model_arg()),
                        "either a textured MESH", learned);
  // A direction label that names no photo.
  save_png((dir / "cut.png").string(), disc_photo(64, true));
  expect_one_line_error(test::run_cli(learn + shell_quote((dir / "cut.png").string()) + " --direction front=other.png"),
                        "no photo 'other.png'", learned);
}

TEST(LearnPhotosCli, EmptyMasksAreSkippedWithAWarningAndNoneLeftIsAnError) {
  const auto dir = test::temp_dir("learn_photos_masks");
  fs::create_directories(dir / "photos");
  fs::create_directories(dir / "masks");
  for (const char* name : {"a", "b"}) {
    save_png((dir / "photos" / (std::string(name) + ".png")).string(), disc_photo(64, false));
    save_png((dir / "masks" / (std::string(name) + ".png")).string(), Image(64, 64, 1, 0.f));  // all black
  }
  const fs::path learned = dir / "concept";
  const auto r = test::run_cli("learn --images " + shell_quote((dir / "photos").string()) + " --masks " +
                               shell_quote((dir / "masks").string()) + " -o " + shell_quote(learned.string()) +
                               depth_model_arg() + " --steps 1");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("warning: " + (dir / "photos" / "a.png").string() + ": skipped, its object mask (mask file"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("b.png: skipped"), std::string::npos) << r.err;
  EXPECT_EQ(last_line(r.err).rfind("error: no usable photo", 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(learned));

  // `texture dataset --images` reads the photos the same way, and needs a depth
  // estimator.
  const auto d = test::run_cli("dataset --images " + shell_quote((dir / "photos").string()) + " -o " +
                               shell_quote((dir / "set").string()));
  expect_one_line_error(d, "--depth-estimator", dir / "set");
}

// Tiny random DPT-hybrid and U2-NetP folders, made once per test process by the binary.
const fs::path& tiny_photo_models() {
  static const fs::path dir = [] {
    const fs::path d = test::temp_dir("learn_photos_models");
    const auto dpt = test::run_cli("make-tiny-model --kind dpt-hybrid " + shell_quote((d / "dpt").string()));
    const auto u2 = test::run_cli("make-tiny-model --kind u2netp " + shell_quote((d / "u2netp").string()));
    EXPECT_EQ(dpt.exit_code, 0) << dpt.err;
    EXPECT_EQ(u2.exit_code, 0) << u2.err;
    return d;
  }();
  return dir;
}

std::string estimator_arg() { return " --depth-estimator " + shell_quote((tiny_photo_models() / "dpt").string()); }

fs::path small_photo_config(const fs::path& dir) {
  const auto path = dir / "photos.json";
  std::ofstream(path) << R"({"transfer": {"dataset_image_size": 64}})"
                      << "\n";
  return path;
}

// Three cut-outs (alpha) of different sizes and one opaque photo with a mask file.
fs::path write_photos(const fs::path& dir) {
  const fs::path photos = dir / "photos";
  fs::create_directories(photos);
  fs::create_directories(dir / "masks");
  for (int i = 0; i < 3; ++i)
    save_png((photos / ("cut" + std::to_string(i) + ".png")).string(), disc_photo(64 + 16 * i, true));
  const Image opaque = disc_photo(80, false);
  save_png((photos / "plain.png").string(), opaque);
  Image mask(80, 80, 1, 0.f);
  for (int y = 20; y < 60; ++y)
    for (int x = 20; x < 60; ++x) mask.at(x, y) = 1.f;
  save_png((dir / "masks" / "plain.png").string(), mask);
  return photos;
}

TEST(LearnPhotosCli, LearnsAConceptFromPhotosAndPaintsACgalMeshWithIt) {
  if (test::cgal_meshes_dir().empty()) GTEST_SKIP() << "libcgal-demo data missing (apt install libcgal-demo)";
  const auto dir = test::temp_dir("learn_photos_concept");
  const fs::path photos = write_photos(dir);
  const fs::path learned = dir / "concept";
  const std::string common = " --masks " + shell_quote((dir / "masks").string()) + depth_model_arg() + estimator_arg() +
                             " --config " + shell_quote(small_photo_config(dir).string()) + " --seed 4 -q";
  const auto r = test::run_cli(
      "learn --images " + shell_quote(photos.string()) + " -o " + shell_quote(learned.string()) + common + " --steps 2",
      600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto manifest = nlohmann::json::parse(test::read_text(learned / "concept.json"));
  ASSERT_EQ(manifest["tokens"].size(), 1u);  // unlabelled photos: the texture token only
  EXPECT_EQ(manifest["tokens"][0]["token"], "<S_texture>");
  EXPECT_EQ(manifest["tokens"][0]["role"], "texture");
  EXPECT_EQ(manifest["training_steps"], 2);
  const auto resumed = test::run_cli("learn --images " + shell_quote(photos.string()) + " -o " +
                                         shell_quote(learned.string()) + common + " --resume --steps 3",
                                     600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  manifest = nlohmann::json::parse(test::read_text(learned / "concept.json"));
  EXPECT_EQ(manifest["training_steps"], 3);

  const fs::path run = dir / "run";
  const auto paint = test::run_cli("paint " + shell_quote((test::cgal_meshes_dir() / "elephant.off").string()) +
                                       " -o " + shell_quote(run.string()) + test::tiny_model_args() + " --concept " +
                                       shell_quote(learned.string()) + " --prompt 'a <D_v> photo of a <S_texture>'" +
                                       " --config " + shell_quote(test::fast_paint_config(dir).string()) +
                                       " --views '0,60,1.4;180,60,1.4' --turntable-frames 0",
                                   600);
  ASSERT_EQ(paint.exit_code, 0) << paint.err;
  EXPECT_TRUE(fs::is_regular_file(run / "mesh.glb"));
  EXPECT_NE(paint.err.find("1 token (no view tokens: <D_v>"), std::string::npos) << paint.err;

  // Labelled photos learn the view tokens too.
  const fs::path labelled = dir / "labelled";
  const auto l =
      test::run_cli("learn --images " + shell_quote(photos.string()) + " -o " + shell_quote(labelled.string()) +
                        common + " --steps 1 --direction front=cut0 --direction back=cut1.png",
                    600);
  ASSERT_EQ(l.exit_code, 0) << l.err;
  manifest = nlohmann::json::parse(test::read_text(labelled / "concept.json"));
  ASSERT_EQ(manifest["tokens"].size(), 7u);
  EXPECT_EQ(manifest["tokens"][0]["token"], "<front>");
}

// The page's data block (report/page.h), parsed back.
nlohmann::json page_data(const fs::path& page) {
  const std::string html = test::read_text(page), open = "id=\"report-data\">";
  const auto begin = html.find(open);
  const auto end = html.find("</script>", begin);
  if (begin == std::string::npos || end == std::string::npos) return {};
  return nlohmann::json::parse(html.substr(begin + open.size(), end - begin - open.size()));
}

// Issue 14: `learn --images` leaves CONCEPT/report.html with the photos' contact sheet, the
// photos listed and the loss curve; a phone JPEG (EXIF Orientation 6, its mask drawn on the
// photo as displayed) is read upright.
TEST(LearnPhotosCli, PhotoConceptHasAReportListingThePhotosUpright) {
  const auto dir = test::temp_dir("learn_photos_report");
  const fs::path photos = write_photos(dir);
  Image stored(96, 64, 3, 0.5f);  // landscape as stored, portrait as displayed
  for (int y = 16; y < 48; ++y)
    for (int x = 24; x < 72; ++x) stored.at(x, y, 0) = (x / 8) % 2 ? 0.9f : 0.1f;
  test::write_jpeg_with_orientation(photos / "turned.jpg", stored, 6);
  Image mask(64, 96, 1, 0.f);
  for (int y = 24; y < 72; ++y)
    for (int x = 16; x < 48; ++x) mask.at(x, y) = 1.f;
  save_png((dir / "masks" / "turned.png").string(), mask);
  const fs::path learned = dir / "concept";
  const auto r =
      test::run_cli("learn --images " + shell_quote(photos.string()) + " -o " + shell_quote(learned.string()) +
                        " --masks " + shell_quote((dir / "masks").string()) + depth_model_arg() + estimator_arg() +
                        " --config " + shell_quote(small_photo_config(dir).string()) + " --steps 2 -q",
                    600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::is_regular_file(learned / "report.html"));
  const auto data = page_data(learned / "report.html");
  const auto& learn = data.at("learn");
  ASSERT_EQ(learn.at("photos").size(), 5u);
  std::map<std::string, nlohmann::json> by_file;
  for (const auto& p : learn["photos"]) by_file[p.at("file").get<std::string>()] = p;
  for (const char* f : {"cut0.png", "cut1.png", "cut2.png", "plain.png", "turned.jpg"})
    EXPECT_TRUE(by_file.count(f)) << f << ": " << learn["photos"].dump();
  EXPECT_EQ(by_file["turned.jpg"]["width"], 64);  // as displayed
  EXPECT_EQ(by_file["turned.jpg"]["height"], 96);
  EXPECT_EQ(by_file["cut1.png"]["width"], 80);
  EXPECT_EQ(by_file["cut0.png"]["mask"], "alpha");
  EXPECT_EQ(learn.at("images").size(), 1u);  // the contact sheet
  EXPECT_EQ(learn.at("losses").at("step"), nlohmann::json({0, 1}));
  const Image sheet = load_image_rgb((learned / "training" / "contact_sheet.png").string());
  EXPECT_EQ(sheet.width, 5 * 128);  // one tile per photo
}

TEST(LearnPhotosCli, DatasetIsDeterministicAndFollowsTheMasks) {
  const auto dir = test::temp_dir("dataset_photos");
  const fs::path photos = write_photos(dir);
  const std::string args = "dataset --images " + shell_quote(photos.string()) + " --masks " +
                           shell_quote((dir / "masks").string()) + estimator_arg() + " --config " +
                           shell_quote(small_photo_config(dir).string()) + " --samples-per-photo 2 --seed 9 -o ";
  const auto a = test::run_cli(args + shell_quote((dir / "a").string()));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = test::run_cli(args + shell_quote((dir / "b").string()));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto index = nlohmann::json::parse(test::read_text(dir / "a" / "index.json"));
  ASSERT_EQ(index["images"].size(), 4u);
  ASSERT_EQ(index["samples"].size(), 8u);
  EXPECT_EQ(index["images"][0]["mask_source"], "alpha");
  EXPECT_EQ(index["images"][3]["mask_source"], "mask file " + (dir / "masks" / "plain.png").string());
  for (const auto& s : index["samples"]) {
    const std::string f = s["file"], d = s["depth_file"];
    EXPECT_EQ(test::read_text(dir / "a" / f), test::read_text(dir / "b" / f)) << f;
    EXPECT_EQ(test::read_text(dir / "a" / d), test::read_text(dir / "b" / d)) << d;
    EXPECT_EQ(load_image((dir / "a" / f).string()).width, 64);
    EXPECT_EQ(load_image((dir / "a" / d).string()).width, 8);
  }
  EXPECT_TRUE(fs::is_regular_file(dir / "a" / "overview.png"));
  // The mask written for the mask-file photo is that file's square.
  const Image mask = load_image((dir / "a" / "masks" / "plain.png").string());
  EXPECT_EQ(mask.at(10, 10, 0), 0.f);
  EXPECT_EQ(mask.at(40, 40, 0), 1.f);
  // Another seed, other samples.
  std::string other_seed = args;
  other_seed.replace(other_seed.find("--seed 9"), 8, "--seed 10");
  const auto c = test::run_cli(other_seed + shell_quote((dir / "c").string()));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const std::string first = index["samples"][0]["file"];
  EXPECT_NE(test::read_text(dir / "a" / first), test::read_text(dir / "c" / first));

  // The saliency network on a photo with neither alpha nor mask: it is used (or, with random
  // weights, its mask may be rejected with a warning); the run still succeeds on the others.
  const auto s = test::run_cli("dataset --images " + shell_quote(photos.string()) + " --saliency-model " +
                               shell_quote((tiny_photo_models() / "u2netp").string()) + estimator_arg() + " --config " +
                               shell_quote(small_photo_config(dir).string()) + " --samples-per-photo 1 -o " +
                               shell_quote((dir / "s").string()));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto si = nlohmann::json::parse(test::read_text(dir / "s" / "index.json"));
  const bool used = si["images"].size() == 4u && si["images"][3]["mask_source"] == "saliency";
  EXPECT_TRUE(used || s.err.find("plain.png: skipped") != std::string::npos) << s.err;
}

TEST(LearnPhotosCli, ModelFoldersOfTheWrongKindAreOneLineErrors) {
  const auto dir = test::temp_dir("learn_photos_models_bad");
  const fs::path photos = write_photos(dir);
  const fs::path learned = dir / "concept";
  const std::string learn = "learn --images " + shell_quote(photos.string()) + " -o " + shell_quote(learned.string()) +
                            depth_model_arg() + " --steps 1 -q --config " +
                            shell_quote(small_photo_config(dir).string());
  // A depth pipeline without depth_estimator/: the default estimator is missing.
  const fs::path bare = dir / "bare-depth";
  fs::copy(test::cli_tiny_models_dir() / "depth", bare, fs::copy_options::recursive);
  fs::remove_all(bare / "depth_estimator");
  expect_one_line_error(test::run_cli("learn --images " + shell_quote(photos.string()) + " -o " +
                                      shell_quote(learned.string()) + " --depth-model " + shell_quote(bare.string()) +
                                      " --steps 1 -q --masks " + shell_quote((dir / "masks").string())),
                        "is a diffusers pipeline without depth_estimator/", learned);
  // A diffusion pipeline is not a DPT, a DPT is not a U2-Net.
  expect_one_line_error(
      test::run_cli(learn + " --masks " + shell_quote((dir / "masks").string()) + " --depth-estimator " +
                    shell_quote((test::cli_tiny_models_dir() / "inpaint").string())),
      "without depth_estimator/", learned);
  expect_one_line_error(test::run_cli(learn + estimator_arg() + " --saliency-model " +
                                      shell_quote((tiny_photo_models() / "dpt").string())),
                        "not a U^2-Net checkpoint", learned);
}

// make-tiny-model --kind depth writes the folders stabilityai/stable-diffusion-2-depth has
// beside its UNet (depth_estimator/: a DPT-hybrid, feature_extractor/: its preprocessing), so
// `learn --images` with the depth model alone finds its depth estimator.
TEST(LearnPhotosCli, TheTinyDepthPipelineHasItsDepthEstimator) {
  const fs::path depth = test::cli_tiny_models_dir() / "depth";
  for (const char* file : {"depth_estimator/config.json", "depth_estimator/model.safetensors",
                           "feature_extractor/preprocessor_config.json"})
    EXPECT_TRUE(fs::is_regular_file(depth / file)) << file;
  const auto index = nlohmann::json::parse(test::read_text(depth / "model_index.json"));
  EXPECT_EQ(index["depth_estimator"], nlohmann::json({"transformers", "DPTForDepthEstimation"}));
  EXPECT_EQ(index["feature_extractor"], nlohmann::json({"transformers", "DPTFeatureExtractor"}));
  const auto dpt = nlohmann::json::parse(test::read_text(depth / "depth_estimator" / "config.json"));
  EXPECT_TRUE(dpt.value("is_hybrid", false)) << dpt.dump();
  const auto extractor =
      nlohmann::json::parse(test::read_text(depth / "feature_extractor" / "preprocessor_config.json"));
  EXPECT_EQ(extractor["size"], dpt["image_size"]);

  const auto dir = test::temp_dir("learn_photos_pipeline_estimator");
  const fs::path photos = write_photos(dir);
  const fs::path learned = dir / "concept";
  const auto r =
      test::run_cli("learn --images " + shell_quote(photos.string()) + " -o " + shell_quote(learned.string()) +
                        " --masks " + shell_quote((dir / "masks").string()) + depth_model_arg() + " --config " +
                        shell_quote(small_photo_config(dir).string()) + " --steps 1 -q",
                    600);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_text(learned / "concept.json"))["training_steps"], 1);
}

}  // namespace
}  // namespace texture
