"""The panel's data: ``scene.canim`` (:class:`CANIM_PG_settings`) holding the key list (:class:`CANIM_PG_key`).

The properties mirror preset format v1 one to one, so a preset loaded into the panel and saved again gives the same
JSON (:func:`apply_animation` / :func:`settings_to_dict`). Nothing is computed here beyond the Euler <-> quaternion
display sync, and that goes through :mod:`canned_animations.core.rotations`.
"""

from __future__ import annotations

import contextlib
import re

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
from ..core import rotations, splines, timing
from ..core.animation import PresetError

_LABELS = {
    "catmull_rom": "Catmull-Rom",
    "kochanek_bartels": "Kochanek-Bartels",
    "bspline": "B-spline",
    "euler_shortest": "Euler (shortest)",
    "slerp": "Slerp",
    "squad": "Squad",
}
_DESCRIPTIONS = {
    "linear": "Straight segments between the keys",
    "catmull_rom": "Smooth cubic through the keys, tangents from the neighbours",
    "cardinal": "Catmull-Rom with a tension (1 = straight, 0 = Catmull-Rom)",
    "kochanek_bartels": "Cardinal with continuity and bias (TCB spline)",
    "natural": "C2 cubic spline through the keys (zero curvature at the ends)",
    "bezier": "One Bezier curve of degree K-1: the keys are its control points",
    "bspline": "Clamped cubic B-spline: the keys are its control points (C2)",
    "slerp": "Constant angular speed between keys (shortest arc)",
    "squad": "Spherical spline through the key orientations (smooth angular velocity)",
    "euler": "Interpolate the Euler angles as typed (may wobble, shows gimbal effects)",
    "euler_shortest": "Interpolate Euler angles, each angle the short way round",
}
OPTION_NAMES = ("tension", "continuity", "bias")


def _items(names, extra=()):
    """Enum items from the core's names (identifiers are the preset's own strings, so nothing needs mapping)."""
    items = [
        (n, _LABELS.get(n, n.replace("_", " ").capitalize()), _DESCRIPTIONS.get(n, n.replace("_", " "))) for n in names
    ]
    return list(extra) + items


INTERPOLATING_ITEMS = _items(splines.INTERPOLATING)
APPROXIMATING_ITEMS = _items(splines.APPROXIMATING)
EASING_ITEMS = _items(timing.EASINGS)
KEY_EASING_ITEMS = _items(timing.EASINGS, [("DEFAULT", "Default", "The animation's easing")])
ROTATION_MODE_ITEMS = _items(rotations.ROTATION_MODES)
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


def _option_given(name):
    def update(self, _context):
        if not _quiet:
            setattr(self, f"{name}_given", True)

    return update


def on_show_guides_changed(self, _context):
    """The Guides toggle (and Handles): draw the guides of the panel's keys, or remove them. Keys the validator
    refuses leave no guides and their reason in ``guides_error``, which the Guides panel shows; drawing or switching
    off clears it."""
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
    guides.show_guides(scene, animation, handles=self.show_handles)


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
    location: FloatVectorProperty(name="Location", size=3, subtype="TRANSLATION", unit="LENGTH", precision=6)
    rotation_input: EnumProperty(name="Orientation", items=ROTATION_INPUT_ITEMS, default="EULER")
    # Degrees, not radians: what the user and the preset typed is kept exactly (359 stays 359).
    euler: FloatVectorProperty(
        name="Euler °",
        description="Euler angles in degrees (°), Blender's convention",
        size=3,
        subtype="XYZ",
        precision=3,
        step=100,
        update=_euler_changed,
    )
    euler_order: EnumProperty(name="Mode", items=EULER_ORDER_ITEMS, default="XYZ", update=_order_changed)
    quaternion: FloatVectorProperty(
        name="Quaternion",
        description="The key's orientation (w, x, y, z); kept in step with the Euler angles",
        size=4,
        subtype="QUATERNION",
        default=(1.0, 0.0, 0.0, 0.0),
        precision=5,
        update=_quaternion_changed,
    )
    use_scale: BoolProperty(
        name="Scale", description="The key sets a scale (otherwise it holds the previous key's)", default=False
    )
    scale: FloatVectorProperty(name="Scale", size=3, subtype="XYZ", default=(1.0, 1.0, 1.0), precision=4)
    easing: EnumProperty(
        name="Easing", description="Easing of the segment that starts at this key", items=KEY_EASING_ITEMS
    )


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

    interpolating: EnumProperty(name="Through", items=INTERPOLATING_ITEMS, default="catmull_rom")
    approximating: EnumProperty(name="Near", items=APPROXIMATING_ITEMS, default="bspline")
    tension: FloatProperty(name="Tension", default=0.0, soft_min=-1.0, soft_max=1.0, update=_option_given("tension"))
    continuity: FloatProperty(
        name="Continuity", default=0.0, soft_min=-1.0, soft_max=1.0, update=_option_given("continuity")
    )
    bias: FloatProperty(name="Bias", default=0.0, soft_min=-1.0, soft_max=1.0, update=_option_given("bias"))
    # Whether the preset (or the user) gave each option, so an untouched default is not written into a saved preset.
    tension_given: BoolProperty(options={"HIDDEN"})
    continuity_given: BoolProperty(options={"HIDDEN"})
    bias_given: BoolProperty(options={"HIDDEN"})
    easing: EnumProperty(name="Easing", items=EASING_ITEMS, default="linear")
    constant_speed: BoolProperty(
        name="Constant Speed", description="Re-time the path so the avatar moves at constant speed (no easing)"
    )
    loop: BoolProperty(name="Loop", description="The last key is the seam and repeats the first key")
    rotation_mode: EnumProperty(name="Rotation", items=ROTATION_MODE_ITEMS, default="slerp")
    euler_order: EnumProperty(
        name="Euler Mode",
        description="Euler mode of the Euler interpolations and the default mode of new keys",
        items=EULER_ORDER_ITEMS,
        default="XYZ",
    )
    fps: FloatProperty(name="FPS", default=24.0, min=0.01, max=1000.0, precision=3, step=100)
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
    guides_error: StringProperty(
        name="Guides Error",
        description="Why Show Guides drew nothing (the keys the validator refuses); empty while guides are drawn",
        default="",
    )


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


def settings_to_dict(settings: CANIM_PG_settings, *, name: str | None = None) -> dict:
    """The preset JSON object described by the panel (not validated: :func:`animation_from_settings` does that)."""
    interpolating, approximating = settings.interpolating, settings.approximating
    applicable = set(splines.FAMILY_OPTIONS.get(interpolating, ())) | set(splines.FAMILY_OPTIONS.get(approximating, ()))
    options = {
        option: _f(getattr(settings, option))
        for option in OPTION_NAMES
        if option in applicable and getattr(settings, f"{option}_given")
    }
    keys = []
    for key in settings.keys:
        entry = {"time": _f(key.time), "location": _vec(key.location)}
        if key.rotation_input == "EULER":
            entry["rotation"] = {"euler": _vec(key.euler), "order": key.euler_order}
        elif key.rotation_input == "QUATERNION":
            entry["rotation"] = {"quaternion": _vec(key.quaternion)}
        if key.use_scale:
            entry["scale"] = _vec(key.scale)
        if key.easing != "DEFAULT":
            entry["easing"] = key.easing
        keys.append(entry)
    fps = animation_fps(settings)
    return {
        "format": core_animation.FORMAT,
        "version": core_animation.VERSION,
        "name": settings.name if name is None else name,
        "description": settings.description,
        "avatar": {"shape": settings.avatar_shape, "size": _f(settings.avatar_size)},
        "fps": int(fps) if fps.is_integer() else fps,
        "loop": settings.loop,
        "position": {
            "interpolating": interpolating,
            "approximating": approximating,
            "options": options,
            "constant_speed": settings.constant_speed,
        },
        "rotation": {"interpolation": settings.rotation_mode, "euler_order": settings.euler_order},
        "timing": {"easing": settings.easing},
        "keys": keys,
    }


def animation_from_settings(settings: CANIM_PG_settings, *, name: str | None = None) -> core_animation.Animation:
    """Validate the panel through the preset loader; raises :class:`~core.animation.PresetError` naming the field."""
    return core_animation.from_dict(settings_to_dict(settings, name=name), source="panel")


def apply_animation(settings: CANIM_PG_settings, animation: core_animation.Animation) -> None:
    """Put ``animation`` (keys and settings) into the panel, keeping per key how its rotation and scale were given."""
    with quiet():
        settings.name = animation.name
        settings.description = animation.description
        settings.avatar_shape = animation.avatar_shape
        settings.avatar_size = animation.avatar_size
        settings.fps = animation.fps
        settings.loop = animation.loop
        settings.interpolating = animation.interpolating
        settings.approximating = animation.approximating
        for option in OPTION_NAMES:
            setattr(settings, option, animation.options.get(option, 0.0))
            setattr(settings, f"{option}_given", option in animation.options)
        settings.constant_speed = animation.constant_speed
        settings.rotation_mode = animation.rotation_mode
        settings.euler_order = animation.euler_order
        settings.easing = animation.easing
        settings.keys.clear()
        for key in animation.keys:
            item = settings.keys.add()
            item.time = key.time
            item.location = key.location
            item.quaternion = key.rotation
            item.euler_order = key.euler_order or animation.euler_order
            if key.euler is not None:
                item.rotation_input = "EULER"
                item.euler = key.euler
            else:
                item.rotation_input = "QUATERNION" if key.rotation_given else "HOLD"
                item.euler = euler_degrees(key.rotation, item.euler_order)
            item.use_scale = key.scale_given
            item.scale = key.scale
            item.easing = key.easing or "DEFAULT"
        settings.key_index = 0
