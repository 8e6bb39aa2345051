"""Bezier curves of any order and dimension, after the course text (seed ``000_c19b9347d7fb9b50``).

A Bezier curve of order ``n`` has ``n + 1`` control points ``P_0 .. P_n`` (rows of a ``(n+1, d)`` array) and is

    P(t) = sum_i B_i^n(t) P_i,      B_i^n(t) = C(n, i) t^i (1 - t)^(n - i),      t in [0, 1].

It is a polynomial (C-infinity in t), passes through ``P_0`` (t = 0) and ``P_n`` (t = 1) and only near the inner
control points; it lies in their convex hull because the basis is non-negative and sums to 1.

All functions take ``t`` as a 1-D non-empty array of finite values in [0, 1] (a scalar is treated as shape (1,)) and
return ``(m, d)`` arrays. Bad input raises ``ValueError`` naming the problem (``TypeError`` for non-numeric input);
finite input never gives NaN / inf, at any order (a derivative too large for float64 raises ValueError).
"""

from __future__ import annotations

from functools import lru_cache
from math import comb, log

import numpy as np

from ._checks import SampleMessages, as_real_array, as_samples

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
    cp = as_real_array(control_points, "control points")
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


# Up to this order the basis is built from binomials and power products (bit for bit the earlier results; a term's
# power product is B_i / C(n, i) >= B_i 2^-n, a normal float64 for every B_i above 2^-890), above it in log space
# (any order: C(1030, 515) already overflows float64, and C(n, i) 1e10 does from n ~ 1000).
DIRECT_MAX_ORDER = 128
_CHUNK = 8192  # samples per block: the basis rows of a block stay in cache (one big array costs page faults)
# Samples x basis columns per block: two float64 scratch arrays of this many entries (8 MiB each), whatever n.
_BLOCK_ENTRIES = 1 << 20
# Stands in for log(0) in the log-space basis: i * _LOG_ZERO is 0 for i = 0 and makes exp underflow to 0 for i >= 1
# (no 0 * inf = NaN); finite down to n ~ 1e8.
_LOG_ZERO = -1e300
# The direct path folds binomials into the control points; above this it scales them by a power of two first.
_FOLD_MAX = 2.0**1000


def _binomials(n: int) -> np.ndarray:
    return np.array([comb(n, i) for i in range(n + 1)], dtype=np.float64)


@lru_cache(maxsize=8)
def _log_binomials(n: int) -> np.ndarray:
    """``ln C(n, i)``, i = 0..n (read-only, cached: curves evaluate their order again and again), each the log of the
    exact integer: ``C(n, i+1) = C(n, i) (n-i) / (i+1)`` in Python ints, half the row, mirrored (O(n^2) bit work,
    ~10 ms at n = 10,000)."""
    half = []
    c = 1
    for i in range(n // 2 + 1):  # a loop over the basis index, once per order (cached), not per sample
        half.append(log(c))
        c = c * (n - i) // (i + 1)
    out = np.array(half + half[: (n + 1) // 2][::-1])
    out.flags.writeable = False
    return out


def _block_size(n: int, m: int) -> int:
    """Samples per block: ``_CHUNK`` for low orders (as before), fewer as n grows, so ``block x (n+1)`` is bounded."""
    return max(1, min(_CHUNK, _BLOCK_ENTRIES // (n + 1), m))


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


def _log_basis(t: np.ndarray, log_binom: np.ndarray, out: np.ndarray, scratch: np.ndarray) -> None:
    """Fill ``out (n+1, k)`` with the Bernstein basis at ``t (k,)`` in log space (any order, no overflow):
    ``B_i = exp(ln C(n,i) + i ln t + (n-i) ln(1-t))``, ``ln(1-t)`` by log1p (exact 1-t). Each entry's relative error is
    about eps times the size of its exponent (<= ~n), so ~1e-13 at n = 1000; terms below 1e-308 underflow to 0."""
    n = out.shape[0] - 1
    with np.errstate(divide="ignore"):
        lt, ls = np.log(t), np.log1p(-t)
    lt[t == 0.0] = _LOG_ZERO
    ls[t == 1.0] = _LOG_ZERO
    i = np.arange(n + 1.0)[:, None]
    np.multiply(i, lt, out=out)
    np.multiply(n - i, ls, out=scratch)
    out += scratch
    out += log_binom[:, None]
    np.exp(out, out=out)


def _basis_blocks(n: int, t: np.ndarray):
    """Yield ``(start, stop, basis (n+1, k))`` over blocks of ``t``; the two buffers are reused (consume each block
    before asking for the next). Direct power products up to ``DIRECT_MAX_ORDER``, log space above."""
    m = t.shape[0]
    size = _block_size(n, m)
    buf, scratch = np.empty((n + 1, size)), np.empty((n + 1, size))
    log_binom = _log_binomials(n) if n > DIRECT_MAX_ORDER else None
    for start in range(0, m, size):  # a loop over blocks of samples, each vectorised
        stop = min(start + size, m)
        k = stop - start
        if log_binom is None:
            _power_products(t[start:stop], buf[:, :k], scratch[:, :k])
        else:
            _log_basis(t[start:stop], log_binom, buf[:, :k], scratch[:, :k])
        yield start, stop, buf[:, :k]


def _basis(n: int, t: np.ndarray) -> np.ndarray:
    """Unchecked Bernstein matrix ``(m, n+1)``: column i is C(n,i) t^i (1-t)^(n-i), built block by block."""
    out = np.empty((t.shape[0], n + 1))
    binom = _binomials(n)[:, None] if n <= DIRECT_MAX_ORDER else None
    for start, stop, block in _basis_blocks(n, t):
        if binom is not None:
            block *= binom
        out[start:stop] = block.T
    return out


def bernstein_basis(n: int, t) -> np.ndarray:
    """The Bernstein basis of order ``n``: ``(m, n+1)`` with ``B[k, i] = C(n, i) t_k^i (1 - t_k)^(n - i)``.

    Each row is non-negative and sums to 1 (partition of unity). Finite at any order (log space above
    ``DIRECT_MAX_ORDER``); built in blocks of samples, so the temporaries stay bounded (8 MiB) however large n.
    """
    n = _as_count(n, "order n", minimum=1)
    return _basis(n, _as_parameter(t))


def _bezier(cp: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Unchecked ``bezier``: Bernstein matrix times control points, block by block (see ``_basis_blocks``).

    Direct path: the binomials are folded into the control points; where that product could overflow the control
    points are first divided by a power of two 2^e (exact) and the result multiplied back, so results are bit for
    bit those of the unscaled sum wherever it did not overflow. Log path: the basis is <= 1, nothing to fold."""
    n = cp.shape[0] - 1
    out = np.empty((t.shape[0], cp.shape[1]))
    e = 0
    if n <= DIRECT_MAX_ORDER:
        binom = _binomials(n)
        big = float(np.abs(cp).max())
        if big > _FOLD_MAX / binom.max():
            e = int(np.frexp(big)[1])
            cp = np.ldexp(cp, -e)
        cp = binom[:, None] * cp
    for start, stop, block in _basis_blocks(n, t):
        np.matmul(block.T, cp, out=out[start:stop])
    return np.ldexp(out, e) if e else out


def bezier(control_points, t) -> np.ndarray:
    """Evaluate the Bezier curve with ``(n+1, d)`` control points at ``t (m,)`` → ``(m, d)``.

    Formula: ``P(t) = B(t) @ P`` with ``B`` the Bernstein matrix (see ``bernstein_basis``); exact up to rounding, the
    same polynomial as ``de_casteljau`` (which it matches to ~1e-15 for n <= 10) at O(m n d) cost. At any order and
    for any finite control points (to ~1e-14 of their scale at n = 1000; log-space basis above ``DIRECT_MAX_ORDER``).
    Passes through the first and last control points; C-infinity.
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
    with np.errstate(over="ignore", invalid="ignore"):  # reported below, as a ValueError
        for _ in range(order):
            n = q.shape[0] - 1
            if n == 0:
                return np.zeros((1, cp.shape[1]))
            q = n * np.diff(q, axis=0)
    if not np.all(np.isfinite(q)):
        raise ValueError(f"derivative of order {order} overflows float64 (control points or order too large)")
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
