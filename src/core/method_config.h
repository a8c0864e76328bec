// Every number of the method (docs/METHOD.md), in one place, with the paper's
// / reference code's names. Defaults are the reference defaults unless a field says otherwise;
// deliberate departures keep the reference behaviour selectable through the same key
// (see docs/REFERENCE_PARITY.md). Serialised to/from JSON for `--config` and for the
// effective config saved into a run directory.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace texture {

// Section 2: normalisation of the input mesh.
struct GeometryConfig {
  float normalize_scale = 0.6f;     // after dividing by the largest vertex norm
  float normalize_y_shift = 0.25f;  // the camera looks at (0, 0.25, 0)
};

struct ViewSpec {
  float azimuth_deg = 0.f;
  float polar_deg = 60.f;  // polar angle from +Y
  float radius = 1.5f;
};

// Section 3: cameras and the painting schedule.
struct CameraConfig {
  float fov_deg = 60.f;
  std::array<float, 3> look_at{0.f, 0.25f, 0.f};
  int render_size = 1200;  // render.train_grid_size
  std::vector<ViewSpec> views = {
      {0, 60, 1.5f},   {45, 60, 1.5f},  {315, 60, 1.5f}, {90, 60, 1.5f},  {270, 60, 1.5f},
      {135, 60, 1.5f}, {225, 60, 1.5f}, {180, 60, 1.5f}, {180, 30, 1.5f}, {180, 150, 1.5f}};
  // Direction words: front |azimuth| < front_half_deg, overhead polar <= overhead_deg, bottom
  // polar >= 180 - overhead_deg. "fixed" = symmetric back [180-front_half, 180+front_half);
  // "reference" = get_view_direction as the reference code runs it (its front test is never
  // true, so azimuths outside [0, 360) fall through to "front"; see docs/RENDERING.md).
  float front_half_deg = 35.f;
  float overhead_deg = 40.f;
  std::string direction_rule = "fixed";
};

// Section 2 / 4.2: texture atlas and the trimap.
struct TrimapConfig {
  std::array<float, 3> default_color{0.8f, 0.1f, 0.8f};  // sentinel of unpainted texels
  float sentinel_l1 = 0.1f;      // exact_generate = L1(render, default_color) < this
  int generate_dilation = 19;    // generate = dilate(exact_generate)
  float z_update_thr = 0.2f;     // refine = z > z_cache + thr
  int refine_opening = 5;        // erode then dilate
  int object_erosion = 7;        // update restricted to erode(object) OR generate
  // Section 6: scribble editing.
  int edit_dilation = 31;
  float edit_min_z = 0.4f;
  float edit_change_l1 = 0.1f;   // texels that differ more than this (L1) are "edited"
  // Scribble editing skips a view whose update region has fewer pixels than min_update_pixels
  // (this project: small edits such as eyes or logos must not vanish) or is a smaller part of
  // the image than min_update_ratio (the reference's rule: 0.01; 0 = off).
  int min_update_pixels = 16;
  float min_update_ratio = 0.f;
  // Scribble editing: an edited texel that no view has refined yet is refined in the first
  // view that sees it at z >= edit_min_z, even when its z cache (raised by an earlier view that
  // saw it too obliquely) blocks the reference's z > z_cache + z_update_thr (false = the
  // reference's rule alone). Meta channel 2 holds "edited, not yet refined".
  bool edit_refine_pending = true;
};

// Section 4.3: crop and conditioning.
struct CropConfig {
  float crop_scale = 1.1f;  // square box side = scale * max(h, w)
  int image_size = 512;     // crop resized for the VAE
};

// Section 4.4: diffusion.
struct GuideConfig {
  float guidance_scale = 7.5f;
  int num_inference_steps = 50;  // PNDM skip_prk: 51 iterations
  std::string scheduler = "pndm";  // pndm | ddim | dpmsolver++
  float strength = 1.0f;
  bool use_inpainting = true;
  int inpaint_first_iter = 11;   // reference: 10 < i < 20
  int inpaint_last_iter = 19;
  float checkerboard_fraction = 0.5f;  // checkerboard while i < int(iters * fraction)
  int checkerboard_cells = 32;         // 32x32 board upsampled to image_size
  long long seed = 0;
  std::string prompt;
  std::string negative_prompt;
  std::string mode = "full";  // naive | keep | inpaint | full (ablation A-D)
  std::string dtype = "auto";  // auto | fp32 | bf16 | fp16
};

// Section 4.5: projection back to the atlas.
struct ProjectionConfig {
  std::string solver = "direct";  // direct (this project) | adam (reference)
  // What the views are projected onto (s4.5: "back to the mesh vertices or atlas"): atlas (the
  // reference's) | vertex (per-vertex colours, no UVs needed; `--colors vertex`)
  std::string target = "atlas";
  int adam_steps = 200;
  float lr = 1e-2f;
  float beta1 = 0.9f;
  float beta2 = 0.99f;
  float eps = 1e-15f;
  int mask_erosion = 5;
  int mask_dilation = 25;
  int blur_kernel = 21;
  float blur_sigma = 16.f;
  bool strict_projection = true;
  float strict_mask_threshold = 0.5f;
  float strict_z_tolerance = 0.2f;  // drop pixels where z + tol < z_cache
};

// Section 2 / 4.6: the atlas itself.
struct AtlasConfig {
  int texture_size = 1024;
  int gutter = 4;             // texels between charts (unwrap) and padding width (export)
  std::string fill = "mean";  // never-painted texels: mean painted colour
};

// Section 5: texture transfer. Mesh augmentations of the source mesh (geometry/augment.h).
struct TransferConfig {
  int spectral_eigenpairs = 21;         // smallest of L phi = lambda M phi; the constant one is dropped
  int spectral_low_band = 10;           // one of the first 10 kept eigenfunctions, one of the others
  float spectral_displacement = 0.25f;  // radial displacement = this * (s1 phi_i + s2 phi_j)
  float axis_stretch = 1.6f;            // one random axis
  float axis_squash = 0.7f;             // another random axis
  float augment_probability = 0.5f;     // each augmentation, independently, per rendered image
  // The training data set (transfer/dataset.h): random views of the (augmented) source mesh.
  int dataset_images_per_direction = 256;  // per direction word, 6 directions
  float dataset_radius_min = 1.0f;         // camera distance from the origin, uniform in [min, max]
  float dataset_radius_max = 1.5f;
  float dataset_upper_fraction = 0.7f;     // upper hemisphere (polar < 90) with this probability
  int dataset_image_size = 512;            // the square training image (the crop, resized)
  int dataset_render_size = 640;           // side of the render the crop is taken from
  // Training (DreamBooth of the depth UNet + the new token rows; nn/training/trainer.h).
  float learning_rate = 5e-6f;          // AdamW, UNet and token rows alike
  float weight_decay = 1e-2f;           // AdamW's decoupled weight decay
  float max_grad_norm = 1.0f;           // gradient clipping over all trained parameters
  // The optimizer's state: "adamw" (the reference's torch AdamW, float32 moments, 8 bytes per
  // parameter), "adamw8bit" (the same update with 8-bit block-wise moments, Dettmers et al.
  // 2022: 2 bytes per parameter; CPU only) or "auto" (adamw8bit on the CPU, adamw on CUDA).
  std::string optimizer = "auto";
  int train_batch_size = 1;             // the paper's batch; the trainer runs batch 1
  int max_train_steps = 10000;          // the reference's training length
  std::string texture_token = "<S_texture>";  // the concept token S; view tokens are <front> ...
  std::string init_word = "texture";    // the word S_texture starts from (--init-word)
  // The data set from photos (transfer/photo_dataset.h, METHOD.md s5 "From images"): the object
  // cut out, the paper's scale / crop augmentations, pasted on a random solid colour.
  float photo_saliency_threshold = 0.5f;   // saliency > this is the object (its largest component)
  float photo_mask_min_coverage = 0.001f;  // a mask below this fraction of the frame is empty: skipped
  float photo_mask_max_coverage = 0.98f;   // above it the mask is the whole frame: skipped
  float photo_scale_min = 0.5f;            // scale: object size relative to the painting's crop
  float photo_scale_max = 1.0f;            //   framing (crop.crop_scale), uniform in [min, max]
  float photo_crop_probability = 0.5f;     // crop: with this probability a random square part of
  float photo_crop_min = 0.6f;             //   side in [photo_crop_min, 1] of the frame is zoomed in
};

// Coverage of the surface by the views (render/coverage.h) and the automatic extra views
// (render/view_planner.h; issue 18, not in the paper: Text2Tex-style view selection).
struct CoverageConfig {
  std::string views = "fixed";   // fixed: camera.views only | auto: then extra views until covered
  int max_extra_views = 6;       // auto: at most this many views after the schedule
  float unseen_target = 0.005f;  // auto stops when the unseen area fraction is below this ...
  float grazing_target = 0.03f;  // ... and the grazing one below this
  float grazing_cos = 0.5f;      // best view's cos(face normal, view axis) below this = grazing
  float grazing_weight = 0.4f;   // score of curing grazing area relative to seeing unseen area
  float face_on_cos = 0.866f;    // tie-break: a view sees not-yet-well-seen area nearly face-on ...
  float face_on_weight = 0.1f;   // ... scored this much more (prefers the best of equal views)
  float min_view_gain = 0.0005f;  // auto stops when no candidate gains this much (scored area)
  int samples = 100000;          // surface samples (at least one per face), area-weighted
  int candidate_directions = 64;   // Fibonacci directions over the sphere, at each schedule radius
  std::vector<float> candidate_distances = {1.f};  // ... times each of these (see docs/PAINTING.md)
  int refine_rings = 3;            // compass search around the chosen candidate: rings of 6 (0 = off) ...
  float refine_min_improvement = 0.2f;  // ... moving when a probe sees this much more unseen area
  int selection_render_size = 128;  // render size of the candidate views' visibility
  // The enclosed surface (render/enclosure.h, issue 28): what no camera outside the bounding
  // sphere sees. Coverage fractions and auto's targets are of the rest, the visible surface.
  int enclosure_directions = 128;                     // Fibonacci eye directions (0 = off) ...
  std::vector<float> enclosure_distances = {1.1f, 2.5f};  // ... at these multiples of the sphere's radius
  int enclosure_render_size = 256;                    // render size of each outside camera
};

// Speed-ups with the same weights (issue 23, not in the paper; `texture paint --fast`).
// DeepCache (Ma et al., CVPR 2024): a full UNet pass every cache_interval steps, the cached
// steps run only the shallow branch cache_branch (the authors' cache_branch_id: up block
// cache_branch / 3 from the top, layer cache_branch % 3; nn/diffusion/deep_cache.h). vae: "full"
// (the SD VAE) or "tiny" (TAESD, madebyollin/taesd, for every encode and decode).
struct DiffusionConfig {
  int cache_interval = 1;    // 1 = off (the paper's method)
  int cache_branch = 0;      // the authors' default
  std::string vae = "full";  // full | tiny
};

struct MethodConfig {
  GeometryConfig geometry;
  CameraConfig camera;
  TrimapConfig trimap;
  CropConfig crop;
  GuideConfig guide;
  ProjectionConfig projection;
  AtlasConfig atlas;
  TransferConfig transfer;
  CoverageConfig coverage;
  DiffusionConfig diffusion;
};

// `texture paint --fast` (issue 23): DeepCache every 3 steps and DPM-Solver++ with 15 steps
// (DeepCache's and DPM-Solver++'s published operating points: 2.3x at N = 3 for SD 2.1; high
// quality in 15-20 steps; caching is not combined with fewer than ~15 steps). The tiny
// autoencoder is chosen by the caller (only when one is on the machine).
void apply_fast_preset(MethodConfig& c);

void to_json(nlohmann::json& j, const MethodConfig& c);
// Missing keys keep their defaults; unknown keys are an error (a typo must not be ignored).
void from_json(const nlohmann::json& j, MethodConfig& c);

// Loads a config file: JSON, or YAML when the name ends in .yaml / .yml.
MethodConfig load_method_config(const std::string& path);
std::string method_config_to_string(const MethodConfig& c);

}  // namespace texture
