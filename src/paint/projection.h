// Projection of a painted view back into the atlas (METHOD.md s4.5): the reference's
// TEXTure.project_back (trainer.py:417). Three parts:
//   1. the loss weight m_s (erode 5, dilate 25, Gaussian 21 / sigma 16, zero outside the
//      eroded object, strict mode) and the in-place z-cache update max(cache, z);
//   2. the fit of the texture (masked rgb MSE) and of the meta texture (z cache), by one of
//      two solvers with the same loss:
//        "adam"   -- the reference's 200 Adam steps through grid_sample (nn/adam/projection_adam.h,
//                    libtorch autograd), for parity; paint itself is torch-free, so that
//                    solver is installed at run time by code that links nn;
//        "direct" -- this project's default: for a fixed rasterisation the render is linear in
//                    the texels, so the minimiser solves the normal equations (B'WB) x = B'W t;
//   3. the renders the caller continues with.
#pragma once

#include <string>
#include <vector>

#include "core/method_config.h"
#include "geometry/mesh.h"
#include "image/image.h"
#include "image/mask.h"
#include "render/raster_frame.h"

namespace texture {

// Step 1: the loss weight of every pixel.
struct ProjectionMask {
  Mask object_eroded;       // erode(object, mask_erosion)
  Mask render_update_mask;  // object_eroded with update == 0 cleared
  Mask dilated;             // dilate(render_update_mask, mask_dilation)
  Image blurred;            // gaussian_blur(dilated, blur_kernel, blur_sigma)
  Image weights;            // m_s: blurred, 0 outside object_eroded; strict: 0 below the
                            // threshold and where z + tolerance < z_cache
};
// `z_cache` is the meta render BEFORE the update (channel 0 is read).
ProjectionMask projection_mask(const Mask& object_mask, const Mask& update_mask, const Image& z_normals,
                               const Image& z_cache, const ProjectionConfig& cfg);

// z_cache channel 0 = max(z_cache channel 0, z_normals), over the whole image (as the
// reference; only object pixels enter the loss).
void update_z_cache(Image& z_cache, const Image& z_normals);

// Step 2: what both solvers minimise. The loss of the reference:
//   rgb  = mean over pixels with w > 0 and channels of (clamp(render) - target)^2 * w
//   meta = mean over object pixels of (meta render channel 0 - z_cache channel 0)^2
struct ProjectionProblem {
  const RasterFrame* frame = nullptr;  // with UVs
  Image background;                    // 3 channels: the render shows it outside the object
  Image target;                        // 3 channels: the painted view (rgb_output)
  Image weights;                       // 1 channel: m_s
  Image z_cache;                       // >= 1 channel: channel 0 already updated
};
void validate_problem(const ProjectionProblem& p, const Image& texture, const Image& meta_texture);

struct ProjectionLoss {
  double rgb = 0, meta = 0;
  // How closely the fitted colours render the view where it was used (w > 0), unweighted:
  // 10 log10(1 / mean squared error) over those pixels' channels; 0 when none.
  double fit_psnr_db = 0;
  double total() const { return rgb + meta; }
};
// NaN rgb term for an empty weight mask (the reference's mean of an empty tensor).
ProjectionLoss projection_loss(const ProjectionProblem& p, const Image& texture, const Image& meta_texture);

struct ProjectionResult {
  Image rgb_render;               // clamped colour render over the background
  Image meta_render;              // meta render over black, not clamped
  ProjectionLoss loss;            // of the returned texture and meta texture
  std::vector<float> loss_curve;  // adam: loss before each step (float32, the reference's)
  int iterations = 0;             // adam steps, or CG iterations (the larger of the solves)
  double seconds = 0;
  // direct solver only: iterations of each solve, and where the time went
  int iterations_rgb = 0, iterations_meta = 0;
  double system_seconds = 0;  // taps and normal equations of both systems
  double cg_seconds = 0;      // both CG solves
};

struct DirectSolverOptions {
  int max_iterations = 300;          // per system (colour, meta)
  double relative_tolerance = 1e-6;  // stop when |r| <= tol * |B'W t| ...
  // ... or when the loss (mean over the weighted pixels of w (render - target)^2, per channel)
  // is below absolute_loss: an rms residual of 1/1000 of an 8-bit step, invisible in the
  // 8-bit images the painting reads and writes ...
  double absolute_loss = (0.001 / 255) * (0.001 / 255);
  // ... or when the last stall_window steps together lowered the loss by less than
  // stall_tolerance of its value: the rest is the slow tail of directions the view barely
  // constrains (see docs/RENDERING.md, "Why the direct solve converged slowly").
  double stall_tolerance = 1e-2;
  int stall_window = 10;
  // Jacobi preconditioner with the diagonal floored at this fraction of its median (0 = plain
  // Jacobi): keeps texels the view reaches only with a bilinear tail near their start.
  double diagonal_floor = 0.1;
  // Texels no earlier view has seen (meta channel 0 == 0) start from the splat average of the
  // pixels that touch them instead of their current value (the sentinel colour).
  bool splat_start = true;
};

// The direct solver: per texel, accumulate the normal equations sum w b_i b_j and sum w b_i t
// (a 3x3 texel stencil, since a pixel's taps are neighbours), then conjugate gradients with a
// floored Jacobi preconditioner, started from the current texture (unseen texels: from the
// splat average). Why CG and not a per-texel solve: a pixel spreads over a 2x2 texel block,
// so neighbouring texels are coupled as strongly as a texel with itself (the system is not
// diagonally dominant) and a per-texel solve is not the minimiser. CG changes the start only
// within the directions the view constrains, so every direction it does not (texels it does
// not see, or sees only in a combination) keeps the start's value, and it decreases the
// quadratic objective monotonically from its start, so the loss never rises above the
// start's. The meta texture's channel 0
// is fitted the same way (weight 1 on object pixels, target z_cache); its other channels are
// left alone, as in the reference (their gradient is zero).
ProjectionResult solve_projection_direct(const ProjectionProblem& p, Image& texture, Image& meta_texture,
                                         const DirectSolverOptions& options = {});

// The same fit with the mesh's vertices as the unknowns (`--colors vertex`,
// paint/vertex_colors.h): `colors` and `meta_colors` are vertex colour images, a pixel's value is
// its face's corners mixed by the barycentric weights, and the frame needs no UVs.
ProjectionResult solve_projection_vertices(const ProjectionProblem& p, const Mesh& mesh, Image& colors,
                                           Image& meta_colors, const DirectSolverOptions& options = {});

// Everything project_back does for one view: mask, z-cache update (in place on `z_cache`),
// fit by cfg.solver ("direct" or "adam"). `mask_out` receives step 1 when non-null.
struct ProjectBackInputs {
  const RasterFrame* frame = nullptr;
  Image background;  // 3 channels
  Image target;      // rgb_output, 3 channels
  Mask update_mask;  // trimap update mask
  Image z_normals;   // 1 channel, clamp(n_z, 0, 1)
  // Set: `texture` and `meta_texture` are this mesh's vertex colours (paint/vertex_colors.h), fitted
  // by solve_projection_vertices (the "direct" solver only).
  const Mesh* vertex_mesh = nullptr;
};
ProjectionResult project_back(const ProjectBackInputs& in, Image& z_cache, Image& texture, Image& meta_texture,
                              const ProjectionConfig& cfg, ProjectionMask* mask_out = nullptr);

// The "adam" solver of project_back. It needs libtorch, which the paint layer must not link
// (the torch-free `texture` binary projects with paint), so it lives in nn (nn/adam/), whose
// install_adam_projection() sets it here. Without it, project_back with solver "adam" fails;
// `texture project` asks adam_projection_available() first and runs in texture-nn instead.
using AdamProjectionSolver = ProjectionResult (*)(const ProjectionProblem& p, Image& texture, Image& meta_texture,
                                                  const ProjectionConfig& cfg);
void set_adam_projection_solver(AdamProjectionSolver solver);
bool adam_projection_available();

}  // namespace texture
