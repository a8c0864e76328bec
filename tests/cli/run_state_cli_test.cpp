// Run folders and concepts carry their own state (issue 15), through the binary
// with tiny random-weight models: `texture paint --resume RUN` alone continues
// a run from RUN/run.json (conflicting flags, another mesh and a changed mesh
// are one-line errors; a folder without run.json still resumes with its flags);
// `texture edit` of a run's mesh.obj / texture.png takes that run's models and
// config; `paint --concept` without --depth-model paints with the base model
// the concept records.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/paint_cli_fixtures.h"
#include "geometry/procedural_meshes.h"
#include "image/image.h"
#include "io/obj_export.h"

namespace texture {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;
using test::shell_quote;

using test::nonempty_lines;

std::string canonical_path(const fs::path& p) { return fs::weakly_canonical(fs::absolute(p)).string(); }
std::string q(const fs::path& p) { return shell_quote(p.string()); }

json read_json(const fs::path& p) { return json::parse(test::read_text(p)); }

TEST(RunStateCli, ResumeAloneEditOfTheRunAndTheOneLineErrors) {
  const fs::path dir = test::temp_dir("run_state_cli_resume");
  const fs::path mesh = dir / "vase.obj", run = dir / "run";
  fs::copy_file(test::source_dir() / "examples" / "vase.obj", mesh);
  const std::string views = "0,60,1.5;180,60,1.5";
  const std::string first = "paint " + q(mesh) + " --prompt 'a glazed vase' -o " + q(run) + " --config " +
                            q(test::fast_paint_config(dir)) + " --views '" + views + "'" + test::tiny_model_args() +
                            " --turntable-frames 0 -q";
  const auto r1 = test::run_cli(first + " --stop-after 1", 600);
  ASSERT_EQ(r1.exit_code, 0) << r1.err;

  // The manifest: the mesh (absolute, hashed), the resolved models, options,
  // the config, the command line.
  const json m = read_json(run / "run.json");
  EXPECT_EQ(m["format"], "texture.cpp-run");
  EXPECT_EQ(m["command"], "paint");
  EXPECT_EQ(m["mesh"]["path"], canonical_path(mesh));
  EXPECT_EQ(m["mesh"]["hash"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(m["depth_model"]["folder"], canonical_path(test::cli_tiny_models_dir() / "depth"));
  EXPECT_EQ(m["inpaint_model"]["folder"], canonical_path(test::cli_tiny_models_dir() / "inpaint"));
  EXPECT_FALSE(m["depth_model"]["weights_hash"].get<std::string>().empty());
  EXPECT_NE(m["depth_model"]["weights_hash"], m["inpaint_model"]["weights_hash"]);
  EXPECT_EQ(m["options"]["turntable_frames"], 0);
  EXPECT_EQ(m["config"]["camera"]["render_size"], 128);
  EXPECT_EQ(m["config"]["guide"]["prompt"], "a glazed vase");
  EXPECT_EQ(m["config"]["camera"]["views"].size(), 2u);
  const auto line = m["command_line"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(line.begin(), line.end(), "--stop-after"), line.end());
  // A flag is recorded as typed: "--quiet", not "--quiet true".
  EXPECT_NE(std::find(line.begin(), line.end(), "--quiet"), line.end());
  EXPECT_EQ(std::find(line.begin(), line.end(), "true"), line.end());

  // A folder from before run.json (the same run, copied): the flags are needed,
  // as before.
  const fs::path old = dir / "old";
  fs::copy(run, old, fs::copy_options::recursive);
  fs::remove(old / "run.json");
  const auto old_alone = test::run_cli("paint --resume " + q(old));
  EXPECT_EQ(old_alone.exit_code, 1);
  EXPECT_EQ(nonempty_lines(old_alone.err), 1) << old_alone.err;
  EXPECT_NE(old_alone.err.find("run.json"), std::string::npos) << old_alone.err;

  // Conflicts are one line each, before any model is loaded, and change
  // nothing.
  const fs::path other = dir / "other.obj";
  test::write_text(other, test::read_text(mesh) + "v 0 0 0\n");
  const std::vector<std::string> conflicts = {"--seed 5",
                                              "--steps 3",
                                              q(other),
                                              "--depth-model " + q(test::cli_tiny_models_dir() / "inpaint"),
                                              "--config " + q(dir / "missing.json"),
                                              "--up z"};
  for (const std::string& bad : conflicts) {
    const auto r = test::run_cli("paint --resume " + q(run) + " " + bad);
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_EQ(nonempty_lines(r.err), 1) << bad << ": " << r.err;
  }
  EXPECT_NE(test::run_cli("paint --resume " + q(run) + " --seed 5").err.find("guide.seed"), std::string::npos);
  EXPECT_FALSE(fs::exists(run / "texture.png"));

  // Flags equal to the recorded ones are fine; then the run completes.
  const auto resumed = test::run_cli("paint --resume " + q(run) + " --seed 0 --views '" + views + "' " + q(mesh), 600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_TRUE(fs::is_regular_file(run / "texture.png"));
  EXPECT_NE(resumed.out.find("mesh.glb"), std::string::npos) << resumed.out;

  // The old folder resumes with its flags.
  const auto old_flags = test::run_cli(first + " --resume " + q(old), 600);
  EXPECT_EQ(old_flags.exit_code, 0) << old_flags.err;
  EXPECT_TRUE(fs::is_regular_file(old / "texture.png"));

  // `texture edit` of the run's own outputs: its models and config, with no
  // model flags.
  const fs::path edit = dir / "edit";
  const auto e1 = test::run_cli("edit " + q(run / "mesh.obj") + " --texture " + q(run / "texture.png") +
                                    " --prompt 'a cracked vase' -o " + q(edit) + " --stop-after 1 -q",
                                600);
  ASSERT_EQ(e1.exit_code, 0) << e1.err;
  const json em = read_json(edit / "run.json");
  EXPECT_EQ(em["command"], "edit");
  EXPECT_EQ(em["edit"]["source_run"], canonical_path(run));
  EXPECT_EQ(em["edit"]["texture"], canonical_path(run / "texture.png"));
  EXPECT_EQ(em["depth_model"]["folder"], canonical_path(test::cli_tiny_models_dir() / "depth"));
  EXPECT_EQ(em["config"]["camera"]["render_size"],
            128);  // the painted run's config
  EXPECT_EQ(em["config"]["guide"]["prompt"], "a cracked vase");
  EXPECT_EQ(em["options"]["turntable_frames"],
            8);  // not a model or config: the edit's own
  // ... and it resumes alone, too; a paint --resume of it names the command to
  // use.
  const auto wrong = test::run_cli("paint --resume " + q(edit));
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.err.find("texture edit --resume"), std::string::npos) << wrong.err;
  const auto e2 = test::run_cli("edit --resume " + q(edit) + " --turntable-frames 8", 600);
  ASSERT_EQ(e2.exit_code, 0) << e2.err;
  EXPECT_TRUE(fs::is_regular_file(edit / "texture.png"));

  // The mesh file changed since the run: resuming from the record refuses it.
  test::write_text(mesh, test::read_text(mesh) + "# touched\n");
  const auto changed = test::run_cli("paint --resume " + q(run));
  EXPECT_EQ(changed.exit_code, 1);
  EXPECT_EQ(nonempty_lines(changed.err), 1) << changed.err;
  EXPECT_NE(changed.err.find("has changed"), std::string::npos) << changed.err;
}

fs::path small_learn_config(const fs::path& dir) {
  const auto path = dir / "learn.json";
  std::ofstream(path) << R"({"transfer": {"dataset_image_size": 64, "dataset_render_size": 96}})"
                      << "\n";
  return path;
}

TEST(RunStateCli, ConceptPaintsWithItsRecordedBaseModel) {
  const fs::path dir = test::temp_dir("run_state_cli_concept");
  Image texture(16, 16, 3, 0.5f);
  for (int i = 0; i < 16 * 16; ++i) texture.data[i * 3] = (i / 4) % 2 ? 0.9f : 0.1f;
  save_obj((dir / "source.obj").string(), test::uv_sphere(8, 16), &texture);
  save_obj((dir / "target.obj").string(), test::uv_sphere(8, 16), nullptr);
  const fs::path learned = dir / "concept", depth = test::cli_tiny_models_dir() / "depth";
  const auto learn =
      test::run_cli("learn " + q(dir / "source.obj") + " -o " + q(learned) + " --depth-model " + q(depth) +
                        " --images-per-direction 1 --steps 1 -q --config " + q(small_learn_config(dir)),
                    300);
  ASSERT_EQ(learn.exit_code, 0) << learn.err;
  const json c = read_json(learned / "concept.json");
  EXPECT_EQ(c["base_model_folder"], canonical_path(depth));
  EXPECT_FALSE(c.value("base_model_weights_hash", "").empty());

  const std::string paint = "paint " + q(dir / "target.obj") + " --concept " + q(learned) +
                            " --prompt 'a <D_v> photo of a <S_texture>' --config " + q(test::fast_paint_config(dir)) +
                            " --inpaint-model " + q(test::cli_tiny_models_dir() / "inpaint") + " --stop-after 0 -q -o ";
  const auto r = test::run_cli(paint + q(dir / "run"), 300);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_json(dir / "run" / "run.json")["depth_model"]["folder"], canonical_path(depth));

  // Another base model (same layout, other weights): a clear error naming the
  // concept.
  const auto made = test::run_cli("make-tiny-model --kind depth --seed 7 " + q(dir / "other-depth"));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const auto other = test::run_cli(paint + q(dir / "run2") + " --depth-model " + q(dir / "other-depth"));
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_EQ(nonempty_lines(other.err), 1) << other.err;
  EXPECT_NE(other.err.find("concept.json"), std::string::npos) << other.err;
  EXPECT_NE(other.err.find("learnt from"), std::string::npos) << other.err;
  // The same model under its own path is fine.
  EXPECT_EQ(test::run_cli(paint + q(dir / "run3") + " --depth-model " + q(depth), 300).exit_code, 0);

  // An old concept without the record: --depth-model's default, as before (not
  // in this cache).
  json stripped = c;
  stripped.erase("base_model_folder");
  stripped.erase("base_model_weights_hash");
  test::write_text(learned / "concept.json", stripped.dump(2));
  ::setenv("HF_HUB_CACHE", (dir / "empty-cache").c_str(), 1);
  const auto old = test::run_cli(paint + q(dir / "run4"));
  ::unsetenv("HF_HUB_CACHE");
  EXPECT_EQ(old.exit_code, 1);
  EXPECT_NE(old.err.find("stabilityai/stable-diffusion-2-depth"), std::string::npos) << old.err;
}

// Issue 15: --allow-external-files is recorded in run.json, so a glTF whose
// buffer lies outside its folder resumes with `paint --resume RUN` alone.
TEST(RunStateCli, AllowExternalFilesIsRecordedAndResumedAlone) {
  const fs::path dir = test::temp_dir("run_state_cli_external");
  fs::create_directories(dir / "model");
  fs::create_directories(dir / "buffers");
  // A unit cube: 8 float positions (96 bytes), 36 uint16 indices (72 bytes), in
  // ../buffers/cube.bin.
  std::string bin;
  for (int i = 0; i < 8; ++i) {
    const float p[3] = {(i & 1) - 0.5f, ((i >> 1) & 1) - 0.5f, ((i >> 2) & 1) - 0.5f};
    bin.append(reinterpret_cast<const char*>(p), sizeof p);
  }
  const std::uint16_t faces[36] = {0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5, 0, 1, 5, 0, 5, 4,
                                   2, 6, 7, 2, 7, 3, 0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6};
  bin.append(reinterpret_cast<const char*>(faces), sizeof faces);
  test::write_text(dir / "buffers" / "cube.bin", bin);
  const fs::path mesh = dir / "model" / "cube.gltf", run = dir / "run";
  test::write_text(mesh, R"({"asset": {"version": "2.0"},
    "buffers": [{"byteLength": 168, "uri": "../buffers/cube.bin"}],
    "bufferViews": [{"buffer": 0, "byteLength": 96}, {"buffer": 0, "byteOffset": 96, "byteLength": 72}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
                   "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
                  {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})");
  const std::string first = "paint " + q(mesh) + " --prompt 'a wooden crate' --config " +
                            q(test::fast_paint_config(dir)) + " --views '0,60,1.5;180,60,1.5'" +
                            test::tiny_model_args() + " --turntable-frames 0 -q --stop-after 1 -o ";
  const auto refused = test::run_cli(first + q(dir / "refused"));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("outside the model's folder"), std::string::npos) << refused.err;

  const auto r1 = test::run_cli(first + q(run) + " --allow-external-files", 600);
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  EXPECT_EQ(read_json(run / "run.json")["options"]["allow_external_files"], true);
  EXPECT_FALSE(fs::exists(run / "texture.png"));
  const auto resumed = test::run_cli("paint --resume " + q(run) + " -q", 600);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_TRUE(fs::is_regular_file(run / "texture.png"));
}

}  // namespace
}  // namespace texture
