// `texture demo`: the quick start's main job on the bundled example (examples/vase.obj).
// For now: load it, keep its UVs (or unwrap when a mesh has none), export OBJ+MTL+PNG and GLB.
// Later issues insert the painting step between loading and export (see run_demo).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <system_error>
#include <unistd.h>

#include "atlas/unwrap.h"
#include "cli/registry.h"
#include "core/error.h"
#include "core/method_config.h"
#include "geometry/topology.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

constexpr const char* kExampleMesh = "vase.obj";

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// The source tree's examples/ (build tree use), else beside an installed binary.
fs::path find_example() {
  std::vector<fs::path> candidates;
#ifdef TEXTURE_EXAMPLES_DIR
  candidates.emplace_back(TEXTURE_EXAMPLES_DIR);
#endif
  const fs::path exe = executable_dir();
  if (!exe.empty()) {
    candidates.push_back(exe / "examples");
    candidates.push_back(exe / ".." / "examples");
    candidates.push_back(exe / ".." / "share" / "texture" / "examples");
  }
  std::error_code ec;
  for (const auto& dir : candidates)
    if (fs::is_regular_file(dir / kExampleMesh, ec)) return dir / kExampleMesh;
  fail(std::string("cannot find the bundled example ") + kExampleMesh + " (looked in examples/ of the source tree and beside the executable)");
}

struct DemoArgs {
  std::string out_dir = "demo-out";
  std::string mesh;  // empty: the bundled example
};

void run_demo(const DemoArgs& args) {
  const std::string path = args.mesh.empty() ? find_example().string() : args.mesh;
  std::printf("demo: loading %s\n", path.c_str());
  Mesh mesh = load_mesh(path);
  const MeshStats stats = compute_mesh_stats(mesh);
  std::printf("demo: %zu vertices, %zu faces, %zu connected components\n", stats.vertices, stats.faces,
              stats.connected_components);
  const MethodConfig config;
  if (!mesh.has_uvs()) {
    std::printf("demo: no UVs, unwrapping\n");
    const UnwrapStats u = unwrap(mesh);
    std::printf("demo: %d charts, utilization %.3f\n", u.charts, u.utilization);
  } else {
    std::printf("demo: keeping the mesh's UVs\n");
  }

  // The atlas to export: the mesh's own texture, else the unpainted atlas (the method's
  // sentinel colour, METHOD.md section 2). The painting step will replace this.
  Image atlas;
  for (const auto& m : mesh.materials)
    if (!m.diffuse_texture.empty() && atlas.empty()) atlas = m.diffuse_texture;
  if (atlas.empty()) {
    const int size = config.atlas.texture_size;
    atlas = Image(size, size, 3);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        for (int c = 0; c < 3; ++c) atlas.at(x, y, c) = config.trimap.default_color[c];
  }

  const fs::path dir(args.out_dir);
  const std::string stem = fs::path(path).stem().string();
  const std::string obj = (dir / (stem + ".obj")).string();
  const std::string glb = (dir / (stem + ".glb")).string();
  save_obj(obj, mesh, &atlas);
  std::printf("demo: wrote %s, %s, %s\n", obj.c_str(), obj_mtl_path(obj).c_str(), obj_texture_path(obj).c_str());
  save_glb(glb, mesh, &atlas);
  std::printf("demo: wrote %s\n", glb.c_str());
}

void setup_demo(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  auto* cmd = app.add_subcommand("demo", "Run the main job on the bundled example mesh and export OBJ and GLB");
  cmd->add_option("-o,--output", args->out_dir, "Output directory (default: demo-out)");
  cmd->add_option("--mesh", args->mesh, "Use this mesh instead of the bundled example");
  cmd->callback([args] { run_demo(*args); });
}

}  // namespace

TEXTURE_COMMAND("demo", setup_demo);

}  // namespace texture::cli
