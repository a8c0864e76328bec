// RUN/report.html of a painting / editing run, CONCEPT/report.html of `texture
// learn`, and the viewer page of any mesh (`texture view`). Each reads whatever
// of its folder exists:
//   RUN/config.json run.json summary.json coverage.json (shown by key; unknown
//   keys generically), RUN/mesh.glb (finished) or RUN/views/mesh.glb (the
//   prepared mesh, written at the start), RUN/texture.png (finished) or the
//   latest RUN/views/NN/atlas.png,
//   RUN/views/NN/{render,trimap,input,output,atlas}.png (downscaled JPEG
//   thumbnails).
// Missing files leave their part out; the page says what it lacks.
#pragma once

#include <filesystem>
#include <string>

#include "geometry/mesh.h"
#include "image/image.h"

namespace texture::report {

// The prepared mesh's file inside a run folder, written before the first view
// so that a report of an interrupted run has the geometry (and the UVs the
// atlas belongs to).
std::filesystem::path prepared_mesh_path(const std::filesystem::path& run_dir);

// Writes RUN/report.html. `mesh` / `texture` (the normalised mesh and the
// current atlas, as the running job holds them) replace the folder's files when
// given. Returns the page's size.
std::size_t write_run_report(const std::filesystem::path& run_dir, const Mesh* mesh = nullptr,
                             const Image* texture = nullptr);

// Writes CONCEPT/report.html: the contact sheet CONCEPT/training/contact_sheet.png
// (when present) with the photos of CONCEPT/training/photos.json listed under it
// (`learn --images`), the loss curve of CONCEPT/training/losses.json, the
// concept's JSON files.
std::size_t write_concept_report(const std::filesystem::path& concept_dir);

struct ViewerPageOptions {
  std::string up = "y";
  std::string config;  // method config JSON (camera / normalisation), default
                       // MethodConfig
};
// The viewer alone for any mesh file: normalised as `texture render` does, its
// own texture or `texture_path`.
std::size_t write_mesh_viewer(const std::string& mesh_path, const std::string& texture_path,
                              const std::filesystem::path& out, const ViewerPageOptions& options = {});

}  // namespace texture::report
