// Cross-checks the renderer's camera against the independent checker
// tests/tools/camera_check.py (its own numpy rasteriser of the reference camera):
// the silhouette must match with IoU >= 0.97 and not fit better upside down or mirrored.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image_io.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "render/rasterizer.h"
#include "support/test_support.h"

namespace texture {
namespace {

namespace fs = std::filesystem;

TEST(CameraCheck, CowMaskMatchesTheIndependentCheckerAtThreeViews) {
  const fs::path meshes = test::cgal_meshes_dir();
  TEXTURE_REQUIRE(!meshes.empty(), "libcgal-demo data");
  const fs::path cow = meshes / "cow.off";
  const fs::path checker = test::tools_dir() / "camera_check.py";
  const MethodConfig config;
  Mesh mesh = load_mesh(cow.string());
  normalize_mesh(mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);
  const fs::path dir = test::temp_dir("render_camera_check");
  // The checker's own interpreter (its shebang): a python3 earlier on PATH may lack numpy.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  auto check = [&](const fs::path& png, const ViewSpec& view, std::string* report) {
    const std::string cmd = python + " " + test::shell_quote(checker.string()) + " " + test::shell_quote(cow.string()) +
                            " " + test::shell_quote(png.string()) + " " + std::to_string(view.azimuth_deg) + " " +
                            std::to_string(view.polar_deg) + " " + std::to_string(view.radius) + " > " +
                            test::shell_quote((dir / "check.txt").string()) + " 2>&1";
    const int rc = std::system(cmd.c_str());
    report->clear();
    if (FILE* f = std::fopen((dir / "check.txt").c_str(), "r")) {
      char buf[512];
      while (std::fgets(buf, sizeof buf, f)) *report += buf;
      std::fclose(f);
    }
    return rc;
  };
  for (const ViewSpec& view : {ViewSpec{0, 60, 1.5f}, ViewSpec{270, 60, 1.5f}, ViewSpec{135, 30, 1.2f}}) {
    const RasterFrame frame = rasterize(mesh, orbit_camera(view, config.camera, 256));
    Image mask(frame.width, frame.height, 1);
    for (std::size_t i = 0; i < frame.pixels(); ++i) mask.data[i] = frame.mask[i] ? 1.f : 0.f;
    const fs::path png = dir / ("mask_" + std::to_string(static_cast<int>(view.azimuth_deg)) + ".png");
    save_png(png.string(), mask);
    std::string report;
    EXPECT_EQ(check(png, view, &report), 0) << report;
    EXPECT_NE(report.find("IoU"), std::string::npos) << report;
    // The same mask from the opposite side (a mirrored cow) must not pass.
    const ViewSpec opposite{view.azimuth_deg + 180, view.polar_deg, view.radius};
    EXPECT_NE(check(png, opposite, &report), 0) << report;
  }
}

}  // namespace
}  // namespace texture
