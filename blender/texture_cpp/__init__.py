"""texture.cpp for Blender: paint the selected object with TEXTure (text-guided, multi-view,
resumable) by running the texture.cpp command line. No Python packages beyond Blender's."""

bl_info = {
    "name": "texture.cpp",
    "author": "texture.cpp developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > texture.cpp",
    "description": "Paint the selected object with TEXTure (texture.cpp): prompt, multi-view, resume, edit",
    "category": "Paint",
}

from . import operators, panel, preferences  # noqa: E402

_modules = (preferences, operators, panel)


def register():
    for m in _modules:
        m.register()


def unregister():
    for m in reversed(_modules):
        m.unregister()
