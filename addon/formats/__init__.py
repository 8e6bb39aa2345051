"""File formats without Blender (numpy and the standard library only): the samples CSV, whole-file checks of what the
writers wrote, binary glTF (``gltf``: the one GLB container, clips, exact samplers, fix-ups) and the USD check.

The layer above the core and below the Blender side: it may import ``canned_animations.core``, never bpy.
"""
