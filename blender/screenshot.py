"""Blender (with a window) side of blender/screenshot.sh: the add-on installed, CGAL's cow
painted with tiny models, the sidebar's texture.cpp tab during the run. It talks to the shell
through files in WORK: ui.json (the sidebar's tab strip, to click), clicked, ready (a view
image is shown), quit."""

import json
import os
import sys

import bpy

ARGS = dict(zip(sys.argv[sys.argv.index("--") + 1::2], sys.argv[sys.argv.index("--") + 2::2]))
WORK = ARGS["--work"]
state = {"phase": "start"}


def view3d():
    window = bpy.context.window_manager.windows[0]
    for area in window.screen.areas:
        if area.type == "VIEW_3D":
            return window, area
    return window, None


def setup():
    bpy.ops.preferences.addon_install(filepath=ARGS["--zip"], overwrite=True)
    bpy.ops.preferences.addon_enable(module="texture_cpp")
    prefs = bpy.context.preferences.addons["texture_cpp"].preferences
    prefs.depth_model = os.path.join(WORK, "models", "depth")
    prefs.inpaint_model = os.path.join(WORK, "models", "inpaint")
    prefs.output_dir = os.path.join(WORK, "runs")
    for o in list(bpy.data.objects):
        if o.type == "MESH":
            bpy.data.objects.remove(o, do_unlink=True)
    bpy.ops.wm.obj_import(filepath=os.path.join(WORK, "cow_uv.obj"))
    cow = bpy.context.selected_objects[0]
    bpy.context.view_layer.objects.active = cow
    s = bpy.context.scene.texture_cpp
    s.prompt = "a black and white spotted cow"
    s.negative_prompt = "blurry, low quality"
    s.seed = 7
    s.atlas_size = "512"
    s.config_file = os.path.join(WORK, "screenshot.json")
    window, area = view3d()
    space = area.spaces[0]
    space.show_region_ui = True
    space.shading.type = "MATERIAL"
    region = [r for r in area.regions if r.type == "UI"][0]
    with bpy.context.temp_override(window=window, area=area, region=[r for r in area.regions if r.type == "WINDOW"][0]):
        bpy.ops.view3d.view_selected()
    with open(os.path.join(WORK, "ui.json"), "w") as f:
        json.dump({"window_height": window.height, "x": region.x, "y": region.y, "width": region.width,
                   "height": region.height}, f)
    state["phase"] = "wait_click"


def tick():
    ops = sys.modules.get("texture_cpp.operators")
    if state["phase"] == "start":
        setup()
    elif state["phase"] == "wait_click" and os.path.exists(os.path.join(WORK, "clicked")):
        window, area = view3d()
        with bpy.context.temp_override(window=window, area=area):
            bpy.ops.texture_cpp.paint("INVOKE_DEFAULT")
        state["phase"] = "painting"
    elif state["phase"] == "painting":
        job = ops.active_job()
        if job is not None and job.latest_image and (job.last_event or {}).get("event") == "step":
            for area in view3d()[0].screen.areas:
                area.tag_redraw()
            state["phase"] = "shown"
            state["shown_ticks"] = 0
    elif state["phase"] == "shown":
        state["shown_ticks"] += 1
        if state["shown_ticks"] == 6:  # a few redraws with the preview loaded
            open(os.path.join(WORK, "ready"), "w").close()
        if os.path.exists(os.path.join(WORK, "quit")):
            if ops.active_job() is not None:
                ops.active_job().process.kill()
            bpy.ops.wm.quit_blender()
            return None
    return 0.5


bpy.app.timers.register(tick, first_interval=2.0)
