#include "paint/projection.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.h"
#include "core/stopwatch.h"
#include "image/ops.h"
#include "paint/texel_taps.h"
#include "paint/vertex_colors.h"
#include "render/parallel.h"

namespace texture {
namespace {

bool same_size(const Image& img, int w, int h) { return img.width == w && img.height == h; }

void require_image(const Image& img, int w, int h, int min_channels, const char* what) {
  if (!same_size(img, w, h) || img.channels < min_channels ||
      img.data.size() != static_cast<std::size_t>(img.width) * img.height * img.channels)
    fail(std::string("projection: ") + what + " must be " + std::to_string(w) + "x" + std::to_string(h) + " with " +
         std::to_string(min_channels) + "+ channels, got " + std::to_string(img.width) + "x" +
         std::to_string(img.height) + "x" + std::to_string(img.channels));
}

// The normal equations of one weighted least-squares fit over the texels a view touches.
// Texel k couples only with its 3x3 neighbourhood (a pixel's four taps form a 2x2 block), so
// A is stored as a 9-point stencil over the touched ("active") texels.
struct StencilSystem {
  int channels = 0;
  std::vector<std::int32_t> texel;              // active -> texel index
  std::vector<std::array<double, 9>> a;         // coefficient to neighbour (dy + 1) * 3 + dx + 1
  std::vector<std::array<std::int32_t, 9>> nb;  // active index of that neighbour, -1 if none
  std::vector<double> rhs;                      // active * channels: sum w b_k t
  std::vector<double> tap_weight;               // active: sum w b_k (the splat's denominator)
  std::array<double, 4> target_energy{};        // per channel: sum w t^2 (the loss at x = 0)
  std::size_t pixels = 0;                       // pixels with w > 0 (the loss is a mean over them)
  std::size_t size() const { return texel.size(); }
};

// `weight(i)` > 0 selects pixel i; `target(i, c)` is its value in channel c.
template <typename Weight, typename Target>
StencilSystem build_system(const RasterFrame& frame, int tex_w, int tex_h, int channels, Weight weight, Target target) {
  StencilSystem s;
  s.channels = channels;
  const std::size_t texels = static_cast<std::size_t>(tex_w) * tex_h;
  std::vector<std::int32_t> active(texels, -1);
  std::vector<TexelTaps> taps;
  std::vector<std::size_t> pixel;
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    const double w = weight(i);
    if (!(w > 0) || !frame.mask[i]) continue;
    const TexelTaps t = texel_taps(frame.uv[2 * i], frame.uv[2 * i + 1], tex_w, tex_h);
    taps.push_back(t);
    pixel.push_back(i);
    for (int k = 0; k < 4; ++k)
      if (t.index[k] >= 0 && t.weight[k] != 0.f && active[t.index[k]] < 0) {
        active[t.index[k]] = static_cast<std::int32_t>(s.texel.size());
        s.texel.push_back(t.index[k]);
      }
  }
  const std::size_t n = s.texel.size();
  s.pixels = taps.size();
  s.a.assign(n, {});
  s.rhs.assign(n * channels, 0.0);
  s.tap_weight.assign(n, 0.0);
  s.nb.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const int x = s.texel[j] % tex_w, y = s.texel[j] / tex_w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        s.nb[j][(dy + 1) * 3 + dx + 1] =
            (xx >= 0 && xx < tex_w && yy >= 0 && yy < tex_h) ? active[static_cast<std::size_t>(yy) * tex_w + xx] : -1;
      }
  }
  for (std::size_t q = 0; q < taps.size(); ++q) {
    const TexelTaps& t = taps[q];
    const double w = weight(pixel[q]);
    for (int c = 0; c < channels; ++c) {
      const double v = target(pixel[q], c);
      s.target_energy[c] += w * v * v;
    }
    for (int k = 0; k < 4; ++k) {
      if (t.index[k] < 0 || t.weight[k] == 0.f) continue;
      const std::int32_t row = active[t.index[k]];
      const double wb = w * t.weight[k];
      s.tap_weight[row] += wb;
      for (int c = 0; c < channels; ++c)
        s.rhs[static_cast<std::size_t>(row) * channels + c] += wb * target(pixel[q], c);
      const int xk = t.index[k] % tex_w, yk = t.index[k] / tex_w;
      for (int l = 0; l < 4; ++l) {
        if (t.index[l] < 0 || t.weight[l] == 0.f) continue;
        const int dx = t.index[l] % tex_w - xk, dy = t.index[l] / tex_w - yk;
        s.a[row][(dy + 1) * 3 + dx + 1] += wb * t.weight[l];
      }
    }
  }
  return s;
}

// y = A x row by row. Rows are independent: split them into chunks for the cores (the matrix
// pass is the solver's main cost). `row(j, acc)` adds row j's products to acc[channel].
template <typename Row>
void multiply_rows(std::size_t n, int c, std::vector<double>& y, Row row) {
  const int chunks = n < 4096 ? 1 : 16;
  render_detail::parallel_for(chunks, 0, [&](int chunk) {
    const std::size_t lo = n * chunk / chunks, hi = n * (chunk + 1) / chunks;
    for (std::size_t j = lo; j < hi; ++j) {
      double acc[4] = {0, 0, 0, 0};
      row(j, acc);
      for (int ch = 0; ch < c; ++ch) y[j * c + ch] = acc[ch];
    }
  });
}

void stencil_multiply(const StencilSystem& s, const std::vector<double>& x, std::vector<double>& y) {
  const int c = s.channels;
  multiply_rows(s.size(), c, y, [&](std::size_t j, double* acc) {
    for (int d = 0; d < 9; ++d) {
      const std::int32_t k = s.nb[j][d];
      if (k < 0) continue;
      const double a = s.a[j][d];
      for (int ch = 0; ch < c; ++ch) acc[ch] += a * x[static_cast<std::size_t>(k) * c + ch];
    }
  });
}

// The same normal equations with the mesh's vertices as unknowns (`--colors vertex`): a pixel
// is b0 c0 + b1 c1 + b2 c2 of its face's corners, so each face the view shows adds a 3x3 block
// sum w b_k b_l. The blocks are kept per face and multiplied per vertex by gathering the faces
// around it (rows independent, so the cores split them as in the atlas's stencil pass).
struct VertexSystem {
  int channels = 0;
  std::vector<std::int32_t> texel;                     // active -> vertex index (its texel in the colour image)
  std::vector<std::array<std::int32_t, 3>> face_rows;  // active face -> active index of its corners
  std::vector<std::array<double, 9>> block;            // active face -> sum w b_k b_l, row-major
  std::vector<std::size_t> incidence_start;            // active vertex -> first of its (face * 3 + corner)
  std::vector<std::int32_t> incidence;
  std::vector<double> diag;
  std::vector<double> rhs;
  std::vector<double> tap_weight;
  std::array<double, 4> target_energy{};
  std::size_t pixels = 0;
  std::size_t size() const { return texel.size(); }
};

double diagonal(const VertexSystem& s, std::size_t j) { return s.diag[j]; }

template <typename Weight, typename Target>
VertexSystem build_vertex_system(const RasterFrame& frame, const Mesh& mesh, int channels, Weight weight,
                                 Target target) {
  VertexSystem s;
  s.channels = channels;
  std::vector<std::int32_t> active(mesh.positions.size(), -1);
  std::vector<std::int32_t> face_active(mesh.faces.size(), -1);
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    const double w = weight(i);
    const std::int32_t f = frame.face_id[i];
    if (!(w > 0) || !frame.mask[i] || f < 0) continue;
    ++s.pixels;
    if (face_active[f] < 0) {
      face_active[f] = static_cast<std::int32_t>(s.face_rows.size());
      std::array<std::int32_t, 3> rows{};
      for (int k = 0; k < 3; ++k) {
        const std::int32_t v = mesh.faces[f][k];
        if (active[v] < 0) {
          active[v] = static_cast<std::int32_t>(s.texel.size());
          s.texel.push_back(v);
        }
        rows[k] = active[v];
      }
      s.face_rows.push_back(rows);
    }
  }
  const std::size_t n = s.size();
  s.block.assign(s.face_rows.size(), {});
  s.rhs.assign(n * channels, 0.0);
  s.tap_weight.assign(n, 0.0);
  for (std::size_t i = 0; i < frame.pixels(); ++i) {
    const double w = weight(i);
    const std::int32_t f = frame.face_id[i];
    if (!(w > 0) || !frame.mask[i] || f < 0) continue;
    const std::int32_t af = face_active[f];
    const float* b = &frame.barycentric[3 * i];
    for (int c = 0; c < channels; ++c) {
      const double v = target(i, c);
      s.target_energy[c] += w * v * v;
    }
    for (int k = 0; k < 3; ++k) {
      const std::int32_t row = s.face_rows[af][k];
      const double wb = w * b[k];
      s.tap_weight[row] += wb;
      for (int c = 0; c < channels; ++c) s.rhs[static_cast<std::size_t>(row) * channels + c] += wb * target(i, c);
      for (int l = 0; l < 3; ++l) s.block[af][k * 3 + l] += wb * b[l];
    }
  }
  s.incidence_start.assign(n + 1, 0);
  for (const auto& rows : s.face_rows)
    for (const std::int32_t r : rows) ++s.incidence_start[static_cast<std::size_t>(r) + 1];
  for (std::size_t j = 0; j < n; ++j) s.incidence_start[j + 1] += s.incidence_start[j];
  s.incidence.resize(s.incidence_start[n]);
  std::vector<std::size_t> cursor(s.incidence_start.begin(), s.incidence_start.end() - 1);
  s.diag.assign(n, 0.0);
  for (std::size_t af = 0; af < s.face_rows.size(); ++af)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t r = s.face_rows[af][k];
      s.incidence[cursor[r]++] = static_cast<std::int32_t>(af * 3 + k);
      s.diag[r] += s.block[af][k * 3 + k];
    }
  return s;
}

void stencil_multiply(const VertexSystem& s, const std::vector<double>& x, std::vector<double>& y) {
  const int c = s.channels;
  multiply_rows(s.size(), c, y, [&](std::size_t j, double* acc) {
    for (std::size_t e = s.incidence_start[j]; e < s.incidence_start[j + 1]; ++e) {
      const std::size_t af = static_cast<std::size_t>(s.incidence[e]) / 3;
      const int k = s.incidence[e] % 3;
      for (int l = 0; l < 3; ++l) {
        const double a = s.block[af][k * 3 + l];
        const std::size_t col = static_cast<std::size_t>(s.face_rows[af][l]);
        for (int ch = 0; ch < c; ++ch) acc[ch] += a * x[col * c + ch];
      }
    }
  });
}

// The preconditioner: the inverse diagonal, with the diagonal floored at
// `options.diagonal_floor` x its median. Why the floor: at ~1 pixel per texel many systems
// are (nearly) singular -- a texel reached only by the far tail of one pixel's bilinear
// footprint has a diagonal of 1e-10 -- and preconditioned CG moves each texel in inverse
// proportion to its diagonal: plain Jacobi sends such texels to +-1e4 at the first step
// (the loss does not see them; every other view does). With the floor they move no faster
// than a moderately seen texel, so the undetermined directions stay near the start.
double diagonal(const StencilSystem& s, std::size_t j) { return s.a[j][4]; }

template <typename System>
std::vector<double> floored_inverse_diagonal(const System& s, double floor_fraction) {
  const std::size_t n = s.size();
  std::vector<double> d(n);
  for (std::size_t j = 0; j < n; ++j) d[j] = diagonal(s, j);
  double floor = 0;
  if (floor_fraction > 0 && n > 0) {
    std::vector<double> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    floor = floor_fraction * sorted[n / 2];
  }
  for (double& v : d) v = 1.0 / std::max(v, floor);
  return d;
}

// Preconditioned conjugate gradients, one independent run per channel (they share the
// matrix, so one stencil pass serves all). `x` holds the start on entry. Each channel stops
// at the first of: the normal-equation residual below relative_tolerance; the loss (tracked
// exactly from the CG scalars) below absolute_loss; the last stall_window steps lowering the
// loss by less than stall_tolerance of its current value; max_iterations.
template <typename System>
int solve_cg(const System& s, std::vector<double>& x, const DirectSolverOptions& opt) {
  const int c = s.channels;
  const std::size_t n = s.size();
  if (n == 0) return 0;
  std::vector<double> r(n * c), z(n * c), p(n * c), q(n * c);
  const std::vector<double> inv_diag = floored_inverse_diagonal(s, opt.diagonal_floor);
  stencil_multiply(s, x, q);
  std::array<double, 4> rz{}, rhs_norm{}, res{}, loss{};
  std::array<bool, 4> done{};
  std::array<std::vector<double>, 4> history;  // loss (sum w (Bx - t)^2) after each step
  for (std::size_t i = 0; i < n * c; ++i) {
    r[i] = s.rhs[i] - q[i];
    z[i] = r[i] * inv_diag[i / c];
    p[i] = z[i];
  }
  // sum w (Bx - t)^2 = x'Ax - 2 b'x + sum w t^2.
  for (int ch = 0; ch < c; ++ch) loss[ch] = s.target_energy[ch];
  for (std::size_t i = 0; i < n * c; ++i) {
    rz[i % c] += r[i] * z[i];
    rhs_norm[i % c] += s.rhs[i] * s.rhs[i];
    res[i % c] += r[i] * r[i];
    loss[i % c] += x[i] * q[i] - 2 * s.rhs[i] * x[i];
  }
  const double loss_floor = opt.absolute_loss * static_cast<double>(s.pixels);
  for (int ch = 0; ch < c; ++ch) {
    done[ch] = !(res[ch] > opt.relative_tolerance * opt.relative_tolerance * rhs_norm[ch]) || loss[ch] <= loss_floor;
    history[ch].push_back(loss[ch]);
  }
  const std::size_t window = static_cast<std::size_t>(std::max(1, opt.stall_window));
  int it = 0;
  for (; it < opt.max_iterations; ++it) {
    bool all_done = true;
    for (int ch = 0; ch < c; ++ch) all_done = all_done && done[ch];
    if (all_done) break;
    stencil_multiply(s, p, q);
    std::array<double, 4> pq{}, alpha{}, rz_new{}, beta{};
    for (std::size_t i = 0; i < n * c; ++i) pq[i % c] += p[i] * q[i];
    for (int ch = 0; ch < c; ++ch) {
      // A is positive semi-definite; a non-positive curvature means the remaining residual is
      // rounding noise in a direction the view does not constrain.
      if (!done[ch] && !(pq[ch] > 0)) done[ch] = true;
      alpha[ch] = done[ch] ? 0.0 : rz[ch] / pq[ch];
      // A (preconditioned) CG step lowers x'Ax - 2b'x by exactly alpha * r'z.
      if (!done[ch]) loss[ch] -= alpha[ch] * rz[ch];
    }
    res.fill(0);
    for (std::size_t i = 0; i < n * c; ++i) {
      const int ch = static_cast<int>(i % c);
      if (done[ch]) continue;
      x[i] += alpha[ch] * p[i];
      r[i] -= alpha[ch] * q[i];
      z[i] = r[i] * inv_diag[i / c];
      rz_new[ch] += r[i] * z[i];
      res[ch] += r[i] * r[i];
    }
    for (int ch = 0; ch < c; ++ch) {
      if (done[ch]) continue;
      beta[ch] = rz_new[ch] / rz[ch];
      rz[ch] = rz_new[ch];
      history[ch].push_back(loss[ch]);
      const std::size_t k = history[ch].size();
      // Stalled: what is left is the slow tail of directions the view barely constrains
      // (fitting per-face discontinuities with oscillating texels), which no longer moves
      // the loss but drives texels out of range.
      const bool stalled = k > window && history[ch][k - 1 - window] - loss[ch] < opt.stall_tolerance * loss[ch];
      if (!(res[ch] > opt.relative_tolerance * opt.relative_tolerance * rhs_norm[ch]) || loss[ch] <= loss_floor ||
          stalled)
        done[ch] = true;
    }
    for (std::size_t i = 0; i < n * c; ++i) {
      const int ch = static_cast<int>(i % c);
      if (!done[ch]) p[i] = z[i] + beta[ch] * p[i];
    }
  }
  return it;
}

// Fits `channels` channels of `texture` (starting at channel 0) to the system's targets.
// Texels no view has seen yet (`seen` false) start from the splat average of the pixels that
// touch them (sum w b t / sum w b), the others from their current value: CG only moves the
// start within the directions the view constrains, so every undetermined direction keeps
// the start's value -- a local average of the painted view rather than the sentinel colour.
template <typename System, typename Seen>
int fit_channels(const System& s, Image& texture, int channels, const DirectSolverOptions& opt, Seen seen) {
  std::vector<double> x(s.size() * channels);
  for (std::size_t j = 0; j < s.size(); ++j) {
    const bool splat = opt.splat_start && !seen(s.texel[j]) && s.tap_weight[j] > 0;
    for (int c = 0; c < channels; ++c)
      x[j * channels + c] = splat ? s.rhs[j * channels + c] / s.tap_weight[j]
                                  : texture.data[static_cast<std::size_t>(s.texel[j]) * texture.channels + c];
  }
  const int it = solve_cg(s, x, opt);
  for (std::size_t j = 0; j < s.size(); ++j)
    for (int c = 0; c < channels; ++c)
      texture.data[static_cast<std::size_t>(s.texel[j]) * texture.channels + c] =
          static_cast<float>(x[j * channels + c]);
  return it;
}

}  // namespace

ProjectionMask projection_mask(const Mask& object_mask, const Mask& update_mask, const Image& z_normals,
                               const Image& z_cache, const ProjectionConfig& cfg) {
  const int w = object_mask.width, h = object_mask.height;
  if (update_mask.width != w || update_mask.height != h) fail("projection: the update mask does not match the view");
  require_image(z_normals, w, h, 1, "the z-normal image");
  require_image(z_cache, w, h, 1, "the z cache");
  ProjectionMask m;
  m.object_eroded = erode(object_mask, cfg.mask_erosion);
  m.render_update_mask = m.object_eroded;
  for (std::size_t i = 0; i < update_mask.size(); ++i)
    if (!update_mask.data[i]) m.render_update_mask.data[i] = 0;
  m.dilated = dilate(m.render_update_mask, cfg.mask_dilation);
  m.blurred = gaussian_blur(mask_to_image(m.dilated), cfg.blur_kernel, cfg.blur_sigma);
  m.weights = m.blurred;
  for (std::size_t i = 0; i < m.weights.data.size(); ++i) {
    float& v = m.weights.data[i];
    if (!m.object_eroded.data[i]) v = 0.f;  // do not leave the object
    if (cfg.strict_projection) {
      if (v < cfg.strict_mask_threshold) v = 0.f;
      // A pixel an earlier view saw clearly better is not overwritten from this view.
      if (z_normals.data[i * z_normals.channels] + cfg.strict_z_tolerance < z_cache.data[i * z_cache.channels]) v = 0.f;
    }
  }
  return m;
}

void update_z_cache(Image& z_cache, const Image& z_normals) {
  require_image(z_normals, z_cache.width, z_cache.height, 1, "the z-normal image");
  for (std::size_t i = 0; i < static_cast<std::size_t>(z_cache.width) * z_cache.height; ++i) {
    float& c = z_cache.data[i * z_cache.channels];
    c = std::max(c, z_normals.data[i * z_normals.channels]);
  }
}

namespace {

// What both fits read of the view: the per-pixel images at the frame's size.
void require_view_images(const ProjectionProblem& p) {
  const RasterFrame& f = *p.frame;
  require_image(p.background, f.width, f.height, 3, "the background");
  require_image(p.target, f.width, f.height, 3, "the painted view");
  require_image(p.weights, f.width, f.height, 1, "the weights");
  require_image(p.z_cache, f.width, f.height, 1, "the z cache");
}

void require_finite_target(const ProjectionProblem& p) {
  for (float v : p.target.data)
    if (!std::isfinite(v)) fail("projection: the painted view holds a non-finite value");
}

}  // namespace

void validate_problem(const ProjectionProblem& p, const Image& texture, const Image& meta_texture) {
  if (!p.frame) fail("projection: no raster frame");
  const RasterFrame& f = *p.frame;
  if (f.uv.size() != 2 * f.pixels() || f.mask.size() != f.pixels())
    fail("projection: the raster frame has no UVs (the mesh needs a UV atlas)");
  require_view_images(p);
  if (texture.channels != 3 || texture.width < 2 || texture.height < 2)
    fail("projection: the texture must be RGB, at least 2x2");
  if (meta_texture.channels < 1 || meta_texture.width != texture.width || meta_texture.height != texture.height)
    fail("projection: the meta texture must have the texture's size");
  require_finite_target(p);
}

namespace {

// The reference's loss from the two renders of a validated problem.
ProjectionLoss loss_from_renders(const ProjectionProblem& p, const Image& rgb, const Image& meta) {
  const RasterFrame& f = *p.frame;
  double rgb_sum = 0, meta_sum = 0, plain_sum = 0;
  std::size_t rgb_n = 0, meta_n = 0;
  for (std::size_t i = 0; i < f.pixels(); ++i) {
    const double w = p.weights.data[i * p.weights.channels];
    if (w > 0) {
      for (int c = 0; c < 3; ++c) {
        const double d = static_cast<double>(rgb.data[3 * i + c]) - p.target.data[3 * i + c];
        rgb_sum += d * d * w;
        plain_sum += d * d;
      }
      rgb_n += 3;
    }
    if (f.mask[i]) {
      const double d = static_cast<double>(meta.data[i * meta.channels]) - p.z_cache.data[i * p.z_cache.channels];
      meta_sum += d * d;
      ++meta_n;
    }
  }
  ProjectionLoss loss;
  loss.rgb = rgb_n ? rgb_sum / rgb_n : std::numeric_limits<double>::quiet_NaN();
  loss.meta = meta_n ? meta_sum / meta_n : std::numeric_limits<double>::quiet_NaN();
  if (rgb_n) loss.fit_psnr_db = 10 * std::log10(1.0 / std::max(plain_sum / rgb_n, 1e-20));
  return loss;
}

}  // namespace

ProjectionLoss projection_loss(const ProjectionProblem& p, const Image& texture, const Image& meta_texture) {
  validate_problem(p, texture, meta_texture);
  const RasterFrame& f = *p.frame;
  return loss_from_renders(p, render_from_frame(f, texture, &p.background, true),
                           render_from_frame(f, meta_texture, nullptr, false));
}

namespace {

// The direct fit of a validated problem, whatever the unknowns: `build(channels, weight, target)`
// makes the normal equations (atlas texels or vertices), `render(values, background, clamp)` the
// frame's render of them. Colour first (weights m_s, target the view), then the meta channel 0
// (weight 1 on the object, target the z cache).
template <typename Build, typename Render>
ProjectionResult fit_view(const ProjectionProblem& p, Image& colors, Image& meta, const DirectSolverOptions& options,
                          Build build, Render render) {
  const auto t0 = SteadyClock::now();
  const RasterFrame& f = *p.frame;
  // "Seen" = some earlier view fitted the unknown's z (meta channel 0 > 0); read before the
  // meta fit below changes it.
  const auto seen = [&](std::int32_t unknown) {
    return meta.data[static_cast<std::size_t>(unknown) * meta.channels] > 0.f;
  };
  ProjectionResult r;
  auto t = SteadyClock::now();
  const auto rgb = build(
      3, [&](std::size_t i) { return double(p.weights.data[i * p.weights.channels]); },
      [&](std::size_t i, int c) { return double(p.target.data[3 * i + c]); });
  r.system_seconds += seconds_since(t);
  t = SteadyClock::now();
  r.iterations_rgb = fit_channels(rgb, colors, 3, options, seen);
  r.cg_seconds += seconds_since(t);
  t = SteadyClock::now();
  const auto z = build(
      1, [&](std::size_t i) { return f.mask[i] ? 1.0 : 0.0; },
      [&](std::size_t i, int) { return double(p.z_cache.data[i * p.z_cache.channels]); });
  r.system_seconds += seconds_since(t);
  t = SteadyClock::now();
  r.iterations_meta = fit_channels(z, meta, 1, options, seen);
  r.cg_seconds += seconds_since(t);
  r.rgb_render = render(colors, &p.background, true);
  r.meta_render = render(meta, nullptr, false);
  r.iterations = std::max(r.iterations_rgb, r.iterations_meta);
  r.loss = loss_from_renders(p, r.rgb_render, r.meta_render);  // the renders just made
  r.seconds = seconds_since(t0);
  return r;
}

}  // namespace

ProjectionResult solve_projection_direct(const ProjectionProblem& p, Image& texture, Image& meta_texture,
                                         const DirectSolverOptions& options) {
  validate_problem(p, texture, meta_texture);
  const RasterFrame& f = *p.frame;
  return fit_view(
      p, texture, meta_texture, options,
      [&](int channels, auto weight, auto target) {
        return build_system(f, texture.width, texture.height, channels, weight, target);
      },
      [&](const Image& values, const Image* background, bool clamp) {
        return render_from_frame(f, values, background, clamp);
      });
}

ProjectionResult solve_projection_vertices(const ProjectionProblem& p, const Mesh& mesh, Image& colors,
                                           Image& meta_colors, const DirectSolverOptions& options) {
  if (!p.frame) fail("projection: no raster frame");
  const RasterFrame& f = *p.frame;
  if (f.face_id.size() != f.pixels() || f.barycentric.size() != 3 * f.pixels() || f.mask.size() != f.pixels())
    fail("projection: the raster frame has no face ids and barycentric weights");
  require_view_images(p);
  require_vertex_image(colors, mesh, "projection: the vertex colours");
  if (colors.channels != 3) fail("projection: the vertex colours must be RGB");
  if (meta_colors.channels < 1 || meta_colors.width != colors.width || meta_colors.height != colors.height)
    fail("projection: the vertex meta colours must have the colours' layout");
  require_finite_target(p);
  return fit_view(
      p, colors, meta_colors, options,
      [&](int channels, auto weight, auto target) { return build_vertex_system(f, mesh, channels, weight, target); },
      [&](const Image& values, const Image* background, bool clamp) {
        return render_vertex_colors(f, mesh, values, background, clamp);
      });
}

namespace {
std::atomic<AdamProjectionSolver> adam_solver{nullptr};
}  // namespace

void set_adam_projection_solver(AdamProjectionSolver solver) { adam_solver = solver; }
bool adam_projection_available() { return adam_solver.load() != nullptr; }

ProjectionResult project_back(const ProjectBackInputs& in, Image& z_cache, Image& texture, Image& meta_texture,
                              const ProjectionConfig& cfg, ProjectionMask* mask_out) {
  if (!in.frame) fail("projection: no raster frame");
  const RasterFrame& f = *in.frame;
  Mask object(f.width, f.height);
  if (f.mask.size() != f.pixels()) fail("projection: the raster frame has no mask");
  for (std::size_t i = 0; i < f.pixels(); ++i) object.data[i] = f.mask[i] != 0;
  ProjectionMask m = projection_mask(object, in.update_mask, in.z_normals, z_cache, cfg);
  update_z_cache(z_cache, in.z_normals);
  ProjectionProblem p;
  p.frame = in.frame;
  p.background = in.background;
  p.target = in.target;
  p.weights = mask_out ? m.weights : std::move(m.weights);  // 6 MB: not copied when unused
  p.z_cache = z_cache;
  ProjectionResult r;
  if (in.vertex_mesh) {
    if (cfg.solver != "direct")
      fail("config: projection.solver '" + cfg.solver + "' fits an atlas; vertex colours use 'direct'");
    r = solve_projection_vertices(p, *in.vertex_mesh, texture, meta_texture);
  } else if (cfg.solver == "direct") {
    r = solve_projection_direct(p, texture, meta_texture);
  } else if (cfg.solver == "adam") {
    const AdamProjectionSolver adam = adam_solver.load();
    if (!adam) fail("projection.solver 'adam' needs libtorch: run this command with texture-nn");
    r = adam(p, texture, meta_texture, cfg);
  } else {
    fail("config: projection.solver must be 'direct' or 'adam', got '" + cfg.solver + "'");
  }
  if (mask_out) *mask_out = std::move(m);
  return r;
}

}  // namespace texture
