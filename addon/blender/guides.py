"""Viewport guides: both paths, the keys and the Bezier control polygons drawn as objects in ``CANIM_guides``.

Everything lives in one collection per scene, named ``CANIM_guides`` (Blender may append ``.001``), marked with a
custom property, excluded from render (``hide_render``) and never exported (the exporters skip ``CANIM_guides*``).
Nothing is computed here: the paths are poly splines through the core's samples, the polygons are the core curves'
control points. Colours are :data:`canned_animations.viz.COLOURS`, set as material colour *and* object colour, so
they show in Solid mode with either colour type.

- :func:`show_guides` draws (replacing any guides the scene had: never stacks).
- :func:`remove_guides` removes the objects and the curve, mesh and material data they used (no orphans).
- :func:`on_show_guides_changed` is the update callback of the panel's ``show_guides`` toggle; keys the validator
  refuses leave no guides and their reason in ``scene.canim.guides_error``, which the Guides panel shows.

Each key marker shows its number (from 1, as the panel's key list) and time in the viewport: it is named
``key I @ T s`` and draws its name (``show_name``), so no text geometry is needed and the label always faces the view.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import bmesh
import bpy
import numpy as np

from ..core import animation as core_animation
from ..core.splines import control_polygon
from ..viz import COLOURS
from .avatar import find_avatar
from .export import GUIDES_PREFIX

COLLECTION_NAME = GUIDES_PREFIX
#: Custom property on the guides' collection, objects and data: the animation's name. What carries it is ours to delete.
GUIDE_PROPERTY = "canim_guide"
#: The paths are sampled this many times per frame (smooth lines also where the avatar moves fast).
OVERSAMPLE = 4
#: Line thickness (bevel radius) and key marker radius, as fractions of the path's largest extent.
LINE_FRACTION = 0.004
MARKER_FRACTION = 0.015


@dataclass
class Guides:
    """What :func:`show_guides` made: the collection and its objects by role."""

    collection: bpy.types.Collection
    paths: dict = field(default_factory=dict)  # variant -> curve object
    polygons: dict = field(default_factory=dict)  # variant -> curve object (control polygon)
    handles: dict = field(default_factory=dict)  # variant -> curve object (tangent handles), when asked for
    markers: list = field(default_factory=list)  # key markers, in key order

    @property
    def objects(self) -> list[bpy.types.Object]:
        return [*self.paths.values(), *self.polygons.values(), *self.handles.values(), *self.markers]


# --------------------------------------------------------------------------------------------------------------------
# Finding and removing


def guides_collection(scene: bpy.types.Scene) -> bpy.types.Collection | None:
    """The scene's guides collection (a child of the scene's master collection), if any."""
    for child in scene.collection.children:
        if child.name.startswith(GUIDES_PREFIX) and GUIDE_PROPERTY in child:
            return child
    return None


def remove_guides(scene: bpy.types.Scene) -> int:
    """Remove the scene's guides: objects, collection and the data only they used. Returns the objects removed."""
    collection = guides_collection(scene)
    if collection is None:
        return 0
    objects = list(collection.all_objects)
    data = {obj.data for obj in objects if obj.data is not None}
    materials = {slot.material for obj in objects for slot in obj.material_slots if slot.material is not None}
    for obj in objects:
        bpy.data.objects.remove(obj)
    bpy.data.collections.remove(collection)
    for block in data:
        _remove_if_ours(block)
    for material in materials:
        _remove_if_ours(material)
    return len(objects)


def _remove_if_ours(block: bpy.types.ID) -> None:
    """Remove a curve / mesh / material that we made and nothing else uses any more."""
    if GUIDE_PROPERTY not in block or block.users > 0:
        return
    for kind, blocks in ((bpy.types.Curve, bpy.data.curves), (bpy.types.Mesh, bpy.data.meshes)):
        if isinstance(block, kind):
            blocks.remove(block)
            return
    if isinstance(block, bpy.types.Material):
        bpy.data.materials.remove(block)


# --------------------------------------------------------------------------------------------------------------------
# Drawing


def show_guides(
    scene: bpy.types.Scene,
    animation: core_animation.Animation,
    obj: bpy.types.Object | None = None,
    *,
    handles: bool = False,
    oversample: int = OVERSAMPLE,
) -> Guides:
    """Draw ``animation``'s guides into the scene's ``CANIM_guides`` collection, replacing what it held.

    Per variant a path (poly spline through the samples) and the control polygon of its Bezier pieces; one marker per
    key, named and labelled in the viewport ``key I @ T s`` (I from 1); with ``handles`` also each key's tangent
    handles (the segments from a piece's end points to their inner control points). ``obj`` (default: the scene's
    avatar of this animation) only places the guides: when the avatar has a parent, they sit in the parent's space, as
    the avatar's path does. Clears ``scene.canim.guides_error`` when the add-on is registered.
    """
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample must be a positive integer, got {oversample!r}")
    remove_guides(scene)
    obj = obj if obj is not None else find_avatar(scene, animation.name)
    samples = core_animation.sample(animation, fps=animation.fps * oversample)
    curves = core_animation.position_curves(animation)
    key_points = np.array([k.location for k in animation.keys])
    extent = max(float(np.ptp(key_points, axis=0).max()), animation.avatar_size, 1e-3)

    collection = bpy.data.collections.new(COLLECTION_NAME)
    collection[GUIDE_PROPERTY] = animation.name
    collection.hide_render = True
    collection.hide_select = True  # a click in the viewport picks the avatar, not a guide
    scene.collection.children.link(collection)
    result = Guides(collection)
    line = LINE_FRACTION * extent
    for variant in core_animation.VARIANTS:
        tag = f"{animation.name}.{variant}"
        result.paths[variant] = poly_curve(
            f"{GUIDES_PREFIX}.path.{tag}", [samples[variant].location], variant, collection, bevel=line
        )
        result.polygons[variant] = poly_curve(
            f"{GUIDES_PREFIX}.control.{tag}", [control_polygon(curves[variant])], "control", collection, bevel=line / 2
        )
        if handles:
            result.handles[variant] = poly_curve(
                f"{GUIDES_PREFIX}.handles.{tag}", handle_segments(curves[variant]), "handles", collection, bevel=line
            )
    result.markers = key_markers(animation, collection, radius=MARKER_FRACTION * extent)
    space = _parent_space(obj)
    for guide in result.objects:
        guide[GUIDE_PROPERTY] = animation.name
        if space is not None:
            guide.matrix_world = space @ guide.matrix_basis
    settings = getattr(scene, "canim", None)  # the add-on's panel settings, when it is registered
    if settings is not None and settings.guides_error:
        settings.guides_error = ""  # guides are drawn: nothing to complain about any more
    return result


def handle_segments(curve) -> list[np.ndarray]:
    """Each piece's two tangent handles as 2-point segments (end point -> inner control point)."""
    cp = np.asarray(curve.control_points)
    if cp.ndim == 2:
        return [cp[:2], cp[-2:][::-1]]
    return [seg for piece in cp for seg in (piece[:2], piece[2:][::-1])]


def poly_curve(
    name: str,
    polylines: list[np.ndarray],
    colour: str,
    collection: bpy.types.Collection,
    *,
    bevel: float = 0.0,
) -> bpy.types.Object:
    """A curve object with one POLY spline per ``(m, 3)`` array, coloured ``COLOURS[colour]``, linked to
    ``collection``. ``bevel`` > 0 gives the lines a round section of that radius (visible in solid shading)."""
    curve = bpy.data.curves.new(name, "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = bevel
    curve.bevel_resolution = 2
    curve[GUIDE_PROPERTY] = True
    for points in polylines:
        points = np.asarray(points, dtype=np.float64)
        spline = curve.splines.new("POLY")
        spline.points.add(len(points) - 1)
        co = np.ones((len(points), 4))
        co[:, :3] = points
        spline.points.foreach_set("co", co.ravel())
    curve.materials.append(guide_material(colour))
    obj = bpy.data.objects.new(name, curve)
    obj.color = (*COLOURS[colour], 1.0)
    collection.objects.link(obj)
    return obj


def guide_material(colour: str) -> bpy.types.Material:
    """The shared guide material of ``COLOURS[colour]`` (made once, reused by every guide of that colour)."""
    name = f"{GUIDES_PREFIX}.{colour}"
    material = bpy.data.materials.get(name)
    if material is None or GUIDE_PROPERTY not in material:
        material = bpy.data.materials.new(name)
        material[GUIDE_PROPERTY] = True
    material.diffuse_color = (*COLOURS[colour], 1.0)
    return material


def marker_name(index: int, key: core_animation.Key) -> str:
    """The name, and viewport label, of the marker of key ``index`` (0-based): numbered from 1 like the panel's list."""
    return f"key {index + 1} @ {key.time:.3f} s"


def key_markers(animation: core_animation.Animation, collection, *, radius: float) -> list[bpy.types.Object]:
    """One small sphere per key at its location, sharing one mesh, showing its :func:`marker_name` in the viewport."""
    mesh = bpy.data.meshes.new(f"{GUIDES_PREFIX}.key_marker")
    mesh[GUIDE_PROPERTY] = True
    bm = bmesh.new()
    try:
        bmesh.ops.create_icosphere(bm, subdivisions=2, radius=radius)
        bm.to_mesh(mesh)
    finally:
        bm.free()
    mesh.materials.append(guide_material("keys"))
    markers = []
    for index, key in enumerate(animation.keys):
        marker = bpy.data.objects.new(marker_name(index, key), mesh)
        marker.show_name = True  # the number and time, drawn beside the marker (viewport only, never rendered)
        marker.location = key.location
        marker.color = (*COLOURS["keys"], 1.0)
        collection.objects.link(marker)
        markers.append(marker)
    return markers


def _parent_space(obj: bpy.types.Object | None):
    """The matrix that takes the avatar's animated location to world space, or None when that is the identity."""
    if obj is None or obj.parent is None:
        return None
    return obj.parent.matrix_world @ obj.matrix_parent_inverse


# --------------------------------------------------------------------------------------------------------------------
# The panel's toggle


def on_show_guides_changed(settings, context) -> None:
    """Update callback of ``scene.canim.show_guides`` (and ``show_handles``): draw the guides of the panel's keys, or
    remove them.

    Keys the validator refuses leave no guides and their reason in ``settings.guides_error`` (in the panel's words:
    keys counted from 1), which the Guides panel shows; drawing or switching off clears it."""
    scene = settings.id_data
    if not settings.show_guides:
        remove_guides(scene)
        settings.guides_error = ""
        return
    from . import properties  # the panel's module imports us; import it late

    try:
        animation = properties.animation_from_settings(settings)
    except ValueError as exc:
        remove_guides(scene)
        settings.guides_error = properties.panel_error(exc)
        return
    show_guides(scene, animation, handles=settings.show_handles)
    settings.guides_error = ""
