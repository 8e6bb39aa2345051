"""The avatar: a simple cube or UV sphere, built with bmesh (no operator context needed, works headless)."""

from __future__ import annotations

import bmesh
import bpy

#: Custom property marking an object as a Canned Animations avatar; its value is the animation's name.
AVATAR_PROPERTY = "canim_animation"
SHAPES = ("sphere", "cube")


def create_avatar(
    scene: bpy.types.Scene,
    *,
    shape: str,
    size: float,
    name: str,
    location=(0.0, 0.0, 0.0),
    collection: bpy.types.Collection | None = None,
) -> bpy.types.Object:
    """A new mesh object: a cube with edge ``size`` or a UV sphere with diameter ``size``, linked into ``collection``
    (default: the scene's master collection), origin at its centre, rotation mode QUATERNION."""
    if shape not in SHAPES:
        raise ValueError(f"avatar shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    if not size > 0:
        raise ValueError(f"avatar size must be greater than 0, got {size!r}")
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    try:
        if shape == "cube":
            bmesh.ops.create_cube(bm, size=size)
        else:
            bmesh.ops.create_uvsphere(bm, u_segments=32, v_segments=16, radius=size / 2)
            for face in bm.faces:
                face.smooth = True
        bm.to_mesh(mesh)
    finally:
        bm.free()
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    obj.rotation_mode = "QUATERNION"
    obj["canim_shape"] = shape
    obj["canim_size"] = float(size)
    (collection or scene.collection).objects.link(obj)
    return obj


def find_avatar(scene: bpy.types.Scene, animation_name: str) -> bpy.types.Object | None:
    """The scene's avatar of ``animation_name`` (the object marked by a previous bake), if any."""
    for obj in scene.objects:
        if obj.get(AVATAR_PROPERTY) == animation_name:
            return obj
    return None
