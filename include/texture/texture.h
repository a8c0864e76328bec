// texture.cpp as a library: the one public header.
//
//   #include <texture/texture.h>
//   find_package(texture CONFIG REQUIRED)
//   target_link_libraries(app PRIVATE texture::geometry)   # meshes, atlas, rendering, coverage
//   target_link_libraries(app PRIVATE texture::texture)    # ... and painting (libtorch)
//
// texture::geometry needs no libtorch (its programs do not load it); the painting functions at
// the end are texture::texture's (a program that calls them and links only texture::geometry
// does not link). docs/LIBRARY.md.
//
// C++17; no libtorch or Eigen types. Every function throws std::runtime_error with a one-line
// message naming the file or argument and the problem ("PATH: problem"), as the CLI prints it.
// Coordinates follow the CLI: Y up; a mesh is normalised as `texture paint` normalises it
// (centred, scaled into the unit sphere's method size) before it is rendered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

// What the shared library exports; everything else in it is hidden.
#if defined(_WIN32)
#define TEXTURE_API
#else
#define TEXTURE_API __attribute__((visibility("default")))
#endif

namespace texture::api {

// The library's version, as `texture --version` prints it.
TEXTURE_API std::string version();

// An image of floats in [0, 1], row-major, row 0 at the top, channels interleaved.
struct TEXTURE_API Image {
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;

  float at(int x, int y, int c) const { return pixels[(static_cast<std::size_t>(y) * width + x) * channels + c]; }
  static Image load(const std::string& path);  // PNG or JPEG (EXIF orientation applied)
  void save_png(const std::string& path) const;
};

struct MeshLoadSettings {
  std::string up = "y";               // the file's up axis: "y" or "z" (rotated to Y-up)
  bool load_textures = true;          // the base-colour images the materials name
  bool allow_external_files = false;  // textures outside the mesh's folder
};

struct UnwrapStats {
  int charts = 0;
  double utilization = 0;  // texel centres the charts cover, of all texels
  double seconds = 0;
};

// A triangle mesh with optional UVs, normals and a base-colour texture. Copyable and movable.
class TEXTURE_API Mesh {
 public:
  // OBJ (+MTL), PLY, OFF, STL, glTF, GLB; the file is checked first (docs/ARCHITECTURE.md).
  static Mesh load(const std::string& path, const MeshLoadSettings& settings = {});

  Mesh();
  Mesh(const Mesh& other);
  Mesh(Mesh&& other) noexcept;
  Mesh& operator=(const Mesh& other);
  Mesh& operator=(Mesh&& other) noexcept;
  ~Mesh();

  std::size_t vertex_count() const;
  std::size_t face_count() const;
  bool has_uvs() const;
  bool has_texture() const;
  std::vector<float> positions() const;     // x, y, z per vertex
  std::vector<std::int32_t> faces() const;  // three vertex indices per triangle, counter-clockwise
  std::vector<float> uvs() const;           // u, v per UV corner (v up); empty without UVs
  Image texture() const;                    // the first material's base colour; empty without one

  // A new UV atlas for a `texture_size` square texture (METHOD.md s2), replacing any UVs.
  UnwrapStats unwrap(int texture_size = 1024);
  // OBJ (+ MTL + PNG) or GLB, by the extension; `texture` (3 channels) becomes the base colour,
  // else the mesh's own texture when it has one.
  void save(const std::string& path, const Image* texture = nullptr) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// A camera on the orbit around the normalised mesh, as the CLI's --view AZ,POLAR,R.
struct View {
  float azimuth_deg = 0;
  float polar_deg = 60;  // 0 = from above, 90 = from the side
  float radius = 1.5f;
};
TEXTURE_API std::vector<View> default_views();                       // the method's painting schedule (METHOD.md s3)
TEXTURE_API std::vector<View> parse_views(const std::string& text);  // "AZ,POLAR,R;..." or a file, as --views

enum class RenderOutput {
  color,   // the texture (given, else the mesh's) over `background`
  depth,   // the reference's normalised depth: 0 background, object in [0.5, 1], 1 nearest
  normal,  // z of the camera-space normal, clamped to [0, 1]
  mask,    // 1 object, 0 background
};
struct RenderSettings {
  int size = 512;
  RenderOutput output = RenderOutput::color;
  const Image* texture = nullptr;  // colour: overrides the mesh's texture (needs UVs)
  float background[3] = {1, 1, 1};
};
// One view of the normalised mesh, as `texture render` draws it: 3 channels for colour, else 1.
TEXTURE_API Image render(const Mesh& mesh, const View& view, const RenderSettings& settings = {});

struct Coverage {
  double unseen_fraction = 0;    // of the surface visible from outside, seen by no view
  double grazing_fraction = 0;   // ... seen only at grazing angles
  double enclosed_fraction = 0;  // of the whole surface, seen from no direction outside the mesh
  std::vector<View> views;       // the views measured (with `auto_views`, the extra ones appended)
};
// How much of the surface `views` see, as `texture views` measures it; with `auto_views`, extra
// views are added while the unseen or grazing part is above the method's targets.
TEXTURE_API Coverage coverage(const Mesh& mesh, const std::vector<View>& views, bool auto_views = false);

// ---- Painting: texture::texture only (it links libtorch) ----------------------------------

struct PaintProgress {
  int view = 0, views = 0;  // the view being painted (0-based), of how many
  int step = 0, steps = 0;  // sampling steps done in it (1 .. steps)
};

struct PaintSettings {
  std::string prompt;  // required; each view's direction word is appended (METHOD.md s4.1)
  std::string negative_prompt;
  long long seed = 0;
  std::vector<View> views;  // empty: the method's schedule
  std::string config_file;  // MethodConfig keys (JSON or YAML), as `texture paint --config`
  // Diffusers folders or Hugging Face repo ids, found offline in the cache (docs/MODELS.md).
  std::string depth_model = "stabilityai/stable-diffusion-2-depth";
  std::string inpaint_model = "stabilityai/stable-diffusion-2-inpainting";
  std::string concept_dir;  // a concept from learn() or `texture learn`: its tokens and UNet
  bool quiet = true;        // false: the CLI's progress bar and notes on stderr

  std::function<void(const PaintProgress&)> on_progress;  // every sampling step
  std::function<bool()> should_stop;                      // asked before each view: true stops; the run stays resumable
};

struct PaintResult {
  bool complete = false;
  int views_painted = 0;    // by this call
  std::string run_dir;      // absolute
  std::string texture_png;  // RUN/texture.png, once complete
  std::string mesh_glb;     // RUN/mesh.glb: the mesh in its own frame, with the atlas and texture
};

// Paints the mesh into the new run folder `run_dir`, as `texture paint MESH -o RUN` with these
// settings would, to the same texture bit for bit. RUN/run.json is written before the first view,
// so a stopped run continues with resume_paint() or `texture paint --resume RUN`.
TEXTURE_API PaintResult paint(const std::string& mesh_path, const std::string& run_dir, const PaintSettings& settings);

// Continues a stopped run (of paint() or `texture paint`) from RUN/run.json; of `settings` only
// quiet and the callbacks are used.
TEXTURE_API PaintResult resume_paint(const std::string& run_dir, const PaintSettings& settings = {});

// ---- Editing (METHOD.md s6): texture::texture only -----------------------------------------

struct EditSettings {
  std::string texture;   // the atlas to refine (PNG / JPEG, square), for the mesh's UVs
  std::string scribble;  // the same atlas with the user's strokes: scribble editing; "" = text refinement
  // When the texture (or the mesh) lies in a run folder, the edit takes that run's models and
  // config, as `texture edit` does; what is set here overrides it.
  std::string prompt;  // required unless the texture's run has one
  std::optional<std::string> negative_prompt;
  std::optional<long long> seed;
  std::vector<View> views;  // empty: the run's (else the method's schedule)
  std::string config_file;  // MethodConfig keys, as `texture edit --config`
  std::string depth_model;  // "" = the texture's run's, else stabilityai/stable-diffusion-2-depth
  std::string inpaint_model;
  bool quiet = true;

  std::function<void(const PaintProgress&)> on_progress;
  std::function<bool()> should_stop;
};

struct EditResult {
  bool complete = false;
  bool nothing_to_edit = false;  // the scribble equals the texture: nothing ran, no run folder
  int views_painted = 0;
  std::string run_dir;
  std::string texture_png;  // RUN/texture.png, once complete
  // Scribble editing, once complete: texels the user changed, and of them those no view saw
  // (they stay as scribbled).
  std::size_t edited_texels = 0, unrefined_texels = 0;
};

// Refines `settings.texture` of the mesh into the new run folder `run_dir`, as `texture edit MESH
// --texture T [--scribble S] -o RUN` would, to the same texture bit for bit.
TEXTURE_API EditResult edit(const std::string& mesh_path, const std::string& run_dir, const EditSettings& settings);
// Continues a stopped edit run from RUN/run.json; of `settings` only quiet and the callbacks are used.
TEXTURE_API EditResult resume_edit(const std::string& run_dir, const EditSettings& settings = {});

// ---- Learning a concept (METHOD.md s5): texture::texture only ------------------------------

struct LearnProgress {
  long long step = 0, steps = 0;  // steps done (counting resumed ones), of how many
  float loss = 0;                 // of the step just done
};

struct LearnSettings {
  std::string depth_model = "stabilityai/stable-diffusion-2-depth";  // folder or repo id (cache)
  long long steps = -1;          // total steps; < 0: transfer.max_train_steps (10000)
  int images_per_direction = 0;  // rendered images per direction; 0: the config's (256)
  int image_size = 0;            // training image size; 0: the config's (512)
  long long seed = 0;
  std::string config_file;     // MethodConfig keys (transfer.*), as `texture learn --config`
  std::string dtype = "fp32";  // fp32 | bf16 | fp16 (CUDA) | auto
  bool gradient_checkpointing = false;
  long long checkpoint_every = 500;  // steps between saves (0 = only at the end)
  bool resume = false;               // continue the training saved in the concept folder
  MeshLoadSettings mesh;             // how the textured mesh is read
  bool quiet = true;

  std::function<void(const LearnProgress&)> on_progress;  // after every step
  std::function<bool()> should_stop;                      // before every step: true saves and stops (resumable)
};

struct LearnResult {
  bool complete = false;
  long long steps_done = 0;   // in total
  std::vector<float> losses;  // of the steps this call ran
  std::string concept_dir;    // absolute; `texture paint --concept` / PaintSettings take it
};

// Learns the textured mesh's texture as a concept in `concept_dir`, as `texture learn MESH -o
// CONCEPT` would (its tokens and fine-tuned depth UNet, losses.json, report.html).
TEXTURE_API LearnResult learn(const std::string& textured_mesh, const std::string& concept_dir,
                              const LearnSettings& settings = {});

}  // namespace texture::api
