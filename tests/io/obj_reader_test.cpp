// The one-pass OBJ reader against assimp: for every file it takes, load_mesh must give what
// load_mesh_with_assimp gives (same welding, numbering, quad split, materials), and for what it
// leaves to assimp it must say so; bad files fail with the pre-check's message.
#include "io/obj_reader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

#include "core/error.h"
#include "core/file_util.h"
#include "image/image_io.h"
#include "io/mesh_io.h"
#include "io/mesh_validate.h"
#include "io/obj_export.h"
#include "io_test_files.h"
#include "native_reader_checks.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace texture;

namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) { return read_file_bytes(p.string()); }

bool native_takes(const fs::path& p) {
  const std::vector<std::uint8_t> bytes = bytes_of(p);
  return read_obj(p.string(), std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size())).has_value();
}

void expect_same_mesh(const fs::path& file) {
  SCOPED_TRACE(file.string());
  ASSERT_TRUE(native_takes(file)) << "the native reader must take this file";
  const Mesh a = load_mesh(file.string());
  const Mesh b = load_mesh_with_assimp(file.string());
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(a.uvs.size(), b.uvs.size());
  ASSERT_EQ(a.uv_faces.size(), b.uv_faces.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  // Assimp's fast_atof may round a decimal one ulp away from from_chars' correctly rounded value.
  for (size_t i = 0; i < a.positions.size(); ++i)
    ASSERT_LE((a.positions[i] - b.positions[i]).cwiseAbs().maxCoeff(), 1e-6f * (1.f + b.positions[i].norm())) << i;
  for (size_t i = 0; i < a.uvs.size(); ++i) ASSERT_LE((a.uvs[i] - b.uvs[i]).cwiseAbs().maxCoeff(), 1e-6f) << i;
  for (size_t i = 0; i < a.normals.size(); ++i)
    ASSERT_LE((a.normals[i] - b.normals[i]).cwiseAbs().maxCoeff(), 1e-5f) << i;
  for (size_t f = 0; f < a.faces.size(); ++f) ASSERT_EQ(a.faces[f], b.faces[f]) << "face " << f;
  for (size_t f = 0; f < a.uv_faces.size(); ++f) ASSERT_EQ(a.uv_faces[f], b.uv_faces[f]) << "uv face " << f;
  EXPECT_EQ(a.face_material, b.face_material);
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t m = 0; m < a.materials.size(); ++m) {
    EXPECT_EQ(a.materials[m].name, b.materials[m].name);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.materials[m].diffuse[c], b.materials[m].diffuse[c], 1e-6f);
    EXPECT_EQ(a.materials[m].diffuse_texture_path, b.materials[m].diffuse_texture_path);
    EXPECT_EQ(a.materials[m].diffuse_texture.width, b.materials[m].diffuse_texture.width);
    EXPECT_EQ(a.materials[m].diffuse_texture.data, b.materials[m].diffuse_texture.data);
  }
}

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  test::write_file(p, text);
  return p;
}

// A bumpy grid of quads (some concave, some split), with UVs and normals, in several materials and
// groups: every branch the reader has.
std::string grid_obj(int n, std::uint32_t seed, bool with_uvs, bool with_normals) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.45f, 0.45f);
  std::ostringstream s;
  s.precision(9);
  s << "# a grid\r\nmtllib grid.mtl\n";
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) s << "v " << x + jitter(rng) << ' ' << y + jitter(rng) << ' ' << jitter(rng) << "\n";
  s << "v 7 7 7\n";  // unreferenced
  if (with_uvs)
    for (int y = 0; y <= n; ++y)
      for (int x = 0; x <= n; ++x) s << "vt " << float(x) / n << ' ' << float(y) / n << "\n";
  if (with_normals)
    for (int i = 0; i < 7; ++i) s << "vn " << jitter(rng) << ' ' << jitter(rng) << " 1\n";
  auto corner = [&](int id, int k) {
    std::string c = std::to_string(id + 1);
    if (with_uvs || with_normals) c += "/" + (with_uvs ? std::to_string(id + 1) : std::string());
    if (with_normals) c += "/" + std::to_string(1 + (id + k) % 7);
    return c;
  };
  const char* materials[] = {"usemtl red\n", "usemtl blue\n", "usemtl nosuch\n"};
  s << materials[0];
  for (int y = 0; y < n; ++y) {
    if (y % 3 == 1) s << materials[y % 3] << "o row" << y << "\n";
    if (y % 3 == 2) s << materials[y % 3] << "g group" << y << "\ns 1\n";
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x, b = a + 1, c = a + n + 2, d = a + n + 1;
      if ((x + y) % 4 == 0) {
        s << "f " << corner(a, 0) << ' ' << corner(b, 1) << ' ' << corner(c, 2) << "\n";
        s << "f " << corner(a, 3) << ' ' << corner(c, 4) << ' ' << corner(d, 5) << "\n";
      } else {
        s << "f " << corner(a, 0) << ' ' << corner(b, 1) << '\t' << corner(c, 2) << ' ' << corner(d, 3) << "\n";
      }
    }
  }
  if (with_uvs || with_normals) return s.str();
  // Negative (relative) indices, and 0 and -0: two lines, one welded position.
  s << "v 0 0 0\nv 5 5 5\nv -0 0 0\nf -3 -2 -5\nf -1 -5 -2\n";
  return s.str();
}

}  // namespace

TEST(ObjReader, GridsMatchAssimp) {
  const fs::path dir = test::temp_dir("obj_reader_grid");
  test::write_file(dir / "grid.mtl",
                   "newmtl red\nKd 0.9 0.1 0.1\nmap_Kd red.png\n\nnewmtl "
                   "blue\nKd 0.1 0.2 0.3\n");
  Image red(4, 2, 3);
  for (float& v : red.data) v = 0.5f;
  save_png((dir / "red.png").string(), red);
  for (const bool uvs : {false, true})
    for (const bool normals : {false, true}) {
      const fs::path p = write(dir, "grid.obj", grid_obj(9, 7 + uvs + 2 * normals, uvs, normals));
      expect_same_mesh(p);
      if (!uvs && !normals) {  // 0 and -0 welded: 100 grid corners + one
        const Mesh m = load_mesh(p.string());
        EXPECT_EQ(m.positions.size(), 102u);
        EXPECT_EQ(m.faces.back()[0], m.faces[m.faces.size() - 2][0]);
      }
    }
}

TEST(ObjReader, ConcaveQuadsAreSplitAtTheirConcaveCorner) {
  const fs::path dir = test::temp_dir("obj_reader_concave");
  // The dart's concave corner is its third; every rotation of its corner list.
  const fs::path p = write(dir, "dart.obj",
                           "v 0 0 0\nv 2 0 0\nv 0.5 0.5 0\nv 0 2 0\n"
                           "f 1 2 3 4\nf 2 3 4 1\nf 3 4 1 2\nf 4 1 2 3\n");
  expect_same_mesh(p);
  const Mesh m = load_mesh(p.string());
  ASSERT_EQ(m.faces.size(), 8u);
  // A fan from corner 0 would cut outside the dart: both triangles must touch the concave corner.
  const int concave = m.faces[0][0];
  EXPECT_EQ(m.positions[concave], Eigen::Vector3f(0.5f, 0.5f, 0.f));
  for (const auto& f : m.faces) EXPECT_TRUE(f[0] == concave || f[1] == concave || f[2] == concave);
}

TEST(ObjReader, ExportedCgalMeshAndTheExampleMatchAssimp) {
  expect_same_mesh(test::source_dir() / "examples" / "vase.obj");
  const fs::path cgal = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!cgal.empty(), "libcgal-demo's meshes");
  const fs::path dir = test::temp_dir("obj_reader_cgal");
  Mesh cow = load_mesh((cgal / "cow.off").string());
  cow.uvs.clear();
  cow.uv_faces.clear();
  for (const auto& p : cow.positions) cow.uvs.emplace_back(p.x(), p.z());  // a planar map
  cow.uv_faces = cow.faces;
  save_obj((dir / "cow.obj").string(), cow, nullptr);
  expect_same_mesh(dir / "cow.obj");
  EXPECT_EQ(load_mesh((dir / "cow.obj").string()).faces.size(), cow.faces.size());
}

TEST(ObjReader, LeavesToAssimpWhatOnlyAssimpReads) {
  const fs::path dir = test::temp_dir("obj_reader_fallback");
  const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nvt 0 0\n";
  const std::pair<const char*, std::string> cases[] = {
      {"pentagon", quad + "f 1 2 3 5 4\n"},
      {"line", quad + "f 1 2 3\nl 1 4\n"},
      {"point", quad + "f 1 2 3\np 4\n"},
      {"mixed corners", quad + "f 1/1 2/1 3/1\nf 1 3 4\n"},
      {"material name with a space", quad + "usemtl two words\nf 1 2 3\n"},
      {"missing mtllib", "mtllib nowhere.mtl\n" + quad + "f 1 2 3\n"},
  };
  for (const auto& [what, text] : cases) {
    SCOPED_TRACE(what);
    const fs::path p = write(dir, "f.obj", text);
    EXPECT_FALSE(native_takes(p));
    const Mesh m = load_mesh(p.string());  // still read, by assimp
    EXPECT_GE(m.faces.size(), 1u);
  }
  // Assimp refuses w = 0: one line, no crash.
  const fs::path w0 = write(dir, "w0.obj", quad + "v 1 1 1 0\nf 1 2 3\n");
  EXPECT_FALSE(native_takes(w0));
  EXPECT_THROW((void)load_mesh(w0.string()), Error);
  test::write_file(dir / "opt.mtl", "newmtl m\nmap_Kd -s 2 2 1 t.png\n");
  EXPECT_FALSE(native_takes(write(dir, "opt.obj", "mtllib opt.mtl\n" + quad + "usemtl m\nf 1 2 3\n")));
}

TEST(ObjReader, BadFilesFailWithThePreChecksMessage) {
  const fs::path dir = test::temp_dir("obj_reader_bad");
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::string cases[] = {
      tri + "f 1 2\n",
      tri + "f 1 2 4\n",
      tri + "f 1 2 0\n",
      tri + "f 1 2 -4\n",
      tri + "f 1 2 -9223372036854775808\n",
      tri + "f 1 2 x\n",
      tri + "f /1 2 3\n",
      "v 0 0\n" + tri + "f 1 2 3\n",
      "v 0 0 nan\n" + tri + "f 1 2 3\n",
      "v 0 0 1e999\n" + tri + "f 1 2 3\n",
      "v 0 0 abc\n" + tri + "f 1 2 3\n",
      tri + "vt 0 0\nf 1/2 2/1 3/1\n",
      tri + "vn 0 0 1\nf 1//1 2//2 3//1\n",
      tri,
      "# nothing\n",
  };
  for (const std::string& text : cases) {
    SCOPED_TRACE(text);
    test::expect_the_pre_checks_error(write(dir, "bad.obj", text), ".obj");
  }
  // A float that overflows single precision is refused after parsing, as by the assimp path.
  const fs::path big = write(dir, "big.obj", "v 0 0 1e39\n" + tri + "f 1 2 3\nf 4 2 3\n");
  try {
    (void)load_mesh(big.string());
    ADD_FAILURE() << "loaded an infinite vertex";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("NaN or infinite"), std::string::npos) << e.what();
  }
}
