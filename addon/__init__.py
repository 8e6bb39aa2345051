"""Canned Animations: key frames in, smooth animations out.

The package has two halves: ``core`` (numpy only, importable anywhere) and ``blender`` (everything that touches bpy).
The Blender half is imported lazily inside :func:`register`, so ``import canned_animations.core`` never needs bpy.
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
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
