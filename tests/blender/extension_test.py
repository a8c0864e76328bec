"""The add-on as a Blender 4.2+ extension (blender_manifest.toml): installed from the same zip
with extensions.package_install_files, it registers under bl_ext.user_default.texture_cpp, finds
its preferences and the build's binary, and paints a mesh without UVs with tiny models.
    python3 extension_test.py -- --texture T --zip Z --work W   (PyPI's bpy; run_blender_test.sh)"""

import os
import subprocess
import sys

import bpy

ARGS = dict(zip(sys.argv[sys.argv.index("--") + 1::2], sys.argv[sys.argv.index("--") + 2::2]))
TEXTURE, WORK = ARGS["--texture"], ARGS["--work"]


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def main():
    if bpy.app.version < (4, 2, 0):
        print("SKIP: extensions need Blender 4.2+ (this is %s)" % bpy.app.version_string)
        sys.exit(77)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.extensions.package_install_files(filepath=ARGS["--zip"], repo="user_default",
                                                      enable_on_install=True)
    check(result == {"FINISHED"}, "extension install returned %s" % result)
    module = "bl_ext.user_default.texture_cpp"
    check(module in bpy.context.preferences.addons, "not enabled as %s: %s" % (module, list(
        bpy.context.preferences.addons.keys())))
    check(os.path.realpath(sys.modules[module + ".cli"].find_binary("")) == os.path.realpath(TEXTURE),
          "the extension does not find the build's binary")
    prefs = bpy.context.preferences.addons[module].preferences
    for kind, seed in (("depth", "0"), ("inpaint", "1")):
        subprocess.run([TEXTURE, "make-tiny-model", "--kind", kind, "--seed", seed, os.path.join(WORK, kind)],
                       check=True, capture_output=True)
    prefs.depth_model = os.path.join(WORK, "depth")
    prefs.inpaint_model = os.path.join(WORK, "inpaint")
    prefs.output_dir = os.path.join(WORK, "runs")
    config = os.path.join(WORK, "fast.json")
    with open(config, "w") as f:
        f.write('{"camera": {"render_size": 128, "views": [[0, 60, 1.5]]}, "crop": {"image_size": 64},'
                ' "guide": {"num_inference_steps": 2, "dtype": "fp32"}}\n')
    settings = bpy.context.scene.texture_cpp
    settings.config_file = config
    settings.atlas_size = "256"
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2)
    ball = bpy.context.active_object
    while ball.data.uv_layers:
        ball.data.uv_layers.remove(ball.data.uv_layers[0])
    result = bpy.ops.texture_cpp.paint(prompt="a ball", seed=3)
    check(result == {"FINISHED"}, "paint returned %s" % result)
    check(os.path.isfile(os.path.join(ball["texture_cpp_run"], "texture.png")), "no texture.png")
    check([l.name for l in ball.data.uv_layers] == ["texture.cpp"], "UV maps %s" % ball.data.uv_layers.keys())
    # Concept: learn from the painted ball (2 steps, 1 image per direction), then paint with it.
    with open(config, "w") as f:
        f.write('{"camera": {"render_size": 128, "views": [[0, 60, 1.5]]}, "crop": {"image_size": 64},'
                ' "guide": {"num_inference_steps": 2, "dtype": "fp32"},'
                ' "transfer": {"dataset_images_per_direction": 1, "dataset_image_size": 64}}\n')
    result = bpy.ops.texture_cpp.learn(steps=2)
    check(result == {"FINISHED"}, "learn returned %s" % result)
    check(settings.use_concept and os.path.isfile(os.path.join(settings.concept_dir, "concept.json")),
          "no concept folder: %s" % settings.concept_dir)
    result = bpy.ops.texture_cpp.paint(prompt="a <D_v> photo of a <S_texture>", seed=4)
    check(result == {"FINISHED"}, "paint with the concept returned %s" % result)
    with open(os.path.join(ball["texture_cpp_run"], "run.json")) as f:
        check(os.path.realpath(settings.concept_dir) in f.read(), "the run does not record the concept")
    print("extension_test: all passed (Blender %s)" % bpy.app.version_string, flush=True)


main()
