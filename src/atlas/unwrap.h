// UV atlas generation for meshes without UVs (issue 4; METHOD.md section 2, where the
// reference calls xatlas). Three steps, each in its own file:
//   charts.h  -- segmentation into nearly developable charts (region growing on normals),
//   lscm.h    -- per-chart conformal parameterisation (LSCM, Levy et al. 2002),
//   pack.h    -- rotation to the minimum-area box and texel-accurate packing with a gutter.
// atlas_stats.h measures the result the way tests/tools/atlas_check.py does.
#pragma once

#include "core/method_config.h"
#include "geometry/mesh.h"

namespace texture {

struct UnwrapOptions {
  int resolution = MethodConfig().atlas.texture_size;  // square atlas side in texels
  int gutter = MethodConfig().atlas.gutter;            // empty texels between charts
  // Segmentation: a face joins a chart only while its normal stays within this angle of the
  // chart's mean normal (the normal cone bounds the chart's curvature, hence its stretch).
  double max_normal_deviation_deg = 90.0;
  // A chart whose parameterisation exceeds this area-weighted L2 stretch (Sander 2001, with
  // the chart's own area normalisation) is split and parameterised again.
  double max_chart_stretch = 1.10;
  // Charts whose net interior Gaussian curvature (radians) exceeds this are split without
  // trying to flatten them (a spherical cap of half-angle 80 degrees holds 5.2; its conformal
  // map already stretches about as much as max_chart_stretch allows).
  double max_chart_curvature = 5.2;
  // Charts of fewer faces left by region growing join their neighbour (see unwrap.cpp).
  int min_chart_faces = 8;
  // Charts of more faces are cut in compact halves (charts.h split_in_two) before they are
  // flattened. LSCM's sparse factorisation grows faster than linearly with the chart (fill-in
  // of a planar mesh), so without a bound one chart of a dense scan costs more than the rest of
  // the unwrap; with it the unwrap time grows linearly with the face count (docs/ATLAS.md).
  int max_chart_faces = 20000;
  int threads = 0;  // 0 = std::thread::hardware_concurrency()
};

struct UnwrapStats {
  int charts = 0;
  double utilization = 0;  // covered texel centres / all texels
  double stretch_l2 = 0;   // area-weighted L2 stretch, whole atlas normalised to 3D area
  double stretch_max = 0;  // 99th percentile of the per-face largest singular value
  double overlap = 0;      // texel centres covered by 2+ faces / covered texel centres
  double seconds = 0;      // wall time of unwrap()
  int flipped_faces = 0;   // faces whose UV orientation disagrees with their chart
  int faces = 0;
};

// Computes UVs for `mesh` (fills mesh.uvs and mesh.uv_faces; positions and faces unchanged,
// faces are never reordered). Deterministic: the same mesh and options give the same atlas,
// whatever the thread count. Throws Error on invalid options or indices out of range.
UnwrapStats unwrap(Mesh& mesh, const UnwrapOptions& options = {});

// The mesh's own UVs are kept when it has them (METHOD.md section 2) unless `reunwrap`;
// otherwise unwrap(). Returns the statistics of the atlas the mesh ends up with (`seconds` is
// the time spent, 0 + measuring when the UVs were kept) and sets *kept accordingly.
UnwrapStats ensure_uvs(Mesh& mesh, const UnwrapOptions& options = {}, bool reunwrap = false, bool* kept = nullptr);

}  // namespace texture
