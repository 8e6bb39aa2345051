"""Time laws for curves: easing per key segment, arc length and constant-speed re-timing.

A curve here is a ``splines.CubicBezierChain`` or ``splines.BezierCurve``: anything with piece ``times`` (the span is
``times[0] .. times[-1]``), ``closed`` and ``velocity(t) -> (m, d)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["EASINGS", "arc_length", "constant_speed_times", "ease", "retime_segments"]

EASINGS = ("linear", "ease_in", "ease_out", "ease_in_out", "smoothstep")

_GAUSS_POINTS = 16  # Gauss-Legendre nodes per sub-interval (exact for polynomials of degree 31)
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
_START_SUBDIVISIONS = 4  # sub-intervals per piece before refinement
_MAX_SUBDIVISIONS = 4096  # refinement stops here (a cusp makes the speed non-smooth: convergence is then slow)
_LENGTH_RTOL = 1e-13  # refine the length table until two levels agree to this, relative
_TIME_TOLERANCE = 1e-9  # t this far outside the span is clamped (frame / fps rounding), further is an error
_NEWTON_MAX_STEPS = 60  # safeguarded Newton / bisection steps; Newton converges in a handful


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
    u = np.asarray(u, dtype=np.float64)
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or inf")
    if u.size and (u.min() < 0.0 or u.max() > 1.0):
        raise ValueError(f"u outside [0, 1]: got values in [{u.min():g}, {u.max():g}]")
    return np.asarray(_EASE[kind](u), dtype=np.float64)


def _as_times(t, name: str = "t") -> np.ndarray:
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a scalar or a 1-D array, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def _into_span(t: np.ndarray, start: float, end: float, closed: bool) -> np.ndarray:
    if closed:
        return start + np.mod(t - start, end - start)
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
    """∫ |P'(t)| dt over each ``[lo_k, hi_k]`` by 16-point Gauss-Legendre, all intervals in one ``velocity`` call."""
    half = 0.5 * (hi - lo)
    nodes = (0.5 * (hi + lo))[:, None] + half[:, None] * _GAUSS_X
    speed = np.linalg.norm(curve.velocity(nodes.ravel()), axis=1).reshape(nodes.shape)
    return half * (speed @ _GAUSS_W)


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
    """Grid ``g`` and cumulative arc length ``cum`` (cum[0] = 0) on it; the grid is refined (doubling the
    sub-intervals per piece) until the total length changes by less than ``_LENGTH_RTOL`` relative."""
    subdivisions = _START_SUBDIVISIONS
    grid = _grid(curve, t0, t1, subdivisions)
    parts = _speed_integrals(curve, grid[:-1], grid[1:])
    while subdivisions < _MAX_SUBDIVISIONS:
        finer = _grid(curve, t0, t1, 2 * subdivisions)
        finer_parts = _speed_integrals(curve, finer[:-1], finer[1:])
        done = abs(finer_parts.sum() - parts.sum()) <= _LENGTH_RTOL * max(finer_parts.sum(), 1e-300)
        grid, parts, subdivisions = finer, finer_parts, 2 * subdivisions
        if done:
            break
    return grid, np.concatenate([[0.0], np.cumsum(parts)])


def arc_length(curve, t0=None, t1=None) -> float:
    """Length of the curve between times ``t0`` and ``t1`` (default: its whole span), ``∫ |P'(t)| dt``.

    Gauss-Legendre (16 nodes) on every piece, the pieces subdivided until two refinements agree to ~1e-13 relative
    (smooth speed converges fast; a cusp, where the speed touches 0, converges slower).
    """
    start, end = _span(curve)
    t0 = start if t0 is None else float(t0)
    t1 = end if t1 is None else float(t1)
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


def constant_speed_times(curve, t, *, tol: float = 1e-6) -> np.ndarray:
    """Re-time ``t`` so that the arc length grows linearly: returns ``t'`` with ``S(t') = L (t - a) / (b - a)``,
    where ``S`` is the arc length from the span start ``a`` and ``L`` the length over ``[a, b]``; so
    ``curve.position(constant_speed_times(curve, t))`` moves at the constant speed ``L / (b - a)``.

    Accurate to ``tol`` relative: ``|S(t') - target| <= tol L``. Inversion, vectorised over all samples: a cumulative
    length table (``_length_table``) locates each target's sub-interval and gives a linear first guess, then
    safeguarded Newton steps ``t' -= (S(t') - target) / |P'(t')|`` (bisection whenever Newton leaves the bracket).
    Closed curves wrap ``t`` into the period first. A curve of zero length returns ``t`` unchanged (wrapped).
    """
    tol = float(tol)
    if not np.isfinite(tol) or tol <= 0:
        raise ValueError(f"tol must be a positive finite number, got {tol}")
    start, end = _span(curve)
    t = _into_span(_as_times(t), start, end, bool(getattr(curve, "closed", False)))
    grid, cum = _length_table(curve, start, end)
    total = cum[-1]
    if total == 0.0:
        return t
    target = total * (t - start) / (end - start)
    j = np.clip(np.searchsorted(cum, target, side="right") - 1, 0, grid.size - 2)
    lo, hi = grid[j].copy(), grid[j + 1].copy()
    base, piece = cum[j], cum[j + 1] - cum[j]
    frac = np.divide(target - base, piece, out=np.zeros_like(target), where=piece > 0)
    tau = lo + np.clip(frac, 0.0, 1.0) * (hi - lo)
    anchor = grid[j]  # S(tau) = cum[j] + ∫_anchor^tau |P'|
    limit = tol * total
    active = np.arange(t.size)
    for _ in range(_NEWTON_MAX_STEPS):
        x = tau[active]
        f = base[active] + _speed_integrals(curve, anchor[active], x) - target[active]
        ok = np.abs(f) <= 0.01 * limit  # margin below tol: rounding in S itself is ~1e-13 L
        active, x, f = active[~ok], x[~ok], f[~ok]
        if active.size == 0:
            break
        a, b = lo[active], hi[active]
        a = np.where(f < 0, x, a)
        b = np.where(f > 0, x, b)
        lo[active], hi[active] = a, b
        speed = np.linalg.norm(curve.velocity(x), axis=1)
        step = np.divide(f, speed, out=np.full_like(f, np.inf), where=speed > 0)
        newton = x - step
        inside = (newton > a) & (newton < b)
        tau[active] = np.where(inside, newton, 0.5 * (a + b))
    return tau
