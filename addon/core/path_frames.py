"""Orientation that follows the path: the rotation mode ``follow_path`` (preset format version 2).

The avatar's ``forward_axis`` points along the path's analytic velocity (never finite differences) and its up (local
+Z; local +Y when the forward axis is ±Z) stays as near to a world ``up`` vector as the path allows. With
``frame="minimal"`` the up instead comes from a rotation-minimising frame (the double reflection method of Wang,
Jüttler, Zheng and Liu, 2008), which does not flip where the path passes vertical. ``bank`` rolls the avatar into a
turn by ``bank · atan(v² κ / g)`` (v the horizontal speed, κ the curvature of the path's horizontal projection),
capped at ``max_bank`` degrees. Where the speed is zero (a key at rest) the last heading holds.

The minimal frame is computed once per curve on a fine grid (each double reflection is a rotation that does not depend
on the frame it moves, so the frames are a cumulative product of rotations: a parallel prefix, vectorised) and carried
from the grid point before each sample with one more double reflection. In a closed curve the frame that comes back
round the loop differs from the first by a roll about the tangent (the holonomy); that roll is distributed linearly
in arc length, so the seam is continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import rotations

AXES = {
    "X": (1.0, 0.0, 0.0),
    "-X": (-1.0, 0.0, 0.0),
    "Y": (0.0, 1.0, 0.0),
    "-Y": (0.0, -1.0, 0.0),
    "Z": (0.0, 0.0, 1.0),
    "-Z": (0.0, 0.0, -1.0),
}
FRAMES = ("up", "minimal")
GRAVITY = 9.81
#: Minimal-frame grid points per key segment (and at least this many per frame of the segment).
GRID_PER_SEGMENT = 64
GRID_PER_FRAME = 4
#: A velocity below this (relative to the path's size per second) is "at rest": the heading holds.
REST_SPEED = 1e-9


@dataclass(frozen=True)
class PathFrame:
    """The options of ``follow_path``; validated here, naming the argument."""

    forward_axis: str = "Y"
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    frame: str = "up"
    bank: float = 0.0
    max_bank: float = 90.0  # degrees
    offset_interpolation: str = "slerp"

    def __post_init__(self):
        if self.forward_axis not in AXES:
            raise ValueError(f"forward_axis: unknown axis {self.forward_axis!r} (valid: {', '.join(AXES)})")
        if self.frame not in FRAMES:
            raise ValueError(f"frame: unknown frame {self.frame!r} (valid: {', '.join(FRAMES)})")
        up = np.asarray(self.up, dtype=float)
        if up.shape != (3,) or not np.isfinite(up).all() or not np.linalg.norm(up) > 1e-12:
            raise ValueError("up: must be a non-zero vector of 3 finite numbers")
        if not 0.0 <= self.bank <= 1.0:
            raise ValueError(f"bank: must be in [0, 1], got {self.bank:g}")
        if not 0.0 <= self.max_bank <= 90.0:
            raise ValueError(f"max_bank: must be in [0, 90] degrees, got {self.max_bank:g}")
        if self.offset_interpolation not in ("slerp", "squad", "euler", "euler_shortest"):
            raise ValueError(f"offset_interpolation: unknown rotation mode {self.offset_interpolation!r}")

    @property
    def local_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The avatar's own forward and up axes."""
        forward = np.array(AXES[self.forward_axis])
        up = np.array([0.0, 1.0, 0.0]) if self.forward_axis in ("Z", "-Z") else np.array([0.0, 0.0, 1.0])
        return forward, up


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product, column by column (np.cross on (n, 3) arrays is several times slower)."""
    a, b = np.broadcast_arrays(a, b)
    out = np.empty(a.shape)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _lengths(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``v`` made unit, and a mask of the rows that had a length to make unit."""
    length = _lengths(v)
    ok = length > 0
    return v / np.where(ok, length, 1.0)[:, None], ok


def _hold(v: np.ndarray, ok: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows where ``ok`` is False take the last good row before them (the first good row at the start; ``fallback``
    when there is none): a heading holds where the avatar rests."""
    if ok.all():
        return v
    if not ok.any():
        return np.broadcast_to(fallback, v.shape).copy()
    index = np.where(ok, np.arange(len(ok)), 0)
    np.maximum.accumulate(index, out=index)
    first = int(np.argmax(ok))
    index[:first] = first
    return v[index]


def tangents(curve, t: np.ndarray, *, scale: float, velocity: np.ndarray | None = None) -> np.ndarray:
    """Unit tangents of ``curve`` at sorted ``t`` (analytic velocity, or the given one), held where it rests."""
    velocity = curve.velocity(t) if velocity is None else velocity
    speed = _lengths(velocity)
    ok = speed > REST_SPEED * scale
    unit = velocity / np.where(ok, speed, 1.0)[:, None]
    return _hold(unit, ok, np.array([0.0, 1.0, 0.0]))


def bank_angles(
    curve, t: np.ndarray, warp_rate: np.ndarray, frame: PathFrame, *, velocity: np.ndarray | None = None
) -> np.ndarray:
    """The roll into the turn, radians (positive: a left turn seen from +Z): ``bank · atan(v² κ / g)``, capped."""
    if frame.bank == 0.0:
        return np.zeros(len(t))
    v = (curve.velocity(t) if velocity is None else velocity)[:, :2]
    a = curve.acceleration(t)[:, :2]
    cross = v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]
    horizontal = np.linalg.norm(v, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        lateral = np.where(horizontal > 0, warp_rate**2 * cross / horizontal, 0.0)  # v_h² κ, signed
    angle = frame.bank * np.arctan(lateral / GRAVITY)
    cap = np.radians(frame.max_bank)
    return np.clip(angle, -cap, cap)


def up_frame_normals(forward: np.ndarray, up) -> np.ndarray:
    """The up of the frame at each forward direction: the world ``up`` made perpendicular to it; held where the
    forward direction is parallel to ``up`` (a vertical tangent), so the avatar never flips there."""
    up = np.asarray(up, dtype=float) / np.linalg.norm(up)
    right, ok = _unit(_cross(forward, up))
    right = _hold(right, ok, _any_perpendicular(forward[0]))
    return _cross(right, forward)


def _any_perpendicular(v: np.ndarray) -> np.ndarray:
    helper = np.array([1.0, 0.0, 0.0]) if abs(v[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    out = _cross(v, helper)
    return out / np.linalg.norm(out)


def _reflect(v: np.ndarray, normal: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Reflect rows of ``v`` in the planes through 0 with ``normal`` rows (``c = |normal|²``; 0: no reflection)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(c > 0, 2.0 * np.sum(normal * v, axis=1) / c, 0.0)
    return v - k[:, None] * normal


def _double_reflection_matrices(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(n-1, 3, 3)``: the rotation that carries a frame from point i to i+1 (Wang et al. 2008, eq. 5): reflect in
    the plane bisecting x_i x_{i+1}, then in the one that maps the reflected tangent onto t_{i+1}."""
    v1 = x[1:] - x[:-1]
    c1 = np.sum(v1 * v1, axis=1)
    t_l = _reflect(t[:-1], v1, c1)
    v2 = t[1:] - t_l
    c2 = np.sum(v2 * v2, axis=1)
    eye = np.broadcast_to(np.eye(3), (len(v1), 3, 3))
    # Both reflections or neither (a rest, where neither the point nor the held tangent moves): one alone would not
    # be a rotation.
    both = (c1 > 0) & (c2 > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = eye - np.where(both, 2.0 / c1, 0.0)[:, None, None] * v1[:, :, None] * v1[:, None, :]
        h2 = eye - np.where(both, 2.0 / c2, 0.0)[:, None, None] * v2[:, :, None] * v2[:, None, :]
    return h2 @ h1


def _prefix_products(q: np.ndarray) -> np.ndarray:
    """Cumulative quaternion products ``q_k ⋯ q_1 q_0`` (later ones applied last), by a parallel prefix: log2(n)
    vectorised passes instead of n sequential ones."""
    out = q.copy()
    step = 1
    while step < len(out):
        out[step:] = rotations.multiply(out[step:], out[:-step])
        out = rotations.normalize(out)
        step *= 2
    return out


@dataclass(frozen=True)
class MinimalFrame:
    """A rotation-minimising frame of one curve on a fixed grid: ``grid`` times (path time), points, tangents and the
    frame's up ``normals`` there (holonomy distributed for closed curves)."""

    grid: np.ndarray
    points: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray

    @classmethod
    def build(cls, curve, key_times: np.ndarray, *, up, fps: float, closed: bool, scale: float) -> MinimalFrame:
        grid = _grid(key_times, fps)
        points = curve.position(grid)
        tangent = tangents(curve, grid, scale=scale)
        start = up_frame_normals(tangent[:1], up)[0]
        steps = _double_reflection_matrices(points, tangent)
        carried = _prefix_products(rotations.from_matrix(steps))
        normals = np.concatenate([start[None], rotations.rotate_vectors(carried, start)])
        normals = cls._orthonormal(normals, tangent)
        if closed:
            normals = cls._distribute_holonomy(normals, tangent, points)
        return cls(grid, points, tangent, normals)

    @staticmethod
    def _orthonormal(normals: np.ndarray, tangent: np.ndarray) -> np.ndarray:
        """Remove the rounding the products gathered: each normal exactly perpendicular to its tangent, unit."""
        normals = normals - np.sum(normals * tangent, axis=1)[:, None] * tangent
        unit, ok = _unit(normals)
        return _hold(unit, ok, _any_perpendicular(tangent[0]))

    @staticmethod
    def _distribute_holonomy(normals: np.ndarray, tangent: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Roll each frame about its tangent by minus the seam's mismatch times its share of the arc length."""
        came_back, start = normals[-1], normals[0]
        angle = np.arctan2(np.dot(_cross(came_back, start), tangent[0]), np.dot(came_back, start))
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        share = arc / arc[-1] if arc[-1] > 0 else np.linspace(0.0, 1.0, len(arc))
        roll = rotations.from_axis_angle(tangent, angle * share)
        return rotations.rotate_vectors(roll, normals)

    def normals_at(self, curve, t: np.ndarray, *, scale: float, tangent: np.ndarray | None = None) -> np.ndarray:
        """The frame's up at path times ``t``: carried from the grid point before each by one double reflection
        (coordinate-major inside: rows of samples)."""
        index = np.clip(np.searchsorted(self.grid, t, side="right") - 1, 0, len(self.grid) - 1)
        x0, t0, n0 = (np.ascontiguousarray(a.T)[:, index] for a in (self.points, self.tangents, self.normals))
        t1 = tangents(curve, t, scale=scale) if tangent is None else tangent
        v1 = np.ascontiguousarray(curve.position(t).T) - x0
        c1 = np.einsum("im,im->m", v1, v1)
        v2 = np.ascontiguousarray(t1.T) - _reflect_rows(t0, v1, c1)
        c2 = np.einsum("im,im->m", v2, v2)
        both = (c1 > 0) & (c2 > 0)
        n1 = _reflect_rows(_reflect_rows(n0, v1, np.where(both, c1, 0.0)), v2, np.where(both, c2, 0.0))
        return self._orthonormal(np.ascontiguousarray(n1.T), t1)


def _reflect_rows(v: np.ndarray, normal: np.ndarray, c: np.ndarray) -> np.ndarray:
    """:func:`_reflect` on coordinate-major ``(3, m)`` vectors."""
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(c > 0, 2.0 * np.einsum("im,im->m", normal, v) / c, 0.0)
    return v - k * normal


def _grid(key_times: np.ndarray, fps: float) -> np.ndarray:
    """Grid times along the keys: per segment max(GRID_PER_SEGMENT, GRID_PER_FRAME per frame) points."""
    h = np.diff(key_times)
    counts = np.maximum(GRID_PER_SEGMENT, np.ceil(h * fps * GRID_PER_FRAME)).astype(int)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    segment = np.repeat(np.arange(len(h)), counts)
    local = (np.arange(offsets[-1]) - offsets[segment]) / counts[segment]
    return np.concatenate([key_times[segment] + local * h[segment], key_times[-1:]])


def orientations(forward: np.ndarray, normal: np.ndarray, roll: np.ndarray, frame: PathFrame) -> np.ndarray:
    """Quaternions (wxyz) turning the avatar's forward axis onto ``forward`` and its up onto ``normal`` rolled by
    ``-roll`` about ``forward`` (into the turn): the shortest arc from the local forward axis, then the twist about
    ``forward`` that brings the up round (closed forms: no matrices). Computed coordinate-major (rows of samples,
    contiguous), several times faster than on ``(m, 3)`` rows."""
    local_forward, local_up = frame.local_axes
    f = np.ascontiguousarray(forward.T)
    n = np.ascontiguousarray(normal.T)
    arc = _shortest_arc(local_forward, f)
    carried_up = _rotate(arc, local_up)
    twist = np.arctan2(np.einsum("im,im->m", _cross_rows(carried_up, n), f), np.einsum("im,im->m", carried_up, n))
    half = 0.5 * (twist - roll)
    twist_q = np.empty((4, len(half)))
    twist_q[0] = np.cos(half)
    twist_q[1:] = np.sin(half) * f
    return rotations.make_sign_continuous(_multiply(twist_q, arc).T)


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of coordinate-major ``(3, m)`` vectors (``a`` may be one ``(3,)`` vector)."""
    a = a if a.ndim == 2 else a[:, None]
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Coordinate-major unit quaternions ``q (4, m)`` applied to one vector ``v``: ``v + 2w (u×v) + 2 u×(u×v)``."""
    u = q[1:]
    uv = np.stack([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
    return v[:, None] + 2.0 * (q[0] * uv + _cross_rows(u, uv))


def _multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of coordinate-major quaternions ``(4, m)`` (wxyz)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def _shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation of least angle taking unit ``a`` onto each unit column of ``b (3, m)``: ``(1 + a·b, a × b)``
    normalised, ``(4, m)``; about an axis perpendicular to ``a`` where ``b = -a`` (any such axis is shortest)."""
    q = np.empty((4, b.shape[1]))
    q[0] = 1.0 + a @ b
    q[1:] = _cross_rows(a, b)
    length = np.sqrt(np.einsum("im,im->m", q, q))
    opposite = length < 1e-12
    if opposite.any():
        q[:, opposite] = np.concatenate([[0.0], _any_perpendicular(a)])[:, None]
        length[opposite] = 1.0
    return q / length
