"""The 3D viewport sidebar panel (N panel, tab "texture.cpp") and the scene settings it shows."""

import os

import bpy

from . import operators

ATLAS_SIZES = [(str(n), "%d" % n, "Atlas of %d x %d texels" % (n, n)) for n in (256, 512, 1024, 2048, 4096)]


class TextureCppSettings(bpy.types.PropertyGroup):
    prompt: bpy.props.StringProperty(name="Prompt", description="What the texture shows")
    negative_prompt: bpy.props.StringProperty(name="Negative", description="What it should not show")
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0)
    views: bpy.props.EnumProperty(
        name="Views", default="fixed",
        items=[("fixed", "Fixed", "The method's 10-view schedule"),
               ("auto", "Auto", "The schedule, then extra views until the surface is covered")])
    fast: bpy.props.BoolProperty(name="Fast", default=False,
                                 description="texture paint --fast: a full UNet pass every 3 steps (DeepCache), "
                                             "DPM-Solver++ with 15 steps, the tiny VAE when it is cached")
    atlas_size: bpy.props.EnumProperty(name="Atlas", items=ATLAS_SIZES, default="1024")
    config_file: bpy.props.StringProperty(name="Config", subtype="FILE_PATH",
                                          description="Optional texture.cpp --config file (MethodConfig keys)")
    edit_prompt: bpy.props.StringProperty(name="Edit prompt", description="Prompt of edits (empty: the prompt)")
    use_concept: bpy.props.BoolProperty(name="Use concept", default=False,
                                        description="Paint with the learnt concept (texture transfer)")
    concept_dir: bpy.props.StringProperty(name="Concept", subtype="DIR_PATH",
                                          description="A concept folder from texture learn")


class VIEW3D_PT_texture_cpp(bpy.types.Panel):
    bl_label = "texture.cpp"
    bl_idname = "VIEW3D_PT_texture_cpp"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "texture.cpp"

    def draw(self, context):
        layout = self.layout
        s = context.scene.texture_cpp
        obj = context.active_object
        job = operators.active_job()
        col = layout.column()
        col.enabled = job is None
        col.prop(s, "prompt")
        col.prop(s, "negative_prompt")
        row = col.row()
        row.prop(s, "seed")
        row.prop(s, "atlas_size")
        row = col.row()
        row.prop(s, "views", expand=True)
        row.prop(s, "fast")
        col.prop(s, "config_file")
        col.operator("texture_cpp.paint", icon="BRUSH_DATA")
        if job is not None:
            box = layout.box()
            where, when = job.status_lines()
            box.label(text=where, icon="TIME")
            fraction = (job.last_event or {}).get("fraction", 0.0)
            if hasattr(box, "progress"):  # Blender 4.0+
                box.progress(factor=fraction, text=when)
            else:
                box.label(text=when)
            box.operator("texture_cpp.cancel", icon="CANCEL")
            icon = operators.latest_preview_icon()
            if icon:
                box.template_icon(icon_value=icon, scale=8)
            return
        run = obj.get(operators.RUN_KEY, "") if obj is not None else ""
        if run:
            box = layout.box()
            box.label(text="Run: %s" % os.path.basename(run), icon="FILE_FOLDER")
            if operators.run_is_resumable(run):
                box.operator("texture_cpp.resume", icon="PLAY")
            box.prop(s, "edit_prompt")
            row = box.row()
            op = row.operator("texture_cpp.edit", text="Refine", icon="SHADERFX")
            op.scribbles = False
            op = row.operator("texture_cpp.edit", text="Edit scribbles", icon="GREASEPENCIL")
            op.scribbles = True
        box = layout.box()
        box.prop(s, "use_concept")
        row = box.row()
        row.enabled = s.use_concept
        row.prop(s, "concept_dir")
        box.operator("texture_cpp.learn", icon="LIGHT")


classes = (TextureCppSettings, VIEW3D_PT_texture_cpp)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.texture_cpp = bpy.props.PointerProperty(type=TextureCppSettings)


def unregister():
    del bpy.types.Scene.texture_cpp
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
