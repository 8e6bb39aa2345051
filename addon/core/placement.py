"""One motion placed on many objects: time offsets, the relative transform, rotations in each object's own mode.

The math of ``blender.apply`` (numpy only), vectorised over objects x frames: arrays ``(M, N, ...)`` are M objects
at N frames each.

Relative placement, precisely. Let the animation's pose at time t be M(t) = (p(t), q(t), s(t)) (location, unit
rotation wxyz, scale) and M0 = (p0, q0, s0) its pose at the first key. The motion relative to that first pose is the
rigid motion D(t) = M0⁻¹ · M(t), rotation ``D_rot = q0⁻¹ q(t)`` and translation ``D_t = q0⁻¹ (p(t) - p0) q0`` (the
displacement seen in the first pose's frame), and the scale ratio ``s(t) / s0`` (per component). An object's basis B
= (L, R, S) (its location, rotation and scale when the animation is applied) then gets

    location(t) = L + R · D_t          rotation(t) = R · D_rot          scale(t) = S * s(t) / s0

so at the first key it keeps its own transform, and it moves, turns and scales as the animation does, in its own
frame (its rotation, not its scale, orients the displacement). Absolute placement is M(t) itself.

Time offsets: the object at rank k (by name, or by distance from an object) starts ``k * stagger`` seconds late, plus
a seeded uniform draw in ``[0, random_offset)`` (drawn in name order, so the same names and seed give the same
offsets whatever the order). Before its start an object holds the first pose, after its end the last.

Rotations in the object's own mode, continuous from frame to frame and starting next to the object's own value
(``reference``): quaternions sign-continuous; Euler angles on the branch nearest the previous frame, never jumping by
a turn; axis-angle with the axis kept on one side and the angle unwrapped.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import rotations

__all__ = [
    "ORDERS",
    "axis_angle_quaternions",
    "continuous_axis_angle",
    "continuous_euler",
    "continuous_quaternions",
    "frame_grid",
    "offset_ranks",
    "other_euler_branch",
    "relative_poses",
    "shared_times",
    "time_offsets",
]

ORDERS = ("name", "distance")
TWO_PI = 2.0 * np.pi
#: An axis-angle rotation closer than this (|sin(angle/2)|) to the identity has no axis of its own: it keeps the
#: previous frame's.
AXIS_EPS = 1e-12
#: Gimbal lock: |cos| of the middle Euler angle below this (the rotation then moves by at most this times the change
#: of the last angle when the two outer angles are re-split; to_euler's own split there is arbitrary).
LOCK_EPS = 1e-9
#: Sample times are rounded to this (2^-30 s, under a nanosecond) so that objects on the same instants share one
#: sample: a stagger of whole frames, or of a simple fraction of a frame, repeats a few phases only.
TIME_QUANTUM = 2.0**-30
#: A time offset within this many frames of a whole frame counts as whole (no extra key for it).
WHOLE_FRAME_EPS = 1e-9


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-π, π)."""
    return np.mod(a + np.pi, TWO_PI) - np.pi


# --------------------------------------------------------------------------------------------------------------------
# time offsets


def offset_ranks(names: Sequence[str], *, order: str = "name", distances=None) -> np.ndarray:
    """``(M,)`` rank of each object (0 starts first): by name, or by ``distances`` (ties by name)."""
    if order not in ORDERS:
        raise ValueError(f"order must be one of {', '.join(ORDERS)}, got {order!r}")
    names = list(names)
    if len(set(names)) != len(names):
        raise ValueError("names: each object once")
    by_name = np.argsort(np.array(names, dtype=object), kind="stable")
    if order == "distance":
        if distances is None:
            raise ValueError("order 'distance' needs the distances (from the active object)")
        d = np.asarray(distances, dtype=float)
        if d.shape != (len(names),) or not np.all(np.isfinite(d)):
            raise ValueError(f"distances: expected {len(names)} finite numbers, got shape {d.shape}")
        by_name = by_name[np.argsort(d[by_name], kind="stable")]  # stable: equal distances stay in name order
    ranks = np.empty(len(names), dtype=int)
    ranks[by_name] = np.arange(len(names))
    return ranks


def time_offsets(
    names: Sequence[str],
    *,
    stagger: float = 0.0,
    order: str = "name",
    distances=None,
    random_offset: float = 0.0,
    seed: int = 0,
) -> np.ndarray:
    """``(M,)`` seconds each object starts late: ``rank * stagger`` plus a draw in ``[0, random_offset)`` (seeded,
    in name order)."""
    for label, value in (("stagger", stagger), ("random_offset", random_offset)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{label} must be a finite number of seconds >= 0, got {value!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a whole number >= 0, got {seed!r}")
    ranks = offset_ranks(names, order=order, distances=distances)
    offsets = ranks * float(stagger)
    if random_offset > 0:
        draws = np.random.default_rng(int(seed)).uniform(0.0, float(random_offset), size=len(ranks))
        offsets = offsets + draws[offset_ranks(names, order="name")]
    return offsets


def frame_grid(frames, offsets, fps: float, *, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Each object's key frames ``(M, N')`` (whole frames) and the animation times they show ``(M, N')``.

    ``frames (N,)``: the animation's own frames at ``fps`` (``motion.frames_of``); ``start``: frames the whole
    animation moves later on the timeline; ``offsets (M,)`` seconds. Object j shows the animation at
    ``(frame - start) / fps - offsets[j]`` on frames from the one before its start to the one after its end: N' = N,
    or N + 1 when an offset is not a whole number of frames.
    """
    frames = np.asarray(frames, dtype=np.int64) + int(start)
    shift = np.asarray(offsets, dtype=float) * fps
    whole = np.abs(shift - np.round(shift)) <= WHOLE_FRAME_EPS
    shift = np.where(whole, np.round(shift), shift)
    count = len(frames) + (0 if whole.all() else 1)
    first = frames[0] + np.floor(shift).astype(np.int64)
    grid = first[:, None] + np.arange(count)[None, :]
    times = (grid - int(start)) / fps - np.asarray(offsets, dtype=float)[:, None]
    return grid, times


def shared_times(times) -> tuple[np.ndarray, np.ndarray]:
    """The distinct instants of ``times`` (rounded to :data:`TIME_QUANTUM`, sorted) and the index of each entry of
    ``times`` (raveled) among them: sample the instants once, then ``samples[index].reshape(times.shape + ...)``."""
    rounded = np.round(np.asarray(times, dtype=float).ravel() / TIME_QUANTUM) * TIME_QUANTUM
    return np.unique(rounded, return_inverse=True)


# --------------------------------------------------------------------------------------------------------------------
# relative placement


def relative_poses(location, rotation, scale, *, first, base) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The poses ``(M, N, 3|4|3)`` placed on each object's basis (see the module's docstring).

    ``first``: ``(p0 (3,), q0 (4,), s0 (3,))`` the animation's first pose; ``base``: ``(L (M, 3), R (M, 4), S (M, 3))``
    the objects' own. ``location (M, N, 3)``, ``rotation (M, N, 4)`` and ``scale (M, N, 3)``: the animation's poses.
    """
    p0, q0, s0 = (np.asarray(a, dtype=float) for a in first)
    base_location, base_rotation, base_scale = (np.asarray(a, dtype=float) for a in base)
    if np.any(s0 == 0):
        raise ValueError("first: the first pose's scale has a zero component; there is no scale ratio")
    # C = R q0⁻¹ carries the animation's frame at its first key onto the object's.
    carry = rotations.normalize(rotations.multiply(rotations.normalize(base_rotation), rotations.conjugate(q0)))
    moved = base_location[:, None, :] + rotations.rotate_vectors(carry[:, None, :], np.asarray(location) - p0)
    turned = rotations.normalize(rotations.multiply(carry[:, None, :], rotation))
    scaled = base_scale[:, None, :] * (np.asarray(scale) / s0)
    return moved, turned, scaled


# --------------------------------------------------------------------------------------------------------------------
# rotations in the object's own mode


def _sign_runs(dots: np.ndarray) -> np.ndarray:
    """``(M, N)`` ±1 from ``dots (M, N)`` (each frame against the previous one, frame 0 against the reference): the
    cumulative product of the signs (0 counts as +)."""
    return np.cumprod(np.where(dots < 0.0, -1.0, 1.0), axis=1)


def continuous_quaternions(rotation, reference) -> np.ndarray:
    """``rotation (M, N, 4)`` unit, flipped so that each frame is in the previous one's hemisphere and frame 0 in the
    hemisphere of ``reference (M, 4)`` (the object's own quaternion)."""
    q = np.asarray(rotation, dtype=float)
    previous = np.concatenate([np.asarray(reference, dtype=float)[:, None, :], q[:, :-1]], axis=1)
    return q * _sign_runs(np.einsum("mnk,mnk->mn", q, previous))[..., None]


def _euler_axes(order: str) -> tuple[int, int, int]:
    axes = tuple("XYZ".index(c) for c in order)
    if sorted(axes) != [0, 1, 2]:
        raise ValueError(f"order must be one of XYZ XZY YXZ YZX ZXY ZYX, got {order!r}")
    return axes


def other_euler_branch(euler, order: str) -> np.ndarray:
    """The same rotations' second Euler triple: the first- and last-applied angles turned by π, the middle one
    ``π - b``."""
    first, middle, last = _euler_axes(order)
    other = np.array(euler, dtype=float, copy=True)
    other[..., first] += np.pi
    other[..., middle] = np.pi - other[..., middle]
    other[..., last] += np.pi
    return other


def _distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sum of the componentwise angle differences, each wrapped to [-π, π) (a turn apart is no distance)."""
    return np.abs(_wrap(a - b)).sum(axis=-1)


def continuous_euler(rotation, order: str, reference) -> np.ndarray:
    """``(M, N, 3)`` Euler angles (radians, Blender's ``order``) of ``rotation (M, N, 4)``, continuous: each frame on
    the branch nearest the previous frame and never a turn away from it; frame 0 nearest ``reference (M, 3)`` (the
    object's own angles, whatever turns they hold).

    Both branches are isometric images of each other under the wrapped distance, so whether frame i changes branch
    depends only on the principal angles of frame i and of the frame it is compared with: the choice is a cumulative
    parity, without a loop. At gimbal lock (the middle angle at ±90°, :data:`LOCK_EPS`) only the sum or difference
    of the outer two angles is defined: a run of locked frames is compared with nothing, and its last-applied angle
    goes linearly from the frame before the run (or the reference) to the frame after it, the first-applied angle
    keeping the rotation.
    """
    q = np.asarray(rotation, dtype=float)
    middle = _euler_axes(order)[1]
    principal = rotations.to_euler(q, order=order)
    other = other_euler_branch(principal, order)
    reference = np.asarray(reference, dtype=float)
    locked = np.abs(np.cos(principal[..., middle])) < LOCK_EPS
    before = _last_unlocked_before(locked)  # (M, N): 0 the reference, k frame k - 1
    compared = np.concatenate([reference[:, None], principal], axis=1)
    compared = np.take_along_axis(compared, before[..., None], axis=1)
    switch = (_distance(compared, other) < _distance(compared, principal)) & ~locked
    on_other = (np.cumsum(switch, axis=1) % 2).astype(bool)
    chosen = np.where(on_other[..., None], other, principal)
    if locked.any():
        chosen[locked] = _resplit(chosen, q, locked, before, reference, order)
    start = chosen[:, 0] + TWO_PI * np.round((reference - chosen[:, 0]) / TWO_PI)
    steps = _wrap(np.diff(chosen, axis=1))
    return np.concatenate([start[:, None], start[:, None] + np.cumsum(steps, axis=1)], axis=1)


def _last_unlocked_before(locked: np.ndarray) -> np.ndarray:
    """``(M, N)``: for each frame, 1 + the index of the last frame before it that is not locked (0: none, the
    reference)."""
    index = np.where(~locked, np.arange(1, locked.shape[1] + 1), 0)
    running = np.maximum.accumulate(index, axis=1)
    return np.concatenate([np.zeros((len(locked), 1), dtype=running.dtype), running[:, :-1]], axis=1)


def _first_unlocked_after(locked: np.ndarray) -> np.ndarray:
    """``(M, N)``: for each frame, the index of the first frame after it that is not locked (N: none)."""
    n = locked.shape[1]
    index = np.where(~locked, np.arange(n), n)
    running = np.minimum.accumulate(index[:, ::-1], axis=1)[:, ::-1]
    return np.concatenate([running[:, 1:], np.full((len(locked), 1), n, dtype=running.dtype)], axis=1)


def _resplit(chosen, q, locked, before, reference, order: str) -> np.ndarray:
    """The locked frames' Euler triples ``(K, 3)``: the last-applied angle interpolated between the unlocked frames
    around the run (held where the run reaches the end), the first-applied one moved to keep the rotation (the first
    angle plus or minus the last is what is defined; the sign that reproduces q is taken)."""
    first, _middle, last = _euler_axes(order)
    n = locked.shape[1]
    rows, frames = np.nonzero(locked)
    after = _first_unlocked_after(locked)[rows, frames]
    outer = np.concatenate([reference[:, None, last], chosen[..., last]], axis=1)
    entry = outer[rows, before[rows, frames]]
    exit_ = np.where(after < n, outer[rows, np.minimum(after, n - 1) + 1], entry)
    exit_ = entry + _wrap(exit_ - entry)
    span = np.where(after < n, after - (before[rows, frames] - 1), 1)
    angle = entry + (exit_ - entry) * (frames - (before[rows, frames] - 1)) / span
    euler = chosen[rows, frames]
    change = angle - euler[:, last]
    candidates = np.repeat(euler[None], 2, axis=0)
    candidates[..., last] = angle
    candidates[0, :, first] -= change
    candidates[1, :, first] += change
    match = np.abs(np.einsum("ckj,kj->ck", rotations.from_euler(candidates, order=order), q[rows, frames]))
    return np.where((match[1] > match[0])[:, None], candidates[1], candidates[0])


def continuous_axis_angle(rotation, reference) -> np.ndarray:
    """``(M, N, 4)`` Blender axis-angle ``(angle, x, y, z)`` of ``rotation (M, N, 4)``, continuous: the unit axis on
    the side of the previous frame's (``(θ, n)`` and ``(-θ, -n)`` are one rotation), kept through the identity where
    the axis is undefined, the angle unwrapped; frame 0 next to ``reference (M, 4)``, the object's own axis-angle."""
    reference = np.asarray(reference, dtype=float)
    ref_axis = _unit_or(reference[:, 1:], np.array([0.0, 1.0, 0.0]))
    q = np.asarray(rotation, dtype=float)
    vector = q[..., 1:]
    length = np.linalg.norm(vector, axis=-1)
    angle = 2.0 * np.arctan2(length, q[..., 0])  # [0, 2π]: the sign-continuous q keeps it continuous
    defined = length > AXIS_EPS
    axis = np.where(defined[..., None], vector / np.where(defined, length, 1.0)[..., None], 0.0)
    # Where undefined, the last defined axis before it (the reference before the first).
    axes = np.concatenate([ref_axis[:, None, :], axis], axis=1)
    filled = np.concatenate([np.ones((len(q), 1), dtype=bool), defined], axis=1)
    source = np.maximum.accumulate(np.where(filled, np.arange(filled.shape[1]), 0), axis=1)
    axes = np.take_along_axis(axes, source[..., None], axis=1)
    sign = _sign_runs(np.einsum("mnk,mnk->mn", axes[:, 1:], axes[:, :-1]))
    axis, angle = axes[:, 1:] * sign[..., None], angle * sign
    start = angle[:, 0] + TWO_PI * np.round((reference[:, 0] - angle[:, 0]) / TWO_PI)
    angle = np.concatenate([start[:, None], start[:, None] + np.cumsum(_wrap(np.diff(angle, axis=1)), axis=1)], axis=1)
    return np.concatenate([angle[..., None], axis], axis=-1)


def _unit_or(vectors: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.where(length > 0, vectors / np.where(length > 0, length, 1.0), fallback)


def quaternions_of(values, mode: str) -> np.ndarray:
    """The unit wxyz of Blender rotation values ``(..., 3|4)`` in rotation ``mode`` (an Euler order, ``"QUATERNION"``
    or ``"AXIS_ANGLE"``; a zero quaternion or axis is the identity, as Blender)."""
    values = np.asarray(values, dtype=float)
    if mode == "QUATERNION":
        length = np.linalg.norm(values, axis=-1, keepdims=True)
        return np.where(length > 0, values / np.where(length > 0, length, 1.0), np.array([1.0, 0.0, 0.0, 0.0]))
    if mode == "AXIS_ANGLE":
        return axis_angle_quaternions(values)
    return rotations.from_euler(values, order=mode)


def axis_angle_quaternions(axis_angle) -> np.ndarray:
    """``(..., 4)`` unit wxyz of Blender axis-angle ``(angle, x, y, z)`` (a zero axis: the identity, as Blender)."""
    axis_angle = np.asarray(axis_angle, dtype=float)
    half = 0.5 * axis_angle[..., 0]
    axis = _unit_or(axis_angle[..., 1:], np.zeros(3))
    q = np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * axis], axis=-1)
    no_axis = ~np.any(axis != 0, axis=-1, keepdims=True)
    return np.where(no_axis, np.array([1.0, 0.0, 0.0, 0.0]), q)
