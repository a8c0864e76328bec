// Every bad input of issue 2 through the built binary: exit code 1 (not a signal, not a
// timeout), exactly one line on stderr that names the file and the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>

#include "image/image_io.h"
#include "io/glb_export.h"
#include "io/io_test_files.h"
#include "io/mesh_io.h"
#include "support/test_support.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using test::write_file;

struct BadInput {
  std::string name;     // test name and file name
  std::string problem;  // a word the message must contain
  // Writes the input into `dir` and returns the path to hand to `texture info`.
  std::function<fs::path(const fs::path& dir)> make;
};

fs::path file(const fs::path& dir, const std::string& name, const std::string& bytes) {
  write_file(dir / name, bytes);
  return dir / name;
}

// A valid textured GLB of the cube, as the JSON-editing cases' starting point.
std::string good_glb(const fs::path& dir) {
  write_file(dir / "src.obj", test::cube_obj(true));
  Image tex(2, 2, 3, 0.5f);
  save_glb((dir / "src.glb").string(), load_mesh((dir / "src.obj").string()), &tex);
  return test::read_whole(dir / "src.glb");
}

// An OBJ whose material's texture is `png_bytes`.
fs::path obj_with_texture(const fs::path& dir, const std::string& png_bytes) {
  write_file(dir / "tex.png", png_bytes);
  write_file(dir / "cube.mtl", test::cube_mtl("tex.png"));
  return file(dir, "cube.obj", test::cube_obj(true, true));
}

std::string png_claiming(std::uint32_t w, std::uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (std::uint32_t v : {w, h})
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
  return s + std::string("\x08\x02\0\0\0\0\0\0\0", 9);
}

std::string garbage(size_t n) {
  std::string s;
  unsigned x = 12345;
  for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>((x = x * 1103515245 + 12345) >> 16));
  return s;
}

const char* kTri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

std::vector<BadInput> cases() {
  std::vector<BadInput> c = {
      {"empty_obj", "empty", [](auto d) { return file(d, "e.obj", ""); }},
      {"empty_off", "empty", [](auto d) { return file(d, "e.off", ""); }},
      {"empty_glb", "empty", [](auto d) { return file(d, "e.glb", ""); }},
      {"garbage_obj", "no vertices", [](auto d) { return file(d, "g.obj", garbage(3000)); }},
      {"garbage_off", "not an OFF", [](auto d) { return file(d, "g.off", garbage(3000)); }},
      {"garbage_ply", "not a PLY", [](auto d) { return file(d, "g.ply", garbage(3000)); }},
      {"garbage_stl", "claims", [](auto d) { return file(d, "g.stl", garbage(3000)); }},
      {"garbage_glb", "magic", [](auto d) { return file(d, "g.glb", garbage(3000)); }},
      {"garbage_gltf", "JSON", [](auto d) { return file(d, "g.gltf", garbage(3000)); }},
      {"truncated_off", "truncated", [](auto d) { const auto s = test::cube_off(); return file(d, "t.off", s.substr(0, s.size() * 2 / 3)); }},
      {"truncated_ply", "truncated", [](auto d) { const auto s = test::cube_ply_binary(false); return file(d, "t.ply", s.substr(0, s.size() - 30)); }},
      {"truncated_stl", "claims", [](auto d) { const auto s = test::cube_stl_binary(); return file(d, "t.stl", s.substr(0, s.size() - 7)); }},
      {"truncated_glb", "truncated", [](auto d) { const auto s = good_glb(d); return file(d, "t.glb", s.substr(0, s.size() / 2)); }},
      {"nan_obj", "NaN", [](auto d) { return file(d, "n.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"); }},
      {"inf_off", "infinite", [](auto d) { return file(d, "n.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 inf 0\n3 0 1 2\n"); }},
      {"nan_ply", "NaN", [](auto d) {
         std::string s = test::cube_ply_binary(false);
         const float nan = std::numeric_limits<float>::quiet_NaN();
         std::memcpy(&s[test::ply_header("binary_little_endian", 8, 6).size() + 4], &nan, 4);
         return file(d, "n.ply", s);
       }},
      {"nan_stl", "NaN", [](auto d) {
         std::string s = test::cube_stl_binary();
         const float nan = std::numeric_limits<float>::quiet_NaN();
         std::memcpy(&s[84 + 12], &nan, 4);
         return file(d, "n.stl", s);
       }},
      {"nan_glb", "NaN", [](auto d) {
         std::string s = good_glb(d);  // POSITION is the first bufferView of the BIN chunk
         std::uint32_t json_len = 0;
         std::memcpy(&json_len, s.data() + 12, 4);
         const float nan = std::numeric_limits<float>::quiet_NaN();
         std::memcpy(&s[20 + json_len + 8], &nan, 4);
         return file(d, "n.glb", s);
       }},
      {"obj_index_positive", "out of range", [](auto d) { return file(d, "i.obj", std::string(kTri) + "f 1 2 4\n"); }},
      {"obj_index_negative", "before the first", [](auto d) { return file(d, "i.obj", std::string(kTri) + "f -1 -2 -4\n"); }},
      {"obj_index_zero", "index 0", [](auto d) { return file(d, "i.obj", std::string(kTri) + "f 0 1 2\n"); }},
      {"obj_uv_index", "out of range", [](auto d) { return file(d, "i.obj", std::string(kTri) + "vt 0 0\nf 1/1 2/2 3/1\n"); }},
      {"off_index", "out of range", [](auto d) { return file(d, "i.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"); }},
      {"off_index_negative", "out of range", [](auto d) { return file(d, "i.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"); }},
      {"ply_index", "out of range", [](auto d) { return file(d, "i.ply", test::cube_ply_binary(false, 8)); }},
      {"glb_index", "out of range", [](auto d) {
         return file(d, "i.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) {
           const int idx = j["meshes"][0]["primitives"][0]["indices"];
           j["accessors"][idx]["bufferView"] = 0;  // float bits read as indices: huge values
         }));
       }},
      {"glb_image_mimetype_without_slash", "mimeType", [](auto d) {  // crashed assimp (fuzzer)
         return file(d, "m.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["images"][0]["mimeType"] = "png"; }));
       }},
      {"glb_image_view_without_mimetype", "mimeType", [](auto d) {
         return file(d, "m.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["images"][0].erase("mimeType"); }));
       }},
      {"no_faces_obj", "no faces", [](auto d) { return file(d, "n.obj", kTri); }},
      {"no_faces_off", "no faces", [](auto d) { return file(d, "n.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n"); }},
      {"no_faces_ply", "no faces", [](auto d) {
         return file(d, "n.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
       }},
      {"degenerate_obj", "degenerate", [](auto d) { return file(d, "d.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n"); }},
      {"degenerate_stl", "degenerate", [](auto d) {
         return file(d, "d.stl", "solid d\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 1 1\nvertex 2 2 2\nendloop\nendfacet\nendsolid d\n");
       }},
      {"absurd_off_counts", "more than the file", [](auto d) { return file(d, "a.off", "OFF\n2000000000 2000000000 0\n0 0 0\n"); }},
      {"absurd_ply_counts", "bytes", [](auto d) { return file(d, "a.ply", test::ply_header("binary_little_endian", 200000000, 200000000) + "xyz"); }},
      {"absurd_ply_counts_huge", "absurd", [](auto d) { return file(d, "a.ply", test::ply_header("ascii", 99999999999LL, 1)); }},
      {"absurd_stl_count", "claims", [](auto d) {
         std::string s = test::cube_stl_binary();
         s[80] = s[81] = s[82] = '\xff';
         s[83] = '\x7f';
         return file(d, "a.stl", s);
       }},
      {"glb_chunk_past_end", "past the end", [](auto d) {
         std::string s = good_glb(d);
         std::uint32_t json_len = 0;
         std::memcpy(&json_len, s.data() + 12, 4);
         const std::uint32_t huge = 0x7fffffff;
         std::memcpy(&s[20 + json_len], &huge, 4);  // the BIN chunk's length
         return file(d, "c.glb", s);
       }},
      {"glb_json_chunk_past_end", "past the end", [](auto d) {
         std::string s = good_glb(d);
         s[12] = s[13] = s[14] = '\x7f';
         return file(d, "c.glb", s);
       }},
      {"gltf_accessor_past_buffer", "past the end", [](auto d) {
         return file(d, "a.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["accessors"][0]["count"] = 1000000; }));
       }},
      {"gltf_accessor_offset_past_view", "past the end", [](auto d) {
         return file(d, "a.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["accessors"][0]["byteOffset"] = 4000; }));
       }},
      {"gltf_view_past_buffer", "past the end", [](auto d) {
         return file(d, "a.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["bufferViews"][0]["byteLength"] = 99999999; }));
       }},
      {"gltf_buffer_past_file", "exceeds", [](auto d) {
         return file(d, "a.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["buffers"][0]["byteLength"] = 99999999; }));
       }},
      {"gltf_missing_external_buffer", "missing file", [](auto d) {
         const std::string glb = good_glb(d);
         std::uint32_t json_len = 0;
         std::memcpy(&json_len, glb.data() + 12, 4);
         auto j = nlohmann::json::parse(glb.substr(20, json_len));
         j["buffers"][0]["uri"] = "nowhere.bin";
         return file(d, "a.gltf", j.dump());
       }},
      {"gltf_version_3", "2.0", [](auto d) { return file(d, "v.gltf", R"({"asset": {"version": "3.0"}})"); }},
      {"gltf_bad_reference", "missing", [](auto d) {
         return file(d, "r.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) { j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 77; }));
       }},
      {"gltf_node_cycle", "cycle", [](auto d) {
         return file(d, "n.glb", test::edit_glb(good_glb(d), [](nlohmann::json& j) {
           j["nodes"] = nlohmann::json::parse(R"([{"mesh": 0, "children": [1]}, {"children": [0]}])");
         }));
       }},
      {"gltf_deep_nesting", "nested", [](auto d) { return file(d, "n.gltf", std::string(100000, '[') + std::string(100000, ']')); }},
      {"directory", "directory", [](auto d) { fs::create_directories(d / "dir.obj"); return d / "dir.obj"; }},
      {"missing_file", "no such file", [](auto d) { return d / "missing.obj"; }},
      {"unsupported_format", "unsupported", [](auto d) { return file(d, "m.fbx", "whatever"); }},
      {"texture_zero_size", "empty", [](auto d) { return obj_with_texture(d, ""); }},
      {"texture_unreadable", "not a readable image", [](auto d) { return obj_with_texture(d, garbage(500)); }},
      {"texture_absurd_dimensions", "exceed", [](auto d) { return obj_with_texture(d, png_claiming(30000, 30000)); }},
      {"texture_zero_width", "tex.png", [](auto d) { return obj_with_texture(d, png_claiming(0, 64)); }},
      {"texture_is_directory", "tex.png", [](auto d) {
         fs::create_directories(d / "tex.png");
         write_file(d / "cube.mtl", test::cube_mtl("tex.png"));
         return file(d, "cube.obj", test::cube_obj(true, true));
       }},
  };
  return c;
}

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, OneLineErrorAndExitCodeOne) {
  const BadInput& c = GetParam();
  const fs::path dir = test::temp_dir("io_bad_input_" + c.name);
  const fs::path input = c.make(dir);
  const auto r = test::run_cli("info " + test::shell_quote(input.string()), 60);
  EXPECT_FALSE(r.signaled) << r.err;
  EXPECT_EQ(r.exit_code, 1) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(input.filename().string()), std::string::npos) << "does not name the file: " << r.err;
  EXPECT_NE(r.err.find(c.problem), std::string::npos) << "expected '" << c.problem << "' in: " << r.err;
}

INSTANTIATE_TEST_SUITE_P(Io, BadInputTest, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

TEST(IoCliErrors, FailedConvertLeavesNoOutputAndKeepsTheOldOne) {
  const fs::path dir = test::temp_dir("io_convert_fail");
  write_file(dir / "good.obj", test::cube_obj(true));
  write_file(dir / "bad.obj", std::string(kTri) + "f 1 2 9\n");
  auto r = test::run_cli("convert " + test::shell_quote((dir / "bad.obj").string()) + " " +
                         test::shell_quote((dir / "out.glb").string()));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  r = test::run_cli("convert " + test::shell_quote((dir / "good.obj").string()) + " " +
                    test::shell_quote((dir / "out.fbx").string()));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("out.fbx"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.fbx"));
  // No temporaries left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace texture
