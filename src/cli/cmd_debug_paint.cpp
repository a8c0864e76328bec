// `texture debug run trimap|checkerboard|crop|depth-prep|project-back --case CASE -o OUT`:
// the paint layer's reference cases (tests/fixtures/reference/texture). Each reads the inputs the
// fixture README names and writes every expected output under the same name (masks U8 0/1,
// boxes I64, the rest F32), through paint/reference_case.h -- the functions the pipeline calls.
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "cli/debug_registry.h"
#include "core/error.h"
#include "io/safetensors.h"
#include "nn/tools/reference_case.h"

namespace texture::cli {
namespace {

struct PaintCaseArgs {
  std::string case_path, out, solver = "adam";
};

using Runner = void (*)(const SafetensorsFile&, SafetensorsWriter&);

void add_component(CLI::App& run, const std::string& name, const std::string& help, Runner runner) {
  auto a = std::make_shared<PaintCaseArgs>();
  auto* cmd = run.add_subcommand(name, help);
  cmd->add_option("--case", a->case_path, "reference case file (.safetensors)")->required();
  cmd->add_option("-o,--output", a->out, "output .safetensors (every expected output, same names)")->required();
  cmd->callback([a, runner] {
    const auto in = SafetensorsFile::open(a->case_path);
    SafetensorsWriter w;
    runner(*in, w);
    w.write(a->out);
  });
}

void setup_trimap(CLI::App& run) {
  add_component(run, "trimap", "TEXTure.calculate_trimap on a trimap/ case", run_trimap_case);
}
void setup_checkerboard(CLI::App& run) {
  add_component(run, "checkerboard", "TEXTure.generate_checkerboard on a checkerboard/ case", run_checkerboard_case);
}
void setup_crop(CLI::App& run) {
  add_component(run, "crop", "utils.get_nonzero_region on every mask.N of a crop/ case", run_crop_case);
}
void setup_depth_prep(CLI::App& run) {
  add_component(run, "depth-prep", "img2img_step's depth preparation on every depth.N of a depth/ case",
                run_depth_prep_case);
}

void setup_project_back(CLI::App& run) {
  auto a = std::make_shared<PaintCaseArgs>();
  auto* cmd = run.add_subcommand("project-back", "TEXTure.project_back (mask, z cache, fit) on a project_back/ case");
  cmd->add_option("--case", a->case_path, "reference case file (.safetensors)")->required();
  cmd->add_option("-o,--output", a->out, "output .safetensors (every expected output, same names)")->required();
  cmd->add_option("--solver", a->solver, "adam (the reference, default) | direct (this project's solver)")
      ->check(CLI::IsMember({"adam", "direct"}));
  cmd->callback([a] {
    const auto in = SafetensorsFile::open(a->case_path);
    SafetensorsWriter w;
    run_project_back_case(*in, w, a->solver);
    w.write(a->out);
  });
}

TEXTURE_DEBUG_COMPONENT("trimap", setup_trimap);
TEXTURE_DEBUG_COMPONENT("checkerboard", setup_checkerboard);
TEXTURE_DEBUG_COMPONENT("crop", setup_crop);
TEXTURE_DEBUG_COMPONENT("depth-prep", setup_depth_prep);
TEXTURE_DEBUG_COMPONENT("project-back", setup_project_back);

}  // namespace
}  // namespace texture::cli
