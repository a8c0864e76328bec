#include "cli/paint_options.h"

#include <CLI/CLI.hpp>

#include "cli/mesh_flags.h"

namespace texture::cli {

void add_paint_options(CLI::App& cmd, PaintCliOptions& o, bool with_mesh_and_output) {
  if (with_mesh_and_output) {
    // Not required: `--resume RUN` alone takes the mesh from RUN/run.json (cli/run_state.h).
    cmd.add_option("mesh", o.mesh, "Mesh to paint (OBJ, PLY, OFF, STL, glTF, GLB); optional with --resume");
    cmd.add_option("-o,--output", o.run_dir, "Run folder (outputs, checkpoints)");
    cmd.add_option("--resume", o.resume_dir,
                   "Continue the interrupted run in this folder (everything else comes from RUN/run.json)");
  }
  cmd.add_option("--concept", o.concept_dir,
                 "Concept folder from `texture learn`: its tokens and fine-tuned depth UNet; write the prompt "
                 "as \"a <D_v> photo of a <S_texture>\" (<D_v> becomes each view's direction token)");
  cmd.add_option("--prompt", o.prompt, "Text prompt (guide.prompt); the view direction is appended");
  cmd.add_option("--negative-prompt", o.negative_prompt, "Negative prompt (guide.negative_prompt)");
  cmd.add_option("--depth-model", o.depth_model, "Depth model: diffusers folder or Hugging Face repo id (cache)")
      ->capture_default_str();
  cmd.add_option("--inpaint-model", o.inpaint_model, "Inpainting model: folder or repo id")->capture_default_str();
  cmd.add_option("--seed", o.seed, "Seed (guide.seed)");
  cmd.add_option("--steps", o.steps, "Diffusion steps (guide.num_inference_steps; PNDM runs steps+1 iterations)");
  cmd.add_option("--guidance", o.guidance, "Classifier-free guidance scale (guide.guidance_scale)");
  cmd.add_option("--scheduler", o.scheduler, "pndm | ddim | dpmsolver++ (guide.scheduler)");
  cmd.add_option("--views", o.views,
                 "View list 'AZ,POLAR,R;AZ,POLAR,R;...' or a file with one view per line; auto: the schedule, then "
                 "extra views until the surface is covered (coverage.views)");
  cmd.add_option("--max-extra-views", o.max_extra_views,
                 "--views auto: at most this many extra views "
                 "(coverage.max_extra_views, default 6)");
  cmd.add_option("--texture-size", o.texture_size, "Atlas size in texels (atlas.texture_size)");
  cmd.add_option("--render-size", o.render_size, "Render size in pixels (camera.render_size)");
  cmd.add_option("--background", o.background, "Background: an image, or a colour (white, #RRGGBB, R,G,B)");
  cmd.add_option("--config", o.config_file, "Config file (JSON or YAML) with MethodConfig keys");
  cmd.add_option("--mode", o.mode, "Ablation: naive | keep | inpaint | full (guide.mode)");
  cmd.add_option("--dtype", o.dtype, "auto | fp32 | bf16 | fp16 (guide.dtype)");
  cmd.add_option("--solver", o.solver, "Projection solver: direct | adam (projection.solver)");
  cmd.add_option("--colors", o.colors,
                 "atlas: a texture atlas (the paper's default); vertex: one colour per mesh vertex, no UVs needed, "
                 "mesh.ply + mesh.glb with vertex colours (projection.target)");
  add_up_axis(cmd, o.up);
  add_allow_external_files(cmd, o.allow_external_files);
  cmd.add_flag("--unwrap", o.unwrap, "Compute a new UV atlas even if the mesh has UVs");
  cmd.add_option("--turntable-frames", o.turntable_frames, "Frames of the turntable (0 = none)");
  cmd.add_flag("--no-view-images", o.no_view_images, "Do not write views/NN/*.png");
  cmd.add_flag("-q,--quiet", o.quiet, "No progress output");
  cmd.add_option("--progress", o.progress,
                 "text: a bar (a line every 5 s when not a terminal); json: one JSON object a line on stderr for "
                 "front ends (docs/PAINTING.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  cmd.add_flag("--fast", o.fast,
               "DeepCache every 3 steps, DPM-Solver++ 15 steps and the tiny VAE when there is one (--tiny-vae, or "
               "madebyollin/taesd in the Hugging Face cache); same weights, not the paper's sampling");
  cmd.add_option("--tiny-vae", o.tiny_vae,
                 "Tiny autoencoder (TAESD, diffusers AutoencoderTiny folder or repo id) for every encode and decode "
                 "(diffusion.vae tiny)");
  cmd.add_option("--stop-after", o.stop_after, "Stop after this many views (as if interrupted; for testing)");
}

}  // namespace texture::cli
