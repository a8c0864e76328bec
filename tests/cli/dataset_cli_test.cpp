// `texture dataset` end to end on a real mesh: CGAL's cow, given UVs by `texture unwrap` and a
// generated texture (map_Kd added to the MTL), written at small sizes for speed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/file_util.h"
#include "image/image_io.h"
#include "render/camera.h"
#include "support/test_support.h"
#include "transfer/dataset.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::shell_quote;

// cow.obj + cow.mtl (from unwrap) + cow_tex.png referenced by map_Kd; empty without CGAL data.
fs::path textured_cow(const fs::path& dir) {
  const fs::path meshes = test::cgal_meshes_dir();
  if (meshes.empty()) return {};
  const fs::path obj = dir / "cow.obj";
  const auto r = test::run_cli("unwrap " + shell_quote((meshes / "cow.off").string()) + " -o " + shell_quote(obj.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Image tex(64, 64, 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      tex.at(x, y, 0) = static_cast<float>(x) / 63.f;
      tex.at(x, y, 1) = ((x / 8 + y / 8) % 2) ? 0.9f : 0.1f;
      tex.at(x, y, 2) = static_cast<float>(y) / 63.f;
    }
  save_png((dir / "cow_tex.png").string(), tex);
  std::ofstream(dir / "cow.mtl", std::ios::app) << "map_Kd cow_tex.png\n";
  return obj;
}

TEST(CliDataset, WritesTheSamplesTheirIndexAndAContactSheet) {
  const fs::path dir = test::temp_dir("cli-dataset");
  const fs::path cow = textured_cow(dir);
  TEXTURE_REQUIRE(!cow.empty(), "libcgal-demo data");
  write_text_atomically(dir / "small.json",
                        R"({"transfer": {"dataset_image_size": 64, "dataset_render_size": 96}})");
  const std::string args = "dataset " + shell_quote(cow.string()) + " --images-per-direction 2 --seed 3 --config " +
                           shell_quote((dir / "small.json").string()) + " -o ";
  const fs::path out = dir / "out";
  auto r = test::run_cli(args + shell_quote(out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const nlohmann::json index = nlohmann::json::parse(read_file_text(out / "index.json"));
  EXPECT_EQ(index["images_per_direction"].get<int>(), 2);
  EXPECT_EQ(index["image_size"].get<int>(), 64);
  EXPECT_EQ(index["depth_size"].get<int>(), 8);
  const auto& samples = index["samples"];
  ASSERT_EQ(samples.size(), 12u);
  const CameraConfig camera;
  for (int i = 0; i < 12; ++i) {
    const auto& s = samples[static_cast<std::size_t>(i)];
    const std::string direction = kConceptDirections[i / 2];
    EXPECT_EQ(s["direction"].get<std::string>(), direction);
    const std::string number = (i < 10 ? "000" : "00") + std::to_string(i);  // NNNN
    EXPECT_EQ(s["file"].get<std::string>(), number + "_" + direction + ".png");
    EXPECT_EQ(s["depth_file"].get<std::string>(), number + "_" + direction + "_depth.png");
    ViewSpec v;
    v.azimuth_deg = s["view"]["azimuth_deg"].get<float>();
    v.polar_deg = s["view"]["polar_deg"].get<float>();
    v.radius = s["view"]["radius"].get<float>();
    EXPECT_EQ(direction_word(v, camera), direction) << i;
    EXPECT_FALSE(s["augmentations"].get<std::string>().empty());
    const Image image = load_image((out / s["file"].get<std::string>()).string());
    EXPECT_EQ(image.width, 64);
    EXPECT_EQ(image.height, 64);
    const Image depth = load_image((out / s["depth_file"].get<std::string>()).string());
    EXPECT_EQ(depth.width, 8);
    EXPECT_EQ(depth.channels, 1);
  }
  const Image sheet = load_image((out / "overview.png").string());
  EXPECT_EQ(sheet.width, 4 + 2 * (64 + 4));   // two samples per row
  EXPECT_EQ(sheet.height, 4 + 6 * (64 + 4));  // one row per direction

  // The same seed writes the same files.
  r = test::run_cli(args + shell_quote((dir / "again").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string name = samples[7]["file"].get<std::string>();
  EXPECT_EQ(read_file_text(dir / "again" / name), read_file_text(out / name));
}

TEST(CliDataset, RefusesAnUntexturedMeshInOneLine) {
  const fs::path meshes = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!meshes.empty(), "libcgal-demo data");
  const fs::path dir = test::temp_dir("cli-dataset-plain");
  const std::string cow = (meshes / "cow.off").string();
  const auto r = test::run_cli("dataset " + shell_quote(cow) + " -o " + shell_quote((dir / "out").string()));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(cow + ": has no texture (texture learn needs a textured mesh"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
  EXPECT_FALSE(fs::exists(dir / "out" / "index.json"));
}

}  // namespace
}  // namespace texture
