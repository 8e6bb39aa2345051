"""Timing: easings, per-segment re-timing, arc length (closed forms, quad, polylines) and constant-speed re-timing."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from canned_animations.core.splines import BezierCurve, bezier_curve, bspline, catmull_rom, linear, make_curve, natural
from canned_animations.core.timing import EASINGS, arc_length, constant_speed_times, ease, retime_segments

MATH = 1e-9  # pure math
LENGTH_RTOL = 1e-9  # arc length vs closed forms / scipy quad (quad itself is asked for 1e-12)
POLYLINE_RTOL = 1e-6  # arc length vs a dense polyline (the polyline's own error is ~L k^2 ds^2 / 24, far below)
SPEED_RTOL = 1e-6  # constant speed: arc length per step of t, relative
POLYLINE_POINTS = 1_000_001
SEED = 77

U = np.linspace(0.0, 1.0, 10_001)


def _keys(n=7, d=3, seed=SEED, closed=False):
    rng = np.random.default_rng(seed + n)
    times = np.cumsum(rng.uniform(0.2, 1.5, n))
    points = rng.uniform(-3, 3, size=(n, d))
    if closed:
        points[-1] = points[0]
    return times, points


def _polyline_length(curve, t0, t1, m=POLYLINE_POINTS):
    p = curve.position(np.linspace(t0, t1, m))
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _quad_length(curve, t0, t1):
    """scipy's adaptive quadrature of the speed, split at the piece times (the speed is only piecewise smooth)."""
    times = np.asarray(curve.times)
    cuts = np.concatenate([[t0], times[(times > t0) & (times < t1)], [t1]])

    def speed(x):
        return float(np.linalg.norm(curve.velocity(x)[0]))

    return sum(
        quad(speed, a, b, epsabs=0, epsrel=1e-12, limit=200)[0] for a, b in zip(cuts[:-1], cuts[1:], strict=True)
    )


# ---------------------------------------------------------------------------------------------------------------------
# easing


@pytest.mark.parametrize("kind", EASINGS)
def test_easing_endpoints_and_monotone(kind):
    f = ease(U, kind)
    assert f[0] == 0.0 and f[-1] == 1.0
    assert np.all(np.diff(f) > 0)  # strictly increasing on the grid
    assert f.min() >= 0.0 and f.max() <= 1.0


def test_easing_closed_forms():
    np.testing.assert_allclose(ease(U, "linear"), U, atol=MATH)
    np.testing.assert_allclose(ease(U, "ease_in"), U**2, atol=MATH)
    np.testing.assert_allclose(ease(U, "ease_out"), 1 - (1 - U) ** 2, atol=MATH)
    np.testing.assert_allclose(ease(U, "smoothstep"), 3 * U**2 - 2 * U**3, atol=MATH)
    cubic = np.array([4 * u**3 if u < 0.5 else 1 - (-2 * u + 2) ** 3 / 2 for u in U])
    np.testing.assert_allclose(ease(U, "ease_in_out"), cubic, atol=MATH)


@pytest.mark.parametrize("kind", ["ease_in_out", "smoothstep"])
def test_symmetric_easings(kind):
    np.testing.assert_allclose(ease(1 - U, kind), 1 - ease(U, kind), atol=MATH)


def test_easing_keeps_shape_and_slopes():
    assert ease(np.full((2, 3), 0.5), "smoothstep").shape == (2, 3)
    h = 1e-6  # the "in" easings start at rest, the "out" ones end at rest (one-sided slope ~ h)
    for kind in ("ease_in", "ease_in_out", "smoothstep"):
        assert ease(h, kind) / h < 1e-5
    for kind in ("ease_out", "ease_in_out", "smoothstep"):
        assert (1 - ease(1 - h, kind)) / h < 1e-5


def test_easing_errors():
    with pytest.raises(ValueError, match=r"unknown easing 'bouncy' \(valid: linear, ease_in, ease_out"):
        ease(U, "bouncy")
    with pytest.raises(ValueError, match=r"outside \[0, 1\]"):
        ease([0.5, 1.5], "linear")
    with pytest.raises(ValueError, match="NaN or inf"):
        ease([np.nan], "smoothstep")


def test_retime_segments_formula_and_keys():
    times = np.array([0.0, 1.0, 1.5, 4.0])
    easings = ["ease_in", "linear", "smoothstep"]
    t = np.linspace(0.0, 4.0, 801)
    out = retime_segments(t, times, easings)
    expected = t.copy()
    for i, kind in enumerate(easings):  # independent per-segment evaluation
        h = times[i + 1] - times[i]
        sel = (t >= times[i]) & (t <= times[i + 1])
        u = (t[sel] - times[i]) / h
        expected[sel] = times[i] + h * {"ease_in": u**2, "linear": u, "smoothstep": 3 * u**2 - 2 * u**3}[kind]
    np.testing.assert_allclose(out, expected, atol=MATH)
    np.testing.assert_allclose(retime_segments(times, times, easings), times, atol=MATH)  # keys keep their times
    assert np.all(np.diff(out) >= 0)


def test_retime_segments_errors():
    times = np.array([0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="one easing per segment: 2 segments but 1"):
        retime_segments([0.5], times, ["linear"])
    with pytest.raises(ValueError, match="unknown easing 'fast'"):
        retime_segments([0.5], times, ["linear", "fast"])
    with pytest.raises(ValueError, match="outside the time span"):
        retime_segments([2.5], times, ["linear", "linear"])
    with pytest.raises(ValueError, match="strictly increasing"):
        retime_segments([0.5], [0.0, 0.0, 1.0], ["linear", "linear"])
    with pytest.raises(ValueError, match="t contains NaN"):
        retime_segments([np.nan], times, ["linear", "linear"])


# ---------------------------------------------------------------------------------------------------------------------
# arc length


def test_arc_length_of_polyline_is_sum_of_chords():
    times, points = _keys()
    expected = np.linalg.norm(np.diff(points, axis=0), axis=1).sum()
    assert arc_length(linear(times, points)) == pytest.approx(expected, rel=LENGTH_RTOL)


def test_arc_length_of_parabola_closed_form():
    """y = x^2, x in [0, 1], as the quadratic Bezier (0,0), (1/2,0), (1,1): L = (2 sqrt 5 + asinh 2) / 4."""
    curve = BezierCurve(np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 1.0]]), 2.0, 5.0)
    expected = (2 * math.sqrt(5) + math.asinh(2)) / 4
    assert arc_length(curve) == pytest.approx(expected, rel=LENGTH_RTOL)
    # the first half (x in [0, 1/2]): L = (sqrt 2 + asinh 1) / 4 ... at t = 2 + 3/2
    assert arc_length(curve, 2.0, 3.5) == pytest.approx((math.sqrt(2) + math.asinh(1)) / 4, rel=LENGTH_RTOL)


@pytest.mark.parametrize("family", ["catmull_rom", "natural", "bspline", "bezier", "kochanek_bartels"])
def test_arc_length_matches_quad_and_polyline(family):
    times, points = _keys()
    curve = make_curve(family, times, points)
    total = arc_length(curve)
    assert total == pytest.approx(_quad_length(curve, times[0], times[-1]), rel=LENGTH_RTOL)
    assert total == pytest.approx(_polyline_length(curve, times[0], times[-1]), rel=POLYLINE_RTOL)
    a, b = times[0] + 0.37, times[-2] - 0.11  # a partial span crossing several pieces
    assert arc_length(curve, a, b) == pytest.approx(_quad_length(curve, a, b), rel=LENGTH_RTOL)
    assert arc_length(curve, times[0], a) + arc_length(curve, a, times[-1]) == pytest.approx(total, rel=1e-12)
    assert arc_length(curve, a, a) == 0.0


def test_arc_length_errors():
    times, points = _keys()
    curve = catmull_rom(times, points)
    with pytest.raises(ValueError, match="outside the curve's time span"):
        arc_length(curve, times[0] - 1.0)
    with pytest.raises(ValueError, match="t1 must not precede t0"):
        arc_length(curve, times[2], times[1])
    with pytest.raises(ValueError, match="t0 must be finite"):
        arc_length(curve, np.nan)


# ---------------------------------------------------------------------------------------------------------------------
# constant speed


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _step_lengths(curve, t_new):
    """Arc length of every step [t_new[k], t_new[k+1]]: an independent 16-point Gauss-Legendre, with the steps also
    cut at the piece times (the speed may be non-smooth there), summed back per step."""
    inner = np.asarray(curve.times)[1:-1]
    cuts = np.union1d(t_new, inner[(inner > t_new[0]) & (inner < t_new[-1])])
    lo, hi = cuts[:-1], cuts[1:]
    nodes = 0.5 * (lo + hi)[:, None] + 0.5 * (hi - lo)[:, None] * _GL_X
    speed = np.linalg.norm(curve.velocity(nodes.ravel()), axis=1).reshape(nodes.shape)
    parts = 0.5 * (hi - lo) * (speed @ _GL_W)
    return np.add.reduceat(parts, np.searchsorted(cuts, t_new[:-1]))


@pytest.mark.parametrize("family", ["catmull_rom", "natural", "bspline", "bezier", "linear"])
@pytest.mark.parametrize("closed", [False, True])
def test_constant_speed(family, closed):
    times, points = _keys(closed=closed)
    curve = make_curve(family, times, points, closed=closed)
    t = np.linspace(times[0], times[-1], 20_001)
    t_new = constant_speed_times(curve, t, tol=1e-11)
    assert t_new[0] == pytest.approx(times[0], abs=MATH) and t_new[-1] == pytest.approx(times[-1], abs=MATH)
    assert np.all(np.diff(t_new) > 0)
    steps = _step_lengths(curve, t_new)  # arc length per step of t: proportional to the speed
    total = arc_length(curve)
    assert steps.sum() == pytest.approx(total, rel=LENGTH_RTOL)
    np.testing.assert_allclose(steps, total / (t.size - 1), rtol=SPEED_RTOL)
    if family == "linear":
        return  # a chord across a corner cuts it: the polyline check below needs a C1 curve
    # and the re-timed samples, joined as a dense polyline, are as long as the curve
    p = curve.position(constant_speed_times(curve, np.linspace(times[0], times[-1], POLYLINE_POINTS)))
    chords = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert chords.sum() == pytest.approx(total, rel=POLYLINE_RTOL)


def test_constant_speed_default_tolerance_against_quad():
    times, points = _keys()
    curve = natural(times, points)
    total = _quad_length(curve, times[0], times[-1])
    t = np.linspace(times[0], times[-1], 13)
    t_new = constant_speed_times(curve, t)  # tol = 1e-6 of the length
    reached = np.array([_quad_length(curve, times[0], x) if x > times[0] else 0.0 for x in t_new])
    target = total * (t - times[0]) / (times[-1] - times[0])
    assert np.abs(reached - target).max() <= 1e-6 * total


def test_constant_speed_skips_a_standing_segment():
    """A repeated key makes a zero-length segment: re-timed samples never sit inside it."""
    times = np.array([0.0, 1.0, 2.0, 3.0])
    points = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0], [3.0, 0, 0]])
    curve = linear(times, points)
    t_new = constant_speed_times(curve, np.linspace(0, 3, 301))
    assert not np.any((t_new > 1.0 + MATH) & (t_new < 2.0 - MATH))
    x = curve.position(t_new)[:, 0]
    np.testing.assert_allclose(x, np.linspace(0, 3, 301), atol=1e-6 * 3)


def test_constant_speed_closed_wraps_and_zero_length():
    times, points = _keys(closed=True)
    curve = catmull_rom(times, points, closed=True)
    t = np.linspace(times[0], times[-1], 50)[1:-1]  # interior: an exact period end may round either way
    period = times[-1] - times[0]
    np.testing.assert_allclose(constant_speed_times(curve, t + period), constant_speed_times(curve, t), atol=MATH)
    assert constant_speed_times(curve, times[0] + 2 * period)[0] == pytest.approx(times[-1])  # period end stays end
    still = linear(times, np.zeros((times.size, 2)))
    np.testing.assert_allclose(constant_speed_times(still, t), t)


def test_constant_speed_errors():
    times, points = _keys()
    curve = bspline(times, points)
    with pytest.raises(ValueError, match="tol must be a positive finite number"):
        constant_speed_times(curve, times, tol=0.0)
    with pytest.raises(ValueError, match="outside the time span"):
        constant_speed_times(curve, [times[-1] + 1.0])
    with pytest.raises(ValueError, match="t contains NaN"):
        constant_speed_times(curve, [np.nan])


@settings(derandomize=True, deadline=None, max_examples=25)
@given(n=st.integers(2, 10), seed=st.integers(0, 2**31 - 1), approximating=st.booleans())
def test_property_constant_speed(n, seed, approximating):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.1, 2.0, n))
    points = rng.uniform(-5, 5, size=(n, 3))
    curve = bezier_curve(times, points) if approximating else catmull_rom(times, points)
    t = np.linspace(times[0], times[-1], 20_001)
    steps = _step_lengths(curve, constant_speed_times(curve, t, tol=1e-11))
    np.testing.assert_allclose(steps, steps.mean(), rtol=SPEED_RTOL)
