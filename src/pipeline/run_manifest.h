// RUN/run.json, the run manifest: everything `texture paint --resume RUN` (or
// `texture edit
// --resume RUN`) needs to continue a run with no other argument, and what
// `texture edit` reuses from the run that painted the texture it edits. Written
// atomically before the first view, so a run killed at any moment can be
// continued.
//
//   format, version       "texture.cpp-run", 1
//   command               "paint" | "edit"
//   command_line          the first invocation, as a list of arguments
//   mesh                  {path (absolute), hash (of the file's bytes)}
//   depth_model, inpaint_model  {spec (as given), folder (resolved),
//   weights_hash} concept               the concept folder (absolute), or ""
//   options               the flags that are not MethodConfig keys: up, unwrap,
//   background,
//                         turntable_frames, save_view_images,
//                         allow_external_files
//   config                the effective MethodConfig (the same as
//   RUN/config.json) edit                  edit runs: {texture, texture_hash,
//   scribble, scribble_hash, source_run}
//
// Old run folders have no run.json; they resume with their flags given again,
// as before.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/method_config.h"

namespace texture {

inline constexpr const char* kRunManifestFormat = "texture.cpp-run";
inline constexpr int kRunManifestVersion = 1;

struct RecordedModel {
  std::string spec, folder, weights_hash;
};

struct RunOptionsRecord {
  std::string up = "y";
  bool unwrap = false;
  std::string background;  // a colour, or an image path (absolute)
  int turntable_frames = 8;
  bool save_view_images = true;
  bool allow_external_files = false;  // --allow-external-files: the mesh's glTF URIs may leave its folder
};

struct EditRecord {
  std::string texture, texture_hash;
  std::string scribble, scribble_hash;  // "" for text refinement
  std::string source_run;               // the run folder the edited texture came from, or ""
};

struct RunManifest {
  std::string command;  // paint | edit
  std::vector<std::string> command_line;
  std::string mesh, mesh_hash;
  RecordedModel depth_model, inpaint_model;
  RecordedModel tiny_vae;  // diffusion.vae "tiny" only (written then, as "tiny_vae")
  std::string concept_dir;
  RunOptionsRecord options;
  MethodConfig config;
  EditRecord edit;
};

std::filesystem::path run_manifest_path(const std::filesystem::path& run_dir);
void save_run_manifest(const std::filesystem::path& run_dir, const RunManifest& manifest);
// nullopt when the folder has no run.json; Error naming the file when it is
// damaged.
std::optional<RunManifest> load_run_manifest(const std::filesystem::path& run_dir);

}  // namespace texture
