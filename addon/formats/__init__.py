"""File formats without Blender (numpy and the standard library only): whole-file checks of what the writers wrote.

The layer above the core and below the Blender side: it may import ``canned_animations.core``, never bpy.
"""
