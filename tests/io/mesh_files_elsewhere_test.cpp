// Files from other tools that assimp reads correctly must load (glTF 1.0, GLB
// version 1, Draco, shading-only required extensions, old Blender PLY headers);
// what would crash assimp or give wrong geometry stays an error; glTF URIs may
// not leave the model's folder.
#include <gtest/gtest.h>

#include <climits>

#include "core/error.h"
#include "io/io_test_files.h"
#include "io/mesh_io.h"
#include "io/mesh_validate.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A unit square: 4 float positions then 6 uint16 indices (60 bytes).
const char *kSquareBuffer =
    "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAgD8AAAAAAA"
    "AAAAAAgD8AAAAAAAABAAIAAAACAAMA";
const char *kSquareDataUri = "data:application/octet-stream;base64,";

// The same square Draco-encoded by libdraco 1.5.5 (TriangleSoupMeshBuilder, 2
// faces, POSITION attribute id 0, 14-bit quantisation, sequential encoding): 69
// bytes.
const char *kDracoSquare =
    "RFJBQ08CAgEAAAACBAEAAQIAAgMBAQAJAwAAAgABAQADAwEwARA"
    "DADSCiAQAAAAA/z8AAAAAAAAAAAAAAAAAAAAAgD8O";

json square_gltf2(const std::string &buffer_uri = std::string(kSquareDataUri) + kSquareBuffer) {
  json j = json::parse(R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 60}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})");
  j["buffers"][0]["uri"] = buffer_uri;
  return j;
}

json square_gltf1(const std::string &buffer_uri) {
  json j = json::parse(R"({"asset": {"version": "1.0"},
    "bufferViews": {"bvp": {"buffer": "buf", "byteOffset": 0, "byteLength": 48, "target": 34962},
                    "bvi": {"buffer": "buf", "byteOffset": 48, "byteLength": 12, "target": 34963}},
    "accessors": {"ap": {"bufferView": "bvp", "byteOffset": 0, "byteStride": 12, "componentType": 5126, "count": 4,
                         "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  "ai": {"bufferView": "bvi", "byteOffset": 0, "byteStride": 0, "componentType": 5123, "count": 6, "type": "SCALAR"}},
    "materials": {"m": {"values": {"diffuse": [1,0,0,1]}}},
    "meshes": {"me": {"primitives": [{"attributes": {"POSITION": "ap"}, "indices": "ai", "material": "m", "mode": 4}]}},
    "nodes": {"n": {"meshes": ["me"], "children": []}},
    "scenes": {"s": {"nodes": ["n"]}}, "scene": "s"})");
  j["buffers"]["buf"] = {{"byteLength", 60}, {"type", "arraybuffer"}, {"uri", buffer_uri}};
  return j;
}

std::string base64_decode(const std::string &text) {
  std::string out;
  unsigned acc = 0;
  int bits = 0;
  for (char c : text) {
    const char *alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char *p = std::strchr(alphabet, c);
    if (c == '=' || !p) break;
    acc = (acc << 6) | static_cast<unsigned>(p - alphabet);
    if ((bits += 6) >= 8) out.push_back(static_cast<char>((acc >> (bits -= 8)) & 0xFF));
  }
  return out;
}

// A GLB version 1: 20-byte header (magic, 1, length, JSON length, format 0),
// JSON, body.
std::string glb_version1(const json &j, const std::string &body) {
  std::string text = j.dump();
  while (text.size() % 4) text.push_back(' ');
  std::string out = "glTF";
  for (std::uint32_t v :
       {1u, static_cast<std::uint32_t>(20 + text.size() + body.size()), static_cast<std::uint32_t>(text.size()), 0u})
    out.append(reinterpret_cast<const char *>(&v), 4);
  return out + text + body;
}

std::string error_of(const std::string &path, const MeshLoadOptions &options = {}) {
  try {
    load_mesh(path, options);
  } catch (const Error &e) {
    return e.what();
  }
  return "";
}

void expect_square(const std::string &path, const MeshLoadOptions &options = {}) {
  try {
    const Mesh m = load_mesh(path, options);
    EXPECT_EQ(m.positions.size(), 4u) << path;
    EXPECT_EQ(m.faces.size(), 2u) << path;
  } catch (const Error &e) {
    ADD_FAILURE() << "refused: " << e.what();
  }
}

// ---------------------------------------------------------------- accepted, as
// assimp reads them

TEST(MeshFilesElsewhere, Gltf1AndGlbVersion1Load) {
  const auto dir = test::temp_dir("elsewhere_gltf1");
  test::write_file(dir / "v1.gltf", square_gltf1(std::string(kSquareDataUri) + kSquareBuffer).dump());
  expect_square((dir / "v1.gltf").string());
  json j = square_gltf1("data:,");
  j["buffers"] = {{"binary_glTF", {{"byteLength", 60}, {"type", "arraybuffer"}, {"uri", "data:,"}}}};
  for (auto &[id, view] : j["bufferViews"].items()) view["buffer"] = "binary_glTF";
  j["extensionsUsed"] = {"KHR_binary_glTF"};
  test::write_file(dir / "v1.glb", glb_version1(j, base64_decode(kSquareBuffer)));
  expect_square((dir / "v1.glb").string());
}

TEST(MeshFilesElsewhere, Gltf1IsCheckedLikeGltf2) {
  // assimp's glTF 1 importer aborts (ai_assert) on an accessor past its
  // bufferView.
  const auto dir = test::temp_dir("elsewhere_gltf1_bad");
  json j = square_gltf1(std::string(kSquareDataUri) + kSquareBuffer);
  j["accessors"]["ap"]["count"] = 100000000;
  test::write_file(dir / "big.gltf", j.dump());
  EXPECT_NE(error_of((dir / "big.gltf").string()).find("past the end"), std::string::npos);
  j = square_gltf1(std::string(kSquareDataUri) + kSquareBuffer);
  j["nodes"]["n"]["children"] = {"n"};  // assimp recurses for ever
  test::write_file(dir / "cycle.gltf", j.dump());
  EXPECT_NE(error_of((dir / "cycle.gltf").string()).find("own child"), std::string::npos);
  j = square_gltf1(std::string(kSquareDataUri) + kSquareBuffer);
  j["meshes"]["me"]["primitives"][0]["indices"] = "nowhere";
  test::write_file(dir / "dangling.gltf", j.dump());
  EXPECT_NE(error_of((dir / "dangling.gltf").string()).find("missing accessors entry 'nowhere'"), std::string::npos);
}

TEST(MeshFilesElsewhere, ShadingOnlyRequiredExtensionsAreIgnoredWithANote) {
  const auto dir = test::temp_dir("elsewhere_ext");
  for (const char *ext : {"KHR_techniques_webgl", "KHR_materials_pbrSpecularGlossiness", "KHR_materials_variants"}) {
    json j = square_gltf2();
    j["extensionsUsed"] = j["extensionsRequired"] = {ext};
    test::write_file(dir / "e.gltf", j.dump());
    expect_square((dir / "e.gltf").string());
    MeshNotes notes;
    const std::string text = j.dump();
    prevalidate_mesh_file((dir / "e.gltf").string(), ".gltf", std::vector<std::uint8_t>(text.begin(), text.end()), {},
                          &notes);
    ASSERT_EQ(notes.size(), 1u) << ext;
    EXPECT_NE(notes[0].find(std::string("ignored required glTF extension ") + ext), std::string::npos) << notes[0];
  }
  // Extensions that change what the buffers mean are not decoded by assimp:
  // wrong geometry.
  for (const char *ext : {"EXT_meshopt_compression", "KHR_mesh_quantization"}) {
    json j = square_gltf2();
    j["extensionsUsed"] = j["extensionsRequired"] = {ext};
    test::write_file(dir / "g.gltf", j.dump());
    EXPECT_NE(error_of((dir / "g.gltf").string()).find(std::string(ext) + " is not supported"), std::string::npos)
        << ext;
  }
}

json draco_square(int position_count = 4, int index_count = 6) {
  const std::string drc = base64_decode(kDracoSquare);
  json j = json::parse(R"({"asset": {"version": "2.0"},
    "extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"],
    "accessors": [{"componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"componentType": 5123, "count": 6, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4,
      "extensions": {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})");
  j["buffers"] = {{{"byteLength", drc.size()}, {"uri", std::string(kSquareDataUri) + kDracoSquare}}};
  j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", drc.size()}}};
  j["accessors"][0]["count"] = position_count;
  j["accessors"][1]["count"] = index_count;
  return j;
}

TEST(MeshFilesElsewhere, DracoCompressedGltfLoads) {
  const auto dir = test::temp_dir("elsewhere_draco");
  test::write_file(dir / "draco.gltf", draco_square().dump());
  expect_square((dir / "draco.gltf").string());
}

TEST(MeshFilesElsewhere, DracoDataThatDisagreesWithItsAccessorsIsRefused) {
  // assimp trusts the accessors: with 3 indices for 6 decoded it silently drops
  // a face.
  const auto dir = test::temp_dir("elsewhere_draco_bad");
  test::write_file(dir / "idx.gltf", draco_square(4, 3).dump());
  EXPECT_NE(error_of((dir / "idx.gltf").string()).find("the indices accessor has 3 elements"), std::string::npos)
      << error_of((dir / "idx.gltf").string());
  test::write_file(dir / "pos.gltf", draco_square(100000, 6).dump());
  EXPECT_NE(error_of((dir / "pos.gltf").string()).find("does not match the Draco data"), std::string::npos);
  json j = draco_square();
  j["buffers"][0]["uri"] = std::string(kSquareDataUri) + "AAAAAAAAAAAAAAAAAAAAAAAAAAAA";
  j["buffers"][0]["byteLength"] = 21;
  j["bufferViews"][0]["byteLength"] = 21;
  test::write_file(dir / "zero.gltf", j.dump());
  EXPECT_NE(error_of((dir / "zero.gltf").string()).find("cannot decode the Draco data"), std::string::npos)
      << error_of((dir / "zero.gltf").string());
}

const char *kPlyBody = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";
std::string ply_with(const std::string &before_elements, const std::string &among_properties = "") {
  return "ply\nformat ascii 1.0\n" + before_elements + "element vertex 4\nproperty float x\n" + among_properties +
         "property float y\nproperty float z\nelement face 2\nproperty list "
         "uchar uint vertex_indices\nend_header\n" +
         kPlyBody;
}

TEST(MeshFilesElsewhere, OldBlenderPlyHeaderLinesAreIgnoredWithANote) {
  const auto dir = test::temp_dir("elsewhere_ply");
  const std::string ply = ply_with("Created by Blender 2.49 - www.blender.org, source file: 'x.blend'\n");
  test::write_file(dir / "blender.ply", ply);
  expect_square((dir / "blender.ply").string());
  MeshNotes notes;
  prevalidate_ply("blender.ply", std::vector<std::uint8_t>(ply.begin(), ply.end()), &notes);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("ignored 1 unrecognised PLY header line (line 3: "
                          "'Created by Blender"),
            std::string::npos)
      << notes[0];
  // Among the properties assimp loses the element's layout (it read all faces
  // degenerate).
  test::write_file(dir / "among.ply", ply_with("", "Created by Blender\n"));
  EXPECT_NE(error_of((dir / "among.ply").string()).find("unknown PLY header keyword 'Created'"), std::string::npos);
}

// ---------------------------------------------------------------- refused:
// crashes and overflow

TEST(MeshFilesElsewhere, ObjMostNegativeIndexIsOutOfRange) {
  // -INT64_MIN overflows; the range check must not depend on negating it.
  const auto dir = test::temp_dir("elsewhere_obj");
  test::write_file(dir / "min.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 " + std::to_string(LLONG_MIN) + "\n");
  const std::string e = error_of((dir / "min.obj").string());
  EXPECT_NE(e.find("points before the first vertex"), std::string::npos) << e;
}

TEST(MeshFilesElsewhere, DeepGltfNodeChainIsAnErrorNotAStackOverflow) {
  // assimp's glTF importer builds nodes recursively: a 100,000-deep chain
  // overflows its stack.
  const auto dir = test::temp_dir("elsewhere_deep");
  json j = square_gltf2();
  j["nodes"] = json::array();
  for (int i = 0; i < 100000 - 1; ++i) j["nodes"].push_back({{"children", {i + 1}}});
  j["nodes"].push_back({{"mesh", 0}});
  test::write_file(dir / "deep.gltf", j.dump());
  EXPECT_NE(error_of((dir / "deep.gltf").string()).find("node hierarchy is too deep"), std::string::npos);
  // A chain at the limit still loads (the loader's own walk is iterative).
  j["nodes"] = json::array();
  for (int i = 0; i < static_cast<int>(kMaxGltfNodeDepth) - 1; ++i) j["nodes"].push_back({{"children", {i + 1}}});
  j["nodes"].push_back({{"mesh", 0}});
  test::write_file(dir / "limit.gltf", j.dump());
  expect_square((dir / "limit.gltf").string());
}

// ---------------------------------------------------------------- external
// files

TEST(MeshFilesElsewhere, GltfUrisOutsideTheModelFolderAreRefused) {
  const auto root = test::temp_dir("elsewhere_uris");
  const fs::path model = root / "model", outside = root / "outside";
  fs::create_directories(model);
  fs::create_directories(outside);
  const std::string bin = base64_decode(kSquareBuffer);
  test::write_file(outside / "square.bin", bin);
  test::write_file(model / "square.bin", bin);
  fs::create_symlink(outside / "square.bin", model / "link.bin");
  const std::vector<std::pair<std::string, std::string>> refused = {
      {(outside / "square.bin").string(), "absolute path"},
      {"file://" + (outside / "square.bin").string(), "file: URI"},
      {"../outside/square.bin", "outside the model's folder"},
      {"%2E%2E/outside/square.bin", "outside the model's folder"},
      {"link.bin", "outside the model's folder"},
  };
  for (const auto &[uri, problem] : refused) {
    test::write_file(model / "m.gltf", square_gltf2(uri).dump());
    const std::string e = error_of((model / "m.gltf").string());
    EXPECT_NE(e.find(problem), std::string::npos) << uri << ": " << e;
    EXPECT_NE(e.find("--allow-external-files"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  // Inside the folder (also through a subfolder and back) loads; outside loads
  // when allowed.
  fs::create_directories(model / "sub");
  test::write_file(model / "m.gltf", square_gltf2("sub/../square.bin").dump());
  expect_square((model / "m.gltf").string());
  MeshLoadOptions trusted;
  trusted.allow_external_files = true;
  for (const std::string &uri :
       std::vector<std::string>{"../outside/square.bin", "link.bin", (outside / "square.bin").string()}) {
    test::write_file(model / "m.gltf", square_gltf2(uri).dump());
    expect_square((model / "m.gltf").string(), trusted);
  }
}

TEST(MeshFilesElsewhere, GltfImageUrisOutsideTheModelFolderAreRefused) {
  const auto dir = test::temp_dir("elsewhere_image_uri");
  json j = square_gltf2();
  j["images"] = {{{"uri", "../../../../etc/passwd"}}};
  j["textures"] = {{{"source", 0}}};
  j["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  j["meshes"][0]["primitives"][0]["material"] = 0;
  test::write_file(dir / "m.gltf", j.dump());
  EXPECT_NE(error_of((dir / "m.gltf").string()).find("images[0] '../../../../etc/passwd' is outside"),
            std::string::npos)
      << error_of((dir / "m.gltf").string());
}

// ---------------------------------------------------------------- two files of Debian's
// assimp-testmodels: glTF 1.0 with a numeric version, a GLB version 1 shorter than its header

std::vector<std::string> notes_of(const std::filesystem::path& file) {
  const std::string bytes = test::read_whole(file);
  MeshNotes notes;
  prevalidate_mesh_file(file.string(), file.extension().string(), std::vector<std::uint8_t>(bytes.begin(), bytes.end()),
                        {}, &notes);
  return notes;
}

const fs::path kTestModels = "/usr/share/assimp/models/glTF";

TEST(MeshFilesElsewhere, AssimpTestModelsCesiumMilkTruckWithNumericVersionLoads) {
  const fs::path truck = kTestModels / "CesiumMilkTruck" / "CesiumMilkTruck.gltf";
  TEXTURE_REQUIRE(fs::exists(truck), "assimp-testmodels");
  ASSERT_NE(test::read_whole(truck).find("\"version\": 1\n"), std::string::npos) << "the file is not the one expected";
  try {
    const Mesh m = load_mesh(truck.string());
    EXPECT_GT(m.faces.size(), 1000u);
    EXPECT_TRUE(m.has_uvs());
  } catch (const Error& e) {
    ADD_FAILURE() << "refused: " << e.what();
  }
}

// The file lacks 33 bytes, lost inside its first shader: the geometry lies inside the file, but
// the image's bytes as the JSON places them run past its end (and are shifted: the JPEG starts
// 33 bytes before its bufferView). Reading it would give a texture of garbage: refused, naming it.
TEST(MeshFilesElsewhere, AssimpTestModelsBoxTexturedGlbWithItsImagePastTheEndIsRefused) {
  const fs::path box = kTestModels / "BoxTextured-glTF-Binary" / "BoxTextured.glb";
  TEXTURE_REQUIRE(fs::exists(box), "assimp-testmodels");
  ASSERT_EQ(fs::file_size(box), 17721u);
  const std::string error = error_of(box.string());
  EXPECT_NE(error.find("truncated: images[0] lies past the end of the file"), std::string::npos) << error;
  EXPECT_NE(error.find("of which 13757 are present"), std::string::npos) << error;
}

TEST(MeshFilesElsewhere, NumericGltfVersionOneIsGltf1) {
  const auto dir = test::temp_dir("elsewhere_numeric_version");
  json j = square_gltf1(std::string(kSquareDataUri) + kSquareBuffer);
  j["asset"]["version"] = 1;
  test::write_file(dir / "one.gltf", j.dump());
  expect_square((dir / "one.gltf").string());
  for (const json version : {json(2), json(3), json(0.5), json(true)}) {
    j["asset"]["version"] = version;
    test::write_file(dir / "other.gltf", j.dump());
    EXPECT_NE(error_of((dir / "other.gltf").string()).find("not a glTF 1.0 or 2.0 file"), std::string::npos) << version;
  }
}

// The square as a GLB version 1 with `extra` more body bytes (an unused view, and optionally an
// image, over them); the tests cut it short.
std::string glb_version1_with_tail(std::size_t extra, bool image_over_tail) {
  json j = square_gltf1("data:,");
  j["buffers"] = {{"binary_glTF", {{"byteLength", 60 + extra}, {"type", "arraybuffer"}, {"uri", "data:,"}}}};
  for (auto& [id, view] : j["bufferViews"].items()) view["buffer"] = "binary_glTF";
  j["bufferViews"]["tail"] = {{"buffer", "binary_glTF"}, {"byteOffset", 60}, {"byteLength", extra}};
  if (image_over_tail)
    j["images"] = {{"im",
                    {{"uri", "data:,"},
                     {"extensions", {{"KHR_binary_glTF", {{"bufferView", "tail"}, {"mimeType", "image/png"}}}}}}}};
  j["extensionsUsed"] = {"KHR_binary_glTF"};
  return glb_version1(j, base64_decode(kSquareBuffer) + std::string(extra, '\0'));
}

std::string without_last(const std::string& bytes, std::size_t n) { return bytes.substr(0, bytes.size() - n); }

TEST(MeshFilesElsewhere, ShortGlbVersion1IsReadWhenEverythingUsedIsInsideWithANote) {
  const auto dir = test::temp_dir("elsewhere_short_glb");
  test::write_file(dir / "short.glb", without_last(glb_version1_with_tail(33, false), 33));
  expect_square((dir / "short.glb").string());
  const auto notes = notes_of(dir / "short.glb");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("the GLB header declares"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("but the file has"), std::string::npos) << notes[0];
}

TEST(MeshFilesElsewhere, ShortGlbVersion1IsRefusedWhenWhatItUsesIsMissing) {
  const auto dir = test::temp_dir("elsewhere_short_glb_bad");
  test::write_file(dir / "image.glb", without_last(glb_version1_with_tail(33, true), 33));
  EXPECT_NE(error_of((dir / "image.glb").string()).find("truncated: images[0] lies past the end of the file"),
            std::string::npos);
  // Cut into the positions (body bytes 0..48) or into the JSON.
  const std::string whole = glb_version1_with_tail(33, false);
  std::uint32_t json_length = 0;
  std::memcpy(&json_length, whole.data() + 12, 4);
  test::write_file(dir / "positions.glb", whole.substr(0, 20 + json_length + 30));
  EXPECT_NE(error_of((dir / "positions.glb").string()).find("truncated: accessors["), std::string::npos)
      << error_of((dir / "positions.glb").string());
  test::write_file(dir / "json.glb", whole.substr(0, 20 + json_length / 2));
  EXPECT_NE(error_of((dir / "json.glb").string()).find("and the JSON runs past its end"), std::string::npos)
      << error_of((dir / "json.glb").string());
}

}  // namespace
}  // namespace texture
