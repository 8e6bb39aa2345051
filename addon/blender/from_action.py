"""Keys from an artist's action: the location / rotation / scale keys of an object's action as a preset.

One key per frame at which any transform channel has a keyframe (the union over the channels); at each such frame
every channel gives the value Blender evaluates there (``FCurve.evaluate``, so a channel without a keyframe at that
frame still gives its value), a channel the action does not animate the object's own value. The key's time is
``frame / fps`` (the scene's rate), so a bake puts the keys on the artist's frames, fractional ones included.

Carried over:

- rotation in the object's own mode: Euler angles (degrees, the object's order; rotation mode ``euler``, which
  interpolates the angles as Blender does, whole turns included), quaternions (wxyz), axis-angle converted exactly
  to quaternions (a zero axis is the identity, as Blender reads it); quaternion and axis-angle objects turn by
  ``squad`` where any of their rotation keys is Bezier, else by ``slerp`` (the short way round: a quaternion key
  series cannot say "a whole turn");
- how each segment moves, where the channels that move in it agree (channels that hold still there have no say):
  CONSTANT keys become ``step``, LINEAR keys ``linear`` (CONSTANT and LINEAR together: ``linear``), Blender's easing
  interpolations (Sine … Elastic) ``linear`` with that per-key easing, when the channels' keyframes bound exactly
  that segment and their easings are the same; a segment no channel moves in is ``linear`` (it holds). On an Euler
  object a rotation that changes more than one angle, or one by 180° or more, in a segment keeps the angles'
  interpolation (the curve), since a ``linear`` segment turns by slerp.

Not carried over: Bezier handles (the curve through the keys has its own tangents), F-curve modifiers and
extrapolation between the keys (their values at the keys are), the NLA, drivers and constraints. The action itself
is only read.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import easing as core_easing
from ..core import limits, placement
from . import compat, keys

#: The transform channels read, with their component counts (delta transforms are not read).
TRANSFORM_PATHS = {"location": 3, "rotation_euler": 3, "rotation_quaternion": 4, "rotation_axis_angle": 4, "scale": 3}
#: Keyframes of different channels closer than this (frames) are one key: float32 frames of hand-placed keys.
SAME_FRAME = 1e-3
#: Blender's easing interpolations (Keyframe.interpolation) and the core's families.
EASING_FAMILIES = {name.upper(): name for name in core_easing.FAMILIES}
#: Blender's AUTO easing: ease out for these types, ease in for the others (``BKE_fcurve`` / easing.cc).
AUTO_EASES_OUT = ("BACK", "BOUNCE", "ELASTIC")
_DIRECTIONS = {"EASE_IN": "in", "EASE_OUT": "out", "EASE_IN_OUT": "in_out"}
# What one channel says about a segment: nothing (it holds still there, or has no keys on both sides), or a kind.
_NONE, _STEP, _LINEAR, _CURVE, _EASED = -1, 0, 1, 2, 3

_KEY_PROPS = bpy.types.Keyframe.bl_rna.properties


def _enum_names(prop: str) -> np.ndarray:
    """A Keyframe enum's identifiers indexed by their values (foreach_get reads the values)."""
    items = _KEY_PROPS[prop].enum_items
    names = np.full(max(item.value for item in items) + 1, "", dtype=object)
    names[[item.value for item in items]] = [item.identifier for item in items]
    return names


_INTERPOLATION, _EASING = _enum_names("interpolation"), _enum_names("easing")


class ActionKeysError(ValueError):
    """An action whose keys cannot become a preset; the message names the object, the action and the reason."""


@dataclass(frozen=True)
class _Channel:
    """One F-curve of a transform channel with its keyframes read in bulk."""

    fcurve: bpy.types.FCurve
    data_path: str
    index: int
    frames: np.ndarray  # (n,) sorted
    values: np.ndarray  # (n,)
    right_handles: np.ndarray  # (n,) the handles' values
    left_handles: np.ndarray
    interpolation: np.ndarray  # (n,) Keyframe.interpolation identifiers
    easing: np.ndarray  # (n,) Keyframe.easing identifiers
    back: np.ndarray
    amplitude: np.ndarray
    period: np.ndarray

    @property
    def label(self) -> str:
        return f"{self.data_path}[{self.index}]"


def rotation_path(obj: bpy.types.Object) -> str:
    """The data path that turns ``obj`` in its rotation mode (the other rotation channels do not move it)."""
    return keys.rotation_path(obj.rotation_mode)


def object_action(obj: bpy.types.Object) -> bpy.types.Action | None:
    """The action ``obj`` plays (its active action), or None."""
    adt = obj.animation_data
    return adt.action if adt is not None else None


def preset_name(text: str) -> str:
    """A preset name (``[a-z0-9_]+``, short enough for Blender, not a Windows device) made from an object's name."""
    name = re.sub(r"_+", "_", re.sub(r"[^a-z0-9_]", "_", text.lower())).strip("_")[: core_animation.NAME_MAX]
    name = name.rstrip("_") or "action"
    return f"{name}_keys"[-core_animation.NAME_MAX :] if name in limits.WINDOWS_RESERVED else name


def keys_from_action(
    obj: bpy.types.Object,
    *,
    action: bpy.types.Action | None = None,
    scene: bpy.types.Scene | None = None,
    name: str | None = None,
) -> dict:
    """The preset (a version-2 dict, not yet validated: :func:`animation_from_action` does that) of the transform
    keys of ``action`` (default: the one ``obj`` plays) at ``scene``'s frame rate (default: the context's scene)."""
    action = action or object_action(obj)
    if action is None:
        raise ActionKeysError(f"{obj.name} has no action")
    scene = scene or bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    channels = _transform_channels(obj, action)
    frames = _key_frames(obj, action, channels, fps)
    poses = {path: _evaluate(obj, channels, path, frames) for path in ("location", rotation_path(obj), "scale")}
    kinds, eased = _segment_kinds(obj, channels, frames, poses[rotation_path(obj)])
    # (kind, easing) of the segment each key starts; the last key starts none
    segments = [(kind, easing) for kind, easing in zip(kinds, eased, strict=True)] + [("curve", None)]
    keys = [
        core_animation.key_dict(
            float(frame / fps),
            _floats(location),
            scale=_floats(scale),
            interpolation=kind if kind != "curve" else None,
            easing=easing.to_json() if easing is not None else None,
            **rotation,
        )
        for frame, location, rotation, scale, (kind, easing) in zip(
            frames, poses["location"], _rotations(obj, poses[rotation_path(obj)]), poses["scale"], segments, strict=True
        )
    ]
    return _preset(obj, action, keys, fps, name=name, rotation_mode=_rotation_mode(obj, channels, kinds))


def animation_from_action(
    obj: bpy.types.Object,
    *,
    action: bpy.types.Action | None = None,
    scene: bpy.types.Scene | None = None,
    name: str | None = None,
) -> core_animation.Animation:
    """:func:`keys_from_action` validated by the preset loader (a :class:`~core.animation.PresetError` names the key
    and field, its file is ``"OBJECT (action ACTION)"``)."""
    action = action or object_action(obj)
    data = keys_from_action(obj, action=action, scene=scene, name=name)
    return core_animation.from_dict(data, source=f"{obj.name} (action {action.name})")


def _preset(obj, action, keys: list[dict], fps: float, *, name: str | None, rotation_mode: str) -> dict:
    return core_animation.preset_dict(
        name if name is not None else preset_name(obj.name),
        keys,
        description=f"The keys of the action {action.name} of {obj.name}",
        fps=fps,
        rotation=rotation_mode,
        euler_order=obj.rotation_mode if obj.rotation_mode in core_animation.EULER_ORDERS else "XYZ",
    )


def _floats(values) -> list[float]:
    return [float(v) for v in values]


# --------------------------------------------------------------------------------------------------------------------
# Reading the channels


def _transform_channels(obj: bpy.types.Object, action: bpy.types.Action) -> list[_Channel]:
    """The F-curves of ``action`` that move ``obj`` (location, its rotation mode's channel, scale; not muted)."""
    wanted = ("location", rotation_path(obj), "scale")
    fcurves = compat.action_fcurves(action, obj)
    channels = [_read(fc) for fc in fcurves if fc.data_path in wanted and not fc.mute and fc.array_index >= 0]
    channels = [c for c in channels if c.index < TRANSFORM_PATHS[c.data_path] and len(c.frames)]
    if not channels:
        raise ActionKeysError(_no_keys_message(obj, action, fcurves, wanted))
    return channels


def _no_keys_message(obj, action, fcurves, wanted) -> str:
    message = f"the action {action.name} has no location, {wanted[1]} (rotation mode {obj.rotation_mode}) or scale keys"
    others = sorted({fc.data_path for fc in fcurves if fc.data_path in TRANSFORM_PATHS} - set(wanted))
    if others:
        message += f" (it has {', '.join(others)} keys: set the object's rotation mode to use them)"
    elif not fcurves and compat.IS_SLOTTED:
        message += f" for {obj.name} (no F-curves in the slot it plays)"
    return message


def _read(fcurve: bpy.types.FCurve) -> _Channel:
    points = fcurve.keyframe_points
    n = len(points)

    def get(name: str, width: int = 1, dtype=np.float32) -> np.ndarray:
        out = np.empty(n * width, dtype=dtype)
        points.foreach_get(name, out)
        return out.reshape(n, width) if width > 1 else out

    co = get("co", 2).astype(np.float64)
    order = np.argsort(co[:, 0], kind="stable")  # kept sorted by Blender; sorted here so nothing depends on it
    return _Channel(
        fcurve=fcurve,
        data_path=fcurve.data_path,
        index=fcurve.array_index,
        frames=co[order, 0],
        values=co[order, 1],
        right_handles=get("handle_right", 2)[order, 1].astype(np.float64),
        left_handles=get("handle_left", 2)[order, 1].astype(np.float64),
        interpolation=_INTERPOLATION[get("interpolation", dtype=np.int32)[order]],
        easing=_EASING[get("easing", dtype=np.int32)[order]],
        back=get("back")[order].astype(np.float64),
        amplitude=get("amplitude")[order].astype(np.float64),
        period=get("period")[order].astype(np.float64),
    )


def _key_frames(obj, action, channels: list[_Channel], fps: float) -> np.ndarray:
    """The union of the channels' keyframe frames (those within SAME_FRAME merged), checked for the preset's limits."""
    frames = np.concatenate([c.frames for c in channels])
    labels = np.concatenate([[c.label] * len(c.frames) for c in channels])
    order = np.argsort(frames, kind="stable")
    frames, labels = frames[order], labels[order]
    first = np.concatenate(([True], np.diff(frames) > SAME_FRAME))
    union, owners = frames[first], labels[first]
    where = f"{obj.name}'s action {action.name}"
    if union[0] < 0:
        raise ActionKeysError(
            f"{where}: {owners[0]} has a key at frame {union[0]:g}; a preset starts at frame 0 (move the keys)"
        )
    if len(union) < 2:
        raise ActionKeysError(f"{where}: every key is at frame {union[0]:g}; a preset needs keys on 2 frames or more")
    _check_spacing(where, union, owners, fps)
    return union


def _check_spacing(where: str, frames: np.ndarray, owners: np.ndarray, fps: float) -> None:
    spacing = max(limits.MIN_KEY_SPACING_FRAMES, limits.MIN_KEY_SPACING * fps)
    close = np.flatnonzero(np.diff(frames) < spacing)
    if close.size:
        i = int(close[0])
        raise ActionKeysError(
            f"{where}: {owners[i]} has a key at frame {frames[i]:g} and {owners[i + 1]} at frame {frames[i + 1]:g}: "
            f"keys closer than {spacing:g} frame cannot both be kept (move one onto the other)"
        )


def _evaluate(obj: bpy.types.Object, channels: list[_Channel], path: str, frames: np.ndarray) -> np.ndarray:
    """``path``'s components at ``frames`` ``(n, d)``: Blender's evaluation of each animated one, else the object's."""
    values = np.tile(np.asarray(tuple(getattr(obj, path)), dtype=np.float64), (len(frames), 1))
    for channel in channels:
        if channel.data_path == path:
            evaluate = channel.fcurve.evaluate
            values[:, channel.index] = np.fromiter((evaluate(f) for f in frames), dtype=np.float64, count=len(frames))
    return values


def _rotations(obj: bpy.types.Object, values: np.ndarray) -> list[dict]:
    """The preset's rotation of each key: Euler degrees in the object's order, or a quaternion (axis-angle exactly)."""
    mode = obj.rotation_mode
    if mode in core_animation.EULER_ORDERS:
        return [{"euler": _floats(angles), "order": mode} for angles in np.degrees(values)]
    if mode == "AXIS_ANGLE":
        values = placement.axis_angle_quaternions(values)
    return [{"quaternion": _floats(q)} for q in values]


# --------------------------------------------------------------------------------------------------------------------
# How each segment moves


def _segment_kinds(obj, channels: list[_Channel], frames: np.ndarray, rotation: np.ndarray):
    """Per segment (key i to key i + 1): ``"curve"``, ``"linear"`` or ``"step"``, and the easing of an eased linear
    segment (else None), from what the channels that move in it say."""
    starts, ends = frames[:-1], frames[1:]
    votes = np.array([_votes(c, starts, ends) for c in channels])  # (channels, segments)
    easings = [_easings(c, starts, votes[i]) for i, c in enumerate(channels)]
    if obj.rotation_mode in core_animation.EULER_ORDERS:
        _keep_euler_turns(votes, channels, rotation)
    kinds = np.full(len(starts), "curve", dtype=object)
    kinds[_only(votes, _STEP, _LINEAR)] = "linear"
    kinds[_only(votes, _STEP)] = "step"
    kinds[~(votes != _NONE).any(axis=0)] = "linear"  # nothing moves: a straight segment holds
    eased = [None] * len(starts)
    for segment in np.flatnonzero(_only(votes, _EASED) & (votes == _EASED).any(axis=0)):
        given = {easings[i][segment] for i in range(len(channels)) if votes[i, segment] == _EASED}
        if len(given) == 1:
            kinds[segment], eased[segment] = "linear", given.pop()
    return list(kinds), eased


def _only(votes: np.ndarray, *kinds: int) -> np.ndarray:
    return np.isin(votes, (_NONE, *kinds)).all(axis=0)


def _votes(channel: _Channel, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """What ``channel`` says about each segment: nothing where it has no keyframes on both sides or holds still,
    else its keyframe's kind (an easing only where that keyframe and the next bound exactly this segment)."""
    frames, values = channel.frames, channel.values
    j = np.searchsorted(frames, starts + SAME_FRAME, side="right") - 1
    covered = (j >= 0) & (j < len(frames) - 1)
    j = np.clip(j, 0, max(len(frames) - 2, 0))
    k = np.minimum(j + 1, len(frames) - 1)
    whole = (np.abs(frames[j] - starts) <= SAME_FRAME) & (np.abs(frames[k] - ends) <= SAME_FRAME)
    kind = channel.interpolation[j]
    bezier = kind == "BEZIER"
    flat_handles = (channel.right_handles[j] == values[j]) & (channel.left_handles[k] == values[j])
    flat = (values[j] == values[k]) & (~bezier | flat_handles)
    votes = np.select([kind == "CONSTANT", kind == "LINEAR", bezier], [_STEP, _LINEAR, _CURVE], _EASED)
    votes = np.where((votes == _EASED) & ~whole, _CURVE, votes)  # an easing split by other keys is no easing there
    return np.where(covered & ~flat, votes, _NONE)


def _easings(channel: _Channel, starts: np.ndarray, votes: np.ndarray) -> dict[int, core_easing.Easing]:
    """The core easing of each eased segment of ``channel`` (a vote becomes a curve where the core has none)."""
    out = {}
    for segment in np.flatnonzero(votes == _EASED):
        j = int(np.searchsorted(channel.frames, starts[segment] + SAME_FRAME, side="right") - 1)
        try:
            out[int(segment)] = _easing(channel, j)
        except ValueError:  # a parameter outside the core's range (an Elastic period of 0: Blender's default)
            votes[segment] = _CURVE
    return out


def _easing(channel: _Channel, j: int) -> core_easing.Easing:
    """Keyframe ``j``'s easing interpolation as the core's: the same ``v0 + change * easing(u)`` over its segment."""
    kind = channel.interpolation[j]
    mode = channel.easing[j]
    if mode == "AUTO":
        mode = "EASE_OUT" if kind in AUTO_EASES_OUT else "EASE_IN"
    family = EASING_FAMILIES[kind]
    params = {}
    if family == "back":
        params["overshoot"] = float(channel.back[j])
    if family == "elastic":  # Blender's amplitude is in the channel's units, its period in frames
        params["amplitude"] = float(channel.amplitude[j]) / abs(channel.values[j + 1] - channel.values[j])
        params["period"] = float(channel.period[j]) / (channel.frames[j + 1] - channel.frames[j])
    return core_easing.Easing(f"{family}_{_DIRECTIONS[mode]}", **params)


def _keep_euler_turns(votes: np.ndarray, channels: list[_Channel], angles: np.ndarray) -> None:
    """Euler rotation: a linear or eased segment turns by slerp, which is the angles' own interpolation only where
    one angle changes, by less than half a turn; elsewhere the rotation channels ask for the curve (whose rotation
    interpolates the angles, whole turns included)."""
    change = np.abs(np.diff(angles, axis=0))  # (segments, 3) radians
    moving = change > 1e-12
    slerp_differs = (moving.sum(axis=1) > 1) | (change.max(axis=1) >= math.pi)
    for i, channel in enumerate(channels):
        if channel.data_path == "rotation_euler":
            votes[i] = np.where(slerp_differs & np.isin(votes[i], (_LINEAR, _EASED)), _CURVE, votes[i])


def _rotation_mode(obj: bpy.types.Object, channels: list[_Channel], kinds: list[str]) -> str:
    """``euler`` for an Euler object; else ``squad`` where a rotation keyframe that starts a moving segment is
    Bezier, ``slerp`` otherwise."""
    if obj.rotation_mode in core_animation.EULER_ORDERS:
        return "euler"
    path = rotation_path(obj)
    curves = [c for c in channels if c.data_path == path and np.any(c.interpolation[:-1] == "BEZIER")]
    return "squad" if curves and "curve" in kinds else "slerp"
