"""The panel's data: ``scene.canim`` (:class:`CANIM_PG_settings`) holding the key list (:class:`CANIM_PG_key`), their
update callbacks and the small helpers the operators and the panel share.

The properties mirror the preset format (version 2: per-key segment, tangent, velocities, TCB and easing with its
parameters; the loop modes and repeat; follow_path with its path-frame options) one to one; converting them to and
from a preset, and which fields apply where, is :mod:`.preset_conversion`; the enum items are :mod:`.items`. Nothing
is computed here beyond the Euler <-> quaternion display sync, and that goes through
:mod:`canned_animations.core.rotations`.
"""

from __future__ import annotations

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
from ..core import limits, rotations
from ..core.animation import PresetError
from . import live_queue, preset_conversion, values
from .items import (
    APPROXIMATING_ITEMS,
    EASING_ITEMS,
    EASING_PARAMETERS,
    EULER_ORDER_ITEMS,
    FORWARD_AXIS_ITEMS,
    FRAME_ITEMS,
    INTERPOLATING_ITEMS,
    KEY_EASING_ITEMS,
    KEY_MODE_ITEMS,
    LOOP_ITEMS,
    OFFSET_MODE_ITEMS,
    PARAMETER_DESCRIPTIONS,
    ROTATION_INPUT_ITEMS,
    ROTATION_MODE_ITEMS,
    SEGMENT_ITEMS,
    SHAPE_ITEMS,
    TANGENT_ITEMS,
)
from .preset_conversion import animation_from_settings, current_handles, panel_error
from .values import euler_degrees, quiet

# --------------------------------------------------------------------------------------------------------------------
# Update callbacks. Python assignments fire them too, so bulk changes (loading a preset) run inside ``quiet()``.


def _euler_changed(self, _context):
    if values.quieted():
        return
    with quiet():
        self.quaternion = rotations.from_euler(np.radians(tuple(self.euler)), order=self.euler_order).tolist()


def _order_changed(self, _context):
    # As Blender does when an object's rotation mode changes: keep the orientation, re-express the angles.
    if values.quieted():
        return
    with quiet():
        self.euler = euler_degrees(self.quaternion, self.euler_order)


def _quaternion_changed(self, _context):
    if values.quieted():
        return
    with quiet():
        self.euler = euler_degrees(self.quaternion, self.euler_order)


def _time_changed(self, context):
    if values.quieted():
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
        if not values.quieted():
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
        if not values.quieted():
            setattr(self, f"{name}_given", True)

    return update


def _choice_given(name, default):
    """An enum whose default is also a value a preset may give: a user's choice marks it given unless it is the
    default (a preset's explicit default stays given: apply_animation sets the flag)."""

    def update(self, _context):
        if not values.quieted():
            setattr(self, f"{name}_given", getattr(self, name) != default)

    return update


def _easing_parameter(name: str) -> FloatProperty:
    default, lo, hi = EASING_PARAMETERS[name]
    return FloatProperty(
        name=name.capitalize(),
        description=f"{PARAMETER_DESCRIPTIONS[name]} (from {lo:g} to {hi:g})",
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


def _handles_toggled(self, _context):
    """Weighted Handles ticked: start from the handles the key's curve has now (the curve does not change)."""
    if values.quieted() or not self.use_handles:
        return
    settings = self.id_data.canim
    with quiet():
        current_handles(settings, key_index(self))


def _handle_time(side: str, where: str) -> FloatProperty:
    return FloatProperty(
        name=f"{side} Length (s)",
        description=f"How far {where} the key the {side.lower()} handle reaches, in seconds (its weight)",
        default=0.1,
        min=1e-4,
        soft_max=10.0,
        precision=4,
        step=1,
        update=_live(),
    )


def _handle_offset(side: str) -> FloatVectorProperty:
    return FloatVectorProperty(
        name=f"{side} Handle",
        description=f"Where the {side.lower()} handle's end is, relative to the key's location",
        size=3,
        subtype="TRANSLATION",
        unit="LENGTH",
        precision=6,
        update=_live(),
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
    weighted = preset_conversion.handle_points(self)
    guides.show_guides(scene, animation, handles=self.show_handles, frames=self.show_frames, weighted=weighted)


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
    # Weighted (free-length) handles of the location: each side's time before / after the key and where its end is
    # relative to the key's location (the preset then carries the location as F-curves with FREE handles).
    use_handles: BoolProperty(
        name="Weighted Handles",
        description="Give this key free-length Bezier handles (Blender's FREE handles): ticking it starts from the "
        "handles the curve has now",
        update=_live(_handles_toggled),
    )
    handle_left_time: _handle_time("In", "before")
    handle_left: _handle_offset("In")
    handle_right_time: _handle_time("Out", "after")
    handle_right: _handle_offset("Out")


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
    # The artist's own curves (preset format 3 "curves", from Keys from Action or a preset file): their JSON, where
    # they came from, and the keys' poses when they were taken (preset_conversion.curves_mismatch compares them).
    # Saved in the .blend and restored by undo with the rest of the panel.
    artist_curves: StringProperty(
        name="Artist's Curves",
        description="The artist's own F-curves (preset JSON) that give the interpolating motion",
        default="",
        options={"HIDDEN"},
    )
    artist_source: StringProperty(
        name="Curves From", description="Where the artist's curves came from", default="", options={"HIDDEN"}
    )
    artist_keys: StringProperty(
        name="Keys of the Curves",
        description="The key poses the artist's curves were taken with (JSON)",
        default="",
        options={"HIDDEN"},
    )


CLASSES = (CANIM_PG_key, CANIM_PG_settings)

# --------------------------------------------------------------------------------------------------------------------
# Helpers shared by the operators, the panel and the tests


#: A frame number within this of a whole number is shown as that whole frame.
WHOLE_FRAME_TOL = 1e-4


def scene_fps(scene: bpy.types.Scene) -> float:
    """The rate the scene plays at (the bake sets it to the animation's; until then it may differ)."""
    return scene.render.fps / scene.render.fps_base


def frame_label(time: float, fps: float, *, prefix: str = "frame") -> str:
    """The frame ``time`` (s) falls on at ``fps`` (the animation's, ``settings.fps``): ``"frame 12"`` on a whole frame,
    ``"frame 18.75"`` between frames. The panel's key list uses ``prefix="f"``."""
    frame = time * fps
    whole = round(frame)
    return f"{prefix} {whole}" if abs(frame - whole) < WHOLE_FRAME_TOL else f"{prefix} {frame:.2f}"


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
