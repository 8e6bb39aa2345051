"""The panel's choices: the items of every enum property and their labels, from the core's own tables (families,
easings, loop modes, path frames), so a new kind in the core shows up in the panel by itself."""

from __future__ import annotations

from ..core import animation as core_animation
from ..core import easing as easings
from ..core import path_frames, rotations, splines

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
    "auto_clamped": (
        "Blender Auto Clamped",
        "Blender's own handles for a new key (keyframe_insert's Auto Clamped, Continuous Acceleration smoothing), "
        "computed as Blender computes them",
        "HANDLE_AUTOCLAMPED",
    ),
    "vector": (
        "Blender Vector",
        "Blender's Vector handles: each a third of the way towards the neighbouring key",
        "HANDLE_VECTOR",
    ),
}
TANGENT_ITEMS = [(n, *_TANGENT_ITEMS[n], i) for i, n in enumerate(core_animation.TANGENTS)]
#: Easing parameter -> (default, lo, hi), over the families that have one (each name belongs to one family).
EASING_PARAMETERS = {name: spec for family in easings.PARAMETERS.values() for name, spec in family.items()}
PARAMETER_DESCRIPTIONS = {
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
