"""One Blender F-curve (one channel) in numpy: its handles and its value exactly as Blender computes them.

The model is unit-agnostic: x is Blender's frame axis in whatever unit the caller uses (frames in Blender, seconds in
our presets); every x-like quantity (handle x, elastic ``period``, ``key_snap``) is in that same unit.

Followed from Blender's sources (``source/blender``):

- handles: ``blenkernel/intern/fcurve.cc`` ``BKE_fcurve_handles_recalc_ex`` (what ``FCurve.update()`` and
  ``keyframe_points.handles_recalc()`` run) → ``blenkernel/intern/curve.cc`` ``BKE_nurb_handle_calc_ex`` /
  ``calchandleNurb_intern`` with ``is_fcurve = true`` (x-only lengths, the 2.5614 factor, the 5x length clamp,
  AUTO_CLAMPED extremes and overshoot clamping, VECTOR at 1/3 towards the neighbour, ALIGNED with no handle selected);
  the flattened first / last auto key under constant extrapolation; cyclic neighbours (``cycle_offset_triple``) when
  ``BKE_fcurve_is_cyclic``; ``BKE_nurb_handle_smooth_fcurve`` / ``bezier_handle_calc_smooth_fcurve`` /
  ``tridiagonal_solve_with_limits`` and ``blenlib/intern/math_solvers.cc`` ``BLI_tridiagonal_solve(_cyclic)`` for
  ``auto_smoothing = "continuous_acceleration"``.
- evaluation: ``fcurve.cc`` ``evaluate_fcurve_ex`` → ``fcurve_eval_keyframes`` (``fcurve_eval_keyframes_extrapolate``,
  ``fcurve_eval_keyframes_interpolate`` with its key snap of 1e-4, ``BKE_fcurve_correct_bezpart``, ``findzero`` /
  ``solve_cubic``, ``berekeny``); ``blenkernel/intern/fmodifier.cc`` ``fcm_cycles_time`` / ``fcm_cycles_evaluate``;
  ``blenlib/intern/easing.cc`` (``BLI_easing_*``, called with begin / change / duration in x units and absolute
  ``amplitude`` / ``period``).

Blender computes in float32; this model in float64, so the two agree to float32 rounding (tests/blender checks it).
Derivatives (``evaluate(t, derivative=1 | 2)``) are analytic everywhere: bezier as dy/ds / dx/ds, the easings from
their closed forms. At a key they are one-sided from inside the key span (the segment that starts at the key, or at
the last key the one that ends there), and they ignore Blender's key snap (a 2e-4 wide plateau at each key that is an
artefact of its key search, not of the curve).

Speed: a call of many values (``_TABLE_MIN_SAMPLES``) reads a table built by the first such call (``_Table``): a
uniform grid over the keys' range, each cell a degree-5 polynomial in time interpolating the exact value (the same
evaluation as below) and checked against it at more points to 5.7e-14 of its values' range; cells with a key (and
its key snap), eased segments and cells failing their check fall back to the exact evaluation. So a large call and
small calls agree to ~1e-13 of the scale plus the value's own rounding in t (a few ulps of t times the slope).

Not modelled: F-modifiers other than one Cycles modifier (first in the stack, no restricted range, no influence),
drivers, sampled (baked) points, ``FCURVE_DISCRETE_VALUES`` / ``FCURVE_INT_VALUES`` channels, selection-dependent
ALIGNED handles (Blender aligns the unselected side to the selected one; we follow its no-selection order).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "AUTO_SMOOTHING",
    "CYCLE_MODES",
    "EASINGS",
    "EXTRAPOLATIONS",
    "HANDLE_TYPES",
    "INTERPOLATIONS",
    "HANDLE_GAP",
    "KEY_SNAP",
    "Cycles",
    "FCurve",
]

INTERPOLATIONS = (
    "constant",
    "linear",
    "bezier",
    "sine",
    "quad",
    "cubic",
    "quart",
    "quint",
    "expo",
    "circ",
    "back",
    "bounce",
    "elastic",
)
EASINGS = ("auto", "ease_in", "ease_out", "ease_in_out")
HANDLE_TYPES = ("free", "aligned", "vector", "auto", "auto_clamped")
EXTRAPOLATIONS = ("constant", "linear")
CYCLE_MODES = ("none", "repeat", "repeat_offset", "mirror")
AUTO_SMOOTHING = ("none", "continuous_acceleration")

#: Blender's key search snaps a time within this many frames of a key to the key's value (the threshold of
#: ``BKE_fcurve_bezt_binarysearch_index_ex`` in ``fcurve_eval_keyframes_interpolate``). In seconds: ``KEY_SNAP / fps``.
KEY_SNAP = 1e-4
#: Blender 4.5+ keeps every handle at least this far (in x) from its key before computing the handles
#: (``BKE_fcurve_handles_recalc_ex``, #141029: a zero-length handle cannot stay aligned); 4.2 keeps only the side
#: (pass ``handle_gap=0``). Frames, like ``KEY_SNAP``.
HANDLE_GAP = 1e-3
#: Keyframe defaults of ``keyframe_insert`` (``initialize_bezt``): back, amplitude, period.
DEFAULT_BACK, DEFAULT_AMPLITUDE, DEFAULT_PERIOD = 1.70158, 0.8, 4.1

_FREE, _ALIGNED, _VECTOR, _AUTO, _CLAMPED = range(5)
_FLT_EPSILON = 1.1920928955078125e-07  # fcurve.cc's flat-segment test compares value differences with it
_FLT_MAX = 3.4028234663852886e38  # the smoothing's unclamped limits (FLT_MAX)
_ALIGN_EPS = 1e-5  # calchandleNurb_intern: an ALIGNED handle is turned only if the other one is longer than this
_OUT_BY_DEFAULT = ("back", "bounce", "elastic")  # AUTO easing means EASE_OUT for these, EASE_IN for the others
_LN2_10 = 10.0 * math.log(2.0)


@dataclass(frozen=True)
class Cycles:
    """Blender's Cycles F-modifier (first in the stack, no restricted frame range, no influence); a count of 0 means
    infinitely many cycles on that side."""

    before: str = "repeat"
    after: str = "repeat"
    before_count: int = 0
    after_count: int = 0

    def __post_init__(self):
        for name in ("before", "after"):
            if getattr(self, name) not in CYCLE_MODES:
                raise ValueError(
                    f"cycles.{name}: unknown mode {getattr(self, name)!r} (valid: {', '.join(CYCLE_MODES)})"
                )
        for name in ("before_count", "after_count"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"cycles.{name}: must be a whole number >= 0, got {value!r}")

    @property
    def makes_cyclic(self) -> bool:
        """``BKE_fcurve_is_cyclic``: infinite repeats (with or without offset) on both sides, which makes Blender
        smooth the auto handles of the first and last key through the cycle."""
        modes = ("repeat", "repeat_offset")
        return self.before_count == 0 == self.after_count and self.before in modes and self.after in modes


# ---------------------------------------------------------------------------------------------------------------------
# input checks


def _per_key(value, n: int, name: str, *, default) -> list:
    if value is None:
        value = default
    if isinstance(value, str) or np.ndim(value) == 0:
        return [value] * n
    items = list(value)
    if len(items) != n:
        raise ValueError(f"{name}: expected {n} entries (one per key) or one for all, got {len(items)}")
    return items


def _names(value, n: int, name: str, valid: tuple, *, default: str) -> np.ndarray:
    items = _per_key(value, n, name, default=default)
    index = {item: i for i, item in enumerate(valid)}
    if set(map(type, items)) <= {str}:  # the common case, at C speed
        codes = list(map(index.get, items, itertools.repeat(-1)))
    else:
        codes = [index.get(item, -1) if isinstance(item, str) else -1 for item in items]
    if -1 in codes:
        i = codes.index(-1)
        raise ValueError(f"{name}[{i}]: unknown {items[i]!r} (valid: {', '.join(valid)})")
    return np.array(codes, dtype=np.int64)


def _numbers(value, n: int, name: str, *, default: float, minimum: float = -math.inf) -> np.ndarray:
    items = np.array(_per_key(value, n, name, default=default), dtype=np.float64)
    bad = np.flatnonzero(~(np.isfinite(items) & (items >= minimum)))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name}[{i}]: must be a finite number >= {minimum:g}, got {items[i]!r}")
    return items


def _keys(x, y) -> tuple[np.ndarray, np.ndarray]:
    x = np.array(x, dtype=np.float64).reshape(-1)
    y = np.array(y, dtype=np.float64).reshape(-1)
    if x.size == 0 or x.shape != y.shape:
        raise ValueError(f"x, y: need the same number (>= 1) of keys, got {x.size} and {y.size}")
    for name, values in (("x", x), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{name}[{bad[0]}]: must be finite, got {values[bad[0]]}")
    steps = np.flatnonzero(np.diff(x) <= 0.0)
    if steps.size:
        i = steps[0] + 1
        raise ValueError(f"x[{i}]: {x[i]!r} is not after x[{i - 1}] = {x[i - 1]!r} (keys must be strictly increasing)")
    return x, y


def _given_handles(value, name: str, x, y, types, *, side: int) -> np.ndarray:
    """The handles as given where the type keeps them (free, aligned), checked; the others are computed later."""
    needs = types <= _ALIGNED
    if value is None:
        if needs.any():
            i = int(np.flatnonzero(needs)[0])
            raise ValueError(f"{name}[{i}]: needed for a {HANDLE_TYPES[types[i]]!r} handle")
        return np.column_stack([x + side, y])  # keyframe_insert's handles, one x unit beside the key
    handles = np.array(value, dtype=np.float64)
    if handles.shape != (x.size, 2):
        raise ValueError(f"{name}: expected shape ({x.size}, 2), got {handles.shape}")
    bad = needs & ~(np.isfinite(handles).all(axis=1) & (side * (handles[:, 0] - x) >= 0.0))
    for i in np.flatnonzero(bad)[:1]:  # checked in bulk; the first bad one named
        _check_handle(handles[i], name, i, x[i], side=side)
    return handles


def _check_handle(point, name: str, i: int, key_x: float, *, side: int) -> None:
    if not np.all(np.isfinite(point)):
        raise ValueError(f"{name}[{i}]: must be finite, got {tuple(point)}")
    if side * (point[0] - key_x) < 0.0:
        where = "before" if side > 0 else "after"
        raise ValueError(f"{name}[{i}]: x {point[0]!r} is {where} its key at {key_x!r}")


# ---------------------------------------------------------------------------------------------------------------------
# handles, first pass: calchandleNurb_intern for every key at once (each key reads only its neighbours' keys)


def _neighbours(x, y, *, cycle: bool):
    """prev / next key points of each key; an end without a neighbour mirrors the other one (``pt = 2 p2 - p3``),
    a cyclic end takes the key one cycle over (``cycle_offset_triple``)."""
    co = np.column_stack([x, y])
    prev, nxt = np.empty_like(co), np.empty_like(co)
    prev[1:], nxt[:-1] = co[:-1], co[1:]
    if cycle:
        prev[0] = co[-2] + (co[0] - co[-1])
        nxt[-1] = co[1] + (co[-1] - co[0])
    else:
        prev[0] = 2.0 * co[0] - nxt[0]
        nxt[-1] = 2.0 * co[-1] - prev[-1]
    return co, prev, nxt


def _auto_handles(co, prev, nxt, h1, h2, left, right, locked, *, smoothing: bool, cycle: bool):
    dva, dvb = co - prev, nxt - co
    len_a, len_b = dva[:, 0].copy(), dvb[:, 0].copy()
    tvec = dvb / len_b[:, None] + dva / len_a[:, None]
    length = (6.0 / 2.5614 if smoothing else tvec[:, 0]) * 2.5614
    if not smoothing:  # neither handle longer than five times the other (sequential, as in C)
        len_a = np.minimum(len_a, 5.0 * len_b)
        len_b = np.minimum(len_b, 5.0 * len_a)
    auto1, auto2 = h1 >= _AUTO, h2 >= _AUTO
    left[auto1] = co[auto1] - tvec[auto1] * (len_a / length)[auto1, None]
    right[auto2] = co[auto2] + tvec[auto2] * (len_b / length)[auto2, None]
    _clamp_auto(co, prev, nxt, h1, h2, left, right, locked, cycle=cycle)


def _clamp_auto(co, prev, nxt, h1, h2, left, right, locked, *, cycle: bool):
    """AUTO_CLAMPED: flat at an extreme, else no handle beyond the neighbour's value (and the other handle turned to
    stay collinear). Only keys with both neighbours (inner keys, or every key of a cyclic curve)."""
    n = co.shape[0]
    has_both = np.ones(n, dtype=bool) if cycle else np.r_[False, np.ones(n - 2, dtype=bool), False][:n]
    yd1, yd2 = prev[:, 1] - co[:, 1], nxt[:, 1] - co[:, 1]
    extreme = ((yd1 <= 0.0) & (yd2 <= 0.0)) | ((yd1 >= 0.0) & (yd2 >= 0.0))
    rising = yd1 <= 0.0
    c1, c2 = has_both & (h1 == _CLAMPED), has_both & (h2 == _CLAMPED)
    left[c1 & extreme, 1] = co[c1 & extreme, 1]
    right[c2 & extreme, 1] = co[c2 & extreme, 1]
    locked |= (c1 | c2) & extreme
    lv = c1 & ~extreme & np.where(rising, prev[:, 1] > left[:, 1], prev[:, 1] < left[:, 1])
    rv = c2 & ~extreme & np.where(rising, nxt[:, 1] < right[:, 1], nxt[:, 1] > right[:, 1])
    left[lv, 1], right[rv, 1] = prev[lv, 1], nxt[rv, 1]
    h1x, h2x = left[:, 0] - co[:, 0], co[:, 0] - right[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        new_right = co[:, 1] + (co[:, 1] - left[:, 1]) / h1x * h2x
        new_left = co[:, 1] + (co[:, 1] - right[:, 1]) / h2x * h1x
    right[lv, 1] = new_right[lv]
    only_right = rv & ~lv
    left[only_right, 1] = new_left[only_right]


def _align(co, h1, h2, left, right):
    """ALIGNED (no handle selected): the left one turned opposite the right, then the right opposite the left, each
    keeping its own length; skipped where either side is FREE."""
    todo = (h1 != _FREE) & (h2 != _FREE) & ((h1 == _ALIGNED) | (h2 == _ALIGNED))
    len_a = np.linalg.norm(co - left, axis=1)
    len_b = np.linalg.norm(co - right, axis=1)
    len_a[len_a == 0.0], len_b[len_b == 0.0] = 1.0, 1.0
    ratio = len_a / len_b
    m1 = todo & (h1 == _ALIGNED) & (len_b > _ALIGN_EPS)
    left[m1] = co[m1] + ratio[m1, None] * (co[m1] - right[m1])
    m2 = todo & (h2 == _ALIGNED) & (len_a > _ALIGN_EPS)
    right[m2] = co[m2] + (1.0 / ratio[m2, None]) * (co[m2] - left[m2])


def _first_pass(x, y, h1, h2, left, right, *, smoothing: bool, cycle: bool, constant: bool) -> np.ndarray:
    co, prev, nxt = _neighbours(x, y, cycle=cycle)
    locked = np.zeros(x.size, dtype=bool)  # auto_handle_type == HD_AUTOTYPE_LOCKED_FINAL
    _auto_handles(co, prev, nxt, h1, h2, left, right, locked, smoothing=smoothing, cycle=cycle)
    vector1, vector2 = h1 == _VECTOR, h2 == _VECTOR
    left[vector1] = co[vector1] - (co - prev)[vector1] / 3.0
    right[vector2] = co[vector2] + (nxt - co)[vector2] / 3.0
    _align(co, h1, h2, left, right)
    autoh = (h1 >= _AUTO) & (h2 >= _AUTO)
    if not cycle and constant:  # automatic ease in / out: a flat first and last auto key
        for i in {0, x.size - 1} & set(np.flatnonzero(autoh)):
            left[i, 1] = right[i, 1] = y[i]
            locked[i] = True
    if cycle and (locked[0] or locked[-1]):  # auto clamp triggered at the seam: keep it symmetric
        for i in (0, x.size - 1):
            left[i, 1] = right[i, 1] = y[i]
        locked[0] = locked[-1] = True
    return locked


# ---------------------------------------------------------------------------------------------------------------------
# handles, second pass: continuous acceleration (BKE_nurb_handle_smooth_fcurve), a port of the C loops


def _div(p: float, q: float) -> float:
    """p / q as C's floats (and numpy's) do it: +-inf or nan for q == 0 instead of an exception."""
    if q != 0.0:
        return p / q
    return math.nan if p == 0.0 or math.isnan(p) else math.copysign(math.inf, p) * math.copysign(1.0, q)


def _tridiagonal(a, b, c, d):
    """``BLI_tridiagonal_solve`` (Thomas, double precision, on Python floats: the systems are short, one per run of
    auto keys); None when the result is not finite."""
    n = len(b)
    c1, d1 = [0.0] * n, [0.0] * n
    c1[0], d1[0] = _div(c[0], b[0]), _div(d[0], b[0])
    for i in range(1, n):
        denom = b[i] - a[i] * c1[i - 1]
        c1[i], d1[i] = _div(c[i], denom), _div(d[i] - a[i] * d1[i - 1], denom)
    h = [0.0] * n
    h[-1] = d1[-1]
    for i in range(n - 2, -1, -1):
        h[i] = d1[i] - c1[i] * h[i + 1]
    return h if math.isfinite(h[0]) else None


def _tridiagonal_cyclic(a, b, c, d):
    """``BLI_tridiagonal_solve_cyclic``: the corner terms a[0], c[-1] by Sherman-Morrison, as Blender does."""
    n = len(b)
    if n == 1:
        h = [_div(d[0], a[0] + b[0] + c[0])]
        return h if math.isfinite(h[0]) else None
    if n == 2:
        return _tridiagonal([0.0, a[1] + c[1]], b, [a[0] + c[0], 0.0], d)
    if a[0] == 0.0 and c[-1] == 0.0:
        return _tridiagonal(a, b, c, d)
    b2 = list(b)
    b2[0] -= a[0]
    b2[-1] -= c[-1]
    u = [0.0] * n
    u[0], u[-1] = a[0], c[-1]
    tmp, h = _tridiagonal(a, b2, c, u), _tridiagonal(a, b2, c, d)
    if tmp is None or h is None:
        return None
    corr = _div(h[0] + h[-1], 1.0 + tmp[0] + tmp[-1])
    return [hi - corr * ti for hi, ti in zip(h, tmp, strict=True)]


def _solve_with_limits(a, b, c, d, hmin, hmax):
    """``tridiagonal_solve_with_limits``: lock the handles past their clamp range, release those that want back."""
    a0, b0, c0, d0 = list(a), list(b), list(c), list(d)
    a, b, c, d = list(a), list(b), list(c), list(d)
    n = len(b)
    is_locked, unlocks = [False] * n, [0] * n
    while True:
        h = _tridiagonal_cyclic(a, b, c, d)
        if h is None:
            return None
        overshoot, locked = _lock_overshoots(h, hmin, hmax, a, b, c, d, is_locked)
        unlocked = False
        if not locked:
            unlocked = _release(h, hmin, hmax, (a, b, c, d), (a0, b0, c0, d0), is_locked, unlocks)
        if not (overshoot or unlocked):
            return h


def _lock_overshoots(h, hmin, hmax, a, b, c, d, is_locked) -> tuple[bool, bool]:
    every, locked, overshoot = False, False, False
    while True:
        for i in range(len(h)):
            if hmin[i] <= h[i] <= hmax[i]:
                continue
            overshoot = True
            target = hmax[i] if h[i] > hmax[i] else hmin[i]
            if target != 0.0 or every:  # first only those going the right way, if there are any
                is_locked[i] = True
                a[i] = c[i] = 0.0
                b[i], d[i] = 1.0, target
                locked = True
        every = True
        if not (overshoot and not locked):
            return overshoot, locked


def _release(h, hmin, hmax, eqs, originals, is_locked, unlocks) -> bool:
    unlocked = False
    n = len(h)
    a0, b0, c0, d0 = originals
    for i in range(n):
        if not is_locked[i] or unlocks[i] >= 2:  # at most twice, so the loop ends
            continue
        state = a0[i] * h[(i + n - 1) % n] + b0[i] * h[i] + c0[i] * h[(i + 1) % n] - d0[i]
        relax = -state * b0[i]
        if (relax > 0 and h[i] < hmax[i]) or (relax < 0 and h[i] > hmin[i]):
            for eq, orig in zip(eqs, originals, strict=True):
                eq[i] = orig[i]
            is_locked[i] = False
            unlocks[i] += 1
            unlocked = True
    return unlocked


def _clamp_range(hmax, hmin, i, dy, clamped: bool) -> None:
    """``bezier_clamp``: an auto-clamped point neither reverses nor overshoots its neighbour."""
    if not clamped:
        return
    if dy > 0:
        hmax[i], hmin[i] = min(hmax[i], dy), 0.0
    elif dy < 0:
        hmax[i], hmin[i] = 0.0, max(hmin[i], dy)
    else:
        hmax[i] = hmin[i] = 0.0


class _Smoother:
    """The state of ``BKE_nurb_handle_smooth_fcurve`` over one curve's handles, on Python floats (the runs of auto
    keys are short and many: numpy's per-element overhead would dominate); ``run`` writes the handles back."""

    def __init__(self, co, h1, h2, left, right, locked, *, cycle: bool):
        self.cx, self.cy = co[:, 0].tolist(), co[:, 1].tolist()
        self.h1, self.h2, self.locked = h1.tolist(), h2.tolist(), locked.tolist()
        self.left_out, self.right_out = left, right
        self.left, self.right = left.tolist(), right.tolist()
        self.total, self.cycle = co.shape[0], cycle

    def free_auto(self, i) -> bool:
        return self.h1[i] >= _AUTO and self.h2[i] >= _AUTO and not self.locked[i]

    def run(self) -> None:
        self.runs()
        self.left_out[:], self.right_out[:] = self.left, self.right

    def runs(self) -> None:
        total = self.total
        cyclic = self.cycle and self.free_auto(0) and self.free_auto(total - 1)
        self.cycle = cyclic
        base = next((i for i in range(1, total - 1) if not self.free_auto(i)), 0) if cyclic else 0
        if cyclic and base == 0:  # every point free: one full cycle
            self.solve(0, total)
            return
        start, count, j = base, 1, base + 1
        for _ in range(1, total):
            if j == total - 1 and cyclic:
                j = 0
            if not self.free_auto(j):  # a fixed point closes the run of free auto points
                self.solve(start, count + 1)
                start, count = j, 1
            else:
                count += 1
            j += 1
        if count > 1:
            self.solve(start, count)

    def indices(self, start, count) -> list[int]:
        """The points of a run, wrapping from the last point (the same as the first) to point 1 when cyclic."""
        out, j = [start], start + 1
        for _ in range(1, count):
            out.append(j)
            j = 0 if (self.cycle and j == self.total - 1) else j
            j += 1
        return out

    def end_solved(self, i, htype, end: bool) -> bool:
        return htype == _VECTOR or (end and htype >= _AUTO and not self.locked[i])

    def solve(self, start: int, count: int) -> None:
        if count < 2:
            return
        total = self.total
        full = start == 0 and count == total and self.cycle
        idx = self.indices(start, count)
        first, last = idx[0], idx[-1]
        solve_first = self.end_solved(first, self.h2[first], start == 0)
        solve_last = self.end_solved(last, self.h1[last], start + count == total)
        if count == 2 and not full and solve_first == solve_last:
            return
        dx, dy, ratio = self.intervals(idx, full)
        hmin, hmax = self.limits(idx, dy, ratio)
        a, b, c, d = [0.0] * count, [0.0] * count, [0.0] * count, [0.0] * count
        solve_count = count
        if full:
            solve_count = count - 1
            hmin[0], hmax[0] = max(hmin[0], hmin[-1]), min(hmax[0], hmax[-1])
            solve_first = solve_last = True
            _eq_continuous(a, b, c, d, dy, ratio, 0)
        else:
            self.boundaries(a, b, c, d, dx, dy, ratio, idx, solve_first, solve_last)
        for i in range(1, count - 1):
            _eq_continuous(a, b, c, d, dy, ratio, i)
        if not full:
            adj_first, adj_last = self.adjustments
            if count > 2 or solve_last:
                b[1] += ratio[1] * adj_first
            if count > 2 or solve_first:
                b[count - 2] += adj_last
        n = solve_count
        h = _solve_with_limits(a[:n], b[:n], c[:n], d[:n], hmin[:n], hmax[:n])
        if h is not None:
            h = [*h, h[0]] if full else h
            self.output(idx, h, ratio, start, count, solve_first, solve_last)

    def intervals(self, idx, full: bool):
        count = len(idx)
        dx, dy = [math.nan] * count, [math.nan] * count
        for i in range(1, count):
            j = idx[i]
            dx[i], dy[i] = self.cx[j] - self.cx[j - 1], self.cy[j] - self.cy[j - 1]
        ratio = [1.0] * count
        if full:
            dx[0], dy[0] = dx[-1], dy[-1]
            ratio[0] = ratio[-1] = dx[1] / dx[0]
        for i in range(1, count - 1):
            ratio[i] = dx[i + 1] / dx[i]
        return dx, dy, ratio

    def limits(self, idx, dy, ratio):
        count = len(idx)
        hmax, hmin = [_FLT_MAX] * count, [-_FLT_MAX] * count
        clamped_cur = _CLAMPED in (self.h1[idx[0]], self.h2[idx[0]])
        for i in range(1, count):
            j = idx[i]
            clamped_prev, clamped_cur = clamped_cur, _CLAMPED in (self.h1[j], self.h2[j])
            if self.cycle and j == self.total - 1:
                clamped_cur = clamped_cur or _CLAMPED in (self.h1[0], self.h2[0])
            _clamp_range(hmax, hmin, i - 1, dy[i], clamped_prev)
            _clamp_range(hmax, hmin, i, dy[i] * ratio[i], clamped_cur)
        return hmin, hmax

    def boundaries(self, a, b, c, d, dx, dy, ratio, idx, solve_first, solve_last) -> None:
        """Fixed end handles (locked unknowns, with the x-size correction) or zero acceleration at the ends."""
        first, last, n = idx[0], idx[-1], len(idx)
        adj_first = adj_last = 0.0
        if not solve_first:
            size = (self.right[first][0] - self.cx[first], self.right[first][1] - self.cy[first])
            adj_first, h0 = _handle_adjust(size, dx[1])
            a[0], b[0], c[0], d[0] = 0.0, 1.0, 0.0, h0
        else:
            a[0], b[0], c[0], d[0] = 0.0, 2.0, 1.0 / ratio[1], dy[1]
        if not solve_last:
            size = (self.cx[last] - self.left[last][0], self.cy[last] - self.left[last][1])
            adj_last, h_end = _handle_adjust(size, dx[n - 1])
            a[-1], b[-1], c[-1], d[-1] = 0.0, 1.0, 0.0, h_end
        else:
            r = ratio[n - 1]
            a[-1], b[-1], c[-1], d[-1] = r * r, 2.0 * r, 0.0, dy[n - 1] * r * r
        self.adjustments = (adj_first, adj_last)

    def output(self, idx, h, ratio, start, count, solve_first, solve_last) -> None:
        total = self.total
        for i in range(1, count - 1):
            j = idx[i]
            end = j == total - 1
            self.set_handle(j, right=False, dy=-h[i] / ratio[i], endpoint=end)
            self.set_handle(0 if end else j, right=True, dy=h[i], endpoint=end)
        if solve_first:
            self.set_handle(idx[0], right=True, dy=h[0], endpoint=start == 0)
        if solve_last:
            self.set_handle(idx[-1], right=False, dy=-h[count - 1] / ratio[count - 1], endpoint=start + count == total)

    def set_handle(self, i, *, right: bool, dy: float, endpoint: bool) -> None:
        """``bezier_output_handle``: only auto / vector handles move (in y); an aligned other side follows, and at an
        end of the curve an auto / vector other side mirrors it."""
        mine, other = (self.right, self.left) if right else (self.left, self.right)
        mine_type, other_type = (self.h2[i], self.h1[i]) if right else (self.h1[i], self.h2[i])
        if mine_type < _VECTOR:
            return
        cx, cy = self.cx[i], self.cy[i]
        mine[i] = [mine[i][0], cy + dy]
        mx, my = cx - mine[i][0], cy - mine[i][1]
        if other_type == _ALIGNED:
            scale = _div(math.hypot(cx - other[i][0], cy - other[i][1]), math.hypot(mx, my))
            other[i] = [cx + mx * scale, cy + my * scale]
        elif endpoint and other_type >= _VECTOR:
            other[i] = [cx + mx, cy + my]


def _eq_continuous(a, b, c, d, dy, ratio, i) -> None:
    a[i], b[i] = ratio[i] * ratio[i], 2.0 * (ratio[i] + 1.0)
    c[i], d[i] = 1.0 / ratio[i + 1], dy[i] * ratio[i] * ratio[i] + dy[i + 1]


def _handle_adjust(size, dx) -> tuple[float, float]:
    """``bezier_calc_handle_adj``: a fixed handle wider than the interval allows is scaled to fit; returns the
    correction of the equation and the handle's (scaled) y size."""
    size_x, size_y = size
    fac = dx / (size_x + dx / 3.0)
    if fac < 1.0:
        size_x, size_y = size_x * fac, size_y * fac
    return 1.0 - 3.0 * size_x / dx, size_y


# ---------------------------------------------------------------------------------------------------------------------
# easings (BLI_easing_*): each family's ease-in F(v) on [0, 1] with F' and F''; Blender's ease-out is 1 - F(1 - u) and
# its ease-in-out F(2u) / 2, then 1 - F(2 - 2u) / 2 (easing.cc's formulas are these, term for term). Elastic is
# separate: its amplitude and period are absolute, so it is not a function of u alone.

_POW_MIN = 2.0**-10  # easing.cc lowers Penner's 2^(10(v-1)) by its value at 0, then rescales, so expo starts at 0
_POW_SCALE = 1.0 / (1.0 - _POW_MIN)
_BOUNCE_K = 7.5625
_BOUNCE = ((1.0 / 2.75, 0.0, 0.0), (2.0 / 2.75, 1.5 / 2.75, 0.75), (2.5 / 2.75, 2.25 / 2.75, 0.9375))
_BOUNCE_LAST = (2.625 / 2.75, 0.984375)


def _power(k: int):
    def curve(v, order):
        if order > k:
            return np.zeros_like(v)
        return math.factorial(k) / math.factorial(k - order) * v ** (k - order)

    return curve


def _sine(v, order):
    w = v * (math.pi / 2.0)
    return [1.0 - np.cos(w), (math.pi / 2.0) * np.sin(w), (math.pi / 2.0) ** 2 * np.cos(w)][order]


def _expo(v, order):
    base = np.exp2(10.0 * (v - 1.0))
    return (base - _POW_MIN) * _POW_SCALE if order == 0 else _LN2_10**order * base * _POW_SCALE


def _circ(v, order):
    root = np.sqrt(np.maximum(1.0 - v * v, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return [1.0 - root, v / root, 1.0 / root**3][order]


def _bounce_out(v, order):
    """Four parabolas, 7.5625 (v - centre)^2 + floor, on Blender's breakpoints."""
    centre = np.full_like(v, _BOUNCE_LAST[0])
    floor = np.full_like(v, _BOUNCE_LAST[1])
    for limit, c, f in reversed(_BOUNCE):
        below = v < limit
        centre[below], floor[below] = c, f
    w = v - centre
    return [_BOUNCE_K * w * w + floor, 2.0 * _BOUNCE_K * w, np.full_like(v, 2.0 * _BOUNCE_K)][order]


def _bounce(v, order):
    # ease-in = 1 - out(1 - v): F' = out'(1 - v), F'' = -out''(1 - v)
    value = _bounce_out(1.0 - v, order)
    return [1.0 - value, value, -value][order]


def _back(v, order, overshoot):
    s1 = overshoot + 1.0
    return [v * v * (s1 * v - overshoot), 3.0 * s1 * v * v - 2.0 * overshoot * v, 6.0 * s1 * v - 2.0 * overshoot][order]


_FAMILY = {
    "sine": _sine,
    "quad": _power(2),
    "cubic": _power(3),
    "quart": _power(4),
    "quint": _power(5),
    "expo": _expo,
    "circ": _circ,
    "bounce": _bounce,
}


def _eased(curve, u, direction: str, order: int):
    """The normalised progress (order 0) or its u-derivatives of an ease-in curve taken in ``direction``."""
    if direction == "ease_in":
        return curve(u, order)
    if direction == "ease_out":
        value = curve(1.0 - u, order)
        return [1.0 - value, value, -value][order]
    first = u < 0.5
    a = curve(np.minimum(2.0 * u, 1.0), order)  # each half fed only its own range (circ's sqrt)
    b = curve(np.minimum(2.0 - 2.0 * u, 1.0), order)
    half = [(0.5 * a, 1.0 - 0.5 * b), (a, b), (2.0 * a, -2.0 * b)][order]
    return np.where(first, *half)


def _elastic(time, begin, change, duration, amplitude, period, direction: str, order: int):
    """``BLI_easing_elastic_ease_in / _out / _in_out`` with their derivatives in time (arrays, one entry per sample).
    The wave is f(tau) A 2^(10 tau) sin(w (tau D - s)) with tau the signed distance from the resting end in
    durations (half durations for in-out); f ramps linearly near that end when A < |change| (``elastic_blend``)."""
    u = time / duration
    in_out = direction == "ease_in_out"
    period = np.where(period == 0.0, duration * (0.45 if in_out else 0.3), period)  # Blender's "0 = default"
    small = (amplitude == 0.0) | (amplitude < np.abs(change))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(small, period / 4.0, period / (2.0 * math.pi) * np.arcsin(np.clip(change / amplitude, -1, 1)))
    tau, sign, rate = _elastic_phase(u, duration, direction)
    factor, dfactor = _elastic_blend(tau, change, duration, amplitude, s, small)
    wave = _wave(tau, duration, period, s, factor, dfactor, np.where(small, change, amplitude), order)
    out = sign * (0.5 if in_out else 1.0) * wave * rate**order
    if order:
        return out
    out = out + begin + np.where(sign < 0.0, change, 0.0)
    return np.where(time == 0.0, begin, np.where(u == 1.0, begin + change, out))  # easing.cc's exact ends


def _elastic_phase(u, duration, direction: str):
    """tau (<= 0, the distance from the resting end), the side (+1: value = begin + wave, the ease-in form; -1:
    begin + change - wave, the ease-out form) and d(tau)/dt."""
    if direction == "ease_in":
        return u - 1.0, 1.0, 1.0 / duration
    if direction == "ease_out":
        return -u, -1.0, -1.0 / duration
    tau = 2.0 * u - 1.0
    first = tau < 0.0
    return np.where(first, tau, -tau), np.where(first, 1.0, -1.0), np.where(first, 2.0, -2.0) / duration


def _elastic_blend(tau, change, duration, amplitude, s, small):
    """``elastic_blend``: the factor f (and df/dtau) that damps the wave to amplitude / |change|, ramping back to 1
    within |s| of the resting end."""
    with np.errstate(divide="ignore", invalid="ignore"):
        damped = np.where(amplitude != 0.0, amplitude / np.abs(change), 0.0)
        near = np.abs(tau * duration) < np.abs(s)
        ramp = np.abs(tau * duration) / np.abs(s)
        factor = np.where(near, damped * ramp + (1.0 - ramp), damped)
        dfactor = np.where(near, (damped - 1.0) * np.sign(tau) * duration / np.abs(s), 0.0)
    active = small & (change != 0.0)
    return np.where(active, factor, 1.0), np.where(active, dfactor, 0.0)


def _wave(tau, duration, period, s, factor, dfactor, amp, order):
    """-(f A 2^(10 tau) sin(w (tau D - s))) and its tau-derivatives (f is piecewise linear: f'' = 0)."""
    omega = 2.0 * math.pi / period * duration
    phase = omega * (tau - s / duration)
    grow = np.exp2(10.0 * tau)
    sin, cos = np.sin(phase), np.cos(phase)
    if order == 0:
        return -factor * amp * grow * sin
    d_es = grow * (_LN2_10 * sin + omega * cos)  # (E S)'
    if order == 1:
        return -amp * (dfactor * grow * sin + factor * d_es)
    dd_es = grow * ((_LN2_10**2 - omega**2) * sin + 2.0 * _LN2_10 * omega * cos)
    return -amp * (2.0 * dfactor * d_es + factor * dd_es)


# ---------------------------------------------------------------------------------------------------------------------
# bezier segments: BKE_fcurve_correct_bezpart, then x(s) solved for s (findzero / solve_cubic), y(s) (berekeny)

_SMALL = -1.0e-10  # solve_cubic accepts a root in [SMALL, 1.000001]
_LINEAR_X = 1e-9  # |x'' coefficients| below this fraction of the segment's x span: x(s) is linear in s


def _correct_bezpart(p):
    """``BKE_fcurve_correct_bezpart`` on (m, 4, 2) control points: a handle longer in x than the whole segment is
    scaled back (towards its key) to the segment's length, so x(s) cannot loop back."""
    p = p.copy()
    span = p[:, 3, 0] - p[:, 0, 0]
    for key, handle in ((0, 1), (3, 2)):
        delta = p[:, key] - p[:, handle]
        length = np.abs(delta[:, 0])
        over = length > span
        fac = np.where(over, span / np.where(over, length, 1.0), 1.0)
        p[over, handle] = p[over, key] - fac[over, None] * delta[over]
    return p


def _power_basis(q):
    """(m, 4) control values -> (m, 4) coefficients c0 + c1 s + c2 s^2 + c3 s^3 (findzero's and berekeny's)."""
    q0, q1, q2, q3 = q.T
    return np.column_stack([q0, 3.0 * (q1 - q0), 3.0 * (q0 - 2.0 * q1 + q2), q3 - q0 + 3.0 * (q1 - q2)])


def _horner(c, s, order: int):
    """The cubic with coefficient columns ``c`` (c[k] one entry per sample) or its s-derivative at s."""
    if order == 0:
        return ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
    if order == 1:
        return (3.0 * c[3] * s + 2.0 * c[2]) * s + c[1]
    return 6.0 * c[3] * s + 2.0 * c[2]


def _in_range(root):
    return (root >= _SMALL) & (root <= 1.000001)


def _first_root(candidates):
    """The first candidate in [SMALL, 1.000001], in solve_cubic's order (NaN when none is)."""
    out = np.full_like(candidates[0], np.nan)
    for root in reversed(candidates):
        out = np.where(_in_range(root), root, out)
    return out


def _cardano(c):
    """solve_cubic's cubic branch (c3 != 0): Cardano for one real root, the trigonometric form for three."""
    a = c[2] / c[3] / 3.0
    b = c[1] / c[3]
    p = b / 3.0 - a * a
    q = (2.0 * a * a * a - a * b + c[0] / c[3]) / 2.0
    d = q * q + p * p * p
    one = d >= 0.0  # d == 0 (a double root) is the one-root formula's limit; both give the in-range root
    t = np.sqrt(np.maximum(d, 0.0))
    root = np.cbrt(t - q) + np.cbrt(-q - t) - a
    three = ~one
    if three.any():
        pa, qa, aa = p[three], q[three], a[three]
        phi = np.arccos(np.clip(-qa / np.sqrt(-(pa * pa * pa)), -1.0, 1.0))
        t, cp = np.sqrt(-pa), np.cos(phi / 3.0)
        sq = np.sqrt(3.0 - 3.0 * cp * cp)
        root[three] = _first_root([2.0 * t * cp - aa, -t * (cp + sq) - aa, -t * (cp - sq) - aa])
    return np.where(_in_range(root), root, np.nan)


def _solve_s(cx, t, span):
    """The s in [0, 1] with x(s) = t (``cx``: the four coefficient columns per sample): Blender's findzero (a cubic,
    a quadratic or a linear x(s)), then a Newton step in float64. x(s) is monotone on a corrected segment, so the
    root in [0, 1] is the one findzero returns; the step repairs Cardano's cancellation where x(s) is nearly linear."""
    c = [cx[0] - t, cx[1], cx[2], cx[3]]
    guess = np.clip(-c[0] / (c[1] + c[2] + c[3]), 0.0, 1.0)  # the chord's s
    tiny = _LINEAR_X * span
    cubic = np.abs(c[3]) > tiny
    quad = ~cubic & (np.abs(c[2]) > tiny)
    if cubic.all():
        s = _cardano(c)
    else:
        s = guess.copy()
        if cubic.any():
            s[cubic] = _cardano([column[cubic] for column in c])
        if quad.any():
            s[quad] = _quadratic_root([column[quad] for column in c])
    s = np.where(np.isnan(s), guess, s)
    return np.where(cubic | quad, _newton(c, s), s)


def _quadratic_root(c):
    disc = c[1] * c[1] - 4.0 * c[2] * c[0]
    root = np.sqrt(np.maximum(disc, 0.0))
    return _first_root([(-c[1] - root) / (2.0 * c[2]), (-c[1] + root) / (2.0 * c[2])])


def _newton(c, s, steps: int = 1):
    for _ in range(steps):
        slope = _horner(c, s, 1)
        ok = slope != 0.0
        step = np.where(ok, _horner(c, s, 0) / np.where(ok, slope, 1.0), 0.0)
        s = np.clip(s - step, 0.0, 1.0)
    return s


def _bezier_values(cx, cy, t, span, order: int):
    s = _solve_s(cx, t, span)
    if order == 0:
        return _horner(cy, s, 0)
    dx, dy = _horner(cx, s, 1), _horner(cy, s, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        if order == 1:
            return dy / dx
        ddx, ddy = _horner(cx, s, 2), _horner(cy, s, 2)
        return (ddy * dx - dy * ddx) / dx**3


# ---------------------------------------------------------------------------------------------------------------------
# fast values: a table of per-cell polynomials in time, fitted to the exact evaluation and verified against it

#: Cells per key span of the value table (uniform in time over the keys' range), within [_CELLS_MIN, _CELLS_MAX];
#: no table below _CELLS_PER_SPAN_MIN per span (more than 1024 spans), where most cells would fail their check.
_CELLS_PER_SPAN, _CELLS_MIN, _CELLS_MAX, _CELLS_PER_SPAN_MIN = 256, 256, 1 << 16, 64
#: The table is used for a call of at least this many times and _TABLE_SAMPLES_PER_CELL per cell of it: below that,
#: building it costs more than the exact evaluation it saves, and its memory (57 bytes a cell) stays under twice that
#: of the call's own result.
_TABLE_MIN_SAMPLES, _TABLE_SAMPLES_PER_CELL = 4096, 4
#: A cell's polynomial may differ from the exact value by this much of the channel's scale, else the cell is exact.
_TABLE_TOL = 2.0**-44  # ~5.7e-14
_CHUNK = 16384  # samples per pass: the temporaries stay in cache
_DEGREE = 5
#: Interpolation nodes (Chebyshev, in the cell's s range) and check points (the ends and the midpoints between nodes).
_NODES = (1.0 - np.cos(np.pi * (2.0 * np.arange(_DEGREE + 1) + 1.0) / (2.0 * _DEGREE + 2.0))) / 2.0
_CHECKS = np.r_[0.0, (_NODES[:-1] + _NODES[1:]) / 2.0, 1.0]


def _unit_root(a, v):
    """The s in [0, 1] with x(s) = v for x(s) = ((a3 s + a2) s + a1) s, monotone on [0, 1] (a: three arrays), for
    building the value table: Newton's steps from s = v, then, where they have not settled, steps kept inside a
    bracket (bisection where a step leaves it) until the step or the bracket is below 1e-15."""
    a1, a2, a3 = (np.asarray(column, dtype=np.float64) for column in a)
    v = np.clip(v, 0.0, 1.0)
    s = v.copy()
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(6):
            s -= (((a3 * s + a2) * s + a1) * s - v) / ((3.0 * a3 * s + 2.0 * a2) * s + a1)
        step = (((a3 * s + a2) * s + a1) * s - v) / ((3.0 * a3 * s + 2.0 * a2) * s + a1)
    settled = (np.abs(step) <= 1e-15) & (s >= 0.0) & (s <= 1.0)
    s = np.where(settled, s - step, v)
    todo = np.flatnonzero(~settled)
    if todo.size:
        s[todo] = _bracketed_root(a1[todo], a2[todo], a3[todo], v[todo])
    return np.clip(s, 0.0, 1.0)


def _bracketed_root(a1, a2, a3, v, iterations: int = 80):
    s, lo, hi = v.copy(), np.zeros_like(v), np.ones_like(v)
    for _ in range(iterations):
        f = ((a3 * s + a2) * s + a1) * s - v
        lo, hi = np.where(f <= 0.0, s, lo), np.where(f >= 0.0, s, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = f / ((3.0 * a3 * s + 2.0 * a2) * s + a1)
        new = s - step
        s = np.where((new >= lo) & (new <= hi), new, 0.5 * (lo + hi))
        if ((np.abs(step) <= 1e-15) | (hi - lo <= 1e-15)).all():
            break
    return s


class _Table:
    """``FCurve`` values as a uniform grid of cells over the keys' range, each a degree-5 polynomial in the cell's
    local time, interpolating the exact value at 6 points and checked at 7 more (its ends and between the nodes).
    A cell that misses by more than ``_TABLE_TOL`` of the channel's scale, holds a key (or a time within key_snap of
    one) or is not bezier / linear / constant is flagged: its samples are evaluated exactly. Cell 0 holds every time
    before the first key, cell G + 1 every time from the last key on (their constant values)."""

    def __init__(self, curve: FCurve):
        x, y = curve._x, curve._y
        spans = x.size - 1
        count = int(min(_CELLS_MAX, max(_CELLS_MIN, _CELLS_PER_SPAN * spans)))
        self.x0, self.x1, self.count = x[0], x[-1], count
        self.inv_h = count / (x[-1] - x[0])
        self.origin = x[0] + (np.arange(count + 2) - 1.0) / self.inv_h  # cell g holds [origin[g], origin[g + 1])
        self.origin[-1] = x[-1]
        coef = np.zeros((_DEGREE + 1, count + 2))
        coef[0, 0], coef[0, -1] = y[0], y[-1]
        flagged = np.ones(count + 2, dtype=bool)
        flagged[0] = flagged[-1] = False
        cells = self._clear_cells(x, curve._key_snap)
        seg = np.clip(np.searchsorted(x, self.origin[cells] + 0.5 / self.inv_h, side="right") - 1, 0, spans - 1)
        kind = curve._kind[seg]
        fit = (kind == _BEZIER) | (kind == _LINEAR) | (kind == _CONSTANT)
        cells, seg = cells[fit], seg[fit]
        if cells.size:
            c, ok = self._fit(curve, cells, seg)
            coef[:, cells[ok]] = c[:, ok]
            flagged[cells[ok]] = False
        self.coef = [np.ascontiguousarray(row) for row in coef]
        self.flagged = flagged
        self.any_flagged = bool(flagged.any())

    def _u(self, t):
        """The cell coordinate: cell g holds u in [g, g + 1)."""
        return (t - self.x0) * self.inv_h + 1.0

    def _clear_cells(self, x, snap):
        """Cells 1..G that hold no key and no time within key_snap of one (with a margin for rounding)."""
        g = self.count
        first = np.floor(self._u(x - snap) - 1e-6).astype(np.int64)
        last = np.floor(self._u(x + snap) + 1e-6).astype(np.int64)
        marks = np.zeros(g + 3, dtype=np.int64)
        np.add.at(marks, np.clip(first, 0, g + 1), 1)
        np.add.at(marks, np.clip(last, 0, g + 1) + 1, -1)
        covered = np.cumsum(marks)[: g + 2] > 0
        return np.flatnonzero(~covered[1 : g + 1]) + 1

    def _fit(self, curve, cells, seg):
        """(6, m) monomial coefficients in w (-1/2 to 1/2 across the cell) of each cell's polynomial, and which
        cells pass their check."""
        x = curve._x
        span, start = x[seg + 1] - x[seg], x[seg] - self.origin[cells]  # start: exact (Sterbenz), <= 0
        bezier = curve._kind[seg] == _BEZIER
        identity = (1.0, 0.0, 0.0)  # x(s) = s: the other kinds are functions of time
        a = [np.where(bezier, column[seg], one) for column, one in zip(curve._ax.T, identity, strict=True)]
        # each cell's s range: s at its edges (an edge between two clear cells is solved once; both are in one span)
        edge_seg = np.full(self.count + 2, -1)
        edge_seg[cells], edge_seg[cells + 1] = seg, seg
        edges = np.flatnonzero(edge_seg >= 0)
        position = np.cumsum(edge_seg >= 0) - 1
        edge_seg = edge_seg[edges]
        root = (self.origin[edges] - x[edge_seg]) / (x[edge_seg + 1] - x[edge_seg])
        bez = np.flatnonzero(curve._kind[edge_seg] == _BEZIER)
        root[bez] = _unit_root([column[edge_seg[bez]] for column in curve._ax.T], root[bez])
        s_lo, s_hi = root[position[cells]], root[position[cells + 1]]

        y, kind = curve._y, curve._kind
        ty = curve._cy.copy()  # y(s): bezier as berekeny, linear y0 + (y1 - y0) s, constant (or flat) y0
        ty[kind == _LINEAR] = np.column_stack([y[:-1], np.diff(y), np.zeros((y.size - 1, 2))])[kind == _LINEAR]
        ty[kind == _CONSTANT] = np.column_stack([y[:-1], np.zeros((y.size - 1, 3))])[kind == _CONSTANT]
        cy = [column[seg] for column in ty.T]

        def points(fractions):
            s = s_lo + (s_hi - s_lo) * fractions[:, None]
            offset = start + span * (((a[2] * s + a[1]) * s + a[0]) * s)  # t - origin, without rounding t
            return offset * self.inv_h - 0.5, _horner(cy, s, 0)

        w, values = points(_NODES)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # coinciding nodes: not finite, flagged
            coef = _monomial(w, values)
            w_check, exact = points(_CHECKS)
            error = np.abs(_polynomial(coef, w_check) - exact).max(axis=0)
        # the channel's scale: its values' range and magnitude (the nodes sample it densely), not its handles'
        scale = max(float(np.ptp(values)), float(np.abs(values).max()), float(np.abs(curve._y).max()))
        ends = (np.abs(w_check[0] + 0.5) <= 1e-6) & (np.abs(w_check[-1] - 0.5) <= 1e-6)
        ok = (error <= _TABLE_TOL * scale) & ends & np.isfinite(coef).all(axis=0)
        return coef, ok

    def values(self, curve: FCurve, t):
        """The values at t (any times: before / after the keys the end values, no extrapolation slope)."""
        out = np.empty_like(t)
        top = float(self.count + 1)
        c5, c4, c3, c2, c1, c0 = self.coef[::-1]
        for start in range(0, t.size, _CHUNK):
            chunk = t[start : start + _CHUNK]
            u = self._u(chunk)
            np.clip(u, 0.0, top, out=u)
            g = u.astype(np.intp)
            w = chunk - self.origin.take(g)  # exact near the cell (Sterbenz)
            w *= self.inv_h
            w -= 0.5
            np.clip(w, -1.0, 1.0, out=w)  # only the end cells (constant) see times far away
            value = c5.take(g)
            for c in (c4, c3, c2, c1):
                value *= w
                value += c.take(g)
            value *= w
            np.add(value, c0.take(g), out=out[start : start + _CHUNK])
            if self.any_flagged:
                exact = self.flagged.take(g)
                if exact.any():
                    where = np.flatnonzero(exact)
                    out[start + where] = curve._interpolate(np.clip(chunk[where], self.x0, self.x1), 0)
        return out


def _monomial(w, values):
    """(n, m) nodes and values -> (n, m) coefficients (constant first) of each column's interpolating polynomial:
    Newton's divided differences, then expanded."""
    n = w.shape[0]
    c = values.copy()
    for k in range(1, n):
        c[k:] = (c[k:] - c[k - 1 : -1]) / (w[k:] - w[: n - k])
    poly = np.zeros_like(c)
    poly[0] = c[n - 1]
    for k in range(n - 2, -1, -1):  # poly <- poly * (w - w_k) + c_k
        poly[1:] = poly[:-1] - w[k] * poly[1:]
        poly[0] = -w[k] * poly[0] + c[k]
    return poly


def _polynomial(coef, w):
    """The polynomials with coefficient rows ``coef`` (constant first; one column per cell) at w (rows of points)."""
    value = np.broadcast_to(coef[-1], w.shape).copy()
    for c in coef[-2::-1]:
        value = value * w + c
    return value


# ---------------------------------------------------------------------------------------------------------------------
# the model

_BEZIER, _CONSTANT, _LINEAR = INTERPOLATIONS.index("bezier"), INTERPOLATIONS.index("constant"), 1


def _resolved_easing(interp: int, easing: int) -> str:
    if easing != 0:
        return EASINGS[easing]
    return "ease_out" if INTERPOLATIONS[interp] in _OUT_BY_DEFAULT else "ease_in"


class FCurve:
    """One Blender F-curve: keys, handles computed as ``FCurve.update()`` leaves them, ``evaluate`` as
    ``fcurve.evaluate`` (see the module's docstring for the Blender functions followed)."""

    def __init__(
        self,
        x,
        y,
        *,
        interpolation,
        easing=None,
        handle_left=None,
        handle_right=None,
        handle_left_type=None,
        handle_right_type=None,
        back=None,
        amplitude=None,
        period=None,
        extrapolation="constant",
        cycles=None,
        auto_smoothing="none",
        key_snap=KEY_SNAP,
        handle_gap=HANDLE_GAP,
    ):
        x, y = _keys(x, y)
        n = x.size
        self._interp = _names(interpolation, n, "interpolation", INTERPOLATIONS, default="bezier")
        self._easing = _names(easing, n, "easing", EASINGS, default="auto")
        self._h1 = _names(handle_left_type, n, "handle_left_type", HANDLE_TYPES, default="auto_clamped")
        self._h2 = _names(handle_right_type, n, "handle_right_type", HANDLE_TYPES, default="auto_clamped")
        self._back = _numbers(back, n, "back", default=DEFAULT_BACK)
        self._amplitude = _numbers(amplitude, n, "amplitude", default=DEFAULT_AMPLITUDE, minimum=0.0)
        self._period = _numbers(period, n, "period", default=DEFAULT_PERIOD)
        self._options(extrapolation, cycles, auto_smoothing, key_snap, handle_gap)
        left = _given_handles(handle_left, "handle_left", x, y, self._h1, side=-1)
        right = _given_handles(handle_right, "handle_right", x, y, self._h2, side=1)
        self._x, self._y = x, y
        self._left, self._right = self._recalc(left.copy(), right.copy())
        self._prepare_segments()
        for array in (self._x, self._y, self._left, self._right):
            array.flags.writeable = False

    def _options(self, extrapolation, cycles, auto_smoothing, key_snap, handle_gap) -> None:
        if extrapolation not in EXTRAPOLATIONS:
            raise ValueError(f"extrapolation: unknown {extrapolation!r} (valid: {', '.join(EXTRAPOLATIONS)})")
        if cycles is not None and not isinstance(cycles, Cycles):
            raise ValueError(f"cycles: expected a Cycles or None, got {cycles!r}")
        if auto_smoothing not in AUTO_SMOOTHING:
            raise ValueError(f"auto_smoothing: unknown {auto_smoothing!r} (valid: {', '.join(AUTO_SMOOTHING)})")
        for name, value in (("key_snap", key_snap), ("handle_gap", handle_gap)):
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and 0.0 <= value < math.inf):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value!r}")
        self._extrapolation, self._cycles = extrapolation, cycles
        self._auto_smoothing, self._key_snap, self._handle_gap = auto_smoothing, float(key_snap), float(handle_gap)

    def _recalc(self, left, right):
        """``BKE_fcurve_handles_recalc``: nothing below two keys (the handles stay as given / inserted)."""
        x, y, h1, h2 = self._x, self._y, self._h1, self._h2
        if x.size < 2:
            return left, right
        left[:, 0] = np.minimum(left[:, 0], x - self._handle_gap)
        right[:, 0] = np.maximum(right[:, 0], x + self._handle_gap)
        autoh = (h1 >= _AUTO) & (h2 >= _AUTO)
        cycle = bool(self._cycles is not None and self._cycles.makes_cyclic and autoh[0] and autoh[-1])
        smoothing = self._auto_smoothing != "none"
        locked = _first_pass(
            x, y, h1, h2, left, right, smoothing=smoothing, cycle=cycle, constant=self._extrapolation == "constant"
        )
        # The smoothing moves only vector and auto handles (bezier_output_handle): a curve without one (every handle
        # given, as read from Blender) is left as it is without the sequential pass.
        if smoothing and bool(np.any((h1 >= _VECTOR) | (h2 >= _VECTOR))):
            co = np.column_stack([x, y])
            _Smoother(co, h1, h2, left, right, locked, cycle=cycle).run()
        return left, right

    def _prepare_segments(self) -> None:
        x, y = self._x, self._y
        p = np.stack([np.column_stack([x, y])[:-1], self._right[:-1], self._left[1:], np.column_stack([x, y])[1:]], 1)
        self._bezier = _correct_bezpart(p)
        self._cx, self._cy = _power_basis(self._bezier[:, :, 0]), _power_basis(self._bezier[:, :, 1])
        self._span = np.diff(x)
        with np.errstate(divide="ignore", invalid="ignore"):  # x(s) over the span, from 0 to 1: the table's solve
            self._ax = self._cx[:, 1:] / self._span[:, None]
        self._table = None  # the value table, built by the first call that needs it
        spans = x.size - 1
        cells = min(_CELLS_MAX, max(_CELLS_MIN, _CELLS_PER_SPAN * spans))
        dense = 0 < spans <= cells // _CELLS_PER_SPAN_MIN  # else too few cells per span to fit them: exact values
        self._table_samples = max(_TABLE_MIN_SAMPLES, _TABLE_SAMPLES_PER_CELL * cells) if dense else math.inf
        py = p[:, :, 1]
        flat = (np.abs(py[:, 0] - py[:, 3]) < _FLT_EPSILON) & (np.abs(py[:, 1] - py[:, 2]) < _FLT_EPSILON)
        flat &= np.abs(py[:, 2] - py[:, 3]) < _FLT_EPSILON  # fcurve.cc's shortcut: all four at one value
        kind = self._interp[:-1].copy()
        kind[(kind == _BEZIER) & flat] = _CONSTANT
        self._kind = kind
        self._directions = [_resolved_easing(i, e) for i, e in zip(self._interp[:-1], self._easing[:-1], strict=True)]

    # -- read-only views ----------------------------------------------------------------------------------------------

    x = property(lambda self: self._x, doc="(n,) key x, strictly increasing.")
    y = property(lambda self: self._y, doc="(n,) key values.")
    handle_left = property(lambda self: self._left, doc="(n, 2) left handles as Blender computes them.")
    handle_right = property(lambda self: self._right, doc="(n, 2) right handles as Blender computes them.")
    interpolation = property(lambda self: tuple(INTERPOLATIONS[i] for i in self._interp))
    easing = property(lambda self: tuple(EASINGS[i] for i in self._easing))
    handle_left_type = property(lambda self: tuple(HANDLE_TYPES[i] for i in self._h1))
    handle_right_type = property(lambda self: tuple(HANDLE_TYPES[i] for i in self._h2))
    back = property(lambda self: self._back.copy())
    amplitude = property(lambda self: self._amplitude.copy())
    period = property(lambda self: self._period.copy())
    extrapolation = property(lambda self: self._extrapolation)
    cycles = property(lambda self: self._cycles)
    auto_smoothing = property(lambda self: self._auto_smoothing)
    key_snap = property(lambda self: self._key_snap)
    handle_gap = property(lambda self: self._handle_gap)

    # -- exporters -----------------------------------------------------------------------------------------------------

    def _segment(self, i) -> int:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < self._x.size - 1:
            raise ValueError(f"segment index must be in [0, {self._x.size - 2}], got {i!r}")
        return int(i)

    def segment_bezier(self, i) -> np.ndarray:
        """(4, 2) control points of bezier segment ``i`` (key, right handle, next key's left handle, next key) after
        ``BKE_fcurve_correct_bezpart``, as Blender evaluates it."""
        i = self._segment(i)
        if self._interp[i] != _BEZIER:
            raise ValueError(f"segment {i} is {INTERPOLATIONS[self._interp[i]]!r}, not 'bezier'")
        return self._bezier[i].copy()

    def native_cubic(self, i) -> bool:
        """Segment ``i`` is BEZIER with x(s) linear in s (handles at 1/3 and 2/3 of its x span, to 1e-9 of it):
        then y is a cubic polynomial in t (a cubic Hermite piece, what glTF's CUBICSPLINE can hold exactly)."""
        i = self._segment(i)
        span = self._x[i + 1] - self._x[i]
        cx = self._cx[i]
        return bool(self._interp[i] == _BEZIER and abs(cx[2]) <= _LINEAR_X * span and abs(cx[3]) <= _LINEAR_X * span)

    # -- evaluation ----------------------------------------------------------------------------------------------------

    def evaluate(self, t, *, derivative: int = 0) -> np.ndarray:
        """The value (``derivative=0``, ``fcurve.evaluate``) or its first / second derivative in t at each of ``t``
        (a 1-D array or a scalar, finite); shape (m,)."""
        if derivative not in (0, 1, 2) or isinstance(derivative, bool):
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative!r}")
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise ValueError("t must be a 1-D array of finite numbers")
        if self._cycles is None:
            return self._evaluate_base(t, derivative)
        base, offset, direction = self.cycle_time(t)
        value = self._evaluate_base(base, derivative)
        return value + offset if derivative == 0 else value * direction**derivative

    def cycle_time(self, t):
        """``fcm_cycles_time``: for each t the time the keys are evaluated at, the value offset added after
        (``repeat_offset``) and dt'/dt (-1 in a mirrored cycle, else 1). Without Cycles: (t, 0, 1)."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        base, offset, direction = t.copy(), np.zeros_like(t), np.ones_like(t)
        cycles, x, y = self._cycles, self._x, self._y
        if cycles is None or x[-1] == x[0]:
            return base, offset, direction
        for side, mode, count in ((-1, cycles.before, cycles.before_count), (1, cycles.after, cycles.after_count)):
            where = (t < x[0]) if side < 0 else (t > x[-1])
            if mode != "none" and where.any():
                result = _cycle(t[where], x[0], x[-1], y[-1] - y[0], side=side, mode=mode, count=count)
                base[where], offset[where], direction[where] = result
        return base, offset, direction

    def _evaluate_base(self, t, order: int):
        x = self._x
        if order == 0 and t.size >= self._table_samples:
            return self._tabulated(t)
        out = np.empty_like(t)
        strict = order > 0 and x.size > 1  # a derivative at an end key is the one from inside the key span
        before = (t < x[0]) if strict else (t <= x[0])
        after = ~before & ((t > x[-1]) if strict else (t >= x[-1]))
        for mask, end in ((before, 0), (after, -1)):
            if mask.any():
                slope = self._end_slope(end)
                out[mask] = (self._y[end] - slope * (x[end] - t[mask])) if order == 0 else (slope if order == 1 else 0)
        inner = ~(before | after)
        if inner.any():
            out[inner] = self._interpolate(t[inner], order)
        return out

    def _tabulated(self, t):
        """Values from the table (built on first use), then the extrapolation's slope past the keys."""
        if self._table is None:
            self._table = _Table(self)
        out = self._table.values(self, t)
        for end, side in ((0, np.minimum), (-1, np.maximum)):
            slope = self._end_slope(end)
            if slope != 0.0:
                out += slope * side(t - self._x[end], 0.0)
        return out

    def _end_slope(self, end: int) -> float:
        """``fcurve_eval_keyframes_extrapolate``: flat, towards the neighbour key (LINEAR), or along the end's outer
        handle (any other interpolation)."""
        x, y, n = self._x, self._y, self._x.size
        if self._interp[end] == _CONSTANT or self._extrapolation == "constant":
            return 0.0
        if self._interp[end] == _LINEAR:
            if n == 1:
                return 0.0
            other = 1 if end == 0 else n - 2
            return (y[other] - y[end]) / (x[other] - x[end])
        handle = self._left[end] if end == 0 else self._right[end]
        dx = x[end] - handle[0]
        return 0.0 if dx == 0.0 else (y[end] - handle[1]) / dx

    def _interpolate(self, t, order: int):
        x, y = self._x, self._y
        seg = np.clip(np.searchsorted(x, t, side="right") - 1, 0, x.size - 2)
        out = np.zeros_like(t)
        for kind in np.unique(self._kind[seg]):
            mask = self._kind[seg] == kind
            if kind == _BEZIER or kind > _BEZIER:
                out[mask] = self._segments_of(int(kind), seg[mask], t[mask], order)
            elif order == 0:
                out[mask] = self._simple(int(kind), seg[mask], t[mask])
            elif kind == _LINEAR and order == 1:
                s = seg[mask]
                out[mask] = (y[s + 1] - y[s]) / (x[s + 1] - x[s])
        if order == 0:  # Blender's key search returns a key's own value within key_snap of it
            near_left, near_right = t - x[seg] <= self._key_snap, x[seg + 1] - t <= self._key_snap
            out = np.where(near_right, y[seg + 1], out)
            out = np.where(near_left, y[seg], out)
        return out

    def _simple(self, kind: int, seg, t):
        x, y = self._x, self._y
        if kind == _CONSTANT:
            return y[seg]
        return (y[seg + 1] - y[seg]) * (t - x[seg]) / (x[seg + 1] - x[seg]) + y[seg]

    def _segments_of(self, kind: int, seg, t, order: int):
        if kind == _BEZIER:
            cx, cy = [column.take(seg) for column in self._cx.T], [column.take(seg) for column in self._cy.T]
            return _bezier_values(cx, cy, t, self._span.take(seg), order)
        out = np.empty_like(t)
        directions = np.array(self._directions)[seg]
        for direction in np.unique(directions):
            mask = directions == direction
            out[mask] = self._eased(kind, str(direction), seg[mask], t[mask], order)
        return out

    def _eased(self, kind: int, direction: str, seg, t, order: int):
        x, y = self._x, self._y
        begin, change = y[seg], y[seg + 1] - y[seg]
        duration, time = x[seg + 1] - x[seg], t - x[seg]
        family = INTERPOLATIONS[kind]
        if family == "elastic":
            return _elastic(time, begin, change, duration, self._amplitude[seg], self._period[seg], direction, order)
        u = time / duration
        if family == "back":
            overshoot = self._back[seg] * (1.525 if direction == "ease_in_out" else 1.0)
            progress = _eased(lambda v, k: _back(v, k, overshoot), u, direction, order)
        else:
            progress = _eased(_FAMILY[family], u, direction, order)
        return begin + change * progress if order == 0 else change * progress / duration**order


def _cycle(t, x0, x1, dy, *, side: int, mode: str, count: int):
    """``fcm_cycles_time`` on one side (t all before the first key, or all after the last)."""
    ofs, span = (x0 if side < 0 else x1), x1 - x0
    cycle = side * (t - ofs) / span
    cyct = np.fmod(t - ofs, span)
    active = (count == 0) | (cycle <= count)  # past the last counted cycle the keys extrapolate as without it
    offset = np.zeros_like(t)
    if mode == "repeat_offset":
        offset = (np.floor if side < 0 else np.ceil)((t - ofs) / span) * dy
    mirror = mode == "mirror"
    at_seam = cyct == 0.0
    reversed_ = mirror & ((cycle + 1).astype(np.int64) % 2 == 1) & ~at_seam
    base = np.where(reversed_, ofs - cyct, x0 + cyct)
    seam = np.where(mirror & (cycle.astype(np.int64) % 2 == 1), x0 if side > 0 else x1, x1 if side > 0 else x0)
    base = np.where(at_seam, seam, base)
    base = np.where(base < x0, base + span, base)
    direction = np.where(reversed_, -1.0, 1.0)
    return np.where(active, base, t), np.where(active, offset, 0.0), np.where(active, direction, 1.0)
