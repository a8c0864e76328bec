// `texture unwrap MESH -o OUT.obj`: computes a UV atlas (atlas/unwrap.h) for a mesh without
// UVs and writes the mesh with it as OBJ, printing the atlas quality (the metrics of
// tests/tools/atlas_check.py). A mesh's own UVs are kept unless --reunwrap.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "atlas/unwrap.h"
#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "io/mesh_io.h"
#include "io/obj_export.h"

namespace texture::cli {
namespace {

struct UnwrapArgs {
  std::string mesh;
  std::string output;
  UnwrapOptions options;
  bool json = false;
  bool reunwrap = false;
  std::string up = "y";
  bool allow_external_files = false;
};

void run_unwrap(const UnwrapArgs& args) {
  MeshLoadOptions load;
  load.up = args.up;
  load.allow_external_files = args.allow_external_files;
  load.load_textures = false;
  Mesh mesh = load_mesh(args.mesh, load);
  bool kept = false;
  const UnwrapStats s = ensure_uvs(mesh, args.options, args.reunwrap, &kept);
  save_obj(args.output, mesh, nullptr);
  if (args.json) {
    nlohmann::json j;
    j["file"] = args.mesh;
    j["output"] = args.output;
    j["kept_own_uvs"] = kept;
    j["faces"] = s.faces;
    j["charts"] = s.charts;
    j["utilization"] = s.utilization;
    j["stretch_l2"] = s.stretch_l2;
    j["stretch_max_p99"] = s.stretch_max;
    j["overlap"] = s.overlap;
    j["flipped_faces"] = s.flipped_faces;
    j["resolution"] = args.options.resolution;
    j["gutter"] = args.options.gutter;
    j["seconds"] = s.seconds;
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  if (kept) std::printf("kept the mesh's own UVs (use --reunwrap to compute new ones)\n");
  std::printf("faces:        %d\n", s.faces);
  std::printf("charts:       %d\n", s.charts);
  std::printf("utilisation:  %.4f\n", s.utilization);
  std::printf("L2 stretch:   %.4f\n", s.stretch_l2);
  std::printf("max stretch:  %.4f (99th percentile)\n", s.stretch_max);
  std::printf("overlap:      %.6f\n", s.overlap);
  std::printf("fold-overs:   %d\n", s.flipped_faces);
  std::printf("time:         %.3f s\n", s.seconds);
  std::printf("wrote %s\n", args.output.c_str());
}

void setup_unwrap(CLI::App& app) {
  auto args = std::make_shared<UnwrapArgs>();
  auto* cmd = app.add_subcommand("unwrap", "Compute a UV atlas for a mesh and write it as OBJ");
  cmd->add_option("MESH", args->mesh, std::string("Mesh file (") + supported_mesh_extensions() + ")")->required();
  cmd->add_option("-o,--output", args->output, "Output OBJ (an MTL is written beside it)")->required();
  cmd->add_option("--resolution", args->options.resolution, "Atlas side in texels")
      ->capture_default_str()
      ->check(CLI::Range(8, 16384));
  cmd->add_option("--gutter", args->options.gutter, "Empty texels between charts")
      ->capture_default_str()
      ->check(CLI::Range(0, 2048));
  cmd->add_flag("--reunwrap", args->reunwrap, "Compute new UVs even when the mesh has its own");
  cmd->add_flag("--json", args->json, "Print one JSON line instead of text");
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->callback([args] { run_unwrap(*args); });
}

}  // namespace

TEXTURE_COMMAND("unwrap", setup_unwrap);

}  // namespace texture::cli
