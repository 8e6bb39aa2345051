"""Bulk key writing: numpy arrays in, F-curve keys out, with ``keyframe_points.add(n)`` + ``foreach_set``.

Never ``keyframe_insert``: that is one Python call, one RNA lookup and one sorted insertion per key and channel,
~100x slower than filling the arrays at once (see benchmarks/bench_bake.py).

Blender stores key coordinates as float32, so frames and values round-trip to ~1e-7 relative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import bpy
import numpy as np

from ..core import animation as core_animation
from ..core import easing as core_easing
from ..core import motion as core_motion
from ..core import placement, rotations
from . import compat

GROUP = "Object Transforms"
KEY_MODES = ("sampled", "exact")
#: The channels ``write_samples`` can write as native keys (rotation is always sampled: Blender interpolates
#: quaternion components independently).
NATIVE_PATHS = ("location", "scale")
NATIVE_KINDS = ("curve", "linear", "step", "eased")
#: Blender's rotation modes; each turns the object by one data path (:func:`rotation_path`).
ROTATION_MODES = ("QUATERNION", "AXIS_ANGLE", *core_animation.EULER_ORDERS)

_KEY_PROPS = bpy.types.Keyframe.bl_rna.properties
_INTERPOLATION = {item.identifier: item.value for item in _KEY_PROPS["interpolation"].enum_items}
_EASING = {item.identifier: item.value for item in _KEY_PROPS["easing"].enum_items}
_HANDLE_TYPE = {item.identifier: item.value for item in _KEY_PROPS["handle_left_type"].enum_items}
_KIND_INTERPOLATION = {"curve": "BEZIER", "linear": "LINEAR", "step": "CONSTANT"}
# What keyframe_insert gives a new key (keyframe_points.add leaves 0): a key later switched to BACK or ELASTIC in
# the editor then behaves like a hand-made one.
_EASING_DEFAULTS = {"back": 1.70158, "amplitude": 0.8, "period": 4.1}
# Inner chain joints may differ by this (relative to the curve's size) and still be written as one key.
JOINT_TOL = 1e-6
# A smooth key's handles are ALIGNED when re-aligning them would move one by at most this (relative to the values).
_ALIGN_TOL = 1e-9


class NotNative(ValueError):
    """A channel Blender's keys cannot hold exactly (an easing Blender does not have): sample it instead."""


@dataclass(frozen=True)
class _Keys:
    """Everything ``foreach_set`` writes for one channel: ``co (d, n, 2)`` and per-key properties ``(d, n[, 2])``."""

    co: np.ndarray
    props: dict  # Keyframe property -> (d, n) or (d, n, 2) array of the dtype Blender stores it in


def _fill(fcurve: bpy.types.FCurve, co, props: dict) -> int:
    """Replace the keys of ``fcurve`` by ``co (n, 2)`` with the per-key ``props`` (name -> (n,) or (n, 2) array,
    already in Blender's storage type); returns n.

    Properties left out stay as ``add()`` leaves them (handles AUTO_CLAMPED at the origin, BEZIER). The keys arrive
    sorted and unique, so ``fcurve.update()`` (a sort plus a handle recalculation, ~0.3 us a key) is not needed.
    """
    n = len(co)
    points = fcurve.keyframe_points
    if len(points):
        points.clear()  # replace, never stack
    points.add(n)
    points.foreach_set("co", np.ascontiguousarray(co, dtype=np.float32).ravel())
    # Enums are bytes inside Blender (BezTriple.ipo / easing / h1 / h2): a uint8 buffer is copied straight in, 10x
    # faster than int32, which foreach_set converts item by item; floats go in as float32 for the same reason.
    for name, values in props.items():
        points.foreach_set(name, np.ascontiguousarray(values).ravel())
    return n


def _check_frames(frames) -> np.ndarray:
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim != 1 or frames.size == 0:
        raise ValueError(f"frames must be a non-empty 1-D array, got shape {frames.shape}")
    if not np.all(np.isfinite(frames)):
        raise ValueError("frames must be finite")
    # Checked in float32, the precision Blender keeps: keys that collapse there would be unsorted duplicates.
    if np.any(np.diff(frames.astype(np.float32)) <= 0):
        raise ValueError("frames must be strictly increasing (also after rounding to float32)")
    return frames


def _check_fps(fps) -> float:
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    return fps


def write_sampled(
    action: bpy.types.Action, obj: bpy.types.ID, data_path: str, frames, values, *, group: str | None = None
) -> int:
    """One LINEAR key per frame for each component of ``values (N,)`` or ``(N, k)``; returns N*k keys written.

    Existing keys of those F-curves are replaced. Only ``co`` and ``interpolation`` are written: LINEAR evaluation
    never reads handles, and Blender's own ``bpy_extras.anim_utils.bake_action`` leaves them the same way (its
    next handle recalculation places them). Writing them too would cost 60% more (benchmarks/bench_bake.py).
    """
    frames = _check_frames(frames)
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2 or values.shape[0] != frames.size:
        raise ValueError(f"values must have shape ({frames.size},) or ({frames.size}, k), got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{data_path}: values must be finite")
    n, k = values.shape
    # co[j, i] = (frame_i, value_ij) for component j, in float32 (Blender's precision) for a straight copy.
    co = np.empty((k, n, 2), dtype=np.float32)
    co[:, :, 0] = frames
    co[:, :, 1] = values.T
    linear = np.full(n, _INTERPOLATION["LINEAR"], dtype=np.uint8)
    written = 0
    for j in range(k):
        fcurve = compat.ensure_fcurve(action, obj, data_path, j, group=group)
        written += _fill(fcurve, co[j], {"interpolation": linear})
    return written


# ---------------------------------------------------------------------------------------------------------------------
# native keys: a NativeChannel as one key per piece boundary


def curve_channel(chain: Any) -> core_motion.NativeChannel:
    """``chain`` (a CubicBezierChain) as a channel of BEZIER pieces only; the handle types follow the geometry."""
    pieces = len(chain.control_points)
    return core_motion.NativeChannel(chain, ("curve",) * pieces, (None,) * pieces, (False,) * (pieces + 1))


def _chain_arrays(channel: Any, data_path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The channel's ``times (K+1,)``, ``control_points (K, 4, d)`` and ``kinds (K,)`` (str), checked."""
    times = np.asarray(channel.chain.times, dtype=np.float64)
    cps = np.asarray(channel.chain.control_points, dtype=np.float64)
    if cps.ndim != 3 or cps.shape[1] != 4 or cps.shape[0] == 0 or times.shape != (cps.shape[0] + 1,):
        raise ValueError(
            f"{data_path}: the chain needs times (K+1,) and control_points (K, 4, d) with K >= 1, "
            f"got {times.shape} and {cps.shape}"
        )
    if not np.all(np.isfinite(cps)):
        raise ValueError(f"{data_path}: control points must be finite")
    pieces = cps.shape[0]
    for name, size in (("kinds", pieces), ("easings", pieces), ("corners", pieces + 1)):
        if len(getattr(channel, name)) != size:
            raise ValueError(f"{data_path}: {name} needs {size} entries, got {len(getattr(channel, name))}")
    kinds = np.asarray(channel.kinds, dtype=str)  # one C conversion; then every test on the kinds is vectorised
    unknown = kinds[~np.isin(kinds, NATIVE_KINDS)]
    if unknown.size:
        raise ValueError(f"{data_path}: unknown piece kind {unknown[0]!r} (valid: {', '.join(NATIVE_KINDS)})")
    return times, cps, kinds


def _key_values(cps: np.ndarray, kinds: np.ndarray, data_path: str) -> np.ndarray:
    """The ``(K+1, d)`` key values: key k is P0 of piece k, the last key P3 of the last piece.

    Only a step may jump at its end (it holds its P0; its P1, P2 are never read, its P3 only as the last key); elsewhere
    a gap is bad input, and a linear piece must be straight at constant speed, as Blender's LINEAR draws it.
    """
    scale = 1.0 + np.abs(cps).max()
    gap = np.abs(cps[1:, 0] - cps[:-1, 3])[kinds[:-1] != "step"].max(initial=0.0)
    if gap > JOINT_TOL * scale:
        raise ValueError(f"{data_path}: the chain has a position gap of {gap:g} at a joint; one F-curve cannot jump")
    line = cps[kinds == "linear"]
    thirds = np.stack([2.0 * line[:, 0] + line[:, 3], line[:, 0] + 2.0 * line[:, 3]], axis=1) / 3.0
    bend = np.abs(line[:, 1:3] - thirds).max(initial=0.0)
    if bend > JOINT_TOL * scale:
        raise ValueError(f"{data_path}: a linear piece's control points are {bend:g} off its chord's thirds")
    return np.concatenate([cps[:, 0], cps[-1:, 3]])


def _handles(frames: np.ndarray, values: np.ndarray, cps: np.ndarray, kinds: np.ndarray):
    """``(left_x, left_v), (right_x, right_v)``: handle frames ``(K+1,)`` and values ``(K+1, d)``.

    Blender reads handles only inside a BEZIER segment: key i's right one and key i+1's left one for piece i,
    whatever key i+1's own interpolation. Those are the piece's P1 and P2 at 1/3 and 2/3 of its frames (so x(u) is
    linear in u and the F-curve is the cubic itself); the handles of other pieces sit on their chord at 1/3 and 2/3,
    where the editor draws them sensibly. The two outer handles mirror their key's inner one.
    """
    third = np.diff(frames) / 3.0
    curve = (kinds == "curve")[:, None]
    chord = np.diff(values, axis=0) / 3.0
    right_v = np.where(curve, cps[:, 1], values[:-1] + chord)
    left_v = np.where(curve, cps[:, 2], values[1:] - chord)
    right_v = np.concatenate([right_v, 2.0 * values[-1:] - left_v[-1:]])
    left_v = np.concatenate([2.0 * values[:1] - right_v[:1], left_v])
    right_x = frames + np.append(third, third[-1])
    left_x = frames - np.insert(third, 0, third[0])
    return (left_x, left_v), (right_x, right_v)


def _handle_types(frames, values, left, right, kinds: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """``(d, K+1)`` uint8: ALIGNED where a key is smooth between BEZIER pieces, FREE everywhere else.

    ALIGNED keeps a smooth key smooth when the handles are edited; Blender's handle recalculation (``update()``,
    any edit of the curve) re-aligns one handle with the other, so it is used only where that would move a handle
    by ``_ALIGN_TOL`` of the values at most (by float rounding, in practice). FREE handles are never recalculated
    — unlike AUTO / AUTO_CLAMPED (what ``add()`` leaves), which would bend a neighbouring BEZIER segment even from
    a LINEAR or CONSTANT key. Corners (``corners[k]``) and keys next to another kind of piece are FREE.
    """
    (left_x, left_v), (right_x, right_v) = left, right
    slope_in = (values - left_v) / (frames - left_x)[:, None]
    slope_out = (right_v - values) / (right_x - frames)[:, None]
    # how far re-aligning would move either handle, in value units
    shift = np.abs(slope_in - slope_out) * np.maximum(frames - left_x, right_x - frames)[:, None]
    curve = kinds == "curve"
    smooth = np.insert(curve, 0, curve[0]) & np.append(curve, curve[-1]) & ~corners  # the ends: their outer mirror
    aligned = smooth[:, None] & (shift <= _ALIGN_TOL * (1.0 + np.abs(values).max()))
    return np.where(aligned, _HANDLE_TYPE["ALIGNED"], _HANDLE_TYPE["FREE"]).astype(np.uint8).T


def _easing_props(channel, kinds: np.ndarray, frames: np.ndarray, values: np.ndarray, data_path: str) -> dict:
    """Per key ``(d, K+1)``: ``interpolation``, ``easing`` (uint8) and ``back`` / ``amplitude`` / ``period``
    (float32); the last key, which starts no segment, repeats the last piece's (what the editor shows there)."""
    d, pieces = values.shape[1], len(kinds)
    by_kind = np.full(pieces, _INTERPOLATION["LINEAR"], dtype=np.uint8)  # eased pieces get their own type below
    for kind, interpolation in _KIND_INTERPOLATION.items():
        by_kind[kinds == kind] = _INTERPOLATION[interpolation]
    props = {
        "interpolation": np.repeat(by_kind[None], d, axis=0),
        "easing": np.full((d, pieces), _EASING["AUTO"], dtype=np.uint8),
        **{name: np.full((d, pieces), value, dtype=np.float32) for name, value in _EASING_DEFAULTS.items()},
    }
    change = np.diff(values, axis=0)
    for i in np.flatnonzero(kinds == "eased"):  # a loop over the eased pieces only, a handful per channel
        easing = channel.easings[i]
        if easing is None:
            raise ValueError(f"{data_path}: piece {i} is eased but has no easing")
        for j in range(d):  # per component: an elastic's amplitude scales with that component's change
            blender = core_easing.blender_easing(easing, frames=frames[i + 1] - frames[i], change=change[i, j])
            if blender is None:
                name = getattr(easing, "kind", easing)
                raise NotNative(f"{data_path}: piece {i}: Blender has no easing like {name} (change {change[i, j]:g})")
            props["interpolation"][j, i] = _INTERPOLATION[blender["interpolation"]]
            props["easing"][j, i] = _EASING[blender.get("easing", "AUTO")]
            for name in _EASING_DEFAULTS:
                if blender.get(name) is not None:
                    props[name][j, i] = blender[name]
    return {name: np.concatenate([array, array[:, -1:]], axis=1) for name, array in props.items()}


def _pairs(x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``(d, n, 2)`` float32 (x, value) pairs of ``x (n,)`` and ``v (n, d)``: one F-curve's buffer per component."""
    out = np.empty((v.shape[1], v.shape[0], 2), dtype=np.float32)
    out[:, :, 0] = x
    out[:, :, 1] = v.T
    return out


def _native_keys(channel: Any, fps: float, data_path: str) -> _Keys:
    """The validated key buffers of ``channel`` (see :func:`write_native`); raises NotNative or ValueError."""
    fps = _check_fps(fps)
    times, cps, kinds = _chain_arrays(channel, data_path)
    frames = _check_frames(times * fps)
    values = _key_values(cps, kinds, data_path)
    left, right = _handles(frames, values, cps, kinds)
    types = _handle_types(frames, values, left, right, kinds, np.array(channel.corners, dtype=bool))
    props = {
        **_easing_props(channel, kinds, frames, values, data_path),
        "handle_left": _pairs(*left),
        "handle_right": _pairs(*right),
        "handle_left_type": types,
        "handle_right_type": types,
    }
    return _Keys(co=_pairs(frames, values), props=props)


def _write_keys(action, obj, data_path: str, keys: _Keys, group: str | None) -> int:
    written = 0
    for j in range(keys.co.shape[0]):
        fcurve = compat.ensure_fcurve(action, obj, data_path, j, group=group)
        written += _fill(fcurve, keys.co[j], {name: array[j] for name, array in keys.props.items()})
    return written


def write_native(
    action: bpy.types.Action,
    obj: bpy.types.ID,
    data_path: str,
    channel: Any,
    fps: float,
    *,
    group: str | None = None,
) -> int:
    """``channel`` (a ``core.motion.NativeChannel``) as keys that Blender evaluates to the core's curve; returns
    (K+1)*d keys written (existing keys of those F-curves are replaced).

    One key per piece boundary of ``channel.chain`` (times in seconds, ``fps`` maps them to frames). Key i's
    interpolation is that of piece i: ``"curve"`` BEZIER (handles at the piece's P1 and P2, at 1/3 and 2/3 of its
    frames, so Blender's evaluation is the cubic itself), ``"linear"`` LINEAR, ``"step"`` CONSTANT (holds P0) and
    ``"eased"`` Blender's easing type, direction and ``back`` / ``amplitude`` / ``period`` from
    ``core.easing.blender_easing`` per component. Handle types: see :func:`_handle_types`. Raises NotNative (a
    ValueError) when an easing has no Blender form, ValueError for a malformed channel; nothing is written then.
    """
    return _write_keys(action, obj, data_path, _native_keys(channel, fps, data_path), group)


def native_problem(channel: Any, fps: float, data_path: str = "channel") -> str | None:
    """Why ``channel`` cannot be written as native keys (an easing Blender does not have), or None when it can."""
    try:
        _native_keys(channel, fps, data_path)
    except NotNative as error:
        return str(error)
    return None


# ---------------------------------------------------------------------------------------------------------------------
# the artist's own F-curves (core.channels.Channel), written back as they are

#: The Cycles modifier's modes in Blender's identifiers, and the F-curve's auto smoothing.
_CYCLE_MODES = {"none": "NONE", "repeat": "REPEAT", "repeat_offset": "REPEAT_OFFSET", "mirror": "MIRROR"}
_SMOOTHING = {"none": "NONE", "continuous_acceleration": "CONT_ACCEL"}


def _channel_units(data_path: str, index: int) -> float:
    """What a preset channel's values are multiplied by for Blender: degrees to radians for angles, else 1."""
    angle = data_path == "rotation_euler" or (data_path == "rotation_axis_angle" and index == 0)
    return np.pi / 180.0 if angle else 1.0


def _fcurve_buffers(channel: Any, fps: float, data_path: str, index: int) -> tuple[np.ndarray, dict]:
    """``co (n, 2)`` and the per-key properties of one artist channel in Blender's frames and units."""
    model, columns = channel.fcurve, channel.columns
    k = _channel_units(data_path, index)
    frames = _check_frames(np.asarray(model.x, dtype=np.float64) * fps)
    values = np.asarray(model.y, dtype=np.float64) * k
    scale = np.array([fps, k])

    def column(name: str, table: dict, default: str) -> np.ndarray:
        codes = {name.lower(): code for name, code in table.items()}
        return np.array([codes[default if x is None else x] for x in columns[name]], dtype=np.uint8)

    def parameter(name: str, default: float, factor: float) -> np.ndarray:
        return np.array([default if x is None else x for x in columns[name]], dtype=np.float64) * factor

    props = {
        "interpolation": column("interpolation", _INTERPOLATION, "bezier"),
        "easing": column("easing", _EASING, "auto"),
        "handle_left_type": column("handle_left_type", _HANDLE_TYPE, "auto_clamped"),
        "handle_right_type": column("handle_right_type", _HANDLE_TYPE, "auto_clamped"),
        "handle_left": (np.asarray(model.handle_left, dtype=np.float64) * scale).astype(np.float32),
        "handle_right": (np.asarray(model.handle_right, dtype=np.float64) * scale).astype(np.float32),
        "back": parameter("back", _EASING_DEFAULTS["back"], 1.0).astype(np.float32),
        "amplitude": parameter("amplitude", _EASING_DEFAULTS["amplitude"], k).astype(np.float32),
        "period": parameter("period", 0.0, fps).astype(np.float32),
    }
    return np.stack([frames, values], axis=1), props


def write_fcurves(action, obj, data_path: str, channels, fps: float, *, group: str | None = GROUP) -> int:
    """The artist's channels of ``data_path`` (``core.channels.Channel``, one per component) as Blender's own keys:
    every key with its interpolation, easing and its parameters, handles (the model's, which are Blender's own
    computation for the computed types) and handle types; the F-curve's extrapolation, auto smoothing and Cycles
    modifier. Validated for every component before anything is written. Returns the keys written."""
    fps = _check_fps(fps)
    buffers = [_fcurve_buffers(channel, fps, data_path, j) for j, channel in enumerate(channels)]
    written = 0
    for j, (channel, (co, props)) in enumerate(zip(channels, buffers, strict=True)):
        fcurve = compat.ensure_fcurve(action, obj, data_path, j, group=group)
        written += _fill(fcurve, co, props)
        _set_curve_options(fcurve, channel.fcurve)
    return written


def _set_curve_options(fcurve, model) -> None:
    """The model's extrapolation, auto smoothing and Cycles modifier on ``fcurve`` (other modifiers removed)."""
    fcurve.extrapolation = model.extrapolation.upper()
    fcurve.auto_smoothing = _SMOOTHING[model.auto_smoothing]
    for modifier in list(fcurve.modifiers):
        fcurve.modifiers.remove(modifier)
    cycles = model.cycles
    if cycles is not None:
        modifier = fcurve.modifiers.new("CYCLES")
        modifier.mode_before = _CYCLE_MODES[cycles.before]
        modifier.mode_after = _CYCLE_MODES[cycles.after]
        modifier.cycles_before = cycles.before_count
        modifier.cycles_after = cycles.after_count


def rotation_path(mode: str) -> str:
    """The data path that turns an object in rotation ``mode`` (one of :data:`ROTATION_MODES`)."""
    _check_rotation_mode(mode)
    return {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}.get(mode, "rotation_euler")


def rotation_width(mode: str) -> int:
    """How many F-curves ``mode``'s data path has: 3 Euler angles, else 4."""
    return 3 if rotation_path(mode) == "rotation_euler" else 4


def _check_rotation_mode(mode) -> None:
    if mode not in ROTATION_MODES:
        raise ValueError(f"rotation_mode must be one of {', '.join(ROTATION_MODES)}, got {mode!r}")


def rotation_values(rotation, rotation_mode: str = "QUATERNION", *, rotation_reference=None) -> np.ndarray:
    """The unit wxyz ``rotation (N, 4)`` as the values of ``rotation_mode``'s data path, ``(N, 3|4)``.

    QUATERNION: the samples as they are (the core's, sign-continuous). An Euler order: radians, continuous from frame
    to frame (the branch nearest the previous frame, never a turn away, gimbal lock re-split smoothly) and the first
    frame nearest ``rotation_reference (3,)``; AXIS_ANGLE: ``(angle, x, y, z)`` with the axis kept on one side and the
    angle unwrapped, the first frame next to ``rotation_reference (4,)`` (see :mod:`core.placement`). The reference:
    what the object shows at the first frame; default the first sample's own principal value. A quaternion takes
    none."""
    _check_rotation_mode(rotation_mode)
    q = np.asarray(rotation, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 4 or not len(q):
        raise ValueError(f"rotation must have shape (N, 4) wxyz, got {q.shape}")
    if rotation_mode == "QUATERNION":
        if rotation_reference is not None:
            raise ValueError("rotation_reference: a quaternion bake writes the samples' own signs; give None")
        return q
    reference = _rotation_reference(q[0], rotation_mode, rotation_reference)
    q = placement.continuous_quaternions(q[None], q[None, 0])
    if rotation_mode == "AXIS_ANGLE":
        return placement.continuous_axis_angle(q, reference[None])[0]
    return placement.continuous_euler(q, rotation_mode, reference[None])[0]


def _rotation_reference(first, mode: str, reference) -> np.ndarray:
    """``reference`` checked (finite, mode's width), or the principal value of the first sample ``first (4,)``."""
    width = rotation_width(mode)
    if reference is None:
        if width == 3:
            return rotations.to_euler(first, order=mode)
        axis, angle = rotations.to_axis_angle(first)
        return np.concatenate([[angle], axis])
    reference = np.asarray(reference, dtype=np.float64)
    if reference.shape != (width,) or not np.all(np.isfinite(reference)):
        raise ValueError(f"rotation_reference for {mode}: expected {width} finite values, got {reference!r}")
    return reference


def sampled_channels(samples: Any, rotation_mode: str = "QUATERNION", *, rotation_reference=None) -> dict:
    """``{data path: (N, k) values}`` a sampled bake writes for ``samples`` on an object in ``rotation_mode``:
    location, the rotation in that mode (:func:`rotation_values`) and scale, in that order; shapes checked."""
    frames = _check_frames(samples.frame)
    raw = {"location": samples.location, "rotation": samples.rotation, "scale": samples.scale}
    for (name, array), width in zip(raw.items(), (3, 4, 3), strict=True):
        if np.shape(array) != (frames.size, width):
            raise ValueError(f"samples for {name}: expected shape ({frames.size}, {width}), got {np.shape(array)}")
    rotation = rotation_values(samples.rotation, rotation_mode, rotation_reference=rotation_reference)
    return {"location": samples.location, rotation_path(rotation_mode): rotation, "scale": samples.scale}


def write_samples(
    action: bpy.types.Action,
    obj: bpy.types.ID,
    samples: Any,
    *,
    key_mode: str = "sampled",
    native: dict | None = None,
    location_chain: Any = None,
    fps: float,
    rotation_mode: str = "QUATERNION",
    rotation_reference=None,
    artist: dict | None = None,
) -> int:
    """Write ``location``, the rotation and ``scale`` of ``samples`` into ``action`` for ``obj``.

    ``samples`` has ``frame (N,)``, ``location (N, 3)``, ``rotation (N, 4)`` wxyz and ``scale (N, 3)``.
    ``key_mode="exact"`` writes the channels of ``native`` (``{"location": NativeChannel | None, "scale": ...}``;
    None or left out: sampled) with :func:`write_native` (times in seconds, so ``fps`` maps them to frames);
    ``location_chain`` (a CubicBezierChain) is short for ``native={"location": curve_channel(location_chain)}``.
    The rotation is keyed in ``rotation_mode`` (the object's: ``rotation_quaternion``, ``rotation_euler`` or
    ``rotation_axis_angle``, continuous and next to ``rotation_reference`` at the first frame, see
    :func:`rotation_values`), sampled (Blender interpolates the components independently). ``artist``
    (``Motion.artist_channels``: data path -> the artist's channels) are written as they are in exact mode
    (:func:`write_fcurves`), a rotation only where its path is ``rotation_mode``'s. ``obj``'s
    previous channels in ``action`` (the other rotation paths too) are removed first, so a re-bake replaces.
    Returns the number of keys written.
    """
    if key_mode not in KEY_MODES:
        raise ValueError(f"key_mode must be one of {KEY_MODES}, got {key_mode!r}")
    if key_mode == "exact" and native is None and location_chain is None:
        raise ValueError('key_mode="exact" needs native channels or a location_chain')
    if native is not None and location_chain is not None:
        raise ValueError("give native or location_chain, not both")
    channels = sampled_channels(samples, rotation_mode, rotation_reference=rotation_reference)
    frames = _check_frames(samples.frame)
    if location_chain is not None:
        native = {"location": curve_channel(location_chain)}
    native = native if key_mode == "exact" else {}
    unknown = sorted(set(native) - set(NATIVE_PATHS))
    if unknown:
        raise ValueError(f"native keys for {unknown[0]!r}: only {', '.join(NATIVE_PATHS)} can be native")
    # Validated before clearing, so bad input leaves the action as it was.
    prepared = {name: _native_keys(channel, fps, name) for name, channel in native.items() if channel is not None}
    own = {path: given for path, given in (artist or {}).items() if path in channels} if key_mode == "exact" else {}
    for path, given in own.items():
        for j, channel in enumerate(given):
            _fcurve_buffers(channel, fps, path, j)
    compat.clear_action(action, obj)
    written = 0
    for name, array in channels.items():
        if name in own:
            written += write_fcurves(action, obj, name, own[name], fps)
        elif name in prepared:
            written += _write_keys(action, obj, name, prepared[name], GROUP)
        else:
            written += write_sampled(action, obj, name, frames, array, group=GROUP)
    return written
