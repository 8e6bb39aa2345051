"""The scene layer: everything that works on Blender data (bake, keys, compat, avatar, export, guides, preview).

Functions with explicit arguments (a scene, an object, a compiled motion); nothing here reads the panel's state or
words messages for it (that is ``canned_animations.ui``).
"""
