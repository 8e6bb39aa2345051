"""Per-key tangents of the curves through the keys, and the Hermite chain they make (preset format version 2).

Every interpolating family is a chain of cubic Hermite pieces: piece i runs from key i to key i + 1 with control
points ``P_i, P_i + m_out_i h/3, P_{i+1} - m_in_{i+1} h/3, P_{i+1}`` (``h`` the piece's duration, ``m`` velocities in
units per second). A family gives every key its ``(m_in, m_out)``; per-key control replaces them:

- ``tangent="clamped"``: per component scipy ``PchipInterpolator``'s derivative at the key (:func:`pchip_tangents`,
  the Fritsch–Butland harmonic mean; 0 at a local extremum or next to a flat chord; scipy's one-sided three-point
  formula at the open ends; in a closed curve the seam's neighbours are the keys before and after it).
- ``tangent="corner"``: arrives along the chord from the previous key, leaves along the chord to the next.
- ``tangent="auto_clamped"`` / ``"vector"`` (format 3): Blender's own handles of that type, computed as Blender
  computes them (:func:`blender_curves`): the curve is then Blender's F-curves, one per component, so that keys typed
  in the panel and the same keys keyframe_insert-ed in Blender (BEZIER, AUTO_CLAMPED) give the same curve.
- ``in_velocity`` / ``out_velocity``: exactly those (m/s): a velocity in the final motion.
- ``tension`` / ``continuity`` / ``bias`` on a key: Kochanek–Bartels at that key (3ds Max's TCB controller).
- A ``linear`` segment is the chord at constant speed (both its end tangents the chord's slope); a ``step`` segment
  holds its first key (the sampler evaluates it at u = 0; its control points are the chord's, so that the chain
  stays continuous and reads well as a polygon).

The monotone family is :func:`pchip_tangents` at every key: per component it is scipy's ``PchipInterpolator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import channels, fcurves, splines

#: Families whose tangents come from a key's neighbours (per-key control applies); natural's come from the whole curve.
LOCAL_FAMILIES = ("linear", "catmull_rom", "cardinal", "kochanek_bartels", "monotone")


@dataclass(frozen=True)
class KeyControls:
    """Per-key control of one curve, arrays over the n keys; ``nan`` rows where a key gives nothing."""

    tangent: tuple[str | None, ...]  # auto / clamped / corner / auto_clamped / vector / None
    in_velocity: np.ndarray  # (n, d), nan where not given
    out_velocity: np.ndarray  # (n, d)
    tcb: np.ndarray  # (n, 3) tension, continuity, bias; nan where not given
    segments: tuple[str, ...]  # (n - 1,) curve / linear / step

    @classmethod
    def none(cls, n: int, d: int) -> KeyControls:
        blank = np.full((n, d), np.nan)
        return cls((None,) * n, blank, blank.copy(), np.full((n, 3), np.nan), ("curve",) * (n - 1))

    @property
    def shaped(self) -> bool:
        """True when anything differs from the family's own curve."""
        given = [self.in_velocity, self.out_velocity, self.tcb]
        plain = all(t in (None, "auto") for t in self.tangent) and all(s == "curve" for s in self.segments)
        return not plain or any(np.isfinite(a).any() for a in given)


def pchip_tangents(times, points, *, closed: bool = False) -> np.ndarray:
    """scipy ``PchipInterpolator``'s key derivatives per component, ``(n, d)`` (closed: periodic neighbours)."""
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    v_prev, v_next, h_prev, h_next = splines.neighbour_slopes(times, points, closed=closed)
    w1, w2 = 2.0 * h_next + h_prev, h_next + 2.0 * h_prev
    flat = (np.sign(v_prev) != np.sign(v_next)) | (v_prev == 0) | (v_next == 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # flat or tiny chords: the mean goes to 0
        harmonic = (w1 + w2) / (w1 / v_prev + w2 / v_next)
    m = np.where(flat, 0.0, harmonic)
    if not closed:
        if len(times) == 2:
            return np.repeat(v_next[:1], 2, axis=0)
        h = np.diff(times)
        m[0] = _pchip_end(h[0], h[1], v_next[0], v_next[1])
        m[-1] = _pchip_end(h[-1], h[-2], v_prev[-1], v_prev[-2])
    return m


def _pchip_end(h0: float, h1: float, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """scipy's one-sided three-point end derivative, kept shape-preserving (``PchipInterpolator._edge_case``)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    wrong_sign = np.sign(d) != np.sign(m0)
    too_big = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    return np.where(wrong_sign, 0.0, np.where(too_big, 3.0 * m0, d))


def family_tangents(
    family: str, times: np.ndarray, points: np.ndarray, *, closed: bool, options: dict, tcb: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(m_in, m_out)`` per key of ``family`` (a :data:`LOCAL_FAMILIES` member or ``natural``); ``tcb (n, 3)`` with
    nan where a key keeps ``options``' tension / continuity / bias (Kochanek–Bartels only)."""
    if family == "natural":
        chain = splines.natural(times, points, closed=closed)
        return _chain_tangents(chain)
    if family == "monotone":
        m = pchip_tangents(times, points, closed=closed)
        return m, m
    if family == "linear":
        slopes = splines.neighbour_slopes(times, points, closed=closed)
        return slopes.v_prev, slopes.v_next
    defaults = [options.get(name, 0.0) for name in ("tension", "continuity", "bias")]
    if family == "catmull_rom":
        defaults = [0.0, 0.0, 0.0]
    elif family == "cardinal":
        defaults = [options.get("tension", 0.0), 0.0, 0.0]
    per_key = np.where(np.isnan(tcb), np.asarray(defaults), tcb)
    return _kochanek_bartels(times, points, closed=closed, tcb=per_key)


def _kochanek_bartels(times, points, *, closed: bool, tcb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """splines.kochanek_bartels' tangents with a tension, continuity and bias per key (``tcb (n, 3)``); T = C = B = 0
    is Catmull-Rom, C = B = 0 cardinal."""
    v_prev, v_next, h_prev, h_next = splines.neighbour_slopes(times, points, closed=closed)
    a, b, span = h_prev * v_prev, h_next * v_next, h_prev + h_next
    tt, cc, bb = (1.0 - tcb[:, 0:1]), tcb[:, 1:2], tcb[:, 2:3]
    m_out = tt * (((1 + bb) * (1 + cc) * a + (1 - bb) * (1 - cc) * b) / span)
    m_in = tt * (((1 + bb) * (1 - cc) * a + (1 - bb) * (1 + cc) * b) / span)
    if not closed:
        m_out[0], m_in[0] = tt[0] * v_next[0], tt[0] * v_next[0]
        m_out[-1], m_in[-1] = tt[-1] * v_prev[-1], tt[-1] * v_prev[-1]
    return m_in, m_out


def _chain_tangents(chain: splines.CubicBezierChain) -> tuple[np.ndarray, np.ndarray]:
    cp, h = chain.control_points, np.diff(chain.times)[:, None]
    leave = 3.0 * (cp[:, 1] - cp[:, 0]) / h
    arrive = 3.0 * (cp[:, 3] - cp[:, 2]) / h
    m_out = np.concatenate([leave, arrive[-1:]])
    m_in = np.concatenate([leave[:1], arrive])
    if chain.closed:
        m_out[-1], m_in[0] = leave[0], arrive[-1]
    return m_in, m_out


def shaped_chain(
    family: str,
    times,
    points,
    *,
    closed: bool = False,
    options: dict | None = None,
    controls: KeyControls | None = None,
) -> splines.CubicBezierChain:
    """The Hermite chain of ``family`` through ``points`` with the per-key ``controls`` applied (see the module)."""
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    n, d = points.shape
    controls = controls or KeyControls.none(n, d)
    m_in, m_out = shaped_tangents(family, times, points, closed=closed, options=options, controls=controls)
    return splines.hermite(times, points, in_tangents=m_in, out_tangents=m_out, closed=closed, family=family)


def shaped_tangents(
    family: str, times, points, *, closed: bool = False, options: dict | None = None, controls: KeyControls
) -> tuple[np.ndarray, np.ndarray]:
    """``(m_in, m_out)`` per key of :func:`shaped_chain`: the family's tangents with the per-key controls applied."""
    m_in, m_out = family_tangents(family, times, points, closed=closed, options=options or {}, tcb=controls.tcb)
    m_in, m_out = _per_key(times, points, closed, controls, m_in, m_out)
    m_in, m_out = _per_segment(times, points, controls.segments, m_in, m_out)
    if closed:  # the seam key leaves as the first key does and the first key arrives as the seam does
        m_out[-1], m_in[0] = m_out[0], m_in[-1]
    return m_in, m_out


# --------------------------------------------------------------------------------------------------------------------
# Blender's own handles (format 3): a key list typed in the panel and the same keys keyframe_insert-ed in Blender
# (BEZIER, AUTO_CLAMPED) give the same curve.

#: Per-key tangents computed as Blender computes a keyframe's handles: ``auto_clamped`` (Blender's default for a new
#: key) and ``vector`` (each handle a third of the way towards the neighbouring key).
BLENDER_TANGENTS = ("auto_clamped", "vector")
#: The auto smoothing of a Blender F-curve made by keyframe_insert (Preferences > Animation > F-Curves > Auto
#: Smoothing: Continuous Acceleration, the default since 4.2).
BLENDER_SMOOTHING = "continuous_acceleration"


def uses_blender_handles(controls: KeyControls) -> bool:
    """True when a key's tangent is one of :data:`BLENDER_TANGENTS` (the curve is then Blender's F-curves)."""
    return any(t in BLENDER_TANGENTS for t in controls.tangent)


def blender_curves(
    family: str,
    times,
    points,
    *,
    closed: bool = False,
    options: dict | None = None,
    controls: KeyControls,
    fps: float,
):
    """The curve through ``points`` as Blender's F-curves, one per component (a ``core.channels.ArtistCurves`` giving
    ``location``; times in seconds, ``fps`` for Blender's key snap and handle gap, which are in frames).

    A key whose tangent is ``auto_clamped`` or ``vector`` has Blender's handles of that type, computed by
    :class:`core.fcurves.FCurve` as Blender computes them (per component, with the keys at their times, under the
    F-curve's :data:`BLENDER_SMOOTHING`); every other key has FREE handles at a third of its neighbouring segments
    along the tangents :func:`shaped_tangents` gives it, so that a segment between two such keys is the Hermite piece
    of :func:`shaped_chain`. Linear and step segments are LINEAR and CONSTANT keys. A closed curve repeats (a Cycles
    modifier: Blender then computes the seam's handles from the keys across it)."""
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    n, d = points.shape
    m_in, m_out = shaped_tangents(family, times, points, closed=closed, options=options, controls=controls)
    gaps = np.diff(times)
    h_prev = np.concatenate([gaps[-1:] if closed else gaps[:1], gaps])
    h_next = np.concatenate([gaps, gaps[:1] if closed else gaps[-1:]])
    segments = (*controls.segments, "curve")
    interpolation = [{"curve": "bezier", "linear": "linear", "step": "constant"}[s] for s in segments]
    kinds = [t if t in BLENDER_TANGENTS else "free" for t in controls.tangent]
    cycles = fcurves.Cycles("repeat", "repeat", 0, 0) if closed else None
    out = []
    for j in range(d):
        left = np.stack([times - h_prev / 3.0, points[:, j] - m_in[:, j] * h_prev / 3.0], axis=1)
        right = np.stack([times + h_next / 3.0, points[:, j] + m_out[:, j] * h_next / 3.0], axis=1)
        model = fcurves.FCurve(
            times,
            points[:, j],
            interpolation=interpolation,
            handle_left=left,
            handle_right=right,
            handle_left_type=kinds,
            handle_right_type=kinds,
            cycles=cycles,
            auto_smoothing=BLENDER_SMOOTHING,
            key_snap=fcurves.KEY_SNAP / fps,
            handle_gap=fcurves.HANDLE_GAP / fps,
        )
        keys = [
            {
                "time": float(times[i]),
                "value": float(points[i, j]),
                "interpolation": interpolation[i],
                "easing": "auto",
                "handle_left": model.handle_left[i].tolist() if kinds[i] == "free" else None,
                "handle_right": model.handle_right[i].tolist() if kinds[i] == "free" else None,
                "handle_left_type": kinds[i],
                "handle_right_type": kinds[i],
            }
            for i in range(n)
        ]
        options = {"extrapolation": "constant", "auto_smoothing": BLENDER_SMOOTHING, "cycles": cycles}
        out.append(channels.Channel.from_keys(keys, options, model))
    return channels.ArtistCurves(rotation_mode="XYZ", location=tuple(out))


def _per_key(times, points, closed, controls: KeyControls, m_in, m_out):
    m_in, m_out = m_in.copy(), m_out.copy()
    kinds = np.array([t or "auto" for t in controls.tangent])
    if (kinds == "clamped").any():
        pchip = pchip_tangents(times, points, closed=closed)
        m_in[kinds == "clamped"] = pchip[kinds == "clamped"]
        m_out[kinds == "clamped"] = pchip[kinds == "clamped"]
    if (kinds == "corner").any():
        slopes = splines.neighbour_slopes(times, points, closed=closed)
        m_in[kinds == "corner"] = slopes.v_prev[kinds == "corner"]
        m_out[kinds == "corner"] = slopes.v_next[kinds == "corner"]
    m_in = np.where(np.isnan(controls.in_velocity), m_in, controls.in_velocity)
    m_out = np.where(np.isnan(controls.out_velocity), m_out, controls.out_velocity)
    return m_in, m_out


def _per_segment(times, points, segments, m_in, m_out):
    """Linear and step segments: both end tangents the chord's slope (a step is drawn as its chord, held by the
    sampler)."""
    straight = np.array([s != "curve" for s in segments])
    if not straight.any():
        return m_in, m_out
    chord = np.diff(points, axis=0) / np.diff(times)[:, None]
    m_out, m_in = m_out.copy(), m_in.copy()
    m_out[:-1][straight] = chord[straight]
    m_in[1:][straight] = chord[straight]
    return m_in, m_out


def evaluate_pieces(chain: splines.CubicBezierChain, piece: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Piece ``piece[j]``'s own cubic at local parameter ``u[j]`` (any real: an overshooting easing runs a piece past
    its end keys), ``(m, d)``."""
    cp = chain.control_points[piece]  # (m, 4, d)
    s = 1.0 - u
    weights = np.stack([s**3, 3.0 * s * s * u, 3.0 * s * u * u, u**3], axis=1)  # (m, 4)
    return np.einsum("mk,mkd->md", weights, cp)
