"""Add-on preferences: where the `texture` binary and the models are, and where runs go."""

import bpy


class TextureCppPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    binary: bpy.props.StringProperty(
        name="Binary", subtype="FILE_PATH",
        description="The texture.cpp `texture` executable; empty: the one beside the add-on's install, else on PATH")
    depth_model: bpy.props.StringProperty(
        name="Depth model",
        description="stable-diffusion-2-depth: a diffusers folder or a Hugging Face repo id; empty: the CLI's "
        "default (stabilityai/stable-diffusion-2-depth in the Hugging Face cache)")
    inpaint_model: bpy.props.StringProperty(
        name="Inpainting model",
        description="stable-diffusion-2-inpainting: a folder or repo id; empty: the CLI's default (the cache)")
    output_dir: bpy.props.StringProperty(
        name="Output folder", subtype="DIR_PATH",
        description="Where run folders go; empty: texture_cpp_runs beside the .blend (or in the temp folder)")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "binary")
        layout.prop(self, "depth_model")
        layout.prop(self, "inpaint_model")
        layout.prop(self, "output_dir")
        layout.label(text="Models are never downloaded; see texture.cpp's docs/MODELS.md to get them.")


def register():
    bpy.utils.register_class(TextureCppPreferences)


def unregister():
    bpy.utils.unregister_class(TextureCppPreferences)
