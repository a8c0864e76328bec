// Keeps a painting / editing run's RUN/summary.json and RUN/report.html
// (report/) current: after every view (an interrupted run has both) and at the
// end. A report that cannot be written (three.js not installed, say) is a
// warning: it never stops a run.
#pragma once

#include <filesystem>
#include <optional>
#include <map>
#include <string>

#include "geometry/mesh.h"
#include "image/image.h"
#include "report/run_summary.h"

namespace texture {

class RunRecorder {
 public:
  // `mesh`: the prepared (normalised) mesh, saved once as views/mesh.glb for
  // reports of an interrupted run. `first_view`: 0-based index of the view this
  // call paints first. `kind`: "paint" or "edit" (the page's title).
  RunRecorder(const std::filesystem::path& run_dir, const Mesh& mesh, int first_view, bool quiet,
              const std::string& kind);

  void view_done(int view_index, double seconds, double diffusion_s, double projection_s, double fit_psnr_db,
                 bool skipped);
  // Vertex colours (`--colors vertex`, paint/vertex_colors.h layout): the page shows them on the mesh.
  void show_vertex_colors(const Image& colors);
  // Writes summary.json and report.html; `atlas`: the current atlas (null: the
  // folder's).
  void write(bool complete, double seconds, const std::map<std::string, double>& seconds_by_stage,
             const std::map<std::string, double>& diffusion_parts, const Image* atlas);

 private:
  std::filesystem::path run_dir_;
  const Mesh& mesh_;
  std::optional<Mesh> coloured_;  // mesh_ with the vertex colours, when painting them
  bool quiet_;
  bool warned_ = false;
  report::RunSummary summary_;
};

}  // namespace texture
