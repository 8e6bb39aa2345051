"""Position curves through (or near) timed key frames: cubic Bezier chains and single Bezier curves.

Every curve is a function of time in seconds. Interpolating families pass through every key at its time; the
approximating ones (``bezier``, ``bspline``) use the keys as control points and pass through the first and last only.

Most families are built as a ``CubicBezierChain``: one cubic Bezier per key interval. A Hermite piece from key i to
key i+1 (duration ``h``, outgoing tangent ``m_out_i``, incoming tangent ``m_in_{i+1}``, both in units per second) has
the control points

    P_i,   P_i + m_out_i h / 3,   P_{i+1} - m_in_{i+1} h / 3,   P_{i+1}.

Where ``m_in_i == m_out_i`` the chain is C1 in time (velocity continuous); C0 always (consecutive pieces share keys).

**Closed curves** (``closed=True``): ``points[-1]`` must equal ``points[0]``; the last key is the seam, the period is
``times[-1] - times[0]`` and ``evaluate`` wraps ``t`` into it. Tangents at the seam use wrap-around neighbours (key
n-2 before key 0, key 1 after key n-1), periodic systems for ``natural`` and a periodic B-spline for ``bspline``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ._checks import SampleMessages, as_real_array, as_samples
from .bezier import _as_control_points, _bezier, elevate, hodograph

__all__ = [
    "APPROXIMATING",
    "FAMILY_OPTIONS",
    "INTERPOLATING",
    "BezierCurve",
    "CubicBezierChain",
    "Derivatives",
    "Junction",
    "NeighbourSlopes",
    "bezier_curve",
    "bspline",
    "cardinal",
    "catmull_rom",
    "control_polygon",
    "hermite",
    "junction",
    "key_distances",
    "kochanek_bartels",
    "linear",
    "make_curve",
    "natural",
    "neighbour_slopes",
]

TIME_TOLERANCE = 1e-9  # open curves accept t this far outside their span (rounding of frame / fps), then clamp
SEAM_TOLERANCE = 1e-9  # closed curves: |points[-1] - points[0]| allowed, relative to the key scale


class Junction(NamedTuple):
    """How two consecutive pieces meet at ``time``: position gap, |velocity jump| (units/s) and the angle in degrees
    between the two velocities (0 when either is zero)."""

    time: float
    position_gap: float
    velocity_jump: float
    direction_angle_deg: float


def junction(time: float, p_left, p_right, v_left, v_right) -> Junction:
    nl, nr = float(np.linalg.norm(v_left)), float(np.linalg.norm(v_right))
    if nl == 0.0 or nr == 0.0:
        angle = 0.0
    else:  # Kahan's angle formula: accurate near 0 and 180 degrees, where acos of the cosine is not
        a, b = np.asarray(v_left) * nr, np.asarray(v_right) * nl
        angle = math.degrees(2.0 * math.atan2(float(np.linalg.norm(a - b)), float(np.linalg.norm(a + b))))
    return Junction(
        float(time),
        float(np.linalg.norm(np.asarray(p_right) - p_left)),
        float(np.linalg.norm(np.asarray(v_right) - v_left)),
        angle,
    )


_T_MESSAGES = SampleMessages(
    shape="{name} must be a scalar or a 1-D array of times, got shape {shape}",
    empty="{name} is empty: need at least one time",
    nonfinite=None,  # checked by _wrap_or_clamp together with the span, in the same min / max pass
)


def _as_times(t) -> np.ndarray:
    return as_samples(t, _T_MESSAGES)


def _derivative_order(derivative) -> int:
    if isinstance(derivative, bool) or not isinstance(derivative, (int, np.integer)) or derivative < 0:
        raise ValueError(f"derivative must be a non-negative integer, got {derivative!r}")
    return int(derivative)


def _wrap_or_clamp(t: np.ndarray, start: float, end: float, closed: bool) -> np.ndarray:
    """Closed: wrap into [start, end] by the period. Open: refuse beyond ``TIME_TOLERANCE``, then clamp.
    NaN / inf are refused too (min / max propagate them, which saves a separate pass)."""
    lo, hi = float(t.min()), float(t.max())
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError("t contains NaN or inf")
    if closed:
        if lo >= start and hi <= end:
            return t
        return start + np.mod(t - start, end - start)
    if lo < start - TIME_TOLERANCE or hi > end + TIME_TOLERANCE:
        raise ValueError(f"t outside the curve's time span [{start:g}, {end:g}]: got values in [{lo:g}, {hi:g}]")
    if lo >= start and hi <= end:
        return t
    return np.clip(t, start, end)


_SLICE_MIN = 512  # sorted t with this many samples per piece: piece-by-piece slices (below, the gather wins)


_BLOCK = 1 << 16  # samples per block on the unsorted path
_BUCKET_STEPS = 8  # the bucket lookup may advance at most this many pieces per sample, else binary search
_BUCKET_MIN_SAMPLES = 256  # fewer samples in a call: a binary search each (the same pieces) beats making the table


def _bucket_table(times: np.ndarray):
    """A uniform lookup table for piece indices: bucket b of G over the span starts in piece ``first[b]``; G is
    chosen so that a bucket holds about one piece boundary. ``None`` when pieces are too uneven for it to pay."""
    pieces, span = times.size - 1, times[-1] - times[0]
    count = int(np.clip(np.ceil(2.0 * span / np.diff(times).min()), pieces, 1 << 20))
    edges = times[0] + span * (np.arange(count) / count)
    first = np.clip(np.searchsorted(times, edges, side="right") - 1, 0, pieces - 1)
    steps = int(np.diff(np.append(first, pieces - 1)).max())
    return None if steps > _BUCKET_STEPS else (count / span, first, steps)


def _locate(times: np.ndarray, buckets, t: np.ndarray) -> np.ndarray:
    """Piece index of each t: the largest k < K with ``times[k] <= t``, like ``searchsorted(side="right") - 1``.

    With a bucket table: start at the bucket's first piece, advance while the next piece has begun (at most
    ``steps + 1`` vectorised passes), then step back once where the bucket index rounded up. ~3x faster than a
    binary search per sample on unsorted input."""
    pieces = times.size - 1
    if buckets is None:
        return np.clip(np.searchsorted(times, t, side="right") - 1, 0, pieces - 1)
    scale, first, steps = buckets
    b = ((t - times[0]) * scale).astype(np.intp)
    np.clip(b, 0, first.size - 1, out=b)
    seg = first[b]
    for _ in range(steps + 1):  # +1: t just past a bucket edge may have rounded into the previous bucket
        seg += (times[seg + 1] <= t) & (seg < pieces - 1)
    seg -= (times[seg] > t) & (seg > 0)
    return seg


def _horner(out: np.ndarray, coeffs, s: np.ndarray) -> None:
    """``out = (((c0 s + c1) s + c2) s + ...)`` in place, highest power first; ``coeffs`` broadcast to ``out``."""
    if len(coeffs) == 1:
        out[...] = coeffs[0]
        return
    np.multiply(coeffs[0], s, out=out)
    for c in coeffs[1:-1]:
        out += c
        out *= s
    out += coeffs[-1]


# ---------------------------------------------------------------------------------------------------------------------
# curve types


class Derivatives:
    """``position`` / ``velocity`` / ``acceleration`` of a curve in time, from its ``evaluate(t, derivative=k)`` (the
    chains, the Bezier curve and ``core.channels.ChannelPath`` share them)."""

    def position(self, t) -> np.ndarray:
        return self.evaluate(t)

    def velocity(self, t) -> np.ndarray:
        return self.evaluate(t, derivative=1)

    def acceleration(self, t) -> np.ndarray:
        return self.evaluate(t, derivative=2)


@dataclass(frozen=True, eq=False)
class CubicBezierChain(Derivatives):
    """K cubic Bezier pieces; piece k spans ``[times[k], times[k+1]]`` with control points ``control_points[k]``.

    In local time ``s = t - times[k]`` (``u = s / h_k``) piece k is ``sum_i B_i^3(u) C[k, i]``; evaluated in power
    form ``c0 + s (c1 + s (c2 + s c3))`` with per-piece coefficients precomputed once (cubic: well conditioned).
    Derivatives are in units per second^k; they exist piecewise (at a junction the right-hand piece is used, at the
    end of the span the last piece). ``evaluate`` returns an ``(m, d)`` array that is the transposed view of a
    coordinate-major buffer (fast inner loops over samples); ``np.ascontiguousarray`` it if C order matters.
    Sorted ``t`` (e.g. frames) is evaluated piece by piece on contiguous slices; unsorted ``t`` through a bucket
    table and one gather of the coefficients per block.
    """

    times: np.ndarray
    control_points: np.ndarray
    closed: bool = False
    family: str = "bezier_chain"
    passes_through_keys: bool = True
    _coeffs: np.ndarray = field(init=False, repr=False)  # (4, K, d): power coefficients in local seconds
    _made: dict = field(init=False, repr=False)  # per derivative its Horner rows, and the bucket table: when first used

    def __post_init__(self):
        times = np.array(self.times, dtype=np.float64)
        cp = np.array(self.control_points, dtype=np.float64)
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"chain times must be a 1-D array of at least 2 values, got shape {times.shape}")
        if not np.all(np.isfinite(times)) or not np.all(np.isfinite(cp)):
            raise ValueError("chain times or control points contain NaN or inf")
        if np.any(np.diff(times) <= 0):
            raise ValueError("chain times must be strictly increasing")
        if cp.ndim != 3 or cp.shape[:2] != (times.size - 1, 4) or cp.shape[2] == 0:
            raise ValueError(f"control points must have shape ({times.size - 1}, 4, d), got {cp.shape}")
        if self.closed and not _seam_closed(cp[-1, 3], cp[0, 0], atol=SEAM_TOLERANCE * _scale(cp)):
            raise ValueError("closed chain: the last piece must end where the first begins")
        h = np.diff(times)[:, None]
        p0, p1, p2, p3 = cp[:, 0], cp[:, 1], cp[:, 2], cp[:, 3]
        # power coefficients in local seconds: a_j / h^j with a the power form in u
        with np.errstate(over="ignore", invalid="ignore"):  # reported below, as a ValueError
            coeffs = np.stack(
                [p0, 3.0 * (p1 - p0) / h, 3.0 * (p0 - 2.0 * p1 + p2) / h**2, (p3 - p0 + 3.0 * (p1 - p2)) / h**3]
            )
        if not np.all(np.isfinite(coeffs)):
            raise ValueError("control points too large for their time spans: the polynomial coefficients overflow")
        for name, value in (("times", times), ("control_points", cp)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_coeffs", coeffs)
        object.__setattr__(self, "_made", {})  # a curve built and sampled once (a clip of a timeline) makes less
        object.__setattr__(self, "closed", bool(self.closed))

    def _poly(self, k: int) -> np.ndarray:
        """Derivative k's Horner rows: ``sum_j j!/(j-k)! c_j s^(j-k)`` highest power first, ``(4-k, d, K)``: per
        power and coordinate a contiguous row over the pieces (cheap gathers, and the evaluation runs
        coordinate-major so the inner loops span samples, not the d = 3 coordinates)."""
        rows = self._made.get(k)
        if rows is None:
            factors = [math.perm(j, k) for j in range(k, 4)]
            rows = np.ascontiguousarray(
                np.stack([f * self._coeffs[j].T for f, j in zip(factors, range(k, 4), strict=True)][::-1])
            )
            rows.flags.writeable = False
            self._made[k] = rows
        return rows

    @property
    def _buckets(self):
        """The bucket table of :func:`_locate` (None where the pieces are too uneven for one)."""
        if "buckets" not in self._made:
            self._made["buckets"] = _bucket_table(self.times)
        return self._made["buckets"]

    @property
    def start(self) -> float:
        return float(self.times[0])

    @property
    def end(self) -> float:
        return float(self.times[-1])

    @property
    def dimension(self) -> int:
        return int(self.control_points.shape[2])

    def evaluate(self, t, *, derivative: int = 0) -> np.ndarray:
        """Position (``derivative=0``) or the k-th time derivative at ``t (m,)`` → ``(m, d)``."""
        k = _derivative_order(derivative)
        t = _wrap_or_clamp(_as_times(t), self.start, self.end, self.closed)
        m, d = t.shape[0], self.dimension
        if k > 3:
            return np.zeros((m, d))
        poly, times = self._poly(k), self.times
        pieces = times.size - 1
        out = np.empty((d, m))  # coordinate-major; returned as its (m, d) transpose (a view, no copy)
        if m >= _SLICE_MIN * pieces and (m == 1 or bool((t[1:] >= t[:-1]).all())):
            # sorted samples (the usual case: frames): each piece is a contiguous slice, coefficients broadcast
            bounds = np.concatenate([[0], np.searchsorted(t, times[1:-1], side="left"), [m]])
            for i in range(pieces):  # a loop over pieces, each slice vectorised
                a, b = bounds[i], bounds[i + 1]
                if a < b:
                    _horner(out[:, a:b], poly[:, :, i : i + 1], t[a:b] - times[i])
            return out.T
        width = poly.shape[0]
        flat = poly.reshape(width * d, pieces)
        buckets = self._buckets if m >= _BUCKET_MIN_SAMPLES else None
        for a in range(0, m, _BLOCK):  # a loop over blocks of samples (bounded temporaries), each vectorised
            tb = t[a : a + _BLOCK]
            seg = _locate(times, buckets, tb)
            s = tb - times[seg]
            c = flat.take(seg, axis=1).reshape(width, d, -1)  # all coefficients of the block, one gather
            _horner(out[:, a : a + _BLOCK], c, s)
        return out.T

    def continuity(self) -> list[Junction]:
        """One ``Junction`` per inner key time (and one at the seam, time ``times[-1]``, when closed)."""
        cp, h = self.control_points, np.diff(self.times)
        v_end = 3.0 * (cp[:, 3] - cp[:, 2]) / h[:, None]  # velocity where each piece ends
        v_start = 3.0 * (cp[:, 1] - cp[:, 0]) / h[:, None]  # ... and where it starts
        result = [
            junction(self.times[k + 1], cp[k, 3], cp[k + 1, 0], v_end[k], v_start[k + 1]) for k in range(len(h) - 1)
        ]
        if self.closed:
            result.append(junction(self.times[-1], cp[-1, 3], cp[0, 0], v_end[-1], v_start[0]))
        return result


@dataclass(frozen=True, eq=False)
class BezierCurve(Derivatives):
    """One Bezier curve of order n over ``[t0, t1]``: ``P(t) = sum_i B_i^n(u) P_i`` with ``u = (t - t0) / (t1 - t0)``.

    C-infinity inside; passes through the first and last control points only. Derivatives in units per second^k:
    ``d^k P / dt^k = hodograph_k(u) / (t1 - t0)^k``. Closed curves (first == last control point) wrap t; they are C0
    at the seam.
    """

    control_points: np.ndarray
    t0: float
    t1: float
    closed: bool = False
    family: str = "bezier"
    passes_through_keys: bool = False

    def __post_init__(self):
        cp = _as_control_points(self.control_points).copy()
        t0, t1 = float(self.t0), float(self.t1)
        if not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
            raise ValueError(f"Bezier time span must be finite with t0 < t1, got [{t0}, {t1}]")
        if self.closed and not _seam_closed(cp[-1], cp[0], atol=SEAM_TOLERANCE * _scale(cp)):
            raise ValueError("closed Bezier curve: the last control point must equal the first")
        cp.flags.writeable = False
        object.__setattr__(self, "control_points", cp)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "t1", t1)
        object.__setattr__(self, "closed", bool(self.closed))

    @property
    def times(self) -> np.ndarray:
        """The piece times ``[t0, t1]`` (one piece), for code that treats chains and single curves alike."""
        return np.array([self.t0, self.t1])

    @property
    def start(self) -> float:
        return self.t0

    @property
    def end(self) -> float:
        return self.t1

    @property
    def dimension(self) -> int:
        return int(self.control_points.shape[1])

    def evaluate(self, t, *, derivative: int = 0) -> np.ndarray:
        k = _derivative_order(derivative)
        t = _wrap_or_clamp(_as_times(t), self.t0, self.t1, self.closed)
        span = self.t1 - self.t0
        u = np.clip((t - self.t0) / span, 0.0, 1.0)
        with np.errstate(over="ignore"):  # reported below, as a ValueError
            q = hodograph(self.control_points, order=k) / span**k
        if not np.all(np.isfinite(q)):
            raise ValueError(f"derivative {k} overflows float64 (control points too large for the time span)")
        if q.shape[0] == 1:
            return np.repeat(q, u.shape[0], axis=0)
        return _bezier(q, u)

    def continuity(self) -> list[Junction]:
        """No inner junctions; the seam junction when closed."""
        if not self.closed:
            return []
        cp = self.control_points
        n, span = cp.shape[0] - 1, self.t1 - self.t0
        return [junction(self.t1, cp[-1], cp[0], n * (cp[-1] - cp[-2]) / span, n * (cp[1] - cp[0]) / span)]


def _scale(a: np.ndarray) -> float:
    return max(1.0, float(np.abs(a).max()))


# ---------------------------------------------------------------------------------------------------------------------
# key validation and Hermite assembly


def _seam_closed(last: np.ndarray, first: np.ndarray, *, atol: float) -> bool:
    """``np.allclose(last, first, rtol=0, atol=atol)`` for finite points (checked before), without its cost."""
    return bool(np.all(np.abs(last - first) <= atol))


def _keys(times, points, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Checked ``times (n,)`` and ``points (n, d)`` (TypeError for non-numeric input)."""
    times = as_real_array(times, "times")
    points = as_real_array(points, "points")
    if times.ndim != 1:
        raise ValueError(f"times must be a 1-D array, got shape {times.shape}")
    if points.ndim != 2 or points.shape[1] == 0:
        raise ValueError(f"points must be a 2-D (n, d) array, got shape {points.shape}")
    if points.shape[0] != times.shape[0]:
        raise ValueError(f"mismatched shapes: {times.shape[0]} times but {points.shape[0]} points")
    n = times.shape[0]
    if n < 2:
        raise ValueError(f"need at least 2 keys, got {n}")
    if not np.all(np.isfinite(times)):
        raise ValueError("times contain NaN or inf")
    if not np.all(np.isfinite(points)):
        raise ValueError("points contain NaN or inf")
    if np.any(np.diff(times) <= 0):
        bad = int(np.argmax(np.diff(times) <= 0))
        raise ValueError(f"times must be strictly increasing (key {bad + 1}: {times[bad + 1]:g} after {times[bad]:g})")
    if closed:
        if n < 3:
            raise ValueError(f"a closed curve needs at least 3 keys (the last repeats the first), got {n}")
        if not _seam_closed(points[-1], points[0], atol=SEAM_TOLERANCE * _scale(points)):
            raise ValueError("closed curve: the last key (the seam) must equal the first, points[-1] != points[0]")
    return times, points


def _option(value, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    except OverflowError:  # a huge int
        raise ValueError(f"{name} must be finite, got an integer beyond float64") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def hermite(
    times, points, *, in_tangents, out_tangents, closed: bool = False, family: str = "hermite"
) -> CubicBezierChain:
    """The cubic Bezier chain of Hermite pieces through ``points (n, d)`` at ``times (n,)`` with the given tangents
    (units per second, ``(n, d)`` each): piece i is ``P_i, P_i + m_out_i h/3, P_{i+1} - m_in_{i+1} h/3, P_{i+1}``.

    ``in_tangents[i]`` arrives at key i, ``out_tangents[i]`` leaves it; nothing arrives at the first key or leaves
    the last, so ``in_tangents[0]`` and ``out_tangents[-1]`` are not used (closed: the seam leaves with
    ``out_tangents[0]`` and arrives with ``in_tangents[-1]``). ``family`` names the chain (``CubicBezierChain.family``).
    """
    times, points = _keys(times, points, closed)
    m_in = _tangents(in_tangents, "in_tangents", points.shape)
    m_out = _tangents(out_tangents, "out_tangents", points.shape)
    return _hermite_chain(times, points, m_out, m_in, closed=closed, family=family)


def _tangents(values, name: str, shape: tuple[int, ...]) -> np.ndarray:
    values = as_real_array(values, name)
    if values.shape != shape:
        raise ValueError(f"{name} must have the shape of points {shape} (one tangent per key), got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} contain NaN or inf")
    return values


def _hermite_chain(times, points, m_out, m_in, *, closed: bool, family: str) -> CubicBezierChain:
    """Pieces ``P_i, P_i + m_out_i h/3, P_{i+1} - m_in_{i+1} h/3, P_{i+1}``; ``m_out``/``m_in`` are ``(n, d)``."""
    h = np.diff(times)[:, None]
    cp = np.stack([points[:-1], points[:-1] + m_out[:-1] * h / 3.0, points[1:] - m_in[1:] * h / 3.0, points[1:]], 1)
    if not np.all(np.isfinite(cp)):
        raise ValueError("points too large for float64: the tangents overflow (coordinates near 1e308)")
    if closed:
        cp[-1, 3] = cp[0, 0]  # the seam key is the first key, exactly
    return CubicBezierChain(times, cp, closed=closed, family=family, passes_through_keys=True)


class NeighbourSlopes(NamedTuple):
    """The chords around each key: slopes ``(n, d)`` (units per second) and spans ``(n, 1)`` (seconds) of the chord
    arriving at the key (``prev``) and of the one leaving it (``next``)."""

    v_prev: np.ndarray
    v_next: np.ndarray
    h_prev: np.ndarray
    h_next: np.ndarray


def neighbour_slopes(times, points, *, closed: bool = False) -> NeighbourSlopes:
    """The chords around each key of ``points (n, d)`` at ``times (n,)``: ``v_prev_i = (P_i - P_{i-1}) / h_{i-1}``,
    ``v_next_i = (P_{i+1} - P_i) / h_i`` and the spans. An open end has one chord, given on both sides; closed: the
    seam's neighbours (key n-2 before key 0, key 1 after key n-1)."""
    times, points = _keys(times, points, closed)
    return NeighbourSlopes(*_neighbour_slopes(times, points, closed))


def _neighbour_slopes(times, points, closed: bool):
    """Chord slopes around each key: ``v_prev_i = (P_i - P_{i-1}) / h_{i-1}``, ``v_next_i``, and the spans ``h_prev``,
    ``h_next`` ``(n, 1)``. Closed: wrap-around neighbours (key n-2 before key 0, key 1 after key n-1). Open ends get
    the one existing chord on both sides."""
    h = np.diff(times)[:, None]
    v = np.diff(points, axis=0) / h
    if closed:
        v_prev = np.concatenate([v[-1:], v])
        v_next = np.concatenate([v, v[:1]])
        h_prev = np.concatenate([h[-1:], h])
        h_next = np.concatenate([h, h[:1]])
    else:
        v_prev = np.concatenate([v[:1], v])
        v_next = np.concatenate([v, v[-1:]])
        h_prev = np.concatenate([h[:1], h])
        h_next = np.concatenate([h, h[-1:]])
    return v_prev, v_next, h_prev, h_next


# ---------------------------------------------------------------------------------------------------------------------
# interpolating families


def linear(times, points, *, closed: bool = False) -> CubicBezierChain:
    """Straight segments between consecutive keys at constant speed per segment: ``P(t) = (1-u) P_i + u P_{i+1}``.

    Passes through the keys; C0 (velocity jumps at keys), also at the seam when closed.
    """
    times, points = _keys(times, points, closed)
    v = np.diff(points, axis=0) / np.diff(times)[:, None]
    m_out = np.concatenate([v, v[-1:]])  # segment i starts with its own slope ...
    m_in = np.concatenate([v[:1], v])  # ... and ends with it
    return _hermite_chain(times, points, m_out, m_in, closed=closed, family="linear")


def _catmull_rom_tangents(times, points, closed: bool) -> np.ndarray:
    # m_i = (P_{i+1} - P_{i-1}) / (t_{i+1} - t_{i-1}) == time-weighted mean of the two chord slopes
    v_prev, v_next, h_prev, h_next = _neighbour_slopes(times, points, closed)
    m = (h_prev * v_prev + h_next * v_next) / (h_prev + h_next)
    if not closed:
        m[0], m[-1] = v_next[0], v_prev[-1]  # one-sided differences at the open ends
    return m


def catmull_rom(times, points, *, closed: bool = False) -> CubicBezierChain:
    """Catmull-Rom in time: Hermite pieces with ``m_i = (P_{i+1} - P_{i-1}) / (t_{i+1} - t_{i-1})``.

    Open ends use one-sided differences (``m_0 = (P_1 - P_0) / (t_1 - t_0)``, likewise at the end); closed curves use
    the wrap-around neighbours. Passes through the keys; C1 in time (incoming = outgoing tangent), also at the seam.
    """
    times, points = _keys(times, points, closed)
    m = _catmull_rom_tangents(times, points, closed)
    return _hermite_chain(times, points, m, m, closed=closed, family="catmull_rom")


def cardinal(times, points, *, closed: bool = False, tension: float = 0.0) -> CubicBezierChain:
    """Cardinal spline: the Catmull-Rom tangents scaled by ``1 - tension`` (0: Catmull-Rom, 1: zero tangents).

    Passes through the keys; C1 (also at the seam when closed).
    """
    tension = _option(tension, "tension")
    times, points = _keys(times, points, closed)
    m = (1.0 - tension) * _catmull_rom_tangents(times, points, closed)
    return _hermite_chain(times, points, m, m, closed=closed, family="cardinal")


def kochanek_bartels(
    times, points, *, closed: bool = False, tension: float = 0.0, continuity: float = 0.0, bias: float = 0.0
) -> CubicBezierChain:
    """Kochanek-Bartels (TCB) spline, adapted to non-uniform key spacing.

    With chord slopes ``v_prev = (P_i - P_{i-1}) / h_{i-1}``, ``v_next = (P_{i+1} - P_i) / h_i`` and time weights
    ``w_prev = h_{i-1} / (h_{i-1} + h_i)``, ``w_next = h_i / (h_{i-1} + h_i)``, the tangents (units per second) are

        m_out_i = (1-T) [ (1+B)(1+C) w_prev v_prev + (1-B)(1-C) w_next v_next ]   (leaving key i)
        m_in_i  = (1-T) [ (1+B)(1-C) w_prev v_prev + (1-B)(1+C) w_next v_next ]   (arriving at key i)

    This is the paper's formula (Kochanek & Bartels 1984: source / outgoing tangent with (1+B)(1+C) on the previous
    chord, destination / incoming with (1+B)(1-C)) with its non-uniform adjustment (the tangents scaled by
    2 h / (h_{i-1} + h_i)) written per second: for equal spacing it is the classic TCB, and T = C = B = 0 gives
    exactly ``catmull_rom``. C = -1 makes a corner: the curve arrives along the previous chord and leaves along the
    next; C = +1 the inverted corner (arrives along the next chord's direction, leaves along the previous one's).
    Open ends use ``(1 - T)`` times the one-sided chord slope. Passes through the keys; C1 when C == 0,
    ``continuity != 0`` deliberately makes ``m_in != m_out`` (a velocity jump at every key, seam included).
    """
    tension = _option(tension, "tension")
    continuity = _option(continuity, "continuity")
    bias = _option(bias, "bias")
    times, points = _keys(times, points, closed)
    v_prev, v_next, h_prev, h_next = _neighbour_slopes(times, points, closed)
    a, b, span = h_prev * v_prev, h_next * v_next, h_prev + h_next  # w_prev v_prev = a / span, w_next v_next = b / span
    tt, cc, bb = 1.0 - tension, continuity, bias
    # divided last, as in _catmull_rom_tangents: T = C = B = 0 gives catmull_rom's tangents bit for bit
    m_out = tt * (((1 + bb) * (1 + cc) * a + (1 - bb) * (1 - cc) * b) / span)
    m_in = tt * (((1 + bb) * (1 - cc) * a + (1 - bb) * (1 + cc) * b) / span)
    if not closed:
        m_out[0], m_in[0] = tt * v_next[0], tt * v_next[0]
        m_out[-1], m_in[-1] = tt * v_prev[-1], tt * v_prev[-1]
    return _hermite_chain(times, points, m_out, m_in, closed=closed, family="kochanek_bartels")


def _solve_tridiagonal(lower, diag, upper, rhs):
    """Thomas algorithm (a loop over keys, each step vectorised over the d coordinates); diagonally dominant."""
    n = diag.shape[0]
    c = np.empty(n)
    x = np.empty_like(rhs)
    c_prev, d_prev = 0.0, np.zeros(rhs.shape[1])
    for i in range(n):
        denom = diag[i] - lower[i] * c_prev
        c_prev = upper[i] / denom
        d_prev = (rhs[i] - lower[i] * d_prev) / denom
        c[i], x[i] = c_prev, d_prev
    for i in range(n - 2, -1, -1):
        x[i] -= c[i] * x[i + 1]
    return x


def _natural_tangents(times, points, closed: bool) -> np.ndarray:
    """Key slopes of the C2 cubic spline. Equating the second derivatives of neighbouring Hermite pieces at key i:

        h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i v_{i-1} + h_{i-1} v_i)

    with natural ends (P'' = 0): ``2 m_0 + m_1 = 3 v_0`` and ``m_{n-2} + 2 m_{n-1} = 3 v_{n-2}``; closed: the same
    equation at every distinct key with cyclic neighbours (periodic spline).
    """
    h = np.diff(times)
    v = np.diff(points, axis=0) / h[:, None]
    n = times.shape[0]
    if not closed:
        lower, diag, upper = np.zeros(n), np.empty(n), np.zeros(n)
        rhs = np.empty_like(points)
        diag[0], upper[0], rhs[0] = 2.0, 1.0, 3.0 * v[0]
        diag[-1], lower[-1], rhs[-1] = 2.0, 1.0, 3.0 * v[-1]
        lower[1:-1], diag[1:-1], upper[1:-1] = h[1:], 2.0 * (h[:-1] + h[1:]), h[:-1]
        rhs[1:-1] = 3.0 * (h[1:, None] * v[:-1] + h[:-1, None] * v[1:])
        return _solve_tridiagonal(lower, diag, upper, rhs)
    # periodic: unknowns m_0 .. m_{q-1} for the q = n-1 distinct keys; key i's previous span is h[i-1] (cyclic)
    q = n - 1
    h_prev, v_prev = np.roll(h, 1), np.roll(v, 1, axis=0)
    lower, diag, upper = h, 2.0 * (h_prev + h), h_prev
    rhs = 3.0 * (h[:, None] * v_prev + h_prev[:, None] * v)
    if q < 3:  # the cyclic corners coincide with the off-diagonals: tiny dense system
        a = np.zeros((q, q))
        idx = np.arange(q)
        a[idx, idx] += diag
        np.add.at(a, (idx, (idx - 1) % q), lower)
        np.add.at(a, (idx, (idx + 1) % q), upper)
        m = np.linalg.solve(a, rhs)
    else:  # Sherman-Morrison: cyclic = tridiagonal + u w^T with the corners moved into a rank-one term
        gamma = -diag[0]
        d2 = diag.copy()
        d2[0] -= gamma
        d2[-1] -= lower[0] * upper[-1] / gamma
        lo, up = lower.copy(), upper.copy()
        lo[0], up[-1] = 0.0, 0.0
        u = np.zeros((q, 1))
        u[0], u[-1] = gamma, upper[-1]
        y = _solve_tridiagonal(lo, d2, up, rhs)
        z = _solve_tridiagonal(lo, d2, up, u)
        w0, w1 = 1.0, lower[0] / gamma  # w = (1, 0, .., 0, lower_0 / gamma)
        factor = (w0 * y[0] + w1 * y[-1]) / (1.0 + w0 * z[0, 0] + w1 * z[-1, 0])
        m = y - z * factor
    return np.concatenate([m, m[:1]])


def natural(times, points, *, closed: bool = False) -> CubicBezierChain:
    """The C2 cubic spline in time: natural end conditions (zero acceleration at the first and last key) when open,
    periodic when closed (C2 across the seam). Passes through the keys."""
    times, points = _keys(times, points, closed)
    m = _natural_tangents(times, points, closed)
    return _hermite_chain(times, points, m, m, closed=closed, family="natural")


# ---------------------------------------------------------------------------------------------------------------------
# approximating families


def bezier_curve(times, points, *, closed: bool = False) -> BezierCurve:
    """One Bezier curve of order n-1 with the n keys as control points over ``[t_0, t_{n-1}]``,
    ``u = (t - t_0) / (t_{n-1} - t_0)``. Passes through the first and last key only (inner key times are ignored);
    C-infinity inside, C0 at the seam when closed."""
    times, points = _keys(times, points, closed)
    return BezierCurve(points, times[0], times[-1], closed=closed)


_DEGREE = 3


def _affine(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``(1 - w) a + w b`` row-wise, ``w (K,)`` in [0, 1] (exact at w = 0 and 1)."""
    w = w[:, None]
    return (1.0 - w) * a + w * b


def _bspline_pieces(knots: np.ndarray, cp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bezier pieces of the cubic B-spline with control points ``cp (N, d)`` and knots ``u (N+4,)`` on its domain
    ``[u_3, u_N]``, all spans at once (linear in N). Returns ``(breakpoints (K+1,), control points (K, 4, d))``.

    Blossoming (de Boor / Boehm): ``P_j = f(u_{j+1}, u_{j+2}, u_{j+3})`` with f symmetric and affine in each argument.
    On a non-empty span ``[a, b] = [u_k, u_{k+1}]`` the Bezier points are ``f(a,a,a), f(a,a,b), f(a,b,b), f(b,b,b)``:
    the inner two lie on the leg ``P_{k-2} P_{k-1}`` (``f(a, b, x)``, x from u_{k-1} to u_{k+2}); ``f(u_{k-1}, a, a)``
    lies on ``P_{k-3} P_{k-2}`` (x from u_{k-2} to b) and ``f(a,a,a)`` between it and ``f(a,a,b)`` (x from u_{k-1}
    to b); mirrored for the last span's end. Every weight is in [0, 1] and every denominator is at least the span's
    width, so repeated knots (the clamped ends) need no special case; empty spans are skipped. Consecutive pieces
    share their end points exactly."""
    u = knots
    k = np.arange(_DEGREE, cp.shape[0])
    k = k[u[k] < u[k + 1]]  # non-empty spans
    a, b = u[k], u[k + 1]
    lo, hi = u[k - 1], u[k + 2]
    inner_a = _affine(cp[k - 2], cp[k - 1], (a - lo) / (hi - lo))  # f(a, a, b)
    inner_b = _affine(cp[k - 2], cp[k - 1], (b - lo) / (hi - lo))  # f(a, b, b)
    left = _affine(cp[k - 3], cp[k - 2], (a - u[k - 2]) / (b - u[k - 2]))  # f(u_{k-1}, a, a)
    start = _affine(left, inner_a, (a - lo) / (b - lo))  # f(a, a, a)
    j = k[-1]  # the last span's end f(b, b, b), mirrored: f(b, b, u_{j+2}) on P_{j-1} P_j, x from u_j to u_{j+3}
    right = _affine(cp[j - 1 : j], cp[j : j + 1], (u[j + 1 : j + 2] - u[j]) / (u[j + 3] - u[j]))
    last = _affine(inner_b[-1:], right, (u[j + 1 : j + 2] - u[j]) / (u[j + 2] - u[j]))
    end = np.concatenate([start[1:], last])
    return np.append(a, b[-1]), np.stack([start, inner_a, inner_b, end], axis=1)


def bspline(times, points, *, closed: bool = False) -> CubicBezierChain:
    """Cubic B-spline with the keys as control points, in time; C2; returned as Bezier pieces (by blossoming, linear in
    the number of keys: 200,000 keys build in a fraction of a second).

    Open (clamped): knots ``t_0`` x4, interior knots by averaging, ``u_{j+3} = (t_j + t_{j+1} + t_{j+2}) / 3`` for
    j = 1..n-4, ``t_{n-1}`` x4; starts at the first key and ends at the last, the pieces span the distinct knots.
    2 or 3 keys: the line / quadratic Bezier of the keys, elevated to a cubic (the clamped B-spline of that degree).
    Closed: periodic cubic B-spline with the knots at the key times (extended periodically), so each key's basis
    function is centred on its own time; pieces are the key intervals and the curve is C2 across the seam.
    Passes through no inner key in general.
    """
    times, points = _keys(times, points, closed)
    n = times.shape[0]
    if closed:
        q = n - 1  # distinct control points D_0 .. D_{q-1}, periodic
        period = times[-1] - times[0]
        j = np.arange(-3, q + 4)  # knot u_c = t_{c-3}, c = 0 .. q+6 (control c <-> D_{c-1}, centred on t_{c-1})
        knots = times[j % q] + period * (j // q)
        control = points[np.arange(-1, q + 2) % q]
        breaks, pieces = _bspline_pieces(knots, control)
        pieces[-1, 3] = pieces[0, 0]  # exact seam (rounding of the two insertions)
    elif n < 4:
        pieces = elevate(points, times=4 - n)[None]
        breaks = np.array([times[0], times[-1]])
    else:
        interior = (times[1:-3] + times[2:-2] + times[3:-1]) / 3.0
        knots = np.concatenate([np.full(4, times[0]), interior, np.full(4, times[-1])])
        breaks, pieces = _bspline_pieces(knots, points)
    return CubicBezierChain(breaks, pieces, closed=closed, family="bspline", passes_through_keys=False)


# ---------------------------------------------------------------------------------------------------------------------
# registries

INTERPOLATING: dict[str, Callable] = {
    "linear": linear,
    "catmull_rom": catmull_rom,
    "cardinal": cardinal,
    "kochanek_bartels": kochanek_bartels,
    "natural": natural,
}
APPROXIMATING: dict[str, Callable] = {"bezier": bezier_curve, "bspline": bspline}
FAMILY_OPTIONS: dict[str, set[str]] = {
    "linear": set(),
    "catmull_rom": set(),
    "cardinal": {"tension"},
    "kochanek_bartels": {"tension", "continuity", "bias"},
    "natural": set(),
    "bezier": set(),
    "bspline": set(),
}
_ALIASES = {"bezier_curve": "bezier"}  # the constructor's name, accepted for the family "bezier"


def make_curve(family: str, times, points, *, closed: bool = False, **options):
    """Build the curve of ``family`` (a key of ``INTERPOLATING`` or ``APPROXIMATING``) with its options."""
    name = _ALIASES.get(family, family)
    constructors = {**INTERPOLATING, **APPROXIMATING}
    if name not in constructors:
        raise ValueError(f"unknown curve family {family!r} (valid: {', '.join(constructors)})")
    unknown = sorted(set(options) - FAMILY_OPTIONS[name])
    if unknown:
        valid = ", ".join(sorted(FAMILY_OPTIONS[name])) or "none"
        raise ValueError(f"unknown option(s) {', '.join(unknown)} for curve family {name!r} (valid: {valid})")
    return constructors[name](times, points, closed=closed, **options)


def key_distances(curve, times, points) -> np.ndarray:
    """Each key's distance from the curve at the key's time, ``(n,)`` (0 where the curve passes through)."""
    times = _as_times(times)
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[0] != times.shape[0]:
        raise ValueError(f"mismatched shapes: {times.shape[0]} times but points of shape {points.shape}")
    return np.linalg.norm(curve.position(times) - points, axis=1)


def control_polygon(curve) -> np.ndarray:
    """The control points of ``curve`` in order, ``(m, d)``: a ``BezierCurve``'s own, a chain's four per piece with
    the ends that neighbouring pieces share given once (``3 K + 1`` points for ``K`` pieces)."""
    cp = np.asarray(curve.control_points)
    if cp.ndim == 2:  # one BezierCurve
        return cp
    return np.concatenate([cp[0, :1], cp[:, 1:].reshape(-1, cp.shape[2])])
