"""Keys from an artist's action: the object's location / rotation / scale F-curves as a preset, exactly.

The preset (format 3) carries the artist's own curves (``curves``, :mod:`core.channels`): every transform channel
of the action as it is — each key at its own frame with its interpolation, easing and parameters, its handles and
handle types, the channel's extrapolation, auto smoothing and Cycles modifier — in seconds at the scene's rate
(degrees for angles). Its interpolating motion is the artist's motion, at the keys and between them, in the
object's rotation mode (Euler angles in their order, quaternion components as Blender interpolates and normalises
them, axis-angle). A component the action does not animate holds the object's own value (one key).

The preset's keys are the object's poses at the union of the channels' key frames (Blender's evaluation there):
they give the approximating motion and the clip's span. Keys of different channels closer than
``limits.MIN_KEY_SPACING_FRAMES`` are one key there (the curves keep both).

Refused, naming the object, the channel and the key (never approximated): a NaN key or handle, a handle on the
wrong side of its key, an F-modifier other than an unrestricted Cycles (Noise, Generator ... or a Cycles with a
restricted range or influence), a driver on a transform channel. Not read: the NLA, constraints, delta transforms.
The action itself is only read.
"""

from __future__ import annotations

import contextlib
import gc
import math
import re
from dataclasses import dataclass

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import channels as core_channels
from ..core import limits, placement
from . import compat, keys

#: The transform channels read, with their component counts (delta transforms are not read).
TRANSFORM_PATHS = {"location": 3, "rotation_euler": 3, "rotation_quaternion": 4, "rotation_axis_angle": 4, "scale": 3}
#: Keyframes of different channels closer than this (frames) are one key: float32 frames of hand-placed keys.
SAME_FRAME = 1e-3
#: Blender's Cycles modes and auto smoothing, as the preset writes them.
CYCLE_MODES = {"NONE": "none", "REPEAT": "repeat", "REPEAT_OFFSET": "repeat_offset", "MIRROR": "mirror"}
SMOOTHING = {"NONE": "none", "CONT_ACCEL": "continuous_acceleration"}

_KEY_PROPS = bpy.types.Keyframe.bl_rna.properties


def _enum_names(prop: str) -> np.ndarray:
    """A Keyframe enum's identifiers indexed by their values (foreach_get reads the values)."""
    items = _KEY_PROPS[prop].enum_items
    names = np.full(max(item.value for item in items) + 1, "", dtype=object)
    names[[item.value for item in items]] = [item.identifier.lower() for item in items]
    return names


_ENUMS = {name: _enum_names(name) for name in ("interpolation", "easing", "handle_left_type", "handle_right_type")}


class ActionKeysError(ValueError):
    """An action whose keys cannot become a preset; the message names the object, the action and the reason."""


@dataclass(frozen=True)
class _Channel:
    """One F-curve of a transform channel with its keyframes read in bulk (frames and Blender's units)."""

    fcurve: bpy.types.FCurve
    data_path: str
    index: int
    co: np.ndarray  # (n, 2) frame, value; sorted
    handle_left: np.ndarray  # (n, 2)
    handle_right: np.ndarray
    enums: dict  # Keyframe enum -> (n,) lower-case identifiers
    params: dict  # back, amplitude, period -> (n,)

    @property
    def label(self) -> str:
        return f"{self.data_path}[{self.index}]"

    @property
    def frames(self) -> np.ndarray:
        return self.co[:, 0]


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
    """The preset (a format-3 dict, not yet validated: :func:`animation_from_action` does that) of the transform
    F-curves of ``action`` (default: the one ``obj`` plays) at ``scene``'s frame rate (default: the context's)."""
    data = _action_preset(obj, action, scene, name)
    return {**data, "curves": core_channels.curves_dict(data["curves"])}


def animation_from_action(
    obj: bpy.types.Object,
    *,
    action: bpy.types.Action | None = None,
    scene: bpy.types.Scene | None = None,
    name: str | None = None,
) -> core_animation.Animation:
    """:func:`keys_from_action` validated by the preset loader (a :class:`~core.animation.PresetError` names the
    channel, the key and the field; its file is ``"OBJECT (action ACTION)"``)."""
    action = action or object_action(obj)
    with _collector_paused():
        data = _action_preset(obj, action, scene, name)  # its curves already read: the loader checks the rest
        return core_animation.from_dict(data, source=f"{obj.name} (action {action.name})")


@contextlib.contextmanager
def _collector_paused():
    """Python's cyclic garbage collector paused (as it was afterwards, even on an error): reading 10,000 keys
    allocates some 10^5 small acyclic objects (floats, tuples, dicts of them), and the collections they trigger
    scan Blender's whole heap each time, a third of the read (benchmarks/bench_from_action.py)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _action_preset(obj, action, scene, name) -> dict:
    """The preset of :func:`keys_from_action` with its ``curves`` as the core's checked
    :class:`~core.channels.ArtistCurves`, built from the F-curves' arrays (no per-key dicts to read again)."""
    action = action or object_action(obj)
    if action is None:
        raise ActionKeysError(f"{obj.name} has no action")
    scene = scene or bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    where = f"{obj.name}'s action {action.name}"
    channels = _transform_channels(obj, action)
    _check_readable(obj, where, channels)
    frames = _key_frames(where, channels, fps)
    artist = _model(where, obj, channels, fps, first=float(frames[0]))
    poses = {path: artist.values(prop, frames / fps) for prop, path in zip(PROPS, _paths(obj), strict=True)}
    keys = _pose_dicts(frames / fps, poses["location"], _rotations(obj, poses[rotation_path(obj)]), poses["scale"])
    return _preset(obj, action, keys, fps, name=name, rotation_mode=_rotation_mode(obj, channels), curves=artist)


def _pose_dicts(times: np.ndarray, locations: np.ndarray, rotations: list[dict], scales: np.ndarray) -> list[dict]:
    """The preset's keys, as :func:`core.animation.key_dict` writes a key with a rotation and a scale."""
    rows = zip(times.tolist(), locations.tolist(), rotations, scales.tolist(), strict=True)
    return [{"time": t, "location": loc, "rotation": rot, "scale": sc} for t, loc, rot, sc in rows]


def _preset(obj, action, keys: list[dict], fps: float, *, name, rotation_mode: str, curves) -> dict:
    return core_animation.preset_dict(
        name if name is not None else preset_name(obj.name),
        keys,
        description=f"The keys of the action {action.name} of {obj.name}",
        fps=fps,
        rotation=rotation_mode,
        euler_order=obj.rotation_mode if obj.rotation_mode in core_animation.EULER_ORDERS else "XYZ",
        curves=curves,
    )


# --------------------------------------------------------------------------------------------------------------------
# Reading the channels


def _transform_channels(obj: bpy.types.Object, action: bpy.types.Action) -> list[_Channel]:
    """The F-curves of ``action`` that move ``obj`` (location, its rotation mode's channel, scale; not muted)."""
    wanted = ("location", rotation_path(obj), "scale")
    fcurves = compat.action_fcurves(action, obj)
    channels = [_read(fc) for fc in fcurves if fc.data_path in wanted and not fc.mute and fc.array_index >= 0]
    channels = [c for c in channels if c.index < TRANSFORM_PATHS[c.data_path] and len(c.co)]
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
        co=co[order],
        handle_left=get("handle_left", 2)[order].astype(np.float64),
        handle_right=get("handle_right", 2)[order].astype(np.float64),
        enums={name: table[get(name, dtype=np.int32)[order]] for name, table in _ENUMS.items()},
        params={name: get(name)[order].astype(np.float64) for name in ("back", "amplitude", "period")},
    )


def _check_readable(obj: bpy.types.Object, where: str, channels: list[_Channel]) -> None:
    """Refuse what the curves cannot carry exactly: NaN keys, modifiers other than a plain Cycles, drivers."""
    for channel in channels:
        at = f"{where}: {channel.label}"
        for name in ("co", "handle_left", "handle_right"):
            bad = np.flatnonzero(~np.isfinite(getattr(channel, name)).all(axis=1))
            if bad.size:
                raise ActionKeysError(
                    f"{at}: key {int(bad[0])} (frame {channel.co[bad[0], 0]:g}): {name} is not finite"
                )
        for modifier in channel.fcurve.modifiers:
            problem = _modifier_problem(modifier)
            if problem:
                raise ActionKeysError(f"{at}: {problem}; remove or apply it first")
    drivers = obj.animation_data.drivers if obj.animation_data is not None else ()
    driven = sorted({f"{d.data_path}[{d.array_index}]" for d in drivers if d.data_path in TRANSFORM_PATHS})
    if driven:
        raise ActionKeysError(f"{obj.name}: {driven[0]} is driven (a driver), which keys cannot hold; remove it first")


def _modifier_problem(modifier) -> str | None:
    """Why an F-modifier cannot be read exactly, or None (a muted one does nothing; a plain Cycles is read)."""
    if modifier.mute:
        return None
    if modifier.type != "CYCLES":
        return f"has a {modifier.type.title()} modifier, which the preset cannot follow"
    if modifier.use_restricted_range or modifier.use_influence:
        return "has a Cycles modifier with a restricted frame range or influence, which the preset cannot follow"
    return None


def _key_frames(where: str, channels: list[_Channel], fps: float) -> np.ndarray:
    """The union of the channels' keyframe frames (those closer than the key spacing merged into the first)."""
    frames = np.sort(np.concatenate([c.frames for c in channels]))
    spacing = max(limits.MIN_KEY_SPACING_FRAMES, limits.MIN_KEY_SPACING * fps, SAME_FRAME)
    union = [frames[0]]
    for frame in frames[1:][np.diff(frames) >= SAME_FRAME]:  # a loop over distinct frames: merged in order
        if frame - union[-1] >= spacing:
            union.append(frame)
    union = np.array(union)
    if union[0] < 0:
        owner = next(c.label for c in channels if c.frames[0] == frames[0])
        raise ActionKeysError(
            f"{where}: {owner} has a key at frame {union[0]:g}; a preset starts at frame 0 (move the keys)"
        )
    if len(union) < 2:
        raise ActionKeysError(f"{where}: every key is at frame {union[0]:g}; a preset needs keys on 2 frames or more")
    return union


PROPS = ("location", "rotation", "scale")


def _paths(obj: bpy.types.Object) -> tuple[str, str, str]:
    return ("location", rotation_path(obj), "scale")


def _model(where: str, obj, channels: list[_Channel], fps: float, *, first: float) -> core_channels.ArtistCurves:
    """The curves as the core evaluates them (Blender's own evaluation, vectorised: the poses at the keys); what
    they cannot be (a handle on the wrong side of its key) refused naming the channel and key."""
    rotation_mode, props = _curves(obj, channels, fps, first=first)
    try:
        return core_channels.from_columns(core_animation.Validator(where), rotation_mode, props, fps=fps)
    except core_animation.PresetError as error:
        raise ActionKeysError(f"{where}: {error.path}: {error.reason}") from None


def _rotations(obj: bpy.types.Object, values: np.ndarray) -> list[dict]:
    """The preset's rotation of each key: Euler degrees in the object's order, or a quaternion (axis-angle exactly)."""
    mode = obj.rotation_mode
    if mode in core_animation.EULER_ORDERS:
        return [{"euler": angles, "order": mode} for angles in np.degrees(values).tolist()]
    if mode == "AXIS_ANGLE":
        values = placement.axis_angle_quaternions(values)
    return [{"quaternion": q} for q in np.asarray(values, dtype=float).tolist()]


def _rotation_mode(obj: bpy.types.Object, channels: list[_Channel]) -> str:
    """How the keys' rotations turn (the approximating motion): ``euler`` for an Euler object; else ``squad`` where
    any rotation key is Bezier, ``slerp`` otherwise."""
    if obj.rotation_mode in core_animation.EULER_ORDERS:
        return "euler"
    path = rotation_path(obj)
    curved = [c for c in channels if c.data_path == path and np.any(c.enums["interpolation"][:-1] == "bezier")]
    return "squad" if curved else "slerp"


# --------------------------------------------------------------------------------------------------------------------
# The curves


def _curves(obj: bpy.types.Object, channels: list[_Channel], fps: float, *, first: float) -> tuple[str, dict]:
    """The rotation mode and, per property, the key columns and options (:func:`core.channels.from_columns`) of
    every component of location, the rotation and scale, as the action has it (a component it does not animate:
    one key holding the object's value at the first key frame)."""
    found = {(c.data_path, c.index): c for c in channels}
    props = {}
    for prop, path in zip(PROPS, _paths(obj), strict=True):
        own = tuple(getattr(obj, path))
        props[prop] = [
            _channel_columns(found[(path, j)], fps) if (path, j) in found else _held(own[j], path, j, first / fps)
            for j in range(TRANSFORM_PATHS[path])
        ]
    return obj.rotation_mode, props


def _units(path: str, index: int) -> float:
    """Blender's value to the preset's: radians to degrees for angles, else 1."""
    return 180.0 / math.pi if path == "rotation_euler" or (path == "rotation_axis_angle" and index == 0) else 1.0


def _held(value: float, path: str, index: int, time: float) -> tuple[dict, dict]:
    key = {"time": time, "value": float(value) * _units(path, index), "interpolation": "linear", "easing": "auto"}
    key.update(handle_left_type="auto_clamped", handle_right_type="auto_clamped")
    return core_channels.key_columns([key]), {"extrapolation": "constant", "auto_smoothing": "none", "cycles": None}


def _channel_columns(channel: _Channel, fps: float) -> tuple[dict, dict]:
    """One F-curve as a preset channel's key columns and options: seconds, the preset's units, every key's own
    settings (an easing parameter only where its interpolation reads it, as the preset writes it)."""
    k = _units(channel.data_path, channel.index)
    scale = np.array([1.0 / fps, k])
    co = channel.co * scale
    columns = {"time": co[:, 0].tolist(), "value": co[:, 1].tolist()}
    columns.update({name: values.tolist() for name, values in channel.enums.items()})
    for side in ("handle_left", "handle_right"):
        columns[side] = list(map(tuple, (getattr(channel, side) * scale).tolist()))
    factors = {"back": 1.0, "amplitude": k, "period": 1.0 / fps}
    interpolation = channel.enums["interpolation"]
    for name, users in core_channels.PARAMETER_USERS.items():
        read = np.isin(interpolation, users)
        values = (channel.params[name] * factors[name]).tolist()
        columns[name] = [value if used else None for value, used in zip(values, read.tolist(), strict=True)]
    fcurve = channel.fcurve
    cycles = next((m for m in fcurve.modifiers if m.type == "CYCLES" and not m.mute), None)
    options = {
        "extrapolation": fcurve.extrapolation.lower(),
        "auto_smoothing": SMOOTHING.get(fcurve.auto_smoothing, "none"),
    }
    options["cycles"] = None if cycles is None else _cycles(cycles)
    return columns, options


def _cycles(modifier):
    return core_channels.fcurves.Cycles(
        before=CYCLE_MODES[modifier.mode_before],
        after=CYCLE_MODES[modifier.mode_after],
        before_count=int(modifier.cycles_before),
        after_count=int(modifier.cycles_after),
    )
