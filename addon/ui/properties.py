"""The panel's data: ``scene.canim`` (:class:`CANIM_PG_settings`) holding the key list (:class:`CANIM_PG_key`).

The properties mirror the preset format (version 2: per-key segment, tangent, velocities, TCB and easing with its
parameters; the loop modes and repeat; follow_path with its path-frame options) one to one, so a preset loaded into
the panel and saved again gives the same JSON (:func:`apply_animation` / :func:`settings_to_dict`). Nothing is
computed here beyond the Euler <-> quaternion display sync, and that goes through
:mod:`canned_animations.core.rotations`.

A per-key field that does not apply where it is (:func:`key_field_reasons`) carries its reason, which the panel shows
under it: *refused* (the loader would refuse it here, e.g. per-key TCB without Kochanek-Bartels): the field is
disabled and not written, as a family option the family does not read is not; *no effect* (the loader accepts it,
the curve does not use it, e.g. the seam key's tangent in a loop): the field is drawn inactive, stays editable and
is written as given. The animation-wide fields of the Curves panel do the same (:func:`curve_field_reasons`: the
repeat without a loop, the path-frame options without Follow Path), and :func:`curve_problems` says what the loader
will refuse of their combination (Follow Path with Ping-pong).
"""

from __future__ import annotations

import contextlib
import re
from typing import NamedTuple

import bpy
import numpy as np
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..blender import guides
from ..core import animation as core_animation
from ..core import easing as easings
from ..core import limits, path_frames, rotations, splines
from ..core.animation import PresetError
from . import live_queue

_LABELS = {
    "catmull_rom": "Catmull-Rom",
    "kochanek_bartels": "Kochanek-Bartels",
    "bspline": "B-spline",
    "euler_shortest": "Euler (shortest)",
    "slerp": "Slerp",
    "squad": "Squad",
    "follow_path": "Follow Path",
}
_DESCRIPTIONS = {
    "linear": "Straight segments between the keys",
    "catmull_rom": "Smooth cubic through the keys, tangents from the neighbours",
    "cardinal": "Catmull-Rom with a tension (1 = straight, 0 = Catmull-Rom)",
    "kochanek_bartels": "Cardinal with continuity and bias (TCB spline)",
    "natural": "C2 cubic spline through the keys (zero curvature at the ends)",
    "monotone": "Cubic through the keys with every tangent clamped (scipy PCHIP): no overshoot between keys",
    "bezier": "One Bezier curve of degree K-1: the keys are its control points",
    "bspline": "Clamped cubic B-spline: the keys are its control points (C2)",
    "slerp": "Constant angular speed between keys (shortest arc)",
    "squad": "Spherical spline through the key orientations (smooth angular velocity)",
    "euler": "Interpolate the Euler angles as typed (may wobble, shows gimbal effects)",
    "euler_shortest": "Interpolate Euler angles, each angle the short way round",
    "follow_path": "The avatar's forward axis along the path and its up near the up vector (the path-frame options "
    "below); the keys' orientations are offsets in that frame",
}
OPTION_NAMES = ("tension", "continuity", "bias")
#: Per-key TCB (Kochanek-Bartels at that key), the same three names as the family options.
TCB_NAMES = core_animation.TCB


def _items(names, extra=()):
    """Enum items from the core's names (identifiers are the preset's own strings, so nothing needs mapping)."""
    items = [
        (n, _LABELS.get(n, n.replace("_", " ").capitalize()), _DESCRIPTIONS.get(n, n.replace("_", " "))) for n in names
    ]
    return list(extra) + items


def _easing_label(kind: str) -> str:
    if kind in easings.V1_KINDS:
        return _LABELS.get(kind, kind.replace("_", " ").title().replace("In Out", "In-Out"))
    family, direction = kind.split("_", 1)
    return f"{family.capitalize()} {direction.replace('_', '-').title()}"


_V1_EASING_DESCRIPTIONS = {
    "linear": "Constant speed along the segment",
    "ease_in": "Starts at rest (u squared)",
    "ease_out": "Comes to rest (1 - (1 - u) squared)",
    "ease_in_out": "Starts and comes to rest (cubic halves)",
    "smoothstep": "Starts and comes to rest (3u squared - 2u cubed)",
}
_DIRECTION_WORDS = {"in": "at rest at the start", "out": "at rest at the end", "in_out": "at rest at both ends"}
_EASING_ICONS = {"linear": "IPO_LINEAR", "ease_in": "IPO_EASE_IN", "ease_out": "IPO_EASE_OUT"}


def _easing_item(kind: str, number: int) -> tuple:
    if kind in easings.V1_KINDS:
        description, icon = _V1_EASING_DESCRIPTIONS[kind], _EASING_ICONS.get(kind, "IPO_EASE_IN_OUT")
    else:
        family, direction = kind.split("_", 1)
        description = f"Blender's {family} easing, {_DIRECTION_WORDS[direction]}"
        icon = f"IPO_{family.upper()}"
    return (kind, _easing_label(kind), description, icon, number)


INTERPOLATING_ITEMS = _items(core_animation.INTERPOLATING_FAMILIES)
APPROXIMATING_ITEMS = _items(splines.APPROXIMATING)
# Numbered as the v1 items were (a saved .blend stores the number): the v1 kinds first, then Blender's set.
EASING_ITEMS = [_easing_item(kind, i) for i, kind in enumerate(easings.KINDS)]
KEY_EASING_ITEMS = [("DEFAULT", "Default", "The animation's easing (Curves panel)", "NONE", 0)] + [
    _easing_item(kind, i + 1) for i, kind in enumerate(easings.KINDS)
]
_SEGMENT_ITEMS = {
    "curve": ("Curve", "The animation's curve family shapes the segment to the next key", "IPO_BEZIER"),
    "linear": ("Linear", "Straight to the next key at constant speed (rotation by slerp, scale by lerp)", "IPO_LINEAR"),
    "step": (
        "Step",
        "The whole pose holds until the next key, then jumps (Blender CONSTANT, glTF STEP)",
        "IPO_CONSTANT",
    ),
}
SEGMENT_ITEMS = [(n, *_SEGMENT_ITEMS[n], i) for i, n in enumerate(core_animation.SEGMENT_KINDS)]
_TANGENT_ITEMS = {
    "auto": ("Auto", "The family's own tangent", "HANDLE_AUTO"),
    "clamped": (
        "Clamped",
        "Per component as scipy PCHIP: flat at a local extremum, no overshoot",
        "HANDLE_AUTOCLAMPED",
    ),
    "corner": (
        "Corner",
        "Arrives along the chord from the previous key, leaves along the chord to the next",
        "HANDLE_VECTOR",
    ),
}
TANGENT_ITEMS = [(n, *_TANGENT_ITEMS[n], i) for i, n in enumerate(core_animation.TANGENTS)]
#: Easing parameter -> (default, lo, hi), over the families that have one (each name belongs to one family).
EASING_PARAMETERS = {name: spec for family in easings.PARAMETERS.values() for name, spec in family.items()}
_PARAMETER_DESCRIPTIONS = {
    "overshoot": "How far back swings past the keys (Penner's s; 1.70158, Blender's default, overshoots by 10 %)",
    "amplitude": "The elastic swing relative to the segment's change (1: the plain wave; below 1 damped, above wider)",
    "period": "The elastic wave's period as a fraction of the segment's duration",
}
ROTATION_MODE_ITEMS = _items(core_animation.ROTATION_MODES)
#: The key interpolations alone: the offsets' interpolation under Follow Path.
OFFSET_MODE_ITEMS = _items(rotations.ROTATION_MODES)
_LOOP_ITEMS = {
    "none": ("Off", "Plays once, from the first key to the last", "NONE"),
    "cycle": (
        "Cycle",
        "The last key is the seam and repeats the first: the closed path plays round and round (true in a preset)",
        "FILE_REFRESH",
    ),
    "ping_pong": (
        "Ping-pong",
        "Plays forward, then back; each there-and-back is one repeat (starts and ends on whole frames)",
        "ARROW_LEFTRIGHT",
    ),
    "offset": (
        "Offset",
        "Each cycle starts where the last ended, moved by the change from the first pose to the last (location and "
        "rotation; scale not accumulated)",
        "FORWARD",
    ),
}
# Numbered in the core's order: none 0 and cycle 1, as the v1 Loop toggle's False / True (a saved .blend stores the
# number, so an old file's ticked Loop reads as Cycle).
LOOP_ITEMS = [(n, *_LOOP_ITEMS[n], i) for i, n in enumerate(core_animation.LOOP_MODES)]
FORWARD_AXIS_ITEMS = [
    (axis, axis, f"The avatar's local {axis if axis.startswith('-') else '+' + axis} points along the path")
    for axis in path_frames.AXES
]
_FRAME_ITEMS = {
    "up": (
        "Up Vector",
        "The avatar's up stays as near the up vector as the path allows (it holds where the path runs along it)",
    ),
    "minimal": (
        "Minimal",
        "A rotation-minimising frame: it turns as little as the path allows and never flips where the path passes "
        "vertical; the up vector sets only its start",
    ),
}
FRAME_ITEMS = [(n, *_FRAME_ITEMS[n]) for n in path_frames.FRAMES]
EULER_ORDER_ITEMS = [
    (o, o, f"Euler angles applied {' then '.join(o)} about fixed axes") for o in core_animation.EULER_ORDERS
]
SHAPE_ITEMS = [("sphere", "Sphere", "UV sphere, size = diameter"), ("cube", "Cube", "Cube, size = edge")]
KEY_MODE_ITEMS = [
    ("sampled", "Sampled", "One linear key per frame (what game engines read)"),
    ("exact", "Exact", "Bezier keys that reproduce cubic location curves exactly (sampled where not cubic)"),
]
ROTATION_INPUT_ITEMS = [
    ("EULER", "Euler", "Orientation typed as Euler angles in degrees (stored as a quaternion too)"),
    ("QUATERNION", "Quaternion", "Orientation given as a quaternion (w, x, y, z)"),
    ("HOLD", "Hold", "No orientation given: the key holds the previous key's"),
]

# --------------------------------------------------------------------------------------------------------------------
# Update callbacks. Python assignments fire them too, so bulk changes (loading a preset) run inside ``quiet()``.

_quiet = 0


@contextlib.contextmanager
def quiet():
    """Suspend the update callbacks (sorting, Euler/quaternion sync) while properties are set in bulk."""
    global _quiet
    _quiet += 1
    try:
        yield
    finally:
        _quiet -= 1


def _euler_changed(self, _context):
    if _quiet:
        return
    with quiet():
        self.quaternion = rotations.from_euler(np.radians(tuple(self.euler)), order=self.euler_order).tolist()


def _order_changed(self, _context):
    # As Blender does when an object's rotation mode changes: keep the orientation, re-express the angles.
    if _quiet:
        return
    with quiet():
        self.euler = euler_degrees(self.quaternion, self.euler_order)


def _quaternion_changed(self, _context):
    if _quiet:
        return
    with quiet():
        self.euler = euler_degrees(self.quaternion, self.euler_order)


def _time_changed(self, context):
    if _quiet:
        return
    settings = self.id_data.canim
    sort_keys(settings, follow=key_index(self))
    _request_live(self.id_data, structure=True)  # a re-sort renumbers the keys: the markers follow


def _request_live(scene, *, structure: bool = False) -> None:
    live_queue.request(scene, structure=structure)


def _live(update=None):
    """An update callback: ``update`` (if any), then a re-bake asked of Live (:func:`live_queue.request`; nothing
    with Live off). On every field of a key (its time through :func:`_time_changed`) and of the Curves panel."""

    def changed(self, context):
        if update is not None:
            update(self, context)
        if not _quiet:
            _request_live(self.id_data)

    return changed


def _on_live_changed(self, _context):
    """The Live toggle: on, re-bake now (in the toggle's undo step); off, forget what was asked for."""
    if self.live:
        live_queue.run_now(self.id_data)
    else:
        live_queue.forget(self.id_data)
        if self.live_report:
            self.live_report = ""


def _option_given(name):
    def update(self, _context):
        if not _quiet:
            setattr(self, f"{name}_given", True)

    return update


def _choice_given(name, default):
    """An enum whose default is also a value a preset may give: a user's choice marks it given unless it is the
    default (a preset's explicit default stays given: apply_animation sets the flag)."""

    def update(self, _context):
        if not _quiet:
            setattr(self, f"{name}_given", getattr(self, name) != default)

    return update


def _easing_parameter(name: str) -> FloatProperty:
    default, lo, hi = EASING_PARAMETERS[name]
    return FloatProperty(
        name=name.capitalize(),
        description=f"{_PARAMETER_DESCRIPTIONS[name]} (from {lo:g} to {hi:g})",
        default=default,
        soft_min=lo,
        soft_max=hi,
        precision=5,
        step=1,
        update=_live(),
    )


def _tcb_value(name: str) -> FloatProperty:
    return FloatProperty(
        name=name.capitalize(),
        description=f"Kochanek-Bartels {name} at this key (-1 to 1), overriding the animation's",
        default=0.0,
        soft_min=-1.0,
        soft_max=1.0,
        update=_live(_option_given(name)),
    )


def _tcb_given(name: str) -> BoolProperty:
    return BoolProperty(name=f"Key {name.capitalize()}", description=f"This key sets its own {name}", update=_live())


def _velocity(name: str, description: str) -> FloatVectorProperty:
    # With a unit the precision is significant digits, as for the location.
    return FloatVectorProperty(
        name=name, description=description, size=3, subtype="VELOCITY", unit="VELOCITY", precision=6, update=_live()
    )


def on_show_guides_changed(self, _context):
    """The Guides toggle (and Handles, Path Frames): draw the guides of the panel's keys, or remove them. Keys the
    validator refuses leave no guides and their reason in ``guides_error``, which the Guides panel shows; drawing or
    switching off clears it."""
    scene = self.id_data
    self.guides_error = ""
    if not self.show_guides:
        guides.remove_guides(scene)
        return
    try:
        animation = animation_from_settings(self)
    except PresetError as exc:
        guides.remove_guides(scene)
        self.guides_error = panel_error(exc)
        return
    guides.show_guides(scene, animation, handles=self.show_handles, frames=self.show_frames)


def euler_degrees(quaternion, order: str) -> list[float]:
    """Euler angles (degrees, Blender's convention) of a quaternion, for display; the identity for a zero one."""
    q = np.array(tuple(quaternion), dtype=float)
    if not np.linalg.norm(q) > 1e-12:
        return [0.0, 0.0, 0.0]
    return np.degrees(rotations.to_euler(rotations.normalize(q), order=order)).tolist()


# --------------------------------------------------------------------------------------------------------------------


class CANIM_PG_key(bpy.types.PropertyGroup):
    # Plain seconds rather than the TIME_ABSOLUTE unit, which shows "639 ms" and cuts off in the narrow list.
    time: FloatProperty(
        name="Time (s)",
        description="Time of the key in seconds (the list stays sorted by time)",
        min=0.0,
        precision=4,
        step=10,
        update=_time_changed,
    )
    # With a unit Blender reads the precision as significant digits: 6 shows 4 decimals up to 99.9999 m (trailing zeros
    # dropped), so a keyed 1.1234 m reads 1.1234 m, not 1.12 m.
    location: FloatVectorProperty(
        name="Location", size=3, subtype="TRANSLATION", unit="LENGTH", precision=6, update=_live()
    )
    rotation_input: EnumProperty(name="Orientation", items=ROTATION_INPUT_ITEMS, default="EULER", update=_live())
    # Degrees, not radians: what the user and the preset typed is kept exactly (359 stays 359).
    euler: FloatVectorProperty(
        name="Euler °",
        description="Euler angles in degrees (°), Blender's convention",
        size=3,
        subtype="XYZ",
        precision=3,
        step=100,
        update=_live(_euler_changed),
    )
    euler_order: EnumProperty(name="Mode", items=EULER_ORDER_ITEMS, default="XYZ", update=_live(_order_changed))
    quaternion: FloatVectorProperty(
        name="Quaternion",
        description="The key's orientation (w, x, y, z); kept in step with the Euler angles",
        size=4,
        subtype="QUATERNION",
        default=(1.0, 0.0, 0.0, 0.0),
        precision=5,
        update=_live(_quaternion_changed),
    )
    use_scale: BoolProperty(
        name="Scale",
        description="The key sets a scale (otherwise it holds the previous key's)",
        default=False,
        update=_live(),
    )
    scale: FloatVectorProperty(
        name="Scale", size=3, subtype="XYZ", default=(1.0, 1.0, 1.0), precision=4, update=_live()
    )
    easing: EnumProperty(
        name="Easing",
        description="Easing of the segment that starts at this key",
        items=KEY_EASING_ITEMS,
        update=_live(),
    )
    easing_overshoot: _easing_parameter("overshoot")
    easing_amplitude: _easing_parameter("amplitude")
    easing_period: _easing_parameter("period")
    # Version 2: per-key control of the curve through the keys.
    interpolation: EnumProperty(
        name="Segment",
        description="How the segment that starts at this key runs to the next key",
        items=SEGMENT_ITEMS,
        default="curve",
        update=_live(_choice_given("interpolation", "curve")),
    )
    interpolation_given: BoolProperty(options={"HIDDEN"}, update=_live())
    tangent: EnumProperty(
        name="Tangent",
        description="The tangent of the curve at this key",
        items=TANGENT_ITEMS,
        default="auto",
        update=_live(_choice_given("tangent", "auto")),
    )
    tangent_given: BoolProperty(options={"HIDDEN"}, update=_live())
    use_velocity: BoolProperty(
        name="Velocity",
        description="Set the velocity at this key (m/s): it replaces the tangent and is the final motion's velocity",
        update=_live(),
    )
    velocity: _velocity("Velocity", "The velocity at this key, both sides (m/s)")
    velocity_broken: BoolProperty(
        name="Broken",
        description="Set the arriving and the leaving velocity apart: a kink with chosen directions and speeds",
        update=_live(),
    )
    use_in_velocity: BoolProperty(name="In", description="Set the velocity arriving at this key", update=_live())
    in_velocity: _velocity("In Velocity", "The velocity arriving at this key (m/s)")
    use_out_velocity: BoolProperty(name="Out", description="Set the velocity leaving this key", update=_live())
    out_velocity: _velocity("Out Velocity", "The velocity leaving this key (m/s)")
    use_scale_velocity: BoolProperty(
        name="Scale Velocity",
        description="Set the rate of change of the scale at this key (1/s, both sides)",
        update=_live(),
    )
    scale_velocity: FloatVectorProperty(
        name="Scale Velocity",
        description="The scale's rate of change at this key (per second, both sides)",
        size=3,
        subtype="XYZ",
        precision=4,
        update=_live(),
    )
    tension: _tcb_value("tension")
    continuity: _tcb_value("continuity")
    bias: _tcb_value("bias")
    tension_given: _tcb_given("tension")
    continuity_given: _tcb_given("continuity")
    bias_given: _tcb_given("bias")


class CANIM_PG_settings(bpy.types.PropertyGroup):
    name: StringProperty(
        name="Name",
        description="Animation name: lower-case letters, digits and _ (actions are NAME.interpolating / "
        "NAME.approximating, the preset file NAME.json)",
        default="my_animation",
    )
    description: StringProperty(name="Description", default="")
    avatar: PointerProperty(name="Avatar", type=bpy.types.Object, description="The object the animations play on")
    avatar_shape: EnumProperty(name="Shape", items=SHAPE_ITEMS, default="sphere")
    avatar_size: FloatProperty(name="Size", default=1.0, min=0.001, soft_max=10.0, unit="LENGTH")

    keys: CollectionProperty(type=CANIM_PG_key)
    key_index: IntProperty(name="Active Key", default=0, min=0)

    interpolating: EnumProperty(name="Through", items=INTERPOLATING_ITEMS, default="catmull_rom", update=_live())
    approximating: EnumProperty(name="Near", items=APPROXIMATING_ITEMS, default="bspline", update=_live())
    tension: FloatProperty(
        name="Tension", default=0.0, soft_min=-1.0, soft_max=1.0, update=_live(_option_given("tension"))
    )
    continuity: FloatProperty(
        name="Continuity", default=0.0, soft_min=-1.0, soft_max=1.0, update=_live(_option_given("continuity"))
    )
    bias: FloatProperty(name="Bias", default=0.0, soft_min=-1.0, soft_max=1.0, update=_live(_option_given("bias")))
    # Whether the preset (or the user) gave each option, so an untouched default is not written into a saved preset.
    tension_given: BoolProperty(options={"HIDDEN"})
    continuity_given: BoolProperty(options={"HIDDEN"})
    bias_given: BoolProperty(options={"HIDDEN"})
    easing: EnumProperty(
        name="Easing",
        description="The easing of every segment whose key gives none",
        items=EASING_ITEMS,
        default="linear",
        update=_live(),
    )
    easing_overshoot: _easing_parameter("overshoot")
    easing_amplitude: _easing_parameter("amplitude")
    easing_period: _easing_parameter("period")
    constant_speed: BoolProperty(
        name="Constant Speed",
        description="Re-time the path so the avatar moves at constant speed (no easing)",
        update=_live(),
    )
    loop: EnumProperty(
        name="Loop", description="How the clip repeats", items=LOOP_ITEMS, default="none", update=_live()
    )
    repeat: IntProperty(
        name="Repeat",
        description="Cycles baked (Ping-pong: each there-and-back is one); only with a loop",
        default=1,
        min=1,
        max=limits.MAX_FRAMES,
        soft_max=20,
        update=_live(),
    )
    rotation_mode: EnumProperty(name="Rotation", items=ROTATION_MODE_ITEMS, default="slerp", update=_live())
    # Follow Path's options (the preset's rotation.forward_axis, up, frame, bank, max_bank, offset_interpolation).
    forward_axis: EnumProperty(
        name="Forward",
        description="The avatar's axis that points along the path (Follow Path only)",
        items=FORWARD_AXIS_ITEMS,
        default="Y",
        update=_live(),
    )
    up: FloatVectorProperty(
        name="Up",
        description="The world direction the avatar's up (local +Z; +Y when forward is Z or -Z) stays nearest to; "
        "with the Minimal frame only the start's (Follow Path only)",
        size=3,
        subtype="XYZ",
        default=(0.0, 0.0, 1.0),
        precision=4,
        update=_live(),
    )
    frame: EnumProperty(
        name="Frame",
        description="How the up is carried along the path (Follow Path only)",
        items=FRAME_ITEMS,
        default="up",
        update=_live(),
    )
    bank: FloatProperty(
        name="Bank",
        description="Roll into the turns: this share of a vehicle's lean atan(v² κ / g) (0: none, 1: all; Follow "
        "Path only)",
        subtype="FACTOR",
        min=0.0,
        max=1.0,
        default=0.0,
        update=_live(),
    )
    # Degrees, as the preset gives it (an ANGLE property would hold radians and change 30 to 29.999998).
    max_bank: FloatProperty(
        name="Max Bank °",
        description="The bank's cap in degrees, 0 to 90 (Follow Path only)",
        min=0.0,
        max=90.0,
        default=90.0,
        precision=2,
        step=100,
        update=_live(),
    )
    offset_interpolation: EnumProperty(
        name="Offsets",
        description="How the keys' orientations, offsets in the path's frame, are interpolated (Follow Path only)",
        items=OFFSET_MODE_ITEMS,
        default="slerp",
        update=_live(),
    )
    euler_order: EnumProperty(
        name="Euler Mode",
        description="Euler mode of the Euler interpolations and the default mode of new keys",
        items=EULER_ORDER_ITEMS,
        default="XYZ",
        update=_live(),
    )
    fps: FloatProperty(name="FPS", default=24.0, min=0.01, max=1000.0, precision=3, step=100, update=_live())
    key_mode: EnumProperty(
        name="Key Mode",
        description="How the bake writes the actions' keys",
        items=KEY_MODE_ITEMS,
        default="sampled",
    )

    last_preset: StringProperty(name="Preset", description="The preset loaded last", default="")
    last_report: StringProperty(name="Last Bake", default="")
    show_guides: BoolProperty(
        name="Show Guides",
        description="Draw both paths, the keys and the control polygons in the viewport (never rendered or exported)",
        default=False,
        update=on_show_guides_changed,
    )
    show_handles: BoolProperty(
        name="Tangent Handles",
        description="Also draw each Bezier piece's tangent handles with the guides",
        default=False,
        update=on_show_guides_changed,
    )
    show_frames: BoolProperty(
        name="Path Frames",
        description="Also draw the avatar's axes (forward, up, side) every few frames along the path through the keys, "
        "as the bake will turn it",
        default=False,
        update=on_show_guides_changed,
    )
    guides_error: StringProperty(
        name="Guides Error",
        description="Why Show Guides drew nothing (the keys the validator refuses); empty while guides are drawn",
        default="",
    )
    live: BoolProperty(
        name="Live",
        description="Re-bake (sampled keys) and redraw the guides after every change of a key, in the list or by "
        "moving, rotating or scaling its marker (Bake still writes the chosen key mode)",
        default=False,
        update=_on_live_changed,
    )
    live_report: StringProperty(name="Live Report", description="What the last live re-bake did", default="")


CLASSES = (CANIM_PG_key, CANIM_PG_settings)

# --------------------------------------------------------------------------------------------------------------------
# Helpers shared by the operators, the panel and the tests


#: A frame number within this of a whole number is shown as that whole frame.
WHOLE_FRAME_TOL = 1e-4


def scene_fps(scene: bpy.types.Scene) -> float:
    """The rate the scene plays at (the bake sets it to the animation's; until then it may differ)."""
    return scene.render.fps / scene.render.fps_base


def animation_fps(settings: CANIM_PG_settings) -> float:
    """The animation's frame rate as the bake reads it (``settings.fps``, float32 shortened: 29.97 stays 29.97). Key
    times and frames convert with this, never with the scene's rate, which only follows it at the bake."""
    return _f(settings.fps)


def frame_label(time: float, fps: float, *, prefix: str = "frame") -> str:
    """The frame ``time`` (s) falls on at ``fps`` (the animation's, ``settings.fps``): ``"frame 12"`` on a whole frame,
    ``"frame 18.75"`` between frames. The panel's key list uses ``prefix="f"``."""
    frame = time * fps
    whole = round(frame)
    return f"{prefix} {whole}" if abs(frame - whole) < WHOLE_FRAME_TOL else f"{prefix} {frame:.2f}"


def key_words(message: str) -> str:
    """A validator message in the panel's words: its JSON paths count keys from 0, the key list from 1."""
    return re.sub(r"keys\[(\d+)\]", lambda m: f"key {int(m.group(1)) + 1}", message)


def panel_error(exc: PresetError) -> str:
    """What the panel says about keys the validator refuses, for the bake and the guides alike:
    ``"key 3.time: times must strictly increase ..."`` (keys counted from 1, as the list shows them)."""
    return key_words(f"{exc.path}: {exc.reason}")


def key_index(key: CANIM_PG_key) -> int:
    """The index of ``key`` in its collection (from its RNA path ``canim.keys[i]``)."""
    path = key.path_from_id()
    return int(path[path.rindex("[") + 1 : path.rindex("]")])


def sort_keys(settings: CANIM_PG_settings, *, follow: int | None = None) -> None:
    """Stable-sort the key list by time; the key at ``follow`` (default: the active one) stays the active key."""
    keys = settings.keys
    follow = settings.key_index if follow is None else follow
    order = sorted(range(len(keys)), key=lambda i: (keys[i].time, i))
    if order == list(range(len(keys))):
        return
    with quiet():
        current = list(range(len(keys)))  # current[p] = original index of the item now at p
        for target, original in enumerate(order):
            at = current.index(original)
            if at != target:
                keys.move(at, target)
                current.insert(target, current.pop(at))
        if 0 <= follow < len(keys):
            settings.key_index = order.index(follow)


def _f(value) -> float:
    """A float32 property value as the shortest decimal that reads back the same (0.1 stays 0.1, not 0.10000000149)."""
    return float(str(np.float32(value)))


def _vec(values) -> list[float]:
    return [_f(v) for v in values]


class Reason(NamedTuple):
    """Why a per-key field does not apply where it is: ``refused`` (the loader would refuse it: drawn disabled, not
    written) or not (it has no effect there: drawn inactive, written as given)."""

    text: str
    refused: bool


NATURAL_TANGENTS = "natural takes its tangents from the whole curve"
MONOTONE_TANGENTS = "monotone clamps every key's tangent already"
TCB_NEEDS_KB = "per-key TCB needs Kochanek-Bartels"
LAST_KEY_SEGMENT = "the last key starts no segment"
#: The fields :func:`key_field_reasons` speaks of (``velocity`` is the toggle and both-sides vector; ``tcb`` all three).
KEY_FIELDS = ("interpolation", "easing", "tangent", "velocity", "in_velocity", "out_velocity", "scale_velocity", "tcb")


def key_field_reasons(settings: CANIM_PG_settings, index: int, *, keys=None) -> dict[str, Reason]:
    """For key ``index``: the :data:`KEY_FIELDS` that do not apply there, each with its :class:`Reason`. The refusals
    follow the loader's rules; the rest say where the curve does not use a field (so nothing is ignored silently).
    ``keys``: ``list(settings.keys)``, for callers that go over every key (a collection's ``[i]`` walks its list)."""
    keys = list(settings.keys) if keys is None else keys
    n, key = len(keys), keys[index]
    family, loop = settings.interpolating, settings.loop == "cycle"  # only a cycle closes the path
    last = index == n - 1
    reasons: dict[str, Reason] = {}

    def add(field_name: str, text: str, refused: bool = False) -> None:
        reasons.setdefault(field_name, Reason(text, refused))

    if last:
        add("interpolation", LAST_KEY_SEGMENT, True)
        add("easing", LAST_KEY_SEGMENT)
    elif key.interpolation == "step":
        add("easing", "a step holds the pose until the next key: no easing")
    if family == "natural":
        add("tangent", NATURAL_TANGENTS, True)
        add("velocity", NATURAL_TANGENTS, True)
    elif family == "monotone":
        add("tangent", MONOTONE_TANGENTS, True)
    if key.use_velocity:
        add("tangent", "a velocity replaces the tangent", True)
    if family != "kochanek_bartels":
        add("tcb", TCB_NEEDS_KB, True)
    shaping = ("tangent", "velocity", "in_velocity", "out_velocity", "scale_velocity", "tcb")
    if loop and last:
        for name in shaping:
            add(name, "in a loop the last key is the seam: key 1's tangent, velocities and TCB apply there")
        return reasons
    # The segments arriving at and leaving the key (None: none at an open end; a loop's first key arrives by the seam,
    # the segment that starts at the key before the seam).
    before = keys[index - 1].interpolation if index > 0 else (keys[n - 2].interpolation if loop and n > 1 else None)
    after = key.interpolation if not last else None
    for side, kind, end in (("in", before, "first"), ("out", after, "last")):
        if kind is None:
            verb = "arrives at" if side == "in" else "leaves"
            add(f"{side}_velocity", f"nothing {verb} the {end} key of an open path")
        elif kind != "curve":
            add(f"{side}_velocity", f"the {kind} segment {'arriving' if side == 'in' else 'leaving'} takes its chord")
    if "curve" not in (before, after) and (before or after):
        straight = "the segments at this key are straight (linear / step): they take their chords"
        for name in shaping:
            add(name, straight)
    if key.use_velocity and "velocity" not in reasons:
        add("tcb", "the velocity replaces the TCB tangent here")
    elif key.tangent != "auto" and "tangent" not in reasons:
        add("tcb", f"the {key.tangent} tangent replaces TCB here")
    return reasons


def easing_json(holder, kind: str) -> str | dict:
    """An easing's preset JSON from ``holder``'s ``easing_*`` parameter fields: its name while every parameter of its
    family has the default (as :meth:`core.easing.Easing.to_json` writes it), else ``{"kind": ..., parameters}``."""
    family = easings.Easing(kind).family
    params = {name: _f(getattr(holder, f"easing_{name}")) for name in easings.PARAMETERS.get(family, {})}
    if all(value == EASING_PARAMETERS[name][0] for name, value in params.items()):
        return kind
    return {"kind": kind, **params}


def easing_parameters(kind: str) -> tuple[str, ...]:
    """The parameter names of an easing kind (back: overshoot; elastic: amplitude, period; else none)."""
    if kind not in easings.KINDS:
        return ()
    return tuple(easings.PARAMETERS.get(easings.Easing(kind).family, ()))


def _set_easing(holder, easing: easings.Easing | None, *, default: str) -> None:
    holder.easing = default if easing is None else easing.kind
    params = {} if easing is None else easing.params
    for name, (value, _lo, _hi) in EASING_PARAMETERS.items():
        setattr(holder, f"easing_{name}", params.get(name, value))


def key_controls_to_dict(settings: CANIM_PG_settings, index: int, *, keys=None) -> dict:
    """The version-2 fields of key ``index`` as the preset writes them; a refused field (:func:`key_field_reasons`) is
    left out, as the options a family does not read are. ``keys``: as for :func:`key_field_reasons`."""
    keys = list(settings.keys) if keys is None else keys
    key = keys[index]
    reasons = key_field_reasons(settings, index, keys=keys)

    def refused(name: str) -> bool:
        return name in reasons and reasons[name].refused

    entry: dict = {}
    if key.interpolation_given and not refused("interpolation"):
        entry["interpolation"] = key.interpolation
    if key.use_velocity and not refused("velocity"):
        if not key.velocity_broken:
            entry["velocity"] = _vec(key.velocity)
        else:
            for side in ("in", "out"):
                if getattr(key, f"use_{side}_velocity"):
                    entry[f"{side}_velocity"] = _vec(getattr(key, f"{side}_velocity"))
    has_velocity = any(name in entry for name in core_animation.VELOCITY_FIELDS)
    # An explicit "auto" is every family's own tangent (the loader takes it with natural and monotone too).
    if key.tangent_given and (not refused("tangent") or (key.tangent == "auto" and not has_velocity)):
        entry["tangent"] = key.tangent
    if key.use_scale_velocity:
        entry["scale_velocity"] = _vec(key.scale_velocity)
    if not refused("tcb"):
        entry.update({name: _f(getattr(key, name)) for name in TCB_NAMES if getattr(key, f"{name}_given")})
    return entry


def unused_key_fields(settings: CANIM_PG_settings) -> list[tuple[str, list[int]]]:
    """``[(reason, [key numbers from 1]), ...]``: keys whose given tangent, velocity or TCB the curve family refuses
    (so the bake and a saved preset leave them out; the panel keeps them for when the family changes back)."""
    found: dict[str, list[int]] = {}
    if settings.interpolating == "kochanek_bartels":
        return []  # it reads every key's tangent, velocity and TCB (a velocity replacing the tangent is the key's own)
    keys = list(settings.keys)
    for i, key in enumerate(keys):
        given = {
            "tangent": key.tangent_given and key.tangent != "auto" and not key.use_velocity,
            "velocity": key.use_velocity,
            "tcb": any(getattr(key, f"{name}_given") for name in TCB_NAMES),
        }
        if not any(given.values()):
            continue
        reasons = key_field_reasons(settings, i, keys=keys)
        for name, is_given in given.items():
            reason = reasons.get(name)
            if is_given and reason is not None and reason.refused:
                numbers = found.setdefault(reason.text, [])
                if i + 1 not in numbers:
                    numbers.append(i + 1)
    return list(found.items())


def key_problems(settings: CANIM_PG_settings, index: int) -> list[str]:
    """What the loader will refuse about key ``index``'s velocities and steps, in the words the bake reports
    (:func:`panel_error`): an explicit velocity beside a segment with a non-linear easing, and velocities or steps
    with constant speed. Checked here so the key's box says it while the key is edited."""
    keys = list(settings.keys)
    entry = key_controls_to_dict(settings, index, keys=keys)
    path = f"keys[{index}]"
    velocity = next((name for name in core_animation.VELOCITY_FIELDS if name in entry), None)
    problems = []
    if velocity or "scale_velocity" in entry:
        default = settings.easing
        for segment in (index - 1, index):
            if not 0 <= segment < len(keys) - 1:
                continue
            kind = keys[segment].easing if keys[segment].easing != "DEFAULT" else default
            if kind != "linear":
                reason = (
                    f"an explicit velocity is the final motion's; the easing {kind} of segment {segment} "
                    f"(keys[{segment}] to keys[{segment + 1}]) would change it"
                )
                problems.append(key_words(f"{path}.{velocity or 'scale_velocity'}: {reason}"))
                break
    if settings.constant_speed and (velocity or entry.get("interpolation") == "step"):
        reason = "position.constant_speed re-times the whole path: no velocities or steps with it"
        problems.append(key_words(f"{path}.{velocity or 'interpolation'}: {reason}"))
    return problems


#: The animation-wide fields :func:`curve_field_reasons` speaks of: the repeat and Follow Path's options.
CURVE_FIELDS = ("repeat", *core_animation.PATH_FRAME_FIELDS)
REPEAT_NEEDS_LOOP = "repeat repeats a loop: choose Cycle, Ping-pong or Offset"
PATH_FRAME_NEEDS_FOLLOW_PATH = "the path-frame options need the rotation Follow Path"
NO_BANK = "no bank: nothing to cap"
NO_OFFSETS = "no key turns the avatar in the path's frame: no offsets to interpolate"
#: The loader's refusal (core.animation), in its words: the panel says it before the bake does.
PING_PONG_FOLLOW_PATH = (
    "loop: ping_pong with follow_path would turn the avatar round in one frame at each end; use cycle"
)
#: Under Up when the frame is Minimal: the up vector is not ignored there, it sets the start.
MINIMAL_UP_NOTE = (
    "Minimal frame: the up vector sets only the start (the first frame's up is the nearest to it); from there "
    "the frame turns as little as the path allows"
)
#: What each loop mode asks of the keys, said under the Loop field.
LOOP_NOTES = {
    "cycle": "The last key must repeat the first",
    "ping_pong": "The first and the last key on whole frames; each there-and-back is one repeat",
    "offset": "The first and the last key on whole frames; each cycle goes on from where the last one ended",
}


def _turns(key: CANIM_PG_key) -> bool:
    """The key gives an orientation other than the identity (an offset in the path's frame under Follow Path)."""
    if key.rotation_input == "HOLD":
        return False
    return abs(abs(float(key.quaternion[0])) - 1.0) > 1e-7 or any(abs(float(c)) > 1e-7 for c in key.quaternion[1:])


def curve_field_reasons(settings: CANIM_PG_settings) -> dict[str, Reason]:
    """The :data:`CURVE_FIELDS` that do not apply, each with its :class:`Reason` (as :func:`key_field_reasons` does
    for a key's): refused (drawn disabled, not written) are the repeat without a loop and the path-frame options
    without Follow Path; of no effect (drawn inactive, written as given) the bank's cap without a bank and the
    offsets' interpolation when no key turns the avatar."""
    reasons: dict[str, Reason] = {}
    if settings.loop == "none":
        reasons["repeat"] = Reason(REPEAT_NEEDS_LOOP, True)
    if settings.rotation_mode != "follow_path":
        for name in core_animation.PATH_FRAME_FIELDS:
            reasons[name] = Reason(PATH_FRAME_NEEDS_FOLLOW_PATH, True)
        return reasons
    if _f(settings.bank) == 0.0:
        reasons["max_bank"] = Reason(NO_BANK, False)
    if not any(_turns(key) for key in settings.keys):
        reasons["offset_interpolation"] = Reason(NO_OFFSETS, False)
    return reasons


def curve_problems(settings: CANIM_PG_settings) -> list[str]:
    """What the loader will refuse of the Curves panel's loop and rotation together, in the words the bake reports
    (:func:`panel_error`), so the panel says it while they are chosen."""
    if settings.rotation_mode == "follow_path" and settings.loop == "ping_pong":
        return [PING_PONG_FOLLOW_PATH]
    return []


def path_frame_to_dict(settings: CANIM_PG_settings) -> dict:
    """Follow Path's options as the preset's ``rotation`` writes them (every one, as ``core.animation.to_dict``
    does); nothing under another rotation mode (the loader refuses them there)."""
    if settings.rotation_mode != "follow_path":
        return {}
    return core_animation.path_frame_dict(
        settings.forward_axis,
        up=_vec(settings.up),
        frame=settings.frame,
        bank=_f(settings.bank),
        max_bank=_f(settings.max_bank),
        offset_interpolation=settings.offset_interpolation,
    )


def settings_to_dict(settings: CANIM_PG_settings, *, name: str | None = None, version: int | None = None) -> dict:
    """The preset JSON object described by the panel (not validated: :func:`animation_from_settings` does that);
    ``version``: as :func:`core.animation.preset_dict` (default: chosen by the fields used)."""
    interpolating, approximating = settings.interpolating, settings.approximating
    applicable = set(splines.FAMILY_OPTIONS.get(interpolating, ())) | set(splines.FAMILY_OPTIONS.get(approximating, ()))
    options = {
        option: _f(getattr(settings, option))
        for option in OPTION_NAMES
        if option in applicable and getattr(settings, f"{option}_given")
    }
    items = list(settings.keys)
    keys = [
        core_animation.key_dict(
            _f(key.time),
            _vec(key.location),
            euler=_vec(key.euler) if key.rotation_input == "EULER" else None,
            order=key.euler_order,
            quaternion=_vec(key.quaternion) if key.rotation_input == "QUATERNION" else None,
            scale=_vec(key.scale) if key.use_scale else None,
            easing=easing_json(key, key.easing) if key.easing != "DEFAULT" else None,
            **key_controls_to_dict(settings, index, keys=items),
        )
        for index, key in enumerate(items)
    ]
    return core_animation.preset_dict(
        settings.name if name is None else name,
        keys,
        description=settings.description,
        shape=settings.avatar_shape,
        size=_f(settings.avatar_size),
        fps=animation_fps(settings),
        loop={"none": False, "cycle": True}.get(settings.loop, settings.loop),
        repeat=settings.repeat if settings.loop != "none" else 1,
        interpolating=interpolating,
        approximating=approximating,
        options=options,
        constant_speed=settings.constant_speed,
        rotation=settings.rotation_mode,
        euler_order=settings.euler_order,
        path_frame=path_frame_to_dict(settings) or None,
        easing=easing_json(settings, settings.easing),
        version=version,
    )


def animation_from_settings(settings: CANIM_PG_settings, *, name: str | None = None) -> core_animation.Animation:
    """Validate the panel through the preset loader; raises :class:`~core.animation.PresetError` naming the field."""
    data = settings_to_dict(settings, name=name, version=core_animation.VERSION)  # validated at once: no file
    return core_animation.from_dict(data, source="panel")


def apply_animation(settings: CANIM_PG_settings, animation: core_animation.Animation) -> None:
    """Put ``animation`` (keys and settings) into the panel, keeping per key how its rotation and scale were given."""
    with quiet():
        settings.name = animation.name
        settings.description = animation.description
        settings.avatar_shape = animation.avatar_shape
        settings.avatar_size = animation.avatar_size
        settings.fps = animation.fps
        settings.loop = animation.loop_mode
        settings.repeat = animation.repeat
        settings.interpolating = animation.interpolating
        settings.approximating = animation.approximating
        for option in OPTION_NAMES:
            setattr(settings, option, animation.options.get(option, 0.0))
            setattr(settings, f"{option}_given", option in animation.options)
        settings.constant_speed = animation.constant_speed
        settings.rotation_mode = animation.rotation_mode
        settings.euler_order = animation.euler_order
        frame = animation.path_frame or path_frames.PathFrame()  # the defaults, for a switch to Follow Path
        for name in core_animation.PATH_FRAME_FIELDS:
            setattr(settings, name, getattr(frame, name))
        _set_easing(settings, animation.easing, default="linear")
        settings.keys.clear()
        for key in animation.keys:
            item = settings.keys.add()
            item.time = key.time
            item.location = key.location
            item.quaternion = key.rotation
            item.euler_order = key.euler_order or animation.euler_order
            # A held orientation holds the previous key's Euler angles too (the loader keeps them): still a hold.
            if not key.rotation_given:
                item.rotation_input = "HOLD"
            else:
                item.rotation_input = "EULER" if key.euler is not None else "QUATERNION"
            if key.euler is not None:
                item.euler = key.euler
            else:
                item.euler = euler_degrees(key.rotation, item.euler_order)
            item.use_scale = key.scale_given
            item.scale = key.scale
            _set_easing(item, key.easing, default="DEFAULT")
            _apply_controls(item, key)
        settings.key_index = 0


def _apply_controls(item: CANIM_PG_key, key: core_animation.Key) -> None:
    """A key's version-2 fields into its panel item (inside ``quiet()``: each ``_given`` flag set explicitly)."""
    item.interpolation = key.interpolation or "curve"
    item.interpolation_given = key.interpolation is not None
    item.tangent = key.tangent or "auto"
    item.tangent_given = key.tangent is not None
    item.use_velocity = key.in_velocity is not None or key.out_velocity is not None
    item.velocity_broken = key.velocity_broken
    if not key.velocity_broken and key.in_velocity is not None:
        item.velocity = key.in_velocity
    for side in ("in", "out"):
        value = getattr(key, f"{side}_velocity")
        setattr(item, f"use_{side}_velocity", key.velocity_broken and value is not None)
        setattr(item, f"{side}_velocity", value if value is not None else (0.0, 0.0, 0.0))
    item.use_scale_velocity = key.scale_velocity is not None
    item.scale_velocity = key.scale_velocity if key.scale_velocity is not None else (0.0, 0.0, 0.0)
    for name, value in zip(TCB_NAMES, key.tcb, strict=True):
        setattr(item, name, 0.0 if value is None else value)
        setattr(item, f"{name}_given", value is not None)
