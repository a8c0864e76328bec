// `texture report FOLDER`: (re)builds the report page of a painting / editing
// run (also an interrupted one) or of a concept folder (`texture learn`).
// `texture view MESH [--texture PNG] -o page.html`: the report's 3D viewer for
// any mesh. Both are torch-free (report/ reads files and embeds three.js).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/mesh_flags.h"
#include "cli/registry.h"
#include "core/error.h"
#include "io/mesh_io.h"
#include "report/run_report.h"

namespace fs = std::filesystem;

namespace texture::cli {
namespace {

struct ReportArgs {
  std::string folder;
};

void run_report(const ReportArgs& a) {
  const fs::path dir = a.folder;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail_file(a.folder, "is not a folder (give a run folder or a concept folder)");
  const bool is_concept = fs::exists(dir / "concept.json", ec) || fs::is_directory(dir / "training", ec);
  const bool is_run = fs::exists(dir / "config.json", ec) || fs::is_directory(dir / "views", ec) ||
                      fs::exists(dir / "checkpoint.safetensors", ec);
  if (!is_concept && !is_run)
    fail_file(a.folder,
              "holds neither a run (config.json, views/) nor a "
              "concept (concept.json): nothing to report");
  const std::size_t bytes = is_run ? report::write_run_report(dir) : report::write_concept_report(dir);
  std::printf("wrote %s (%.1f MB)\n", (dir / "report.html").string().c_str(), static_cast<double>(bytes) / 1e6);
}

struct ViewArgs {
  std::string mesh, texture, output, up = "y", config;
};

void run_view(const ViewArgs& a) {
  report::ViewerPageOptions options;
  options.up = a.up;
  options.config = a.config;
  const std::size_t bytes = report::write_mesh_viewer(a.mesh, a.texture, a.output, options);
  std::printf("wrote %s (%.1f MB)\n", a.output.c_str(), static_cast<double>(bytes) / 1e6);
}

void setup_report(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report",
                                 "Rebuild FOLDER/report.html: a run's (or a "
                                 "concept's) page with a 3D viewer");
  cmd->add_option("FOLDER", a->folder,
                  "Run folder (paint / edit, finished or interrupted) or "
                  "concept folder (learn)")
      ->required();
  cmd->callback([a] { run_report(*a); });
}

void setup_view(CLI::App& app) {
  auto a = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand("view", "Write a self-contained HTML page with an interactive 3D view of a mesh");
  cmd->add_option("MESH", a->mesh, std::string("Mesh file (") + supported_mesh_extensions() + ")")->required();
  cmd->add_option("--texture", a->texture, "Atlas PNG/JPEG to show (default: the mesh's own texture)");
  add_up_axis(*cmd, a->up);
  cmd->add_option("--config", a->config, "Method config JSON (camera, normalisation)");
  cmd->add_option("-o,--output", a->output, "Output HTML page")->required();
  cmd->callback([a] { run_view(*a); });
}

}  // namespace

TEXTURE_COMMAND("report", setup_report);
TEXTURE_COMMAND("view", setup_view);

}  // namespace texture::cli
