"""Bulk key writing: numpy arrays in, F-curve keys out, with ``keyframe_points.add(n)`` + ``foreach_set``.

Never ``keyframe_insert``: that is one Python call, one RNA lookup and one sorted insertion per key and channel,
~100x slower than filling the arrays at once (see benchmarks/bench_bake.py).

Blender stores key coordinates as float32, so frames and values round-trip to ~1e-7 relative.
"""

from __future__ import annotations

from typing import Any

import bpy
import numpy as np

from . import compat

GROUP = "Object Transforms"
KEY_MODES = ("sampled", "exact")

_KEY_PROPS = bpy.types.Keyframe.bl_rna.properties
_INTERPOLATION = {item.identifier: item.value for item in _KEY_PROPS["interpolation"].enum_items}
_HANDLE_TYPE = {item.identifier: item.value for item in _KEY_PROPS["handle_left_type"].enum_items}
# Inner chain joints may differ by this (relative to the curve's size) and still be written as one key.
JOINT_TOL = 1e-6


def _fill(fcurve: bpy.types.FCurve, co, interpolation: str, handles=None) -> int:
    """Replace the keys of ``fcurve`` by ``co (n, 2)``; returns n.

    ``handles=(left, right, handle_type)`` sets both handles, each ``(n, 2)``, and their type; without it they stay
    as ``add()`` leaves them (AUTO_CLAMPED at the origin). The keys arrive sorted and unique, so
    ``fcurve.update()`` (a sort plus a handle recalculation, ~0.3 us a key) is not needed.
    """
    n = len(co)
    points = fcurve.keyframe_points
    if len(points):
        points.clear()  # replace, never stack
    points.add(n)
    points.foreach_set("co", np.ascontiguousarray(co, dtype=np.float32).ravel())
    # Enums are bytes inside Blender (BezTriple.ipo / h1 / h2): a uint8 buffer is copied straight in, 10x faster
    # than int32, which foreach_set converts item by item.
    points.foreach_set("interpolation", np.full(n, _INTERPOLATION[interpolation], dtype=np.uint8))
    if handles is not None:
        left, right, handle_type = handles
        points.foreach_set("handle_left", np.ascontiguousarray(left, dtype=np.float32).ravel())
        points.foreach_set("handle_right", np.ascontiguousarray(right, dtype=np.float32).ravel())
        types = np.full(n, _HANDLE_TYPE[handle_type], dtype=np.uint8)
        points.foreach_set("handle_left_type", types)
        points.foreach_set("handle_right_type", types)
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
    written = 0
    for j in range(k):
        fcurve = compat.ensure_fcurve(action, obj, data_path, j, group=group)
        written += _fill(fcurve, co[j], "LINEAR")
    return written


def _bezier_keys(chain: Any, fps: float, data_path: str):
    """Validated key arrays of a chain: ``co, left, right``, each ``(d, K+1, 2)`` (frame, value) pairs."""
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    times = np.asarray(chain.times, dtype=np.float64)
    cps = np.asarray(chain.control_points, dtype=np.float64)
    if cps.ndim != 3 or cps.shape[1] != 4 or cps.shape[0] == 0 or times.shape != (cps.shape[0] + 1,):
        raise ValueError(
            f"chain needs times (K+1,) and control_points (K, 4, d) with K >= 1, got {times.shape} and {cps.shape}"
        )
    if not np.all(np.isfinite(cps)):
        raise ValueError(f"{data_path}: control points must be finite")
    frames = _check_frames(times * fps)
    gap = np.abs(cps[1:, 0] - cps[:-1, 3]).max(initial=0.0)
    if gap > JOINT_TOL * (1.0 + np.abs(cps).max()):
        raise ValueError(f"{data_path}: the chain has a position gap of {gap:g} at a joint; one F-curve cannot jump")
    third = np.diff(frames) / 3.0  # (K,)
    # Values (K+1, d): key k is P0 of piece k (P3 of the last piece for the final key); the right handle is P1 of
    # the piece starting there, the left handle P2 of the piece ending there; the two outer handles are mirrored.
    value = np.concatenate([cps[:, 0], cps[-1:, 3]])
    right_v = np.concatenate([cps[:, 1], 2.0 * cps[-1:, 3] - cps[-1:, 2]])
    left_v = np.concatenate([2.0 * cps[:1, 0] - cps[:1, 1], cps[:, 2]])
    right_x = frames + np.append(third, third[-1])
    left_x = frames - np.insert(third, 0, third[0])

    def pairs(x, v):
        out = np.empty((v.shape[1], v.shape[0], 2))
        out[:, :, 0] = x
        out[:, :, 1] = v.T
        return out

    return pairs(frames, value), pairs(left_x, left_v), pairs(right_x, right_v)


def _write_bezier_keys(action, obj, data_path, keys, group) -> int:
    co, left, right = keys
    written = 0
    for j in range(co.shape[0]):
        fcurve = compat.ensure_fcurve(action, obj, data_path, j, group=group)
        written += _fill(fcurve, co[j], "BEZIER", (left[j], right[j], "FREE"))
    return written


def write_bezier_chain(
    action: bpy.types.Action, obj: bpy.types.ID, data_path: str, chain: Any, fps: float, *, group: str | None = None
) -> int:
    """A cubic Bezier chain of ``d``-vectors as BEZIER keys, one per piece boundary; returns (K+1)*d keys written.

    ``chain`` has ``times (K+1,)`` in seconds and ``control_points (K, 4, d)``. Piece k over frames [f_a, f_b]
    becomes the key (f_a, P0) with right handle (f_a + (f_b - f_a)/3, P1) and the key (f_b, P3) with left handle
    (f_b - (f_b - f_a)/3, P2), FREE. With handles at exactly 1/3 and 2/3 in x, the Bezier's x(u) is linear in u,
    so Blender's F-curve evaluation at frame f is the piece's cubic at u = (f - f_a)/(f_b - f_a): the chain itself.
    The outer handles (before the first key, after the last) mirror the inner ones; they only show in the editor.
    Existing keys of those F-curves are replaced.
    """
    return _write_bezier_keys(action, obj, data_path, _bezier_keys(chain, fps, data_path), group)


def write_samples(
    action: bpy.types.Action,
    obj: bpy.types.ID,
    samples: Any,
    *,
    key_mode: str = "sampled",
    location_chain: Any = None,
    fps: float,
) -> int:
    """Write ``location``, ``rotation_quaternion`` and ``scale`` of ``samples`` into ``action`` for ``obj``.

    ``samples`` has ``frame (N,)``, ``location (N, 3)``, ``rotation (N, 4)`` wxyz and ``scale (N, 3)``.
    ``key_mode="exact"`` writes location as the Bezier keys of ``location_chain`` (times in seconds, so ``fps``
    maps them to frames); rotations are always sampled because Blender interpolates quaternion components
    independently. ``obj``'s previous channels in ``action`` are removed first, so a re-bake replaces.
    Returns the number of keys written.
    """
    if key_mode not in KEY_MODES:
        raise ValueError(f"key_mode must be one of {KEY_MODES}, got {key_mode!r}")
    if key_mode == "exact" and location_chain is None:
        raise ValueError('key_mode="exact" needs location_chain')
    frames = _check_frames(samples.frame)
    channels = {"location": samples.location, "rotation_quaternion": samples.rotation, "scale": samples.scale}
    for (name, array), width in zip(channels.items(), (3, 4, 3), strict=True):
        if np.shape(array) != (frames.size, width):
            raise ValueError(f"samples for {name}: expected shape ({frames.size}, {width}), got {np.shape(array)}")
    # Validated before clearing, so bad input leaves the action as it was.
    chain_keys = _bezier_keys(location_chain, fps, "location") if key_mode == "exact" else None
    compat.clear_action(action, obj)
    if chain_keys is not None:
        written = _write_bezier_keys(action, obj, "location", chain_keys, GROUP)
    else:
        written = write_sampled(action, obj, "location", frames, channels["location"], group=GROUP)
    written += write_sampled(action, obj, "rotation_quaternion", frames, channels["rotation_quaternion"], group=GROUP)
    written += write_sampled(action, obj, "scale", frames, channels["scale"], group=GROUP)
    return written
