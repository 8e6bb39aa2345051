"""Exact samplers: the core's native channels (``core.motion.NativeChannel``) as glTF samplers that play the core's
curve between the frames too (:func:`native_sampler`): CUBICSPLINE with a key at every piece boundary, LINEAR or
STEP where the whole channel is so. An eased piece whose easing is a cubic between its breakpoints is written
exactly; the other easings as denser cubic pieces within :data:`DENSE_TOLERANCE`. Where the core's curve jumps, the
jump takes one float32 tick of the time. See docs/engines.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .clips import NativeSampler

#: Largest deviation (value units: metres, scale factors) of an eased piece whose easing is not a cubic from the
#: denser cubic pieces that stand for it.
DENSE_TOLERANCE = 1e-6
#: Bisections of such a piece (per stretch between its breakpoints) before giving up: the channel stays sampled.
DENSE_MAX_DEPTH = 24
#: A value change at a time where the core's curve is discontinuous (a step's end, elastic's resting end) bigger than
#: this (relative to the values) is written as a jump over one float32 tick of the time.
_JUMP_TOL = 1e-7
#: A fitted piece is exact (its easing is a cubic there) when it is off by at most this fraction of its change.
_EXACT_FIT = 1e-10
#: Check points per fitted piece (inside it, ends excluded).
_CHECKS = np.linspace(0.0, 1.0, 18)[1:-1]
#: The parabolas of Blender's bounce (``BLI_easing_bounce_ease_out``) meet at these v.
_BOUNCE_OUT_JOINTS = (1.0 / 2.75, 2.0 / 2.75, 2.5 / 2.75)


@dataclass
class _Stretch:
    """One cubic stretch of a channel between two times: values (right limit at ``t0``, left limit at ``t1``) and
    velocities per second there."""

    t0: float
    t1: float
    v0: np.ndarray
    v1: np.ndarray
    d0: np.ndarray
    d1: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The stretch's cubic and its velocity at ``t`` (beyond its ends too: a key on a float32 time next to them)."""
        h = self.t1 - self.t0
        s = (t - self.t0) / h
        value = (
            (2 * s**3 - 3 * s**2 + 1) * self.v0
            + (s**3 - 2 * s**2 + s) * h * self.d0
            + (-2 * s**3 + 3 * s**2) * self.v1
            + (s**3 - s**2) * h * self.d1
        )
        velocity = (
            (6 * s**2 - 6 * s) * self.v0 / h
            + (3 * s**2 - 4 * s + 1) * self.d0
            + (-6 * s**2 + 6 * s) * self.v1 / h
            + (3 * s**2 - 2 * s) * self.d1
        )
        return value, velocity


def _easing_breaks(easing) -> list[float]:
    """Where ``easing`` (a ``core.easing.Easing``) is not smooth inside (0, 1): its in-out half-way point, bounce's
    parabola joints, elastic's damping ramp (amplitude < 1). A missing one only costs bisections."""
    family, direction = getattr(easing, "family", None), getattr(easing, "direction", None)
    if direction is None:
        return []
    kind = getattr(easing, "kind", "")
    if family == "bounce":
        ins = [1.0 - v for v in _BOUNCE_OUT_JOINTS]
        outs = list(_BOUNCE_OUT_JOINTS)
    elif family == "elastic" and getattr(easing, "amplitude", 1.0) < 1.0:
        ins, outs = [1.0 - easing.period / 4.0], [easing.period / 4.0]
    else:
        ins, outs = [], []
    if direction == "in":
        breaks = ins
    elif direction == "out":
        breaks = outs
    else:
        breaks = [b / 2.0 for b in ins] + [0.5] + [0.5 + b / 2.0 for b in outs]
    if kind == "smoothstep":  # one cubic over the whole segment
        breaks = []
    return sorted(b for b in set(breaks) if 0.0 < b < 1.0)


def _slope(f, u: float, step: float) -> float:
    """f'(u) by the fourth-order one-sided difference towards ``u + 4 step`` (``step`` signed): exact for a quartic,
    and it reads the side of a discontinuity it looks into."""
    f0, f1, f2, f3, f4 = f(u + step * np.arange(5.0))
    return float((-25.0 * f0 + 48.0 * f1 - 36.0 * f2 + 16.0 * f3 - 3.0 * f4) / (12.0 * step))


def _fit_eased(easing, ua: float, ub: float, tolerance: float, depth: int, shortest: float, out: list):
    """Append to ``out`` the (u0, u1, e0, e1, slope0, slope1) of cubic stretches that follow ``easing`` over
    [ua, ub] within ``tolerance`` (normalised units), bisecting down to ``shortest``; returns ``(largest deviation,
    width over the tolerance)``, None past ``depth`` bisections.

    A stretch no longer than ``shortest`` (two ticks of float32 time) is kept even when it is off by more: float32
    times cannot place keys closer. Only an infinite slope needs that (circ's vertical tangent at its in-out middle)."""

    def f(u):
        return np.asarray(easing(np.clip(u, 0.0, 1.0)), dtype=np.float64)

    width = ub - ua
    inside = (np.nextafter(ua, ub), np.nextafter(ub, ua))  # the limits from inside (elastic's ends jump)
    e0, e1 = float(f(inside[0])), float(f(inside[1]))
    m0, m1 = _slope(f, inside[0], 1e-3 * width / 4.0), _slope(f, inside[1], -1e-3 * width / 4.0)
    s = _CHECKS
    hermite = (
        (2 * s**3 - 3 * s**2 + 1) * e0
        + (s**3 - 2 * s**2 + s) * width * m0
        + (-2 * s**3 + 3 * s**2) * e1
        + (s**3 - s**2) * width * m1
    )
    error = float(np.abs(hermite - f(ua + s * width)).max())
    if error <= tolerance:
        out.append((ua, ub, e0, e1, m0, m1))
        return error, 0.0
    if width <= shortest:  # the chord: an infinite slope's finite difference would overshoot
        chord = (e1 - e0) / width
        out.append((ua, ub, e0, e1, chord, chord))
        return float(np.abs(e0 + s * (e1 - e0) - f(ua + s * width)).max()), width
    if depth <= 0:
        return None
    mid = 0.5 * (ua + ub)
    left = _fit_eased(easing, ua, mid, tolerance, depth - 1, shortest, out)
    right = None if left is None else _fit_eased(easing, mid, ub, tolerance, depth - 1, shortest, out)
    return None if right is None else (max(left[0], right[0]), left[1] + right[1])


def _fit_function(piece, t0: float, t1: float, tolerance: float, depth: int, out: list, shortest: float = 0.0):
    """Append to ``out`` the cubic stretches that follow ``piece`` (``evaluate(t, derivative=0|1) -> (m, d)``, smooth
    inside [t0, t1]) within ``tolerance`` (value units), bisecting; returns the largest deviation, None past
    ``depth`` bisections. The ends are the limits from inside (a step's end jumps). A stretch no longer than
    ``shortest`` (two float32 ticks of time) is kept as it is: float32 times cannot place keys closer (Blender's key
    snap next to an elastic's jumping start is narrower than that)."""
    inside = np.array([np.nextafter(t0, t1), np.nextafter(t1, t0)])
    (v0, v1), (d0, d1) = piece.evaluate(inside), piece.evaluate(inside, derivative=1)
    stretch = _Stretch(t0, t1, v0, v1, d0, d1)
    checks = t0 + _CHECKS * (t1 - t0)
    error = float(np.abs(stretch.at(checks[:, None])[0] - piece.evaluate(checks)).max())
    if error <= tolerance or t1 - t0 <= shortest:
        out.append(stretch)
        return error if error <= tolerance else 0.0
    if depth <= 0:
        return None
    mid = 0.5 * (t0 + t1)
    left = _fit_function(piece, t0, mid, tolerance, depth - 1, out, shortest)
    right = None if left is None else _fit_function(piece, mid, t1, tolerance, depth - 1, out, shortest)
    return None if right is None else max(left, right)


def _stretches(channel, tolerance: float, max_depth: int):
    """The channel's cubic stretches in time order, whether all are exact, the largest fit error and the seconds
    over the tolerance; None when an eased piece needs more than ``max_depth`` bisections."""
    times = np.asarray(channel.chain.times, dtype=np.float64)
    cps = np.asarray(channel.chain.control_points, dtype=np.float64)
    stretches: list[_Stretch] = []
    exact, worst, unresolved = True, 0.0, 0.0
    for i, kind in enumerate(channel.kinds):
        t0, t1 = times[i], times[i + 1]
        h = t1 - t0
        p0, p1, p2, p3 = cps[i]
        zero = np.zeros_like(p0)
        if kind == "curve":
            stretches.append(_Stretch(t0, t1, p0, p3, 3.0 * (p1 - p0) / h, 3.0 * (p3 - p2) / h))
        elif kind == "linear":  # on its chord at constant speed; its own control points all the same
            stretches.append(_Stretch(t0, t1, p0, p3, 3.0 * (p1 - p0) / h, 3.0 * (p3 - p2) / h))
        elif kind == "step":  # holds its start; the next key's value shows from the next key's time
            stretches.append(_Stretch(t0, t1, p0, p0, zero, zero))
        elif kind == "eased":  # a linear piece re-timed: p0 + (p3 - p0) * easing(u)
            change = p3 - p0
            size = float(np.abs(change).max())
            if size == 0.0:
                stretches.append(_Stretch(t0, t1, p0, p0, zero, zero))
                continue
            easing = channel.easings[i]
            if easing is None:
                raise ValueError(f"piece {i} is eased but has no easing")
            tick = float(np.spacing(np.float32(max(abs(t0), abs(t1)))))
            pieces: list = []
            bounds = [0.0, *_easing_breaks(easing), 1.0]
            for ua, ub in zip(bounds[:-1], bounds[1:], strict=True):
                fit = _fit_eased(easing, ua, ub, tolerance / size, max_depth, 2.0 * tick / h, pieces)
                if fit is None:
                    return None
                worst = max(worst, fit[0] * size)
                unresolved += fit[1] * h
                exact &= fit[0] <= _EXACT_FIT
            for ua, ub, e0, e1, m0, m1 in pieces:
                stretches.append(
                    _Stretch(
                        t0 + ua * h, t0 + ub * h, p0 + e0 * change, p0 + e1 * change, m0 * change / h, m1 * change / h
                    )
                )
        elif kind == "fitted":  # a function of time (the artist's channels): cubic where it is one, else bisected
            tick = float(np.spacing(np.float32(max(abs(t0), abs(t1)))))
            fit = _fit_function(channel.easings[i], t0, t1, tolerance, max_depth, stretches, 2.0 * tick)
            if fit is None:
                return None
            worst = max(worst, fit)
            exact &= fit <= _EXACT_FIT * (1.0 + float(np.abs(cps[i]).max()))
        else:
            raise ValueError(f"piece {i}: unknown kind {kind!r}")
    return stretches, exact, (0.0 if exact else worst), unresolved


def _float32_time(t: float, side: int, *, strict: bool = False) -> float:
    """A float32 time next to ``t``: the nearest (``side`` 0), the nearest at or before it (-1) or at or after it
    (+1); ``strict``: the next float32 beyond ``t`` (itself a float32) on that side."""
    t32 = np.float32(t)
    toward = np.float32(-np.inf if side < 0 else np.inf)
    if strict:
        return float(np.nextafter(t32, toward))
    if (side < 0 and float(t32) > t) or (side > 0 and float(t32) < t):
        t32 = np.nextafter(t32, toward)
    return float(t32)


def native_sampler(
    channel, *, tolerance: float = DENSE_TOLERANCE, max_depth: int = DENSE_MAX_DEPTH
) -> NativeSampler | None:
    """``channel`` (a ``core.motion.NativeChannel``: chain times in seconds, control points ``(K, 4, d)``, a kind and
    an easing per piece) as a glTF sampler that plays the core's curve (Blender's Z up; map with
    ``NativeSampler.mapped(Y_UP[path])``).

    - only ``"linear"`` pieces, no jump: LINEAR, one key per piece boundary; only ``"step"`` pieces: STEP (exact);
    - otherwise CUBICSPLINE with a key at every piece boundary: ``"curve"`` and ``"linear"`` pieces are their own
      cubic Hermite (tangents = the piece's velocities there), ``"step"`` a hold (equal values, zero tangents);
    - ``"fitted"``: the piece's ``easings[i]`` is a function of time (``evaluate(t, derivative=0 | 1)``: the
      artist's F-curves, ``core.channels.ChannelPath``), written as one cubic Hermite where it is a cubic in time,
      else bisected until within ``tolerance`` at 16 points of each stretch (None past ``max_depth``);
    - ``"eased"`` (a linear piece re-timed by an easing): a cubic Hermite per stretch between the easing's breakpoints
      where the easing is a cubic there (quad, cubic, back and bounce families, the v1 ``ease_*``, smoothstep): exact;
      for the others (sine, quart, quint, expo, circ, elastic) the stretches are bisected until the cubic is within
      ``tolerance`` (value units) of the easing at 16 points of each (``exact`` False, ``fit_error`` the largest
      deviation found); None when that takes more than ``max_depth`` bisections (then sample the channel). Circ's
      infinite slope (its in-out middle, its resting end) cannot be followed closer than float32 times allow: the
      last two ticks (µs) next to it stay off by more (``unresolved``: their seconds, ``fit_error`` includes them);
    - where the core's curve jumps (a step's end, an elastic's resting end) the key at the time holds the core's
      value there and one more key one float32 tick (2⁻²⁴ relative) to the other side holds the limit: the jump takes
      that tick (``jumps`` counts them). Such a key sits on the float32 time at or before (a jump into it) or at or
      after (a jump out of it) the core's key time, so the key time itself reads the key's value; other keys at the
      nearest float32 time.

    What is left: float32 rounding of values and tangents (~1e-7 relative) and of key times the float32 cannot hold
    (a time off by up to half a tick moves the curve by velocity × that, ~3e-6 m at 4 m/s next to 25.7 s)."""
    found = _stretches(channel, tolerance, max_depth)
    if found is None:
        return None
    stretches, exact, worst, unresolved = found
    cps = np.asarray(channel.chain.control_points, dtype=np.float64)
    kinds = tuple(channel.kinds)
    values_at_keys = np.concatenate([cps[:, 0], cps[-1:, 3]])
    key_times = np.asarray(channel.chain.times, dtype=np.float64)
    if set(kinds) == {"step"}:  # each key at or before its time, so that the time itself shows the key's pose
        return NativeSampler("STEP", np.array([_float32_time(t, -1) for t in key_times]), values_at_keys)
    scale = 1.0 + float(np.abs(values_at_keys).max())

    def differs(a, b) -> bool:
        return bool(np.abs(a - b).max() > _JUMP_TOL * scale)

    # The core's value at each key time: key i's (P0 of piece i; the last key P3 of the last piece).
    key_value = {float(t): v for t, v in zip(key_times, values_at_keys, strict=True)}
    rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []  # (time, value, in-tangent, out-tangent)
    jumps = 0
    zero = np.zeros(cps.shape[2])

    def side(stretch: _Stretch | None, t: float, fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (fallback, zero) if stretch is None else stretch.at(t)

    # Every key sits on a float32 time and holds the core's curve there: the mean of its two stretches' cubics there
    # (one value where the curve is smooth, so a key time float32 cannot hold costs nothing; at a corner each side
    # is off by at most half the velocity jump times the time's rounding), with each stretch's own velocity there as
    # the tangents.
    for j in range(len(stretches) + 1):
        left = stretches[j - 1] if j else None
        right = stretches[j] if j < len(stretches) else None
        t = right.t0 if right is not None else left.t1
        value = key_value.get(float(t), right.v0 if left is None else left.v1)
        arrive = left is not None and differs(left.v1, value)  # a jump into the key's value (a step's end)
        leave = right is not None and differs(value, right.v0)  # a jump out of it (elastic's resting start)
        if not (arrive or leave):
            at = _float32_time(t, 0)
            v_left, d_in = side(left, at, value)
            v_right, d_out = side(right, at, value)
            rows.append((at, 0.5 * (v_left + v_right), d_in, d_out))
            continue
        # The jump takes one float32 tick on its side of the key; the key itself goes to the float32 time on the
        # key's side of t (at or before it for a jump into it, at or after it for one out of it), so that t itself,
        # in float64, reads the key's value.
        if arrive:
            at = _float32_time(t, -1)
            before = _float32_time(at, -1, strict=True)
            rows.append((before, *left.at(before), zero))
            v_right, d_out = (value, zero) if leave else side(right, at, value)
            rows.append((at, v_right, zero, d_out))
            jumps += 1
        if leave:
            at = _float32_time(t, +1)
            if not arrive:
                v_left, d_in = side(left, at, value)
                rows.append((at, v_left, d_in, zero))
            elif at != rows[-1][0]:
                rows.append((at, value, zero, zero))
            after = _float32_time(at, +1, strict=True)
            v_after, d_after = right.at(after)
            rows.append((after, v_after, zero, d_after))
            jumps += 1
    times = np.array([r[0] for r in rows])
    stored = times.astype(np.float32)
    if not np.all(np.diff(stored) > 0):  # stretches shorter than float32 can tell apart
        return None
    thirds = np.stack([2.0 * cps[:, 0] + cps[:, 3], cps[:, 0] + 2.0 * cps[:, 3]], axis=1) / 3.0
    straight = np.abs(cps[:, 1:3] - thirds).max() <= _JUMP_TOL * scale  # LINEAR draws the chord
    if set(kinds) == {"linear"} and jumps == 0 and straight:
        return NativeSampler("LINEAR", key_times, values_at_keys)
    return NativeSampler(
        "CUBICSPLINE",
        times,
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        np.array([r[3] for r in rows]),
        exact=exact,
        fit_error=worst,
        unresolved=unresolved,
        jumps=jumps,
    )
