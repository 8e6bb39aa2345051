"""Rotations: quaternion algebra, Euler angles, slerp and key-series interpolation (numpy only).

Conventions (docs/architecture.md):

- Quaternions are float64 arrays ``(..., 4)`` in **w, x, y, z** order (Blender's ``rotation_quaternion``); every
  function is vectorised over the leading axes. ``q`` and ``-q`` are the same rotation.
- Products follow the course table (Hamilton): ``i j = k``, ``j k = i``, ``k i = j``, ``i^2 = j^2 = k^2 = -1``.
- A unit quaternion ``(cos θ/2, sin θ/2 n)`` rotates vectors by ``θ`` about ``n`` (right hand): ``v' = q v q^-1``.
- Euler angles are radians, always given as ``[x, y, z]``; the mode names the order in which the axes are applied
  about **fixed** (extrinsic) axes, Blender's convention: mode ``XYZ`` is ``R = Rz(z) @ Ry(y) @ Rx(x)``.
- Bad input raises ``ValueError`` naming the argument and the problem (``TypeError`` for non-numeric input); finite
  input never gives NaN / inf: quaternions and axes are scaled by a power of two near their largest component before
  any norm is taken (exact, so results are unchanged where nothing overflowed), so components anywhere in float64's
  range normalise, and a result that cannot be represented raises. Options are keyword-only.
"""

from __future__ import annotations

import numpy as np

from ._checks import SampleMessages, as_real_array, as_samples

__all__ = [
    "EULER_ORDERS",
    "ROTATION_MODES",
    "RotationCurve",
    "angle_between",
    "angular_velocity",
    "conjugate",
    "dot",
    "euler_keys_lerp",
    "euler_to_matrix",
    "exp",
    "from_axis_angle",
    "from_euler",
    "from_matrix",
    "from_zxz",
    "gimbal_proximity",
    "interpolate_keys",
    "inverse",
    "log",
    "make_sign_continuous",
    "matrix_to_euler",
    "multiply",
    "multiply_rows",
    "norm",
    "normalize",
    "normalize_as_blender",
    "power",
    "rotate_vectors",
    "slerp",
    "slerp_keys",
    "slerp_rows",
    "squad_keys",
    "to_axis_angle",
    "to_euler",
    "to_matrix",
    "to_zxz",
]

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
ROTATION_MODES = ("slerp", "squad", "euler", "euler_shortest")

# Below this 4-D angle φ slerp switches to normalised lerp (the seed's L'Hôpital limit). The sin form itself is accurate
# down to φ = 0 exclusive (we compute φ with atan2, not arccos), so only φ -> 0 needs care; nlerp's 4-D angle error is
# max_t |atan2(t sin φ, 1 - t + t cos φ) - tφ| ≈ 0.016 φ^3, i.e. ~2e-20 here, far below the 1e-12 promise.
SLERP_NLERP_ANGLE = 1e-6
# A quaternion pair magnitude (e.g. |sin(θ2/2)| of a normalised quaternion) below this counts as gimbal lock in
# to_euler / to_zxz; the last-applied angle is then set to 0 (as Blender does). Rotation error of that choice < 1e-12.
GIMBAL_LOCK_EPS = 1e-13
# Open key series accept sample times this far outside [times[0], times[-1]] (then clamp), like core.splines.
TIME_TOL = 1e-9
# closed=True: quats[-1] must equal quats[0] as a rotation to within this angle (radians).
SEAM_TOL = 1e-9

_AXIS = {"X": 0, "Y": 1, "Z": 2}
# Norms in this range are computed directly (no scaling); outside it the rows are scaled by a power of two first.
_SAFE_NORM_MIN, _SAFE_NORM_MAX = 2.0**-500, 2.0**500
# from_matrix refuses entries of 2^996 (6.7e299) and more: below, Shepperd's sums of four entries cannot overflow.
_MATRIX_MAX_EXPONENT = 996


# ----------------------------------------------------------------------------------------------------------------------
# validation helpers


def _as_float(a, name: str) -> np.ndarray:
    arr = as_real_array(a, name)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def _as_quat(q, name: str = "q") -> np.ndarray:
    arr = _as_float(q, name)
    if arr.ndim == 0 or arr.shape[-1] != 4:
        raise ValueError(f"{name}: expected shape (..., 4) quaternions (w, x, y, z), got shape {arr.shape}")
    return arr


def _as_vec3(v, name: str) -> np.ndarray:
    arr = _as_float(v, name)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name}: expected shape (..., 3), got shape {arr.shape}")
    return arr


def _check_order(order: str) -> tuple[int, int, int]:
    if not isinstance(order, str) or order.upper() != order or order not in EULER_ORDERS:
        raise ValueError(f"order: unknown Euler mode {order!r}; valid modes are {', '.join(EULER_ORDERS)}")
    return _AXIS[order[0]], _AXIS[order[1]], _AXIS[order[2]]


def _pow2_scaled(a: np.ndarray, message: str) -> tuple[np.ndarray, np.ndarray]:
    """``(a / 2^e, e)`` per row (last axis) with ``2^e`` the power of two just above the row's largest |component|,
    so the scaled components are below 1 and the largest is at least 1/2: norms of it neither overflow nor underflow.
    Exact (a power of two), so ``norm(scaled) * 2^e`` is the norm ``a`` would have without overflow, bit for bit. An
    all-zero row raises ValueError(message). ``e`` has shape ``a.shape[:-1] + (1,)``."""
    big = np.max(np.abs(a), axis=-1, keepdims=True)
    if np.any(big == 0.0):
        raise ValueError(message)
    e = np.frexp(big)[1]
    return np.ldexp(a, -e), e


def _pow2_exponent(a: np.ndarray, axis=-1) -> np.ndarray:
    """``e`` (keepdims) with ``max |a| < 2^e <= 2 max |a|`` over ``axis``; 0 for all-zero rows."""
    return np.frexp(np.max(np.abs(a), axis=axis, keepdims=True))[1]


def _norm(a: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis computed on the power-of-two-scaled rows: inf only where it exceeds float64;
    bit for bit ``np.linalg.norm`` wherever that neither overflows nor underflows."""
    e = _pow2_exponent(a)
    return np.ldexp(np.linalg.norm(np.ldexp(a, -e), axis=-1, keepdims=True), e)[..., 0]


def _direction(a: np.ndarray) -> np.ndarray:
    """Rows of ``a`` over their norm, computed on the power-of-two-scaled rows (exact for subnormal components too,
    bit for bit ``a / |a|`` otherwise); zero rows stay zero."""
    scaled = np.ldexp(a, -_pow2_exponent(a))
    n = np.linalg.norm(scaled, axis=-1, keepdims=True)
    return scaled / np.where(n > 0.0, n, 1.0)


def _zero_message(name: str) -> str:
    return f"{name}: zero quaternion (norm 0) has no direction / inverse"


def _unit(a: np.ndarray, message: str) -> np.ndarray:
    """Rows (last axis) of ``a`` scaled to unit length, for any finite components (see ``_pow2_scaled``).

    Fast path: when every norm lies in [2^-500, 2^500] the squares neither overflow nor lose anything that matters
    to underflow, and ``a / |a|`` is what the scaled rows give, bit for bit; otherwise all rows are scaled first."""
    with np.errstate(over="ignore", under="ignore"):
        n = np.linalg.norm(a, axis=-1, keepdims=True)
    if n.size and n.min() >= _SAFE_NORM_MIN and n.max() <= _SAFE_NORM_MAX:
        return a / n
    scaled, _ = _pow2_scaled(a, message)
    return scaled / np.linalg.norm(scaled, axis=-1, keepdims=True)


def _finite(message: str, fn, *args) -> np.ndarray:
    """``fn(*args)``, or ValueError(message) where it overflowed (finite input whose result float64 cannot hold);
    numpy's overflow warnings are silenced, the ValueError reports them."""
    with np.errstate(over="ignore", invalid="ignore"):
        result = fn(*args)
    if not np.all(np.isfinite(result)):
        raise ValueError(message)
    return result


def _wrap_pi(a):
    """Wrap angles into (-π, π]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


# ----------------------------------------------------------------------------------------------------------------------
# algebra


def multiply(a, b) -> np.ndarray:
    """Hamilton product ``a b`` (wxyz), broadcasting over leading axes; the seed's table.

    ``(s1 s2 - x1 x2 - y1 y2 - z1 z2,  s1 x2 + x1 s2 + y1 z2 - z1 y2,
       s1 y2 - x1 z2 + y1 s2 + z1 x2,  s1 z2 + x1 y2 - y1 x2 + z1 s2)``.
    """
    a = _as_quat(a, "a")
    b = _as_quat(b, "b")
    return _finite("a, b: the product overflows float64 (components too large)", _mul, a, b)


def multiply_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`multiply` (the same bits) of float arrays ``(m, 4)`` the caller made and holds finite and unit (the
    timeline's mix of each layer), without the input and overflow checks that cost more than the product there."""
    return _mul(a, b)


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    s1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    s2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack(
        (
            s1 * s2 - x1 * x2 - y1 * y2 - z1 * z2,
            s1 * x2 + x1 * s2 + y1 * z2 - z1 * y2,
            s1 * y2 - x1 * z2 + y1 * s2 + z1 * x2,
            s1 * z2 + x1 * y2 - y1 * x2 + z1 * s2,
        ),
        axis=-1,
    )


def _conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def conjugate(q) -> np.ndarray:
    """``q* = (s, -x, -y, -z)``."""
    return _conj(_as_quat(q))


def norm(q) -> np.ndarray:
    """``|q| = sqrt(s^2 + x^2 + y^2 + z^2)``, shape ``q.shape[:-1]`` (0 for a zero quaternion); computed on the
    power-of-two-scaled q, so it overflows only where |q| itself exceeds float64 (then ValueError)."""
    return _finite("q: the norm exceeds float64 (components too large)", _norm, _as_quat(q))


def normalize(q) -> np.ndarray:
    """``q / |q|`` for any finite components (scaled by a power of two first); a zero quaternion raises ValueError."""
    return _unit(_as_quat(q), _zero_message("q"))


#: What Blender's ``normalize_qt`` makes of a zero quaternion (a replace halfway between q and -q mixes to one).
BLENDER_ZERO_QUATERNION = np.array([0.0, 1.0, 0.0, 0.0])


def normalize_as_blender(q: np.ndarray) -> np.ndarray:
    """Rows ``(m, 4)`` of finite quaternions made unit as Blender's ``normalize_qt`` does: a zero row becomes
    :data:`BLENDER_ZERO_QUATERNION` instead of an error (what an object with such a quaternion shows)."""
    length = np.sqrt(np.einsum("ij,ij->i", q, q))
    zero = length == 0.0
    out = q / np.where(zero, 1.0, length)[:, None]
    if zero.any():
        out[zero] = BLENDER_ZERO_QUATERNION
    return out


def inverse(q) -> np.ndarray:
    """``q^-1 = q* / |q|^2`` (also for non-unit q); a zero quaternion raises ValueError, and so does a q so small that
    its inverse overflows. With ``q = 2^e s`` (``_pow2_scaled``): ``q^-1 = 2^-e s* / |s|^2``."""
    scaled, e = _pow2_scaled(_as_quat(q), _zero_message("q"))
    n = np.linalg.norm(scaled, axis=-1, keepdims=True)
    # two divisions: |s|^2 could underflow where |s| does not
    return _finite("q: too small to invert in float64 (|q|^-1 overflows)", np.ldexp, _conj(scaled) / n / n, -e)


def dot(a, b) -> np.ndarray:
    """4-D dot product ``s0 s1 + x0 x1 + y0 y1 + z0 z1``, shape of the broadcast leading axes."""
    a, b = _as_quat(a, "a"), _as_quat(b, "b")
    return _finite("a, b: the dot product overflows float64 (components too large)", lambda: np.sum(a * b, axis=-1))


def exp(q) -> np.ndarray:
    """Quaternion exponential ``e^(s, v) = e^s (cos|v|, sin|v| v/|v|)``; ValueError where ``e^s`` overflows."""
    return _finite("q: exp overflows float64 (real part above ~709)", _exp, _as_quat(q))


def _exp(q: np.ndarray) -> np.ndarray:
    v = q[..., 1:]
    r = _norm(v)
    ex = np.exp(q[..., 0])
    sinc = np.sinc(r / np.pi)  # sin(r)/r, exact 1 at r = 0
    return np.concatenate(((ex * np.cos(r))[..., None], (ex * sinc)[..., None] * v), axis=-1)


def log(q) -> np.ndarray:
    """Quaternion logarithm ``ln q = (ln|q|, n α)`` with ``q = |q| (cos α, n sin α)``, ``α = atan2(|v|, s) ∈ [0, π]``.

    For a negative real ``q = (s < 0, 0, 0, 0)`` the axis is undefined; we return ``(ln|q|, π, 0, 0)``. Zero raises.
    """
    return _log(*_log_args(_as_quat(q), "q"))


_LN2 = float(np.log(2.0))
_TINY = float(np.finfo(np.float64).tiny)  # the smallest normal float64


def _log_args(q: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``(q / 2^e, ln|q|)`` for ``_log`` (the vector part is scale-invariant, so the scaled q serves): ``ln|q|`` is
    ``log(|s| 2^e)`` where that norm is a normal float64 (bit for bit the unscaled value), else ``log|s| + e ln 2``."""
    scaled, e = _pow2_scaled(q, _zero_message(name))
    ns = np.linalg.norm(scaled, axis=-1)
    e = e[..., 0]
    n = np.ldexp(ns, e)
    normal = (n >= _TINY) & (n < np.inf)
    return scaled, np.where(normal, np.log(np.where(normal, n, 1.0)), np.log(ns) + e * _LN2)


def _log(q: np.ndarray, log_n) -> np.ndarray:
    """``ln q`` given ``log_n = ln|q|`` (0 for unit q); q's components must be of moderate size (unit or scaled)."""
    s = q[..., 0]
    v = q[..., 1:]
    r = _norm(v)  # scaled: v may be tiny next to s (its squares would underflow)
    alpha = np.arctan2(r, s)
    # α/|v|, with its r -> 0 limit 1/s for s > 0 (the 0/0 case); the s < 0, r = 0 branch is handled below.
    safe_r = np.where(r > 0.0, r, 1.0)
    log_n = np.broadcast_to(log_n, s.shape)
    with np.errstate(over="ignore", invalid="ignore"):  # α/|v| for a subnormal |v|: those rows are redone below
        scale = np.where(r > 0.0, alpha / safe_r, 1.0 / np.where(s > 0.0, s, 1.0))
        out = np.concatenate((log_n[..., None], scale[..., None] * v), axis=-1)
    subnormal = (r > 0.0) & (r < _TINY)  # α times the direction of v instead (v scaled first: no overflow)
    if np.any(subnormal):
        out[subnormal, 1:] = alpha[subnormal, None] * _direction(v[subnormal])
    neg_real = (r == 0.0) & (s < 0.0)
    if np.any(neg_real):
        out[neg_real, 1] = np.pi
    return out


def power(q, t) -> np.ndarray:
    """``q^t = |q|^t e^(n α t) = exp(t ln q)`` (the seed's power form); ``t`` broadcasts against ``q.shape[:-1]``."""
    q = _as_quat(q)
    t = _as_float(t, "t")
    lq = _log(*_log_args(q, "q"))
    return _finite("q, t: q^t overflows float64 (|q|^t too large)", lambda: _exp(t[..., None] * lq))


def from_axis_angle(axis, angle) -> np.ndarray:
    """``(cos θ/2, sin θ/2 n̂)`` for axis ``(..., 3)`` (normalised here; zero raises) and angle ``(...)`` radians."""
    axis = _as_vec3(axis, "axis")
    angle = _as_float(angle, "angle")
    unit = _unit(axis, "axis: zero-length rotation axis")
    half = 0.5 * angle
    shape = np.broadcast_shapes(unit.shape[:-1], half.shape)
    w = np.broadcast_to(np.cos(half), shape)
    xyz = np.broadcast_to(np.sin(half)[..., None] * unit, (*shape, 3))
    return np.concatenate((w[..., None], xyz), axis=-1)


def to_axis_angle(q) -> tuple[np.ndarray, np.ndarray]:
    """``(axis (..., 3) unit, angle (...) in [0, π])`` with ``angle = 2 atan2(|v|, |s|)``, ``axis = sign(s) v / |v|``.

    The identity has no axis; we return (0, 1, 0), Blender's default axis-angle axis.
    """
    q, _ = _pow2_scaled(_as_quat(q), _zero_message("q"))  # the axis and angle are scale-invariant
    sgn = np.where(q[..., 0] < 0.0, -1.0, 1.0)
    v = sgn[..., None] * q[..., 1:]
    r = _norm(v)  # scaled: v may be tiny next to s (its squares would underflow)
    angle = 2.0 * np.arctan2(r, np.abs(q[..., 0]))
    axis = np.where(r[..., None] > 0.0, _direction(v), np.array([0.0, 1.0, 0.0]))
    return axis, angle


def to_matrix(q) -> np.ndarray:
    """Rotation matrix ``(..., 3, 3)`` of the (normalised) quaternion, the seed's matrix::

    [[1 - 2y² - 2z², 2xy - 2sz,     2xz + 2sy    ],
     [2xy + 2sz,     1 - 2x² - 2z², 2yz - 2sx    ],
     [2xz - 2sy,     2sx + 2yz,     1 - 2x² - 2y²]]
    """
    q = normalize(q)
    s, x, y, z = np.moveaxis(q, -1, 0)
    m = np.empty((*q.shape[:-1], 3, 3))
    m[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    m[..., 0, 1] = 2.0 * (x * y - s * z)
    m[..., 0, 2] = 2.0 * (x * z + s * y)
    m[..., 1, 0] = 2.0 * (x * y + s * z)
    m[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    m[..., 1, 2] = 2.0 * (y * z - s * x)
    m[..., 2, 0] = 2.0 * (x * z - s * y)
    m[..., 2, 1] = 2.0 * (s * x + y * z)
    m[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return m


def from_matrix(m) -> np.ndarray:
    """Unit quaternion (w >= 0) of rotation matrices ``(..., 3, 3)`` by Shepperd's largest-diagonal method.

    Of ``4w² = 1 + tr``, ``4x² = 1 + m00 - m11 - m22``, ``4y² = 1 - m00 + m11 - m22``, ``4z² = 1 - m00 - m11 + m22``
    the largest is used for the division (it is >= 1, so no cancellation), the other components come from the
    off-diagonal sums/differences. Matrices with det <= 0 (reflections, singular) raise ValueError.
    """
    m = _as_float(m, "m")
    if m.ndim < 2 or m.shape[-2:] != (3, 3):
        raise ValueError(f"m: expected shape (..., 3, 3) rotation matrices, got shape {m.shape}")
    e = _pow2_exponent(m, axis=(-2, -1))
    if np.any(e > _MATRIX_MAX_EXPONENT):
        raise ValueError("m: entries of magnitude 6.7e299 (2^996) or more (a rotation matrix has entries in [-1, 1])")
    if np.any(np.linalg.det(np.ldexp(m, -e)) <= 0.0):  # the sign of det, without overflow (det(2^-e m) = 2^-3e det m)
        raise ValueError("m: not a rotation matrix (determinant <= 0)")
    q = _unit(_shepperd(m), "m: not a rotation matrix")
    return np.where(q[..., :1] < 0.0, -q, q)


def _shepperd(m: np.ndarray) -> np.ndarray:
    """The un-normalised quaternion of ``from_matrix``: the candidate row of the largest of the four squares."""
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    # Rows: candidates scaled by 4 * (chosen component); each row is a valid quaternion times a positive factor.
    d21, d02, d10 = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    s01, s02, s12 = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    cands = np.stack(
        (
            np.stack((1.0 + m00 + m11 + m22, d21, d02, d10), axis=-1),
            np.stack((d21, 1.0 + m00 - m11 - m22, s01, s02), axis=-1),
            np.stack((d02, s01, 1.0 - m00 + m11 - m22, s12), axis=-1),
            np.stack((d10, s02, s12, 1.0 - m00 - m11 + m22), axis=-1),
        ),
        axis=-2,
    )
    diag = np.stack((m00 + m11 + m22, m00, m11, m22), axis=-1)  # argmax of the four squares
    diag[..., 1:] = 2.0 * diag[..., 1:] - diag[..., :1]
    pick = np.argmax(diag, axis=-1)
    return np.take_along_axis(cands, pick[..., None, None], axis=-2)[..., 0, :]


def rotate_vectors(q, v) -> np.ndarray:
    """``q v q^-1`` for vectors ``(..., 3)`` (q normalised; broadcasts), as ``v + 2s (u×v) + 2 u×(u×v)``, u = (x,y,z).

    Equals ``to_matrix(q) @ v``.
    """
    q = normalize(q)
    v = _as_vec3(v, "v")
    u = q[..., 1:]
    uv = np.cross(u, v)
    return _finite(
        "v: components too large, the rotated vectors overflow float64",
        lambda: v + 2.0 * (q[..., :1] * uv + np.cross(u, uv)),
    )


def angle_between(q0, q1) -> np.ndarray:
    """Rotation angle in [0, π] of ``q0^-1 q1``: ``2 atan2(|v_r|, |s_r|)`` (q and -q are the same rotation).

    atan2 rather than ``2 arccos|q0·q1|``: arccos loses half the digits near 0.
    """
    q0 = normalize(q0)
    q1 = normalize(q1)
    r = _mul(_conj(q0), q1)
    return 2.0 * np.arctan2(np.linalg.norm(r[..., 1:], axis=-1), np.abs(r[..., 0]))


# ----------------------------------------------------------------------------------------------------------------------
# Euler angles


def _axis_quat(axis: int, angle: np.ndarray) -> np.ndarray:
    q = np.zeros((*angle.shape, 4))
    q[..., 0] = np.cos(0.5 * angle)
    q[..., 1 + axis] = np.sin(0.5 * angle)
    return q


def from_euler(angles, order: str = "XYZ") -> np.ndarray:
    """Quaternion of Euler angles ``[x, y, z]`` (radians, ``(..., 3)``), Blender's convention.

    Mode ``ABC`` applies A first, then B, then C about fixed axes: ``q = q_C(c) q_B(b) q_A(a)`` (``R = R_C R_B R_A``).
    """
    i, j, k = _check_order(order)
    angles = _as_vec3(angles, "angles")
    return _mul(_axis_quat(k, angles[..., k]), _mul(_axis_quat(j, angles[..., j]), _axis_quat(i, angles[..., i])))


def _axis_matrix(axis: int, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    p, r = (axis + 1) % 3, (axis + 2) % 3
    m = np.zeros((*angle.shape, 3, 3))
    m[..., axis, axis] = 1.0
    m[..., p, p] = c
    m[..., r, r] = c
    m[..., r, p] = s
    m[..., p, r] = -s
    return m


def euler_to_matrix(angles, order: str = "XYZ") -> np.ndarray:
    """``(..., 3, 3)`` rotation matrix ``R_C(c) @ R_B(b) @ R_A(a)`` for mode ``ABC`` (angles ``[x, y, z]``, radians).

    Built from the elementary matrices (an independent route from :func:`from_euler`).
    """
    i, j, k = _check_order(order)
    angles = _as_vec3(angles, "angles")
    return _axis_matrix(k, angles[..., k]) @ _axis_matrix(j, angles[..., j]) @ _axis_matrix(i, angles[..., i])


def _proper_angles(q: np.ndarray, p: int, r: int, zero_first: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Intrinsic proper Euler angles of unit q for the sequence p-r-p (q = q_p(θ1) q_r(θ2) q_p(θ3)).

    With s the third axis and ε the sign of the permutation (p, r, s) (Bernardes & Viollet 2022):
    ``q = (cos(θ2/2) cos Σ, cos(θ2/2) sin Σ e_p, sin(θ2/2) cos Δ e_r, ε sin(θ2/2) sin Δ e_s)``, Σ = (θ1+θ3)/2,
    Δ = (θ1-θ3)/2. So θ2 = 2 atan2(|(q_r, ε q_s)|, |(q_w, q_p)|) ∈ [0, π], Σ = atan2(q_p, q_w), Δ = atan2(ε q_s, q_r).
    At gimbal lock (one pair ~ 0) only Σ or Δ is defined; we then zero θ1 (``zero_first``) or θ3.
    """
    s = 3 - p - r
    eps = (p - r) * (r - s) * (s - p) / 2.0
    a, b = q[..., 0], q[..., 1 + p]
    c, d = q[..., 1 + r], eps * q[..., 1 + s]
    m_ab, m_cd = np.hypot(a, b), np.hypot(c, d)
    theta2 = 2.0 * np.arctan2(m_cd, m_ab)
    hs, hd = np.arctan2(b, a), np.arctan2(d, c)
    theta1, theta3 = hs + hd, hs - hd
    lock0, lock_pi = m_cd < GIMBAL_LOCK_EPS, m_ab < GIMBAL_LOCK_EPS  # θ2 ≈ 0: only Σ; θ2 ≈ π: only Δ
    if zero_first:
        theta3 = np.where(lock0, 2.0 * hs, np.where(lock_pi, -2.0 * hd, theta3))
        theta1 = np.where(lock0 | lock_pi, 0.0, theta1)
    else:
        theta1 = np.where(lock0, 2.0 * hs, np.where(lock_pi, 2.0 * hd, theta1))
        theta3 = np.where(lock0 | lock_pi, 0.0, theta3)
    return _wrap_pi(theta1), theta2, _wrap_pi(theta3)


def to_euler(q, order: str = "XYZ") -> np.ndarray:
    """Euler angles ``[x, y, z]`` (radians, ``(..., 3)``) of quaternions, Blender's convention (see :func:`from_euler`).

    Principal branch: the middle (second-applied) angle in [-π/2, π/2], the others in (-π, π]. Mode ``ABC`` about
    fixed axes equals the intrinsic sequence C-B'-A''; a Tait-Bryan sequence p-r-s is turned into the proper sequence
    p-r-p by ``q' = q q_r(π/2)`` (which maps θ2 -> θ2 + π/2 and θ3 -> -ε θ3) and solved in closed form. At gimbal
    lock the last-applied angle is set to 0, as Blender does. (Blender's own ``to_euler`` may instead return the
    other branch when its sum of |angles| is smaller; the rotation is the same.)
    """
    i, j, k = _check_order(order)
    q = normalize(q)
    p, r, s = k, j, i  # intrinsic sequence
    eps = (p - r) * (r - s) * (s - p) / 2.0
    qr = np.zeros(4)
    qr[0] = qr[1 + r] = np.sqrt(0.5)
    theta1, theta2, theta3 = _proper_angles(_mul(q, qr), p, r, zero_first=True)
    out = np.empty((*q.shape[:-1], 3))
    out[..., k] = theta1
    out[..., j] = theta2 - 0.5 * np.pi
    out[..., i] = _wrap_pi(-eps * theta3)
    return out


def matrix_to_euler(m, order: str = "XYZ") -> np.ndarray:
    """Euler angles ``[x, y, z]`` of rotation matrices ``(..., 3, 3)``: ``to_euler(from_matrix(m), order)``."""
    _check_order(order)
    return to_euler(from_matrix(m), order)


def from_zxz(alpha, beta, gamma) -> np.ndarray:
    """The seed's proper Euler angles: α about z, β about the moving N axis, γ about the moving Z axis.

    Intrinsic z-x'-z'': ``q = q_z(α) q_x(β) q_z(γ)`` (scipy ``Rotation.from_euler("ZXZ", [α, β, γ])``).
    """
    alpha, beta, gamma = np.broadcast_arrays(
        _as_float(alpha, "alpha"), _as_float(beta, "beta"), _as_float(gamma, "gamma")
    )
    return _mul(_axis_quat(2, alpha), _mul(_axis_quat(0, beta), _axis_quat(2, gamma)))


def to_zxz(q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(α, β, γ)`` with ``from_zxz(α, β, γ) == ±q``: β ∈ [0, π], α, γ ∈ (-π, π]; at β ∈ {0, π} γ is set to 0."""
    theta1, theta2, theta3 = _proper_angles(normalize(q), 2, 0, zero_first=False)
    return theta1, theta2, theta3


# ----------------------------------------------------------------------------------------------------------------------
# slerp


def _unit_pair(q0, q1) -> tuple[np.ndarray, np.ndarray, float]:
    q0 = _as_quat(q0, "q0")
    q1 = _as_quat(q1, "q1")
    if q0.shape != (4,) or q1.shape != (4,):
        raise ValueError(f"q0, q1: expected two quaternions of shape (4,), got {q0.shape} and {q1.shape}")
    q0 = _unit(q0, _zero_message("q0"))
    q1 = _unit(q1, _zero_message("q1"))
    if q0 @ q1 < 0.0:  # q and -q are the same rotation: take the short arc
        q1 = -q1
    phi = 2.0 * np.arctan2(np.linalg.norm(q0 - q1), np.linalg.norm(q0 + q1))  # = arccos(q0·q1), accurate near 0
    return q0, q1, float(phi)


_UNIT_SHAPE = "{name}: expected a non-empty 1-D array, got shape {shape}"
_UNIT_RANGE = "{name}: values must be finite and in [0, 1] (got min {lo}, max {hi})"
_UNIT_MESSAGES = SampleMessages(shape=_UNIT_SHAPE, empty=_UNIT_SHAPE, nonfinite=_UNIT_RANGE, outside_unit=_UNIT_RANGE)


def _as_unit_interval(t, name: str = "t") -> np.ndarray:
    return as_samples(t, _UNIT_MESSAGES, name)


def slerp(q0, q1, t) -> np.ndarray:
    """Spherical linear interpolation, ``(m, 4)`` unit quaternions for ``t`` of shape ``(m,)`` in [0, 1].

    ``q(t) = sin((1-t)φ)/sin φ · q0 + sin(tφ)/sin φ · q1`` with ``φ = arccos(q0·q1)`` (the seed's form). Inputs are
    normalised, and ``q1`` is negated when ``q0·q1 < 0`` so the shortest rotation is taken; this equals the power form
    ``q0 (q0^-1 q1)^t``. For ``φ < SLERP_NLERP_ANGLE`` the weights become ``(1-t, t)`` (L'Hôpital) and the rows are
    normalised. Cost: two sines per sample and one ``(m, 2) @ (2, 4)`` product.
    """
    q0, q1, phi = _unit_pair(q0, q1)
    t = _as_unit_interval(t)
    w = np.empty((t.size, 2))
    if phi < SLERP_NLERP_ANGLE:
        np.subtract(1.0, t, out=w[:, 0])
        w[:, 1] = t
        out = w @ np.stack((q0, q1))
        return out / np.linalg.norm(out, axis=1, keepdims=True)
    np.multiply(t, -phi, out=w[:, 0])
    w[:, 0] += phi  # (1 - t) φ without a temporary
    np.multiply(t, phi, out=w[:, 1])
    np.sin(w, out=w)
    return w @ (np.stack((q0, q1)) / np.sin(phi))


def _arc(q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """4-D angle ``φ = 2 atan2(|q0 - q1|, |q0 + q1|)`` of unit rows, ``1 / sin φ`` and the nlerp mask ``φ < threshold``.

    ``sin φ = 2 sin(φ/2) cos(φ/2) = |q0 - q1| |q0 + q1| / 2`` for unit rows, which saves a sine per row.
    """
    dm, dp = q0 - q1, q0 + q1
    a = np.sqrt(np.einsum("...i,...i->...", dm, dm))
    b = np.sqrt(np.einsum("...i,...i->...", dp, dp))
    phi = 2.0 * np.arctan2(a, b)
    small = phi < SLERP_NLERP_ANGLE
    inv_sin = 2.0 / np.where(small, 1.0, a * b)
    return phi, inv_sin, small


def _blend(q0: np.ndarray, q1: np.ndarray, phi, inv_sin, small, u: np.ndarray) -> np.ndarray:
    """``sin((1-u)φ)/sin φ · q0 + sin(uφ)/sin φ · q1`` per row; rows flagged small use normalised lerp."""
    w0 = np.sin((1.0 - u) * phi) * inv_sin
    w1 = np.sin(u * phi) * inv_sin
    out = w0[:, None] * q0 + w1[:, None] * q1
    if np.any(small):
        lerp = (1.0 - u[small, None]) * q0[small] + u[small, None] * q1[small]
        out[small] = lerp / np.linalg.norm(lerp, axis=1, keepdims=True)
    return out


def slerp_rows(q0, q1, u) -> np.ndarray:
    """Row-wise slerp ``q0 (q0^-1 q1)^u`` of quaternions ``(m, 4)`` at ``u (m,)``, the short way round (``q1`` taken
    as ``-q1`` where ``q0·q1 < 0``), for any real ``u``: beyond [0, 1] it keeps turning (an overshooting easing).
    Returns ``(m, 4)`` unit quaternions; the rows need not be unit (the power form is scale-free)."""
    q0, q1, u = _as_quat(q0, "q0"), _as_quat(q1, "q1"), _as_float(u, "u")
    if q0.ndim != 2 or q1.shape != q0.shape or u.shape != q0.shape[:1]:
        raise ValueError(f"q0, q1, u: expected shapes (m, 4), (m, 4), (m,); got {q0.shape}, {q1.shape}, {u.shape}")
    for name, rows in (("q0", q0), ("q1", q1)):
        if not np.all(np.any(rows, axis=1)):
            raise ValueError(_zero_message(name))
    q1 = np.where((np.sum(q0 * q1, axis=1) < 0)[:, None], -q1, q1)
    return normalize(multiply(q0, power(multiply(conjugate(q0), q1), u)))


# ----------------------------------------------------------------------------------------------------------------------
# key series


def make_sign_continuous(qs) -> np.ndarray:
    """Flip each quaternion of a series ``(n, 4)`` into the hemisphere of the previous (already flipped) one.

    Row k is multiplied by ``prod_{j<=k} sign(q_j · q_{j-1})`` (sign 0 counts as +), so ``q_k · q_{k-1} >= 0``.
    """
    qs = _as_quat(qs, "qs")
    return qs * sign_continuity_flips(qs)[:, None]


def sign_continuity_flips(qs) -> np.ndarray:
    """``(n,)`` of ±1 that make a series ``(n, 4)`` sign-continuous (see :func:`make_sign_continuous`); the component
    order does not matter (wxyz or glTF's xyzw), only the dot products do."""
    qs = as_real_array(qs, "qs")
    if qs.ndim != 2 or qs.shape[1] != 4:
        raise ValueError(f"qs: expected shape (n, 4), got {qs.shape}")
    if qs.shape[0] < 2:
        return np.ones(qs.shape[0])
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        d = np.einsum("ij,ij->i", qs[1:], qs[:-1])
    unsure = ~np.isfinite(d) | (d == 0.0)  # overflow (inf, or NaN from inf - inf) or underflow: redo those scaled
    if np.any(unsure):
        rows = np.flatnonzero(unsure)
        a, b = qs[rows + 1], qs[rows]
        d[rows] = np.einsum("ij,ij->i", np.ldexp(a, -_pow2_exponent(a)), np.ldexp(b, -_pow2_exponent(b)))  # same signs
    return np.concatenate(([1.0], np.cumprod(np.where(d < 0.0, -1.0, 1.0))))


def _check_times(times, n_name: str = "times") -> np.ndarray:
    times = _as_float(times, n_name)
    if times.ndim != 1:
        raise ValueError(f"{n_name}: expected a 1-D array, got shape {times.shape}")
    if times.size < 2:
        raise ValueError(f"{n_name}: need at least 2 keys, got {times.size}")
    if np.any(np.diff(times) <= 0.0):
        raise ValueError(f"{n_name}: key times must be strictly increasing")
    return times


def _check_key_quats(times: np.ndarray, quats, *, closed: bool) -> np.ndarray:
    quats = _as_quat(quats, "quats")
    if quats.shape != (times.size, 4):
        raise ValueError(f"quats: expected shape ({times.size}, 4) (one per key time), got {quats.shape}")
    zero = ~np.any(quats, axis=1)
    if np.any(zero):
        raise ValueError(f"quats: zero quaternion at key {int(np.argmax(zero))}")
    quats = make_sign_continuous(_unit(quats, "quats: zero quaternion"))
    if closed and angle_between(quats[0], quats[-1]) > SEAM_TOL:
        raise ValueError("quats: closed=True needs quats[-1] == quats[0] as a rotation (the last key is the seam)")
    return quats


_SAMPLE_SHAPE = "{name}: expected a non-empty 1-D array of sample times, got shape {shape}"
_SAMPLE_MESSAGES = SampleMessages(
    shape=_SAMPLE_SHAPE, empty=_SAMPLE_SHAPE, nonfinite="{name}: contains NaN or infinite values"
)


def _key_times(times: np.ndarray, t, *, closed: bool) -> np.ndarray:
    """Validate sample times; wrap (closed) into [t0, tN) or clamp (open, TIME_TOL slack)."""
    t = as_samples(t, _SAMPLE_MESSAGES)
    t0, t1 = times[0], times[-1]
    if closed:
        return t0 + np.mod(t - t0, t1 - t0)
    if t.min() < t0 - TIME_TOL or t.max() > t1 + TIME_TOL:
        raise ValueError(f"t: sample times must lie in [{t0}, {t1}] (got {t.min()} .. {t.max()}); use closed=True")
    return np.clip(t, t0, t1)


def _segments(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    u = (t - times[seg]) / (times[seg + 1] - times[seg])
    return seg, np.clip(u, 0.0, 1.0)


class RotationCurve:
    """Rotation keys interpolated in ``mode`` (:data:`ROTATION_MODES`), built once and evaluated at any times, like
    scipy's ``Slerp(times, rotations)(t)``.

    The constructor checks the keys (ValueError naming the argument) and makes what the mode needs, once: the slerp
    arcs, squad's control points (:func:`squad_keys` gives the scheme), the Euler keys; :meth:`evaluate` only finds
    each sample's segment and blends. ``slerp`` / ``squad`` interpolate ``quats (n, 4)``, normalised and made
    sign-continuous (the shortest arc per segment: :attr:`quats`). ``euler`` / ``euler_shortest`` interpolate per
    angle (:func:`euler_keys_lerp`, ``shortest`` for the latter) the ``euler_keys (n, 3)`` radians if given (then
    ``quats`` may be None and is otherwise ignored, so multi-turn Euler keys survive), else ``to_euler(quats,
    order)``, and convert back with ``from_euler(order)`` (:attr:`eulers`, unwrapped for ``euler_shortest``).
    ``closed=True``: the last key is the seam (equal to the first as a rotation), ``t`` is wrapped into
    ``[times[0], times[-1])``.
    """

    def __init__(self, times, quats, *, mode: str, closed: bool = False, euler_keys=None, order: str = "XYZ"):
        _check_curve_options(mode, quats, euler_keys, order)
        self.times = _frozen(_check_times(times))
        self.mode, self.closed, self.order = mode, bool(closed), order
        self.quats = self.eulers = None
        if mode == "slerp":
            self._build_slerp(quats)
        elif mode == "squad":
            self._build_squad(quats)
        else:
            self._build_euler(quats, euler_keys)

    def evaluate(self, t) -> np.ndarray:
        """``(m, 4)`` unit quaternions at the times ``t (m,)`` (seconds), sign-continuous along ``t``. An open curve
        takes ``t`` in ``[times[0], times[-1]]`` (TIME_TOL slack, then clamped); a closed one any ``t``."""
        seg, u = _segments(self.times, _key_times(self.times, t, closed=self.closed))
        return make_sign_continuous(self._blend_segments(seg, u))

    def _build_slerp(self, quats) -> None:
        self.quats = _frozen(_check_key_quats(self.times, quats, closed=self.closed))
        self._arcs = _arc(self.quats[:-1], self.quats[1:])  # per segment, not per sample
        self._blend_segments = self._slerp

    def _slerp(self, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
        phi, inv_sin, small = self._arcs
        return _blend(self.quats[seg], self.quats[seg + 1], phi[seg], inv_sin[seg], small[seg], u)

    def _build_squad(self, quats) -> None:
        self.quats = _frozen(_check_key_quats(self.times, quats, closed=self.closed))
        self._controls = _squad_controls(self.times, self.quats, closed=self.closed)
        self._blend_segments = self._squad

    def _squad(self, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
        """de Casteljau with slerp on the control points ``q_i, a_i, b_{i+1}, q_{i+1}``, each step along the arc
        its two points give (they are near each other; no hemisphere flip)."""
        a, b = self._controls

        def step(p: np.ndarray, q: np.ndarray) -> np.ndarray:
            return _blend(p, q, *_arc(p, q), u)

        p01, p12, p23 = step(self.quats[seg], a[seg]), step(a[seg], b[seg]), step(b[seg], self.quats[seg + 1])
        out = step(step(p01, p12), step(p12, p23))
        return out / np.linalg.norm(out, axis=1, keepdims=True)

    def _build_euler(self, quats, euler_keys) -> None:
        eulers = _euler_key_angles(self.times, quats, euler_keys, order=self.order, closed=self.closed)
        self.eulers = _frozen(_finite(_EULER_OVERFLOW, _unwrapped, eulers) if self.mode == "euler_shortest" else eulers)
        self._blend_segments = self._euler

    def _euler(self, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
        return from_euler(_finite(_EULER_OVERFLOW, _lerp_angles, self.eulers, seg, u), self.order)


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy: the curve keeps its keys whatever the caller does with the arrays it passed."""
    a = a.copy()
    a.flags.writeable = False
    return a


def _check_curve_options(mode, quats, euler_keys, order) -> None:
    if mode not in ROTATION_MODES:
        raise ValueError(f"mode: unknown rotation mode {mode!r}; valid modes are {', '.join(ROTATION_MODES)}")
    _check_order(order)
    if quats is None and (mode in ("slerp", "squad") or euler_keys is None):
        raise ValueError(f"quats: required for mode {mode!r} (only the Euler modes can use euler_keys instead)")


def _euler_key_angles(times: np.ndarray, quats, euler_keys, *, order: str, closed: bool) -> np.ndarray:
    """The Euler keys ``(n, 3)`` radians of an Euler-mode curve: ``euler_keys`` checked, else ``quats``' angles."""
    if euler_keys is None:
        return to_euler(_check_key_quats(times, quats, closed=closed), order)
    eulers = _as_vec3(euler_keys, "euler_keys")
    if eulers.shape != (times.size, 3):
        raise ValueError(f"euler_keys: expected shape ({times.size}, 3) (one per key time), got {eulers.shape}")
    if closed and angle_between(from_euler(eulers[0], order), from_euler(eulers[-1], order)) > SEAM_TOL:
        raise ValueError("euler_keys: closed=True needs the last key to equal the first as a rotation (the seam)")
    return eulers


def slerp_keys(times, quats, t, *, closed: bool = False) -> np.ndarray:
    """Piecewise slerp through keys (C0 at the keys): segment i maps ``u = (t - t_i)/(t_{i+1} - t_i)``.

    Keys are normalised and made sign-continuous first (shortest arc per segment). ``closed=True``: the last key is
    the seam (equal to the first as a rotation) and ``t`` is wrapped into ``[times[0], times[-1])``. Returns
    ``(m, 4)`` unit quaternions, sign-continuous along ``t``. Once: ``RotationCurve(times, quats, mode="slerp")``.
    """
    return RotationCurve(times, quats, mode="slerp", closed=closed).evaluate(t)


def _rel_log(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Vector part of ``ln(qa^-1 qb)`` on the short arc (half the rotation vector), rows of unit quaternions."""
    r = _mul(_conj(qa), qb)
    r = np.where(r[..., :1] < 0.0, -r, r)
    return _log(r, 0.0)[..., 1:]


def _pure_exp(v: np.ndarray) -> np.ndarray:
    return _exp(np.concatenate((np.zeros((*v.shape[:-1], 1)), v), axis=-1))


def squad_keys(times, quats, t, *, closed: bool = False) -> np.ndarray:
    """C1 cubic Bezier on the 4-D sphere through the keys, evaluated by de Casteljau with slerp.

    Segment i (span ``h_i = t_{i+1} - t_i``) has control points ``q_i, a_i, b_{i+1}, q_{i+1}`` with
    ``a_i = q_i exp(v_i h_i / 3)`` and ``b_{i+1} = q_{i+1} exp(-v_{i+1} h_i / 3)``. A spherical cubic leaves its
    ends with velocity ``3 log`` of the first/last leg, so ``dq/dt = q_i v_i`` on both sides of key i: the curve is
    C1 **in time** (angular velocity ``ω = 2 v_i`` in the body frame) even for non-uniform key spacing, because
    each leg is scaled by its own span. The body-frame tangent is the three-point (Bessel) estimate
    ``v_i = (h_i s_{i-1} + h_{i-1} s_i) / (h_{i-1} + h_i)`` with segment slopes ``s_i = ln(q_i^-1 q_{i+1}) / h_i``
    (exact for constant angular velocity about a fixed axis). Open ends use the one-sided slope (two keys give
    exactly slerp); ``closed=True`` takes the neighbours across the seam, so the curve is C1 there too.
    Returns ``(m, 4)`` unit quaternions, sign-continuous along ``t``. Once: ``RotationCurve(times, quats,
    mode="squad")``.
    """
    return RotationCurve(times, quats, mode="squad", closed=closed).evaluate(t)


def _squad_controls(times: np.ndarray, quats: np.ndarray, *, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(a, b)``, each ``(n-1, 4)``: the inner control points of every segment (see :func:`squad_keys`)."""
    h = np.diff(times)
    slopes = _rel_log(quats[:-1], quats[1:]) / h[:, None]  # (n-1, 3)
    v = _bessel_tangents(h, slopes, closed=closed)
    a = _mul(quats[:-1], _pure_exp(v[:-1] * h[:, None] / 3.0))
    b = _mul(quats[1:], _pure_exp(-v[1:] * h[:, None] / 3.0))
    return a, b


def _bessel_tangents(h: np.ndarray, slopes: np.ndarray, *, closed: bool) -> np.ndarray:
    """Body-frame tangents ``(n, 3)`` at the keys from the segment spans and slopes (see :func:`squad_keys`)."""
    v = np.empty((h.size + 1, 3))
    hl, hr = h[:-1, None], h[1:, None]
    v[1:-1] = (hr * slopes[:-1] + hl * slopes[1:]) / (hl + hr)
    if closed:
        hl, hr = h[-1], h[0]  # the key before the seam is quats[-2], the one after is quats[1]
        v[0] = v[-1] = (hr * slopes[-1] + hl * slopes[0]) / (hl + hr)
    else:
        v[0], v[-1] = slopes[0], slopes[-1]
    return v


_EULER_OVERFLOW = "eulers: angles too large, their differences overflow float64"


def euler_keys_lerp(times, eulers, t, *, shortest: bool = False) -> np.ndarray:
    """Per-angle linear interpolation of Euler keys ``(n, 3)`` radians at ``t`` -> ``(m, 3)`` radians.

    ``α(t) = (1-u) α_i + u α_{i+1}`` per angle, the seed's naive scheme with its artefacts (1° -> 359° turns the long
    way round; gimbal lock). ``shortest=True`` first wraps each key-to-key difference into (-π, π] (unwrapping the
    keys), which fixes the long way but not gimbal lock. ``t`` must lie in ``[times[0], times[-1]]``.
    """
    times = _check_times(times)
    eulers = _as_vec3(eulers, "eulers")
    if eulers.shape != (times.size, 3):
        raise ValueError(f"eulers: expected shape ({times.size}, 3) (one per key time), got {eulers.shape}")
    seg, u = _segments(times, _key_times(times, t, closed=False))
    if shortest:
        eulers = _finite(_EULER_OVERFLOW, _unwrapped, eulers)
    return _finite(_EULER_OVERFLOW, _lerp_angles, eulers, seg, u)


def _unwrapped(eulers: np.ndarray) -> np.ndarray:
    """The keys with each key-to-key difference wrapped into (-π, π] (the short way from key to key)."""
    steps = _wrap_pi(np.diff(eulers, axis=0))
    return np.concatenate((eulers[:1], eulers[0] + np.cumsum(steps, axis=0)))


def _lerp_angles(eulers: np.ndarray, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
    return eulers[seg] + u[:, None] * (eulers[seg + 1] - eulers[seg])


def interpolate_keys(
    times, quats, t, *, mode: str, closed: bool = False, euler_keys=None, order: str = "XYZ"
) -> np.ndarray:
    """Rotation keys interpolated at ``t`` in ``mode`` -> ``(m, 4)`` unit, sign-continuous: the one-off form of
    ``RotationCurve(times, quats, mode=mode, closed=closed, euler_keys=euler_keys, order=order).evaluate(t)``
    (see :class:`RotationCurve`; build the curve once to evaluate it many times)."""
    curve = RotationCurve(times, quats, mode=mode, closed=closed, euler_keys=euler_keys, order=order)
    return curve.evaluate(t)


# ----------------------------------------------------------------------------------------------------------------------
# diagnostics


def angular_velocity(q, dt) -> np.ndarray:
    """World-frame angular velocity ``(m-1, 3)`` rad/s of a sampled series ``q (m, 4)``.

    ``ω_k = 2 ln(q_{k+1} q_k^-1) / dt`` (vector part; short arc), a first-order estimate at the interval midpoint.
    ``dt`` is a positive scalar or ``(m-1,)`` array of sample spacings.
    """
    q = _as_quat(q)
    if q.ndim != 2 or q.shape[0] < 2:
        raise ValueError(f"q: expected shape (m, 4) with m >= 2, got {q.shape}")
    q = _unit(q, _zero_message("q"))
    dt = _as_float(dt, "dt")
    if dt.ndim > 1 or (dt.ndim == 1 and dt.shape[0] != q.shape[0] - 1) or np.any(dt <= 0.0):
        raise ValueError(f"dt: expected a positive scalar or ({q.shape[0] - 1},) array of positive spacings")
    r = _mul(q[1:], _conj(q[:-1]))
    r = np.where(r[:, :1] < 0.0, -r, r)
    dt = np.reshape(dt, (-1, 1)) if dt.ndim else dt
    message = "dt: spacings too small, the angular velocity overflows float64"
    return _finite(message, lambda: 2.0 * _log(r, 0.0)[:, 1:] / dt)


def gimbal_proximity(eulers_rad, order: str) -> np.ndarray:
    """Distance in degrees of the middle (second-applied) angle from the nearest ±90° + k·180° (0 = gimbal lock).

    For mode ``ABC`` the middle angle is the B component of ``[x, y, z]``; shape ``eulers.shape[:-1]``, in [0, 90].
    """
    _, j, _ = _check_order(order)
    eulers = _as_vec3(eulers_rad, "eulers_rad")
    r = _finite("eulers_rad: angles too large for degrees", lambda: np.mod(np.degrees(eulers[..., j]) - 90.0, 180.0))
    return np.minimum(r, 180.0 - r)
