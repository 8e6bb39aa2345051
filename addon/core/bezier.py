"""Bezier curves of any order and dimension, after the course text (seed ``000_c19b9347d7fb9b50``).

A Bezier curve of order ``n`` has ``n + 1`` control points ``P_0 .. P_n`` (rows of a ``(n+1, d)`` array) and is

    P(t) = sum_i B_i^n(t) P_i,      B_i^n(t) = C(n, i) t^i (1 - t)^(n - i),      t in [0, 1].

It is a polynomial (C-infinity in t), passes through ``P_0`` (t = 0) and ``P_n`` (t = 1) and only near the inner
control points; it lies in their convex hull because the basis is non-negative and sums to 1.

All functions take ``t`` as a 1-D non-empty array of finite values in [0, 1] (a scalar is treated as shape (1,)) and
return ``(m, d)`` arrays. Bad input raises ``ValueError`` naming the problem.
"""

from __future__ import annotations

from math import comb

import numpy as np

from ._checks import SampleMessages, as_samples

__all__ = [
    "bernstein_basis",
    "bezier",
    "bezier_derivative",
    "de_casteljau",
    "elevate",
    "hodograph",
    "split",
]


# ---------------------------------------------------------------------------------------------------------------------
# validation


_T_MESSAGES = SampleMessages(
    shape="{name} must be a scalar or a 1-D array, got shape {shape}",
    empty="{name} is empty: need at least one parameter value",
    nonfinite="{name} contains NaN or inf",
    outside_unit="{name} outside [0, 1]: got values in [{lo:g}, {hi:g}]",
)


def _as_parameter(t) -> np.ndarray:
    """``t`` as a float64 ``(m,)`` array, checked: non-empty, finite, within [0, 1]."""
    return as_samples(t, _T_MESSAGES)


def _as_control_points(control_points, *, min_rows: int = 2) -> np.ndarray:
    """Control points as a float64 ``(n+1, d)`` array, checked: 2-D, at least ``min_rows`` rows, finite."""
    cp = np.asarray(control_points, dtype=np.float64)
    if cp.ndim != 2:
        raise ValueError(f"control points must be a 2-D (n+1, d) array, got shape {cp.shape}")
    if cp.shape[0] < min_rows:
        raise ValueError(f"control points need at least {min_rows} rows (order >= {min_rows - 1}), got {cp.shape[0]}")
    if cp.shape[1] == 0:
        raise ValueError("control points have dimension 0")
    if not np.all(np.isfinite(cp)):
        raise ValueError("control points contain NaN or inf")
    return cp


def _as_count(value, name: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


# ---------------------------------------------------------------------------------------------------------------------
# evaluation


def _binomials(n: int) -> np.ndarray:
    return np.array([comb(n, i) for i in range(n + 1)], dtype=np.float64)


def _power_products(t: np.ndarray, tp: np.ndarray, sp: np.ndarray) -> None:
    """Fill ``tp (n+1, k)`` with ``t^i (1-t)^(n-i)`` (row i, no binomial) for ``t (k,)``; ``sp`` is same-shape scratch.

    Powers are built by repeated multiplication (n cheap passes, no ``pow``); both factors are non-negative, so the
    products carry only rounding error (no cancellation), unlike the monomial basis. Rows are contiguous, so each
    pass streams memory.
    """
    n = tp.shape[0] - 1
    tp[0] = 1.0  # row i: t^i
    sp[0] = 1.0  # row j: (1-t)^j
    if n == 0:
        return
    tp[1] = t
    np.subtract(1.0, t, out=sp[1])
    for i in range(2, n + 1):
        np.multiply(tp[i - 1], tp[1], out=tp[i])
        np.multiply(sp[i - 1], sp[1], out=sp[i])
    tp *= sp[::-1]  # t^i (1-t)^(n-i)


def _basis(n: int, t: np.ndarray) -> np.ndarray:
    """Unchecked Bernstein matrix ``(m, n+1)``: column i is C(n,i) t^i (1-t)^(n-i) (see ``_power_products``)."""
    tp = np.empty((n + 1, t.shape[0]))
    _power_products(t, tp, np.empty_like(tp))
    tp *= _binomials(n)[:, None]
    return tp.T


def bernstein_basis(n: int, t) -> np.ndarray:
    """The Bernstein basis of order ``n``: ``(m, n+1)`` with ``B[k, i] = C(n, i) t_k^i (1 - t_k)^(n - i)``.

    Each row is non-negative and sums to 1 (partition of unity).
    """
    n = _as_count(n, "order n", minimum=1)
    return np.ascontiguousarray(_basis(n, _as_parameter(t)))


_CHUNK = 8192  # samples per block: the basis rows of a block stay in cache (one big array costs page faults)


def _bezier(cp: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Unchecked ``bezier``: Bernstein matrix times control points, block by block (a loop over blocks of samples;
    the blocks' power products share two scratch buffers, the binomials are folded into the control points)."""
    n = cp.shape[0] - 1
    m = t.shape[0]
    out = np.empty((m, cp.shape[1]))
    weighted = _binomials(n)[:, None] * cp
    size = min(_CHUNK, m)
    tp = np.empty((n + 1, size))
    sp = np.empty((n + 1, size))
    for start in range(0, m, size):
        stop = min(start + size, m)
        k = stop - start
        tk = tp[:, :k]
        _power_products(t[start:stop], tk, sp[:, :k])
        np.matmul(tk.T, weighted, out=out[start:stop])
    return out


def bezier(control_points, t) -> np.ndarray:
    """Evaluate the Bezier curve with ``(n+1, d)`` control points at ``t (m,)`` → ``(m, d)``.

    Formula: ``P(t) = B(t) @ P`` with ``B`` the Bernstein matrix (see ``bernstein_basis``); exact up to rounding, the
    same polynomial as ``de_casteljau`` (which it matches to ~1e-15 for n <= 10) at O(m n d) cost. Passes through the
    first and last control points; C-infinity.
    """
    return _bezier(_as_control_points(control_points), _as_parameter(t))


def de_casteljau(control_points, t, *, return_levels: bool = False):
    """The seed's recursive definition, literally: ``P_{0..n}(t) = (1-t) P_{0..n-1}(t) + t P_{1..n}(t)``.

    Level 0 is the control points; level k (k = 1..n) holds the ``n+1-k`` points of the k-th construction step, each
    the linear interpolation of two neighbours of level k-1; level n is the curve point. Vectorised over ``t``.

    Returns ``(m, d)`` points, or ``(points, levels)`` when ``return_levels`` is true, where ``levels`` is a list of
    n+1 arrays, level k of shape ``(m, n+1-k, d)``.
    """
    cp = _as_control_points(control_points)
    t = _as_parameter(t)
    tt = t[:, None, None]
    level = np.broadcast_to(cp, (t.shape[0], *cp.shape))
    levels = [level]
    while level.shape[1] > 1:
        level = (1.0 - tt) * level[:, :-1] + tt * level[:, 1:]
        if return_levels:
            levels.append(level)
    points = level[:, 0]
    if return_levels:
        levels[0] = np.array(levels[0])  # a real array, not a read-only broadcast view
        return points, levels
    return points


def hodograph(control_points, *, order: int = 1) -> np.ndarray:
    """Control points of the ``order``-th derivative curve (with respect to t).

    Formula (applied ``order`` times): ``Q_i = n (P_{i+1} - P_i)``, i = 0..n-1, an order n-1 Bezier; so
    ``P'(0) = n (P_1 - P_0)``. Past order n the derivative is identically zero: a single zero row is returned.
    ``order=0`` returns a copy of the control points.
    """
    cp = _as_control_points(control_points)
    order = _as_count(order, "derivative order", minimum=0)
    q = cp.copy()
    for _ in range(order):
        n = q.shape[0] - 1
        if n == 0:
            return np.zeros((1, cp.shape[1]))
        q = n * np.diff(q, axis=0)
    return q


def bezier_derivative(control_points, t, *, order: int = 1) -> np.ndarray:
    """The ``order``-th derivative ``d^k P / dt^k`` at ``t (m,)`` → ``(m, d)``: the hodograph evaluated at ``t``."""
    t = _as_parameter(t)
    q = hodograph(control_points, order=order)
    if q.shape[0] == 1:  # constant (or zero) derivative
        return np.repeat(q, t.shape[0], axis=0)
    return _bezier(q, t)


def split(control_points, t) -> tuple[np.ndarray, np.ndarray]:
    """Split the curve at parameter ``t`` (a scalar in [0, 1]) into two Bezier curves of the same order.

    From the de Casteljau levels: ``left_k`` = first point of level k, ``right_k`` = last point of level n-k. The
    left curve on [0, 1] traces P on [0, t], the right one traces P on [t, 1]; both pass through P(t).
    """
    t_arr = _as_parameter(t)
    if t_arr.shape != (1,):
        raise ValueError(f"split needs a single parameter value, got {t_arr.shape[0]}")
    _, levels = de_casteljau(control_points, t_arr, return_levels=True)
    n = len(levels) - 1
    left = np.array([levels[k][0, 0] for k in range(n + 1)])
    right = np.array([levels[n - k][0, -1] for k in range(n + 1)])
    return left, right


def elevate(control_points, *, times: int = 1) -> np.ndarray:
    """Degree elevation, ``times`` times: the same curve with one more control point per step.

    Formula: ``Q_i = (i / (n+1)) P_{i-1} + (1 - i / (n+1)) P_i``, i = 0..n+1 (P_{-1}, P_{n+1} unused).
    """
    q = _as_control_points(control_points)
    times = _as_count(times, "elevation times", minimum=0)
    for _ in range(times):
        n = q.shape[0] - 1
        a = (np.arange(1, n + 1) / (n + 1))[:, None]
        inner = a * q[:-1] + (1.0 - a) * q[1:]
        q = np.concatenate([q[:1], inner, q[-1:]])
    return q
