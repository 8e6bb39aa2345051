"""Time laws for curves: easing per key segment, arc length and constant-speed re-timing.

A curve here is a ``splines.CubicBezierChain`` or ``splines.BezierCurve``: anything with piece ``times`` (the span is
``times[0] .. times[-1]``), ``closed`` and ``velocity(t) -> (m, d)``.
"""

from __future__ import annotations

import numpy as np

from ._checks import SampleMessages, as_real_array, as_samples

__all__ = ["EASINGS", "arc_length", "constant_speed_times", "ease", "retime_segments"]

EASINGS = ("linear", "ease_in", "ease_out", "ease_in_out", "smoothstep")

_GAUSS_POINTS = 16  # Gauss-Legendre nodes per sub-interval (exact for polynomials of degree 31)
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
_START_SUBDIVISIONS = 4  # sub-intervals per piece before refinement
_MAX_HALVINGS = 60  # rounds of halving the length table's unconverged cells (only cells at a cusp get that far)
_LENGTH_RTOL = 1e-13  # refine each length-table cell until its halves agree to its share of this, relative
_EPS = float(np.finfo(np.float64).eps)
# Rounding floors. A time t is only known to eps |t|: moving the 16 nodes of a cell by that much changes its
# Gauss-Legendre value by up to (max - min node speed) eps |t| / 2 (so a cell against its two halves by twice that),
# and evaluating the speed adds ~eps h max speed; a table point is only worth speed eps |t|. Without these floors a
# curve far from t = 0 with short keys (t ~ 1e6 s, 1e-4 s spacing) refines forever. Factors:
_NODE_NOISE = 2.0  # on spread * eps |t|
_EVAL_NOISE = 16.0  # on eps h max speed
_GRID_NOISE = 16.0  # on speed * eps |t| (the constant-speed table)
# The length table checks at most this many cells per starting cell, and at least _MIN_BUDGET in all (a single
# high-order Bezier starts with 4): a safety net on the floors.
_MAX_NEW_CELLS, _MIN_BUDGET = 64, 1 << 14
_CELL_BLOCK = 1 << 16  # intervals per velocity call (16 nodes each): bounded temporaries for long curves
_TIME_TOLERANCE = 1e-9  # t this far outside the span is clamped (frame / fps rounding), further is an error
_ROUNDING = 64 * np.finfo(np.float64).eps  # S itself carries this relative rounding: no use iterating below it
_NEWTON_MAX_STEPS = 60  # safeguarded Newton / bisection steps on a cubic; Newton converges in a handful
_MAX_REFINEMENTS = 40  # rounds of halving the constant-speed table's cells


def _ease_in_out(u):
    # cubic in/out: 4u^3 on the first half, mirrored on the second
    return np.where(u < 0.5, 4.0 * u**3, 1.0 - 4.0 * (1.0 - u) ** 3)


_EASE = {
    "linear": lambda u: u,
    "ease_in": lambda u: u * u,  # quadratic, starts at rest
    "ease_out": lambda u: u * (2.0 - u),  # 1 - (1-u)^2, ends at rest
    "ease_in_out": _ease_in_out,
    "smoothstep": lambda u: u * u * (3.0 - 2.0 * u),  # 3u^2 - 2u^3, C1, at rest at both ends
}


def _check_kind(kind) -> str:
    if not isinstance(kind, str) or kind not in _EASE:
        raise ValueError(f"unknown easing {kind!r} (valid: {', '.join(EASINGS)})")
    return kind


def ease(u, kind: str) -> np.ndarray:
    """Map ``u`` in [0, 1] (any shape) through the easing ``kind``; every easing maps 0 → 0, 1 → 1, monotone.

    ``linear`` u; ``ease_in`` u²; ``ease_out`` 1 − (1 − u)²; ``ease_in_out`` 4u³ for u < ½, 1 − 4(1 − u)³ after
    (C1); ``smoothstep`` 3u² − 2u³.
    """
    kind = _check_kind(kind)
    u = as_real_array(u, "u")
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or inf")
    if u.size and (u.min() < 0.0 or u.max() > 1.0):
        raise ValueError(f"u outside [0, 1]: got values in [{u.min():g}, {u.max():g}]")
    return np.asarray(_EASE[kind](u), dtype=np.float64)


_TIMES_MESSAGES = SampleMessages(
    shape="{name} must be a scalar or a 1-D array, got shape {shape}",
    empty="{name} is empty",
    nonfinite="{name} contains NaN or inf",
)


def _as_times(t, name: str = "t") -> np.ndarray:
    return as_samples(t, _TIMES_MESSAGES, name)


def _as_scalar(value, name: str) -> float:
    """A real scalar (TypeError for non-numeric input, ValueError for arrays or numbers beyond float64)."""
    arr = as_real_array(value, name)
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a scalar, got shape {arr.shape}")
    return float(arr)


def _into_span(t: np.ndarray, start: float, end: float, closed: bool) -> np.ndarray:
    if closed:  # wrap by the period; the end of a period stays the end (a time law must not jump back)
        wrapped = start + np.mod(t - start, end - start)
        wrapped[(wrapped == start) & (t > start)] = end
        return wrapped
    if t.min() < start - _TIME_TOLERANCE or t.max() > end + _TIME_TOLERANCE:
        raise ValueError(f"t outside the time span [{start:g}, {end:g}]: got values in [{t.min():g}, {t.max():g}]")
    return np.clip(t, start, end)


def retime_segments(t, times, easings) -> np.ndarray:
    """Per-segment easing: in segment i (``times[i] <= t <= times[i+1]``, ``h_i = times[i+1] - times[i]``)
    ``t' = t_i + h_i ease((t - t_i) / h_i, easings[i])``.

    The keys keep their times (t' = t at every key); C0 in time, C1 where neighbouring easings have matching end
    slopes. ``easings`` has one name per segment (``len(times) - 1``).
    """
    times = _as_times(times, "times")
    if times.size < 2:
        raise ValueError(f"need at least 2 key times, got {times.size}")
    if np.any(np.diff(times) <= 0):
        raise ValueError("times must be strictly increasing")
    easings = list(easings) if not isinstance(easings, str) else [easings]
    if len(easings) != times.size - 1:
        raise ValueError(f"need one easing per segment: {times.size - 1} segments but {len(easings)} easings")
    kinds = [_check_kind(k) for k in easings]
    t = _into_span(_as_times(t), float(times[0]), float(times[-1]), closed=False)
    seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    h = np.diff(times)[seg]
    u = np.clip((t - times[seg]) / h, 0.0, 1.0)
    kind_of_seg = np.array([EASINGS.index(k) for k in kinds])[seg]
    eased = u.copy()
    for code, kind in enumerate(EASINGS):  # a loop over the easing kinds, each applied to all its samples at once
        mask = kind_of_seg == code
        if kind != "linear" and mask.any():
            eased[mask] = _EASE[kind](u[mask])
    return times[seg] + h * eased


# ---------------------------------------------------------------------------------------------------------------------
# arc length


def _speed_integrals(curve, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(3, K)``: ∫ |P'(t)| dt over each ``[lo_k, hi_k]`` by 16-point Gauss-Legendre, and the largest and smallest
    node speed of each; one ``velocity`` call per block of ``_CELL_BLOCK`` intervals."""
    out = np.empty((3, lo.size))
    for a in range(0, lo.size, _CELL_BLOCK):  # a loop over blocks of intervals, each vectorised
        b = a + _CELL_BLOCK
        half = 0.5 * (hi[a:b] - lo[a:b])
        nodes = (0.5 * (hi[a:b] + lo[a:b]))[:, None] + half[:, None] * _GAUSS_X
        speed = np.linalg.norm(curve.velocity(nodes.ravel()), axis=1).reshape(nodes.shape)
        out[0, a:b] = half * (speed @ _GAUSS_W)
        out[1, a:b] = speed.max(axis=1)
        out[2, a:b] = speed.min(axis=1)
    return out


def _time_rounding(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """How precisely times in ``[lo, hi]`` are represented: eps times their magnitude."""
    return _EPS * np.maximum(np.abs(lo), np.abs(hi))


def _split(grid: np.ndarray, values: np.ndarray, cells: np.ndarray, mid: np.ndarray, halves):
    """Halve ``cells`` (ascending indices) at ``mid``; ``values`` (one per cell) get ``halves = (first, second)``.
    Returns the new grid, values and the index of each first half."""
    values = np.insert(values, cells + 1, halves[1])
    first = cells + np.arange(cells.size)  # the first halves' indices after the insertions
    values[first] = halves[0]
    return np.insert(grid, cells + 1, mid), values, first


def _span(curve) -> tuple[float, float]:
    times = np.asarray(curve.times)
    return float(times[0]), float(times[-1])


def _grid(curve, t0: float, t1: float, subdivisions: int) -> np.ndarray:
    """Piece boundaries within [t0, t1] plus t0, t1, each interval cut into ``subdivisions`` equal parts."""
    times = np.asarray(curve.times, dtype=np.float64)
    inner = times[(times > t0) & (times < t1)]
    breaks = np.concatenate([[t0], inner, [t1]])
    frac = np.arange(subdivisions) / subdivisions
    grid = (breaks[:-1, None] + np.diff(breaks)[:, None] * frac).ravel()
    return np.append(grid, t1)


def _length_table(curve, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid ``g`` and cumulative arc length ``cum`` (cum[0] = 0) on it, refined locally: every cell still to check
    is halved (``_halves``); where its value and its halves' sum differ by more than the cell's share of
    ``_LENGTH_RTOL`` (``rtol L h / span``, or the rounding floor when larger) the halves are checked next round.
    Refinement also stops once a round changes the total by less than ``_LENGTH_RTOL`` relative (the old global
    rule: evaluation noise, e.g. of a high-order Bezier, averages out in the total but not per cell). Smooth pieces
    settle after one round; a cusp refines only its own cells, so the work is linear in the number of pieces."""
    grid = _grid(curve, t0, t1, _START_SUBDIVISIONS)
    parts = _speed_integrals(curve, grid[:-1], grid[1:])[0]
    todo = np.arange(parts.size)
    budget = max(_MAX_NEW_CELLS * parts.size, _MIN_BUDGET)
    for _ in range(_MAX_HALVINGS):
        budget -= todo.size
        if todo.size == 0 or budget < 0:
            break
        lo, hi, whole, total = grid[todo], grid[todo + 1], parts[todo], parts.sum()
        mid, left, right, failing = _halves(curve, lo, hi, whole, _LENGTH_RTOL * total / (t1 - t0))
        grid, parts, first = _split(grid, parts, todo, mid, (left, right))
        todo = np.stack([first[failing], first[failing] + 1], axis=1).ravel()
        if abs(float((left + right - whole).sum())) <= _LENGTH_RTOL * total:
            break
    return grid, np.concatenate([[0.0], np.cumsum(parts)])


def _halves(curve, lo: np.ndarray, hi: np.ndarray, whole: np.ndarray, rate: float):
    """``(mid, left, right, failing)`` for cells ``[lo, hi]`` with Gauss-Legendre values ``whole``: the halves'
    values, and where they miss ``whole`` by more than ``rate h`` or the rounding floor (``_NODE_NOISE``,
    ``_EVAL_NOISE``), whichever is larger."""
    mid = 0.5 * (lo + hi)
    left, right = _speed_integrals(curve, lo, mid), _speed_integrals(curve, mid, hi)
    vmax = np.maximum(left[1], right[1])
    spread = vmax - np.minimum(left[2], right[2])
    floor = _NODE_NOISE * spread * _time_rounding(lo, hi) + _EVAL_NOISE * vmax * (hi - lo) * _EPS
    failing = np.abs(left[0] + right[0] - whole) > np.maximum(rate * (hi - lo), floor)
    return mid, left[0], right[0], failing


def arc_length(curve, t0=None, t1=None) -> float:
    """Length of the curve between times ``t0`` and ``t1`` (default: its whole span), ``∫ |P'(t)| dt``.

    Gauss-Legendre (16 nodes) on every piece, each piece's cells halved until their halves agree to their share of
    ~1e-13 relative (smooth speed converges at once; a cusp, where the speed touches 0, refines only its own cells).
    Far from t = 0 the time's own rounding (speed * eps |t|) bounds the accuracy instead.
    """
    start, end = _span(curve)
    t0 = start if t0 is None else _as_scalar(t0, "t0")
    t1 = end if t1 is None else _as_scalar(t1, "t1")
    for name, value in (("t0", t0), ("t1", t1)):
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value}")
        if value < start - _TIME_TOLERANCE or value > end + _TIME_TOLERANCE:
            raise ValueError(f"{name}={value:g} outside the curve's time span [{start:g}, {end:g}]")
    if t1 < t0:
        raise ValueError(f"t1 must not precede t0, got t0={t0:g}, t1={t1:g}")
    t0, t1 = min(max(t0, start), end), min(max(t1, start), end)
    if t1 == t0:
        return 0.0
    return float(_length_table(curve, t0, t1)[1][-1])


def _hermite_table(curve, start: float, end: float, limit: float):
    """Grid ``g``, cumulative length ``cum`` and speed ``v`` at the grid, refined until the cubic Hermite model of
    the arc length on every cell (values ``cum``, slopes ``v``) is within ``limit`` of the Gauss-Legendre length at
    the cell's midpoint (the Hermite error, h^4 max|S^(4)| / 384, peaks there), or within the rounding floor
    ``_GRID_NOISE * speed * eps |t|`` when that is larger; failing cells are halved, all at once per round, and only the
    new halves are checked again."""
    grid, cum = _length_table(curve, start, end)
    parts = np.diff(cum)
    speed = np.linalg.norm(curve.velocity(grid), axis=1)
    todo = np.arange(parts.size)
    for _ in range(_MAX_REFINEMENTS):
        lo, hi = grid[todo], grid[todo + 1]
        mid = 0.5 * (lo + hi)
        left = _speed_integrals(curve, lo, mid)
        model = 0.5 * parts[todo] + (hi - lo) * (speed[todo] - speed[todo + 1]) / 8.0
        vmax = np.maximum(np.maximum(speed[todo], speed[todo + 1]), left[1])
        bad = np.abs(left[0] - model) > np.maximum(limit, _GRID_NOISE * vmax * _time_rounding(lo, hi))
        cells = todo[bad]
        if cells.size == 0:
            break
        grid, parts, first = _split(grid, parts, cells, mid[bad], (left[0][bad], parts[cells] - left[0][bad]))
        speed = np.insert(speed, cells + 1, np.linalg.norm(curve.velocity(mid[bad]), axis=1))
        todo = np.stack([first, first + 1], axis=1).ravel()
    return grid, np.concatenate([[0.0], np.cumsum(parts)]), speed


def constant_speed_times(curve, t, *, tol: float = 1e-6) -> np.ndarray:
    """Re-time ``t`` so that the arc length grows linearly: returns ``t'`` with ``S(t') = L (t - a) / (b - a)``,
    where ``S`` is the arc length from the span start ``a`` and ``L`` the length over ``[a, b]``; so
    ``curve.position(constant_speed_times(curve, t))`` moves at the constant speed ``L / (b - a)``.

    Accurate to ``tol`` relative: ``|S(t') - target| <= tol L`` (or to the times' own rounding, ``speed * eps |t|``,
    where that is larger: keys 1e-4 s apart near t = 1e6 s). Inversion, vectorised over all samples: a dense
    cumulative length table whose cubic Hermite model of S on each cell, in r = (t' - g_j) / h,
    ``S_j + dS (3r^2 - 2r^3) + h v_j (r^3 - 2r^2 + r) + h v_{j+1} (r^3 - r^2)``, is within ``tol L / 100`` of the
    true length (``_hermite_table``); each target is located by ``searchsorted`` and solved by safeguarded Newton
    steps on its cell's cubic (bisection whenever Newton leaves the bracket), so there is no curve evaluation per
    sample. Closed curves wrap ``t`` into the period first (the end of a period stays the end). A curve of zero
    length returns ``t`` unchanged.
    """
    tol = _as_scalar(tol, "tol")
    if not np.isfinite(tol) or tol <= 0:
        raise ValueError(f"tol must be a positive finite number, got {tol}")
    start, end = _span(curve)
    t = _into_span(_as_times(t), start, end, bool(getattr(curve, "closed", False)))
    total = arc_length(curve)
    if total == 0.0:
        return t
    good = max(0.01 * tol, _ROUNDING) * total
    grid, cum, speed = _hermite_table(curve, start, end, good)
    target = total * (t - start) / (end - start)
    j = np.clip(np.searchsorted(cum, target, side="right") - 1, 0, grid.size - 2)
    h = grid[j + 1] - grid[j]
    ds = cum[j + 1] - cum[j]
    a0, a1 = h * speed[j], h * speed[j + 1]
    c3, c2, c1 = a0 + a1 - 2.0 * ds, 3.0 * ds - 2.0 * a0 - a1, a0  # the cubic minus S_j: c3 r^3 + c2 r^2 + c1 r
    rhs = target - cum[j]
    r = np.clip(np.divide(rhs, ds, out=np.zeros_like(rhs), where=ds > 0), 0.0, 1.0)  # chord guess
    lo, hi = np.zeros_like(r), np.ones_like(r)
    active = np.arange(r.size)
    for _ in range(_NEWTON_MAX_STEPS):
        x = r[active]
        f = ((c3[active] * x + c2[active]) * x + c1[active]) * x - rhs[active]
        ok = np.abs(f) <= 0.01 * good
        active, x, f = active[~ok], x[~ok], f[~ok]
        if active.size == 0:
            break
        a = np.where(f < 0, x, lo[active])
        b = np.where(f > 0, x, hi[active])
        lo[active], hi[active] = a, b
        slope = (3.0 * c3[active] * x + 2.0 * c2[active]) * x + c1[active]
        newton = x - np.divide(f, slope, out=np.full_like(f, np.inf), where=slope > 0)
        r[active] = np.where((newton > a) & (newton < b), newton, 0.5 * (a + b))
    return grid[j] + h * r
