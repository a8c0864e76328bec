#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"
#include "core/method_config.h"
#include "support/test_support.h"

namespace texture {
namespace {

TEST(MethodConfig, DefaultsAreTheReferenceNumbers) {
  MethodConfig c;
  EXPECT_EQ(c.camera.views.size(), 10u);
  EXPECT_FLOAT_EQ(c.camera.views[2].azimuth_deg, 315.f);
  EXPECT_FLOAT_EQ(c.camera.views[8].polar_deg, 30.f);
  EXPECT_EQ(c.trimap.generate_dilation, 19);
  EXPECT_FLOAT_EQ(c.guide.guidance_scale, 7.5f);
  EXPECT_EQ(c.projection.adam_steps, 200);
}

TEST(MethodConfig, RoundTripsThroughJson) {
  MethodConfig c;
  c.guide.seed = 1234;
  c.camera.views = {{10, 20, 1.2f}};
  c.projection.solver = "adam";
  nlohmann::json j;
  to_json(j, c);
  MethodConfig d;
  from_json(j, d);
  EXPECT_EQ(d.guide.seed, 1234);
  ASSERT_EQ(d.camera.views.size(), 1u);
  EXPECT_FLOAT_EQ(d.camera.views[0].radius, 1.2f);
  EXPECT_EQ(d.projection.solver, "adam");
}

TEST(MethodConfig, UnknownKeysAreErrors) {
  MethodConfig c;
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"guide": {"guidanse_scale": 3}})"), c), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"gide": {}})"), c), Error);
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"guide": {"seed": "x"}})"), c), Error);
  from_json(nlohmann::json::parse(R"({"guide": {"seed": 7}, "camera": {"views": [[0, 60, 1.5]]}})"), c);
  EXPECT_EQ(c.guide.seed, 7);
  EXPECT_EQ(c.camera.views.size(), 1u);
}

TEST(FileUtil, AtomicWriteKeepsOldFileOnFailure) {
  const auto dir = test::temp_dir("atomic");
  const auto path = dir / "out.txt";
  write_text_atomically(path, "good");
  EXPECT_THROW(write_atomically(path,
                                [](const std::filesystem::path& tmp) {
                                  std::ofstream(tmp) << "half";
                                  fail("simulated failure");
                                }),
               Error);
  EXPECT_EQ(read_file_text(path), "good");
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename(), "out.txt") << "temporary left behind";
}

TEST(FileUtil, DirectoriesAndMissingFilesAreClearErrors) {
  const auto dir = test::temp_dir("reads");
  try {
    read_file_bytes(dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
  try {
    read_file_bytes(dir / "missing.obj");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
}

}  // namespace
}  // namespace texture

namespace texture {
namespace {

TEST(MethodConfig, LoadsYamlAndJsonFiles) {
  const auto dir = test::temp_dir("config-files");
  write_text_atomically(dir / "c.yaml", "guide:\n  seed: 42\n  prompt: \"a wooden elephant\"\n  use_inpainting: false\n"
                                        "camera:\n  views:\n    - [0, 60, 1.5]\n    - {azimuth_deg: 90, polar_deg: 60, radius: 1.25}\n");
  const MethodConfig y = load_method_config((dir / "c.yaml").string());
  EXPECT_EQ(y.guide.seed, 42);
  EXPECT_EQ(y.guide.prompt, "a wooden elephant");
  EXPECT_FALSE(y.guide.use_inpainting);
  ASSERT_EQ(y.camera.views.size(), 2u);
  EXPECT_FLOAT_EQ(y.camera.views[1].radius, 1.25f);
  write_text_atomically(dir / "bad.yaml", "guide: [unclosed\n");
  EXPECT_THROW(load_method_config((dir / "bad.yaml").string()), Error);
  write_text_atomically(dir / "c.json", R"({"atlas": {"texture_size": 512}})");
  EXPECT_EQ(load_method_config((dir / "c.json").string()).atlas.texture_size, 512);
}

}  // namespace
}  // namespace texture
