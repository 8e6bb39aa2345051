"""Canned Animations: key frames in, smooth animations out.

Layers, each importing only those before it: ``core`` (numpy: math, the animation model and its loader, the compiled
motion) ← ``formats`` (file formats without bpy) ← ``viz`` (matplotlib plots) ← ``blender`` (the scene: bake, keys,
export, guides, preview) ← ``ui`` (the sidebar). The Blender layers are imported inside :func:`register` only, so
``import canned_animations.core`` never needs bpy.
"""

bl_info = {
    "name": "Canned Animations",
    "author": "Canned Animations developers",
    "version": (0, 1, 0),
    "blender": (4, 2, 0),
    "location": "3D Viewport > Sidebar > Canned",
    "description": "Bake key frames into interpolating and approximating animations; export for game engines",
    "category": "Animation",
}

__version__ = "0.1.0"


def register():
    from . import ui

    ui.register()


def unregister():
    from . import ui

    ui.unregister()
