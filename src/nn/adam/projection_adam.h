// The reference's projection solver (trainer.py:417 project_back, its 200-step loop): Adam on
// the texture and meta-texture parameters through a differentiable render (libtorch autograd
// through grid_sample, bilinear, align_corners=False, padding 'border', on kaolin's grid), with
// torch 1.13's single-tensor Adam update and eps 1e-15. Kept for parity with the reference
// (projection.solver = "adam"); the project's default is the direct solver (projection.h).
// libtorch stays inside projection_adam.cpp: this header does not include it. This is its own
// layer (nn, above paint) so that paint, and the `texture` binary, stay torch-free.
#pragma once

#include <map>
#include <utility>
#include <vector>

#include "core/method_config.h"
#include "image/image.h"
#include "paint/projection.h"

namespace texture {

struct AdamOptions {
  int steps = 200;
  double lr = 0.01;  // the reference's Python float (see adam_options_from_config)
  double beta1 = 0.9, beta2 = 0.99;
  double eps = 1e-15;
  std::vector<int> snapshot_steps;  // parameters after these step counts are returned
};

// cfg's float fields read back as the decimal numbers they were written as (0.01f -> 0.01),
// so that the step sizes are the reference's double arithmetic.
AdamOptions adam_options_from_config(const ProjectionConfig& cfg);

struct AdamSnapshot {
  Image texture;
  Image meta_texture;
};

// Runs the fit; `texture` / `meta_texture` receive the parameters after the last step. The
// result's renders are those of the LAST ITERATION (parameters before the last step), as the
// reference returns them; loss_curve[i] is the loss before step i + 1.
ProjectionResult solve_projection_adam(const ProjectionProblem& p, Image& texture, Image& meta_texture,
                                       const AdamOptions& options, std::map<int, AdamSnapshot>* snapshots = nullptr);

// Makes project_back's "adam" solver (paint/projection.h) this one, with
// adam_options_from_config. Idempotent; called by texture-nn at start and by the Painter.
void install_adam_projection();

}  // namespace texture
