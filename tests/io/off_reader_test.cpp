// The one-pass OFF reader against assimp (through off_for_assimp): the CGAL meshes and written
// variants give the same Mesh either way; polygons are left to assimp; bad files fail with the
// pre-check's message.
#include "io/off_reader.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "core/file_util.h"
#include "io/mesh_io.h"
#include "io/mesh_validate.h"
#include "io_test_files.h"
#include "native_reader_checks.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace texture;

namespace {

std::optional<Mesh> native(const fs::path& p) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(p);
  return read_off(p.string(), std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void expect_same_mesh(const fs::path& file) {
  SCOPED_TRACE(file.string());
  ASSERT_TRUE(native(file).has_value()) << "the native reader must take this file";
  const Mesh a = load_mesh(file.string());
  const Mesh b = load_mesh_with_assimp(file.string());
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  for (size_t i = 0; i < a.positions.size(); ++i)
    ASSERT_LE((a.positions[i] - b.positions[i]).cwiseAbs().maxCoeff(), 1e-6f * (1.f + b.positions[i].norm())) << i;
  for (size_t f = 0; f < a.faces.size(); ++f) ASSERT_EQ(a.faces[f], b.faces[f]) << "face " << f;
  EXPECT_EQ(a.uvs.size(), b.uvs.size());
  EXPECT_EQ(a.normals.size(), b.normals.size());
  EXPECT_EQ(a.face_material, b.face_material);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t m = 0; m < a.materials.size(); ++m) {
    EXPECT_EQ(a.materials[m].name, b.materials[m].name);
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(a.materials[m].diffuse[c], b.materials[m].diffuse[c]);
  }
}

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  test::write_file(p, text);
  return p;
}

}  // namespace

TEST(OffReader, CgalMeshesMatchAssimp) {
  const fs::path cgal = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!cgal.empty(), "libcgal-demo's meshes");
  int native_files = 0, files = 0;
  for (const auto& entry : fs::directory_iterator(cgal)) {
    if (entry.path().extension() != ".off") continue;
    ++files;
    if (!native(entry.path())) continue;  // polygons: assimp's
    expect_same_mesh(entry.path());
    ++native_files;
  }
  for (const char* name : {"cow", "elephant", "bunny00", "armadillo", "knot1", "homer", "man", "ChineseDragon-10kv"})
    EXPECT_TRUE(native(cgal / (std::string(name) + ".off")).has_value()) << name;
  std::printf(
      "%d of %d CGAL OFF files read natively, each the same as through "
      "assimp\n",
      native_files, files);
}

TEST(OffReader, CommentsColoursDuplicatesAndUnreferencedVertices) {
  const fs::path dir = test::temp_dir("off_reader_variants");
  // COFF colours after the coordinates and after the indices; comments; a duplicate of vertex 0
  // (welded); an unreferenced vertex (kept, as assimp keeps it); -0.
  const fs::path p = write(dir, "v.off",
                           "COFF # colour variant\n# a comment line\n\n6 3 0\n"
                           "0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 "
                           "255 255\n-0 0 0 1 1 1 1\n"
                           "9 9 9 0 0 0 0\n1 1 0 1 1 1 1\n"
                           "3 0 1 2 # first\n3 3 1 5 0.5 0.5 0.5\n3\t2 1 5\n");
  expect_same_mesh(p);
  const Mesh m = load_mesh(p.string());
  EXPECT_EQ(m.positions.size(), 5u);
  EXPECT_EQ(m.faces[1][0], m.faces[0][0]);
}

TEST(OffReader, PolygonsAreLeftToAssimp) {
  const fs::path dir = test::temp_dir("off_reader_polygons");
  const fs::path p = write(dir, "q.off", "OFF\n4 2\n0 0 0\n2 0 0\n0.5 0.5 0\n0 2 0\n3 0 1 3\n4 1 2 3 0\n");
  EXPECT_FALSE(native(p).has_value());
  EXPECT_EQ(load_mesh(p.string()).faces.size(), 3u);
}

TEST(OffReader, BadFilesFailWithThePreChecksMessage) {
  const fs::path dir = test::temp_dir("off_reader_bad");
  const std::string cases[] = {
      "",
      "# only a comment\n",
      "PLY\n3 1 0\n",
      "4OFF\n3 1 0\n",
      "OFF\n",
      "OFF\nthree one\n",
      "OFF\n-3 1 0\n0 0 0\n",
      "OFF\n300 100 0\n0 0 0\n",
      "OFF\n0 1 0\n3 0 1 2\n",
      "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n",
      "OFF\n3 1 0\n0 0 0\n1 0 0\n",
      "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n",
      "OFF\n3 1 0\n0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n",
      "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n",
      "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
      "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
      "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
      "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 y\n",
      "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
  };
  for (const std::string& text : cases) {
    SCOPED_TRACE(text);
    test::expect_the_pre_checks_error(write(dir, "bad.off", text), ".off");
  }
}
