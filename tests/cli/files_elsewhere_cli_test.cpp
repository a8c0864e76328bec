// Files from elsewhere through the binary: what was ignored is one "note:" line, external glTF
// files need --allow-external-files (info, convert), and libtorch's multi-line errors keep the
// one-line "error: ..." contract unless --verbose (cli/error_print, linked into this binary).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>

#include "cli/error_print.h"
#include "io/io_test_files.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;
using test::shell_quote;

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

TEST(FilesElsewhereCli, IgnoredPlyHeaderLineIsOneNote) {
  const fs::path dir = test::temp_dir("cli_elsewhere_ply");
  test::write_file(
      dir / "blender.ply",
      "ply\nformat ascii 1.0\nCreated by Blender 2.49 - www.blender.org\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\n"
      "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const auto r = test::run_cli("info " + shell_quote((dir / "blender.ply").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("note: " + (dir / "blender.ply").string() + ": ignored 1 unrecognised PLY header line", 0), 0u)
      << r.err;
  EXPECT_NE(r.out.find("faces:                 1"), std::string::npos) << r.out;
}

TEST(FilesElsewhereCli, ExternalGltfBufferNeedsAllowExternalFiles) {
  const fs::path root = test::temp_dir("cli_elsewhere_uri");
  fs::create_directories(root / "model");
  fs::create_directories(root / "other");
  // A triangle: 3 float positions (36 bytes) in ../other/tri.bin.
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  test::write_file(root / "other" / "tri.bin",
                   std::string(reinterpret_cast<const char*>(positions), sizeof(positions)));
  const nlohmann::json gltf = nlohmann::json::parse(R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 36, "uri": "../other/tri.bin"}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})");
  const fs::path model = root / "model" / "tri.gltf";
  test::write_file(model, gltf.dump());
  auto r = test::run_cli("info " + shell_quote(model.string()));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("outside the model's folder"), std::string::npos) << r.err;
  r = test::run_cli("info --allow-external-files " + shell_quote(model.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("faces:                 1"), std::string::npos) << r.out;
  const fs::path out = root / "model" / "tri.glb";
  r = test::run_cli("convert " + shell_quote(model.string()) + " " + shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = test::run_cli("convert --allow-external-files " + shell_quote(model.string()) + " " + shell_quote(out.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out));
}

// libtorch's c10::Error text is the message, "Exception raised from ..." and a stack trace: the
// CLI prints its first line (the one-line contract) unless --verbose.
TEST(FilesElsewhereCli, LibtorchErrorIsOneLine) {
  std::string what;
  try {
    torch::zeros({2, 3}).matmul(torch::zeros({4, 5}));  // TORCH_CHECK: a c10::Error
  } catch (const c10::Error& e) {
    what = e.what();
  }
  ASSERT_GT(lines(what), 0u) << "expected a multi-line c10::Error: " << what;
  const std::string line = cli::one_line_error(what);
  EXPECT_EQ(line.find('\n'), std::string::npos) << line;
  EXPECT_EQ(line.rfind(what.substr(0, what.find('\n')), 0), 0u) << line;
  EXPECT_NE(line.find("--verbose"), std::string::npos) << line;
  EXPECT_EQ(cli::one_line_error("PATH: one line"), "PATH: one line");  // texture::Error stays as it is
}

TEST(FilesElsewhereCli, VerboseIsAGlobalFlag) {
  for (const std::string args : {"--verbose info /nonexistent/m.obj", "info /nonexistent/m.obj --verbose"}) {
    const auto r = test::run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.err;
    EXPECT_EQ(r.err, "error: /nonexistent/m.obj: no such file\n") << args;
  }
}

}  // namespace
}  // namespace texture
