// `texture convert IN OUT`: mesh format conversion (any supported input -> OBJ+MTL+PNG or GLB).
#include <CLI/CLI.hpp>

#include <cstdio>

#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/method_config.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"

namespace texture::cli {
namespace {

struct ConvertArgs {
  std::string in, out, up = "y";
  bool normalized = false;
  bool allow_external_files = false;
};

void convert(const ConvertArgs& args) {
  MeshLoadOptions options;
  options.up = args.up;
  options.allow_external_files = args.allow_external_files;
  Mesh mesh = load_mesh(args.in, options);
  if (args.normalized) {
    const GeometryConfig g = MethodConfig().geometry;
    normalize_mesh(mesh, g.normalize_scale, g.normalize_y_shift);
  }
  save_mesh(args.out, mesh, nullptr);
  std::printf("wrote %s (%zu vertices, %zu faces%s)\n", args.out.c_str(), mesh.positions.size(), mesh.faces.size(),
              mesh.has_texture() ? ", textured" : "");
}

void setup_convert(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  auto* cmd = app.add_subcommand("convert", "Convert a mesh: OUT's extension picks .obj (+ .mtl + _texture.png) or .glb");
  cmd->add_option("IN", args->in, std::string("Input mesh (") + supported_mesh_extensions() + ")")->required();
  cmd->add_option("OUT", args->out, "Output mesh (.obj or .glb)")->required();
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->add_flag("--normalized", args->normalized,
                "Write the normalised frame the painter works in (mean-centred, scaled to 0.6, +0.25 y) "
                "instead of the input's frame");
  cmd->callback([args] { convert(*args); });
}

}  // namespace

TEXTURE_COMMAND("convert", setup_convert);

}  // namespace texture::cli
