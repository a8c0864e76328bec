// `texture augment MESH -o OUT.obj --seed N [--kind spectral|axis|both|random]`: writes one
// augmented copy of a mesh, exactly as `texture learn` deforms the source mesh for its training
// renders (METHOD.md section 5), so users can look at what the model trains on.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/method_config.h"
#include "geometry/augment.h"
#include "io/glb_export.h"
#include "io/mesh_io.h"

namespace texture::cli {
namespace {

struct AugmentArgs {
  std::string mesh, out, up = "y", kind = "both", config;
  std::uint64_t seed = 0;
  bool allow_external_files = false;
};

const char* axis_name(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

void augment(const AugmentArgs& args) {
  const MethodConfig config = args.config.empty() ? MethodConfig() : load_method_config(args.config);
  MeshLoadOptions options;
  options.up = args.up;
  options.allow_external_files = args.allow_external_files;
  Mesh mesh = load_mesh(args.mesh, options);
  // The frame `texture learn` renders in: normalised, Y-up (the output stays in it).
  normalize_mesh(mesh, config.geometry.normalize_scale, config.geometry.normalize_y_shift);

  AugmentRng rng(args.seed);
  const bool spectral = args.kind == "spectral" || args.kind == "both" || args.kind == "random";
  SpectralBasis basis;
  if (spectral) {
    basis = compute_spectral_basis(mesh, config.transfer);
    std::printf("eigen solve: %d eigenfunctions of %zu vertices in %.2f s\n",
                static_cast<int>(basis.functions.cols()) + 1, mesh.positions.size(), basis.solve_seconds);
  }
  std::string applied;
  auto describe_spectral = [&](const SpectralChoice& c) {
    // 1-based eigenfunction numbers with the constant one as number 0, as in the paper.
    applied += "spectral (eigenfunctions " + std::to_string(c.low_index + 1) + (c.low_sign > 0 ? "+" : "-") +
               " and " + std::to_string(c.high_index + 1) + (c.high_sign > 0 ? "+" : "-") + ")";
  };
  auto describe_axis = [&](const AxisChoice& c) {
    if (!applied.empty()) applied += ", ";
    applied += std::string("axis (stretch ") + axis_name(c.stretch_axis) + ", squash " + axis_name(c.squash_axis) + ")";
  };
  if (args.kind == "random") {
    const AugmentationRecord r = apply_random_augmentation(mesh, basis, rng, config);
    if (r.spectral) describe_spectral(r.spectral_choice);
    if (r.axis) describe_axis(r.axis_choice);
    if (applied.empty()) applied = "none (each augmentation is drawn with its probability)";
  } else {
    if (spectral) describe_spectral(apply_spectral_augmentation(mesh, basis, rng, config));
    if (args.kind == "axis" || args.kind == "both") describe_axis(apply_axis_augmentation(mesh, rng, config));
  }
  save_mesh(args.out, mesh, nullptr);
  std::printf("applied: %s\nwrote %s (%zu vertices, %zu faces)\n", applied.c_str(), args.out.c_str(),
              mesh.positions.size(), mesh.faces.size());
}

void setup_augment(CLI::App& app) {
  auto args = std::make_shared<AugmentArgs>();
  auto* cmd = app.add_subcommand(
      "augment", "Write one augmented copy of a mesh (the deformations `texture learn` trains on)");
  cmd->add_option("MESH", args->mesh, std::string("Input mesh (") + supported_mesh_extensions() + ")")->required();
  cmd->add_option("-o,--output", args->out, "Output mesh (.obj, or .glb); in the normalised Y-up frame")->required();
  cmd->add_option("--seed", args->seed, "Random seed (the same seed gives the same copy)")->required();
  cmd->add_option("--kind", args->kind,
                  "spectral, axis, both (spectral then axis; default), or random (each with the "
                  "training probability, transfer.augment_probability)")
      ->check(CLI::IsMember({"spectral", "axis", "both", "random"}));
  add_allow_external_files(*cmd, args->allow_external_files);
  add_up_axis(*cmd, args->up);
  cmd->add_option("--config", args->config, "Method config JSON (transfer and geometry sections)");
  cmd->callback([args] { augment(*args); });
}

}  // namespace

TEXTURE_COMMAND("augment", setup_augment);

}  // namespace texture::cli
