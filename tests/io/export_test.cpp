#include <gtest/gtest.h>

#include <cstring>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/glb_export.h"
#include "io/io_test_files.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

Mesh cube(bool uvs) {
  const auto dir = test::temp_dir("export_cube_src");
  test::write_file(dir / "c.obj", test::cube_obj(uvs));
  return load_mesh((dir / "c.obj").string());
}

TEST(ObjExport, WritesOpaqueMaterialWithMapKd) {
  const auto dir = test::temp_dir("export_obj");
  Image tex(2, 2, 3, 0.5f);
  save_obj((dir / "m.obj").string(), cube(true), &tex);
  EXPECT_EQ(obj_texture_path((dir / "m.obj").string()), (dir / "m_texture.png").string());
  ASSERT_TRUE(fs::exists(dir / "m_texture.png"));
  const std::string mtl = test::read_whole(dir / "m.mtl");
  EXPECT_NE(mtl.find("map_Kd m_texture.png"), std::string::npos) << mtl;
  EXPECT_EQ(mtl.find("Tr "), std::string::npos) << mtl;
  EXPECT_EQ(mtl.find("d 0"), std::string::npos) << mtl;
  EXPECT_NE(test::read_whole(dir / "m.obj").find("mtllib m.mtl"), std::string::npos);
}

TEST(ObjExport, RefusesATextureWithoutUvs) {
  const auto dir = test::temp_dir("export_obj_nouv");
  Image tex(2, 2, 3, 0.5f);
  EXPECT_THROW(save_obj((dir / "m.obj").string(), cube(false), &tex), Error);
  EXPECT_FALSE(fs::exists(dir / "m.obj"));
  save_obj((dir / "m.obj").string(), cube(false), nullptr);  // untextured is fine
  EXPECT_TRUE(fs::exists(dir / "m.obj"));
}

TEST(GlbExport, LayoutIsAlignedAndPositionBoundsAreExact) {
  const auto dir = test::temp_dir("export_glb");
  Image tex(3, 3, 3, 0.25f);
  save_glb((dir / "c.glb").string(), cube(true), &tex);
  const std::string glb = test::read_whole(dir / "c.glb");
  ASSERT_GE(glb.size(), 28u);
  std::uint32_t magic, version, length, json_len, json_type;
  std::memcpy(&magic, glb.data(), 4);
  std::memcpy(&version, glb.data() + 4, 4);
  std::memcpy(&length, glb.data() + 8, 4);
  std::memcpy(&json_len, glb.data() + 12, 4);
  std::memcpy(&json_type, glb.data() + 16, 4);
  EXPECT_EQ(magic, 0x46546C67u);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(length, glb.size());
  EXPECT_EQ(json_type, 0x4E4F534Au);
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_EQ(glb.size() % 4, 0u);
  const auto j = nlohmann::json::parse(glb.substr(20, json_len));
  for (const auto& v : j["bufferViews"]) EXPECT_EQ(v.value("byteOffset", 0) % 4, 0);
  const auto& pos = j["accessors"][j["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
  EXPECT_EQ(pos["min"], nlohmann::json({0.0, 0.0, 0.0}));
  EXPECT_EQ(pos["max"], nlohmann::json({1.0, 1.0, 1.0}));
  EXPECT_EQ(j["images"][0]["mimeType"], "image/png");
  EXPECT_EQ(j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
  // 24 seam-split vertices: every cube face has its own UV chart.
  EXPECT_EQ(pos["count"], 24);
}

TEST(SaveMesh, PicksTheWriterFromTheExtension) {
  const auto dir = test::temp_dir("export_save_mesh");
  const Mesh m = cube(true);
  save_mesh((dir / "a.OBJ").string(), m, nullptr);
  save_mesh((dir / "a.glb").string(), m, nullptr);
  EXPECT_TRUE(fs::exists(dir / "a.OBJ"));
  EXPECT_TRUE(fs::exists(dir / "a.mtl"));
  EXPECT_TRUE(fs::exists(dir / "a.glb"));
  EXPECT_THROW(save_mesh((dir / "a.fbx").string(), m, nullptr), Error);
}

TEST(Export, FailedWriteKeepsTheOldFile) {
  const auto dir = test::temp_dir("export_atomic");
  const Mesh good = cube(true);
  save_glb((dir / "x.glb").string(), good, nullptr);
  const std::string before = test::read_whole(dir / "x.glb");
  Mesh bad = good;
  bad.faces[0][0] = 1000;  // out of range: the writer refuses
  EXPECT_THROW(save_glb((dir / "x.glb").string(), bad, nullptr), Error);
  EXPECT_EQ(test::read_whole(dir / "x.glb"), before);
}

}  // namespace
}  // namespace texture
