"""Key-frame splines: scipy oracles, passing through keys, continuity (reported and measured), closed seams, errors."""

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline, CubicHermiteSpline, CubicSpline

from canned_animations.core import splines
from canned_animations.core.bezier import bezier
from canned_animations.core.splines import (
    APPROXIMATING,
    FAMILY_OPTIONS,
    INTERPOLATING,
    BezierCurve,
    CubicBezierChain,
    bezier_curve,
    bspline,
    cardinal,
    catmull_rom,
    key_distances,
    kochanek_bartels,
    linear,
    make_curve,
    natural,
)

MATH = 1e-9  # pure math (positions, oracle agreement, junction gaps), relative to the key scale
FD_STEP = 1e-7  # seconds; central differences across a junction
# Error of the central difference at a C1 (not C2) junction: step |acceleration jump| / 4 <= step max|P''| / 2, plus
# rounding eps |P| / step ~ 1e-8; the bound used is FD_STEP max|P''| + FD_ROUNDING max|P'|.
FD_ROUNDING = 1e-7
JUMP_MIN = 1e-3  # a deliberate velocity jump (KB continuity, linear) is at least this (units/s) on random keys
# KB corner test: velocities sampled this far (s) after / before the key turn by at most step max|P''| / |P'|
# ~ 1e-7 * 10 / 0.5 rad ~ 1e-4 degrees away from the key's one-sided tangent (0 for C = -1: straight pieces)
CORNER_STEP = 1e-7
CORNER_ANGLE_TOL_DEG = 1e-3
AWAY_MIN = 1e-3  # approximating curves miss inner random keys by at least this much
SEED = 1234

C1_FAMILIES = ["catmull_rom", "cardinal", "kochanek_bartels", "natural", "bspline"]
OPTIONS = {"cardinal": {"tension": 0.3}, "kochanek_bartels": {"tension": 0.2, "bias": -0.4}}


def _keys(n=7, d=3, seed=SEED, closed=False):
    rng = np.random.default_rng(seed + n + 100 * d)
    times = np.cumsum(rng.uniform(0.2, 1.5, n)) - 0.5  # non-uniform spacing on purpose
    points = rng.uniform(-3, 3, size=(n, d))
    if closed:
        points[-1] = points[0]
    return times, points


def _curve(family, times, points, closed=False):
    return make_curve(family, times, points, closed=closed, **OPTIONS.get(family, {}))


def _dense(times, m=2001):
    return np.linspace(times[0], times[-1], m)


def _cr_tangents(times, points, closed):
    """Catmull-Rom tangents written out independently of the module (explicit neighbours)."""
    n = len(times)
    m = np.empty_like(points)
    for i in range(n):
        if 0 < i < n - 1:
            m[i] = (points[i + 1] - points[i - 1]) / (times[i + 1] - times[i - 1])
        elif closed:  # wrap-around: key n-2 (one period earlier) before key 0, key 1 (one period later) after n-1
            period = times[-1] - times[0]
            m[i] = (points[1] - points[-2]) / (times[1] + period - times[-2])
        elif i == 0:
            m[i] = (points[1] - points[0]) / (times[1] - times[0])
        else:
            m[i] = (points[-1] - points[-2]) / (times[-1] - times[-2])
    return m


# ---------------------------------------------------------------------------------------------------------------------
# oracles


@pytest.mark.parametrize("closed", [False, True])
def test_catmull_rom_matches_scipy_hermite(closed):
    times, points = _keys(closed=closed)
    curve = catmull_rom(times, points, closed=closed)
    oracle = CubicHermiteSpline(times, points, _cr_tangents(times, points, closed))
    t = _dense(times)[:-1] if closed else _dense(times)  # closed: the end wraps to the start (P'' jumps there)
    for k in range(3):
        np.testing.assert_allclose(curve.evaluate(t, derivative=k), oracle(t, k), rtol=0, atol=MATH * 10**k)


def test_hermite_with_one_tangent_per_key_matches_scipy():
    times, points = _keys()
    tangents = np.random.default_rng(SEED).normal(size=points.shape)
    chain = splines.hermite(times, points, in_tangents=tangents, out_tangents=tangents, family="mine")
    oracle = CubicHermiteSpline(times, points, tangents)
    t = _dense(times)
    for k in range(2):
        np.testing.assert_allclose(chain.evaluate(t, derivative=k), oracle(t, k), rtol=0, atol=MATH * 10**k)
    assert chain.family == "mine" and chain.passes_through_keys


@pytest.mark.parametrize("closed", [False, True])
def test_hermite_arrives_and_leaves_each_key_with_its_own_tangent(closed):
    times, points = _keys(closed=closed)
    gen = np.random.default_rng(SEED + 1)
    arrive, leave = gen.normal(size=points.shape), gen.normal(size=points.shape)
    chain = splines.hermite(times, points, in_tangents=arrive, out_tangents=leave, closed=closed)
    h = np.diff(times)[:, None]
    cp = chain.control_points
    np.testing.assert_allclose(3.0 * (cp[:, 1] - cp[:, 0]) / h, leave[:-1], rtol=0, atol=MATH)
    np.testing.assert_allclose(3.0 * (cp[:, 3] - cp[:, 2]) / h, arrive[1:], rtol=0, atol=MATH)
    assert len(chain.continuity()) == len(times) - 2 + closed
    assert min(j.velocity_jump for j in chain.continuity()) > JUMP_MIN  # broken tangents: a jump at every key


@pytest.mark.parametrize(
    ("tangents", "match"),
    [
        ({"in_tangents": np.zeros((6, 3))}, r"in_tangents must have the shape of points \(7, 3\)"),
        ({"out_tangents": np.zeros((7, 2))}, r"out_tangents must have the shape of points \(7, 3\)"),
        ({"out_tangents": np.full((7, 3), np.nan)}, "out_tangents contain NaN or inf"),
        ({"in_tangents": [["a"] * 3] * 7}, "in_tangents must hold real numbers"),
    ],
)
def test_hermite_refuses_bad_tangents(tangents, match):
    times, points = _keys()
    given = {"in_tangents": np.zeros((7, 3)), "out_tangents": np.zeros((7, 3)), **tangents}
    with pytest.raises((ValueError, TypeError), match=match):
        splines.hermite(times, points, **given)


@pytest.mark.parametrize("closed", [False, True])
def test_neighbour_slopes_are_the_chords_around_each_key(closed):
    times, points = _keys(closed=closed)
    slopes = splines.neighbour_slopes(times, points, closed=closed)
    chords, spans = np.diff(points, axis=0) / np.diff(times)[:, None], np.diff(times)[:, None]
    before, after = (chords[-1], chords[0]) if closed else (chords[0], chords[-1])  # at the first key / the last
    np.testing.assert_array_equal(slopes.v_prev, np.vstack([before, chords]))
    np.testing.assert_array_equal(slopes.v_next, np.vstack([chords, after]))
    np.testing.assert_array_equal(slopes.h_prev[1:], spans)
    np.testing.assert_array_equal(slopes.h_next[:-1], spans)
    with pytest.raises(ValueError, match="strictly increasing"):
        splines.neighbour_slopes(times[::-1], points, closed=closed)


@pytest.mark.parametrize("tension", [-0.5, 0.0, 0.4, 1.0])
def test_cardinal_scales_catmull_rom_tangents(tension):
    times, points = _keys()
    oracle = CubicHermiteSpline(times, points, (1 - tension) * _cr_tangents(times, points, False))
    t = _dense(times)
    np.testing.assert_allclose(cardinal(times, points, tension=tension).position(t), oracle(t), atol=MATH)


@pytest.mark.parametrize("closed", [False, True])
def test_natural_matches_scipy_cubic_spline(closed):
    times, points = _keys(closed=closed)
    curve = natural(times, points, closed=closed)
    oracle = CubicSpline(times, points, bc_type="periodic" if closed else "natural")
    t = _dense(times)[:-1] if closed else _dense(times)  # scipy wraps the end to the start; the 3rd derivative jumps
    for k in range(4):
        np.testing.assert_allclose(curve.evaluate(t, derivative=k), oracle(t, k), rtol=0, atol=MATH * 10**k)


@pytest.mark.parametrize("n", [3, 4, 5, 12])
def test_natural_periodic_small_and_large(n):
    times, points = _keys(n=n, closed=True)
    t = _dense(times)
    np.testing.assert_allclose(
        natural(times, points, closed=True).position(t), CubicSpline(times, points, bc_type="periodic")(t), atol=MATH
    )


@pytest.mark.parametrize("n", [4, 5, 6, 9, 15])
def test_bspline_matches_scipy_with_averaged_knots(n):
    times, points = _keys(n=n)
    interior = [(times[j] + times[j + 1] + times[j + 2]) / 3 for j in range(1, n - 3)]
    knots = np.r_[[times[0]] * 4, interior, [times[-1]] * 4]
    curve = bspline(times, points)
    assert isinstance(curve, CubicBezierChain)
    np.testing.assert_allclose(curve.times, np.unique(knots), atol=0)
    oracle = BSpline(knots, points, 3)
    t = _dense(times)
    for k in range(3):
        np.testing.assert_allclose(curve.evaluate(t, derivative=k), oracle(t, k), rtol=0, atol=MATH * 10**k)


@pytest.mark.parametrize("n", [2, 3])
def test_bspline_few_keys_is_the_lower_degree_bezier(n):
    times, points = _keys(n=n)
    oracle = BSpline(np.r_[[times[0]] * n, [times[-1]] * n], points, n - 1)  # clamped, degree n-1, no interior knot
    t = _dense(times)
    curve = bspline(times, points)
    assert curve.control_points.shape == (1, 4, 3)
    np.testing.assert_allclose(curve.position(t), oracle(t), atol=MATH)


@pytest.mark.parametrize("n", [3, 4, 7])
def test_closed_bspline_matches_scipy_periodic_knots(n):
    """Documented choice: knots at the key times, extended by the period; control point j is key j (cyclic)."""
    times, points = _keys(n=n, closed=True)
    q, period = n - 1, times[-1] - times[0]
    j = np.arange(-3, q + 4)
    knots = times[j % q] + period * (j // q)
    oracle = BSpline(knots, points[np.arange(-1, q + 2) % q], 3)
    t = _dense(times)
    curve = bspline(times, points, closed=True)
    np.testing.assert_allclose(curve.times, times, atol=MATH)
    for k in range(3):
        np.testing.assert_allclose(curve.evaluate(t, derivative=k), oracle(t, k), rtol=0, atol=MATH * 10**k)


def test_linear_is_numpy_interp():
    times, points = _keys()
    t = _dense(times)
    expected = np.stack([np.interp(t, times, points[:, i]) for i in range(points.shape[1])], axis=1)
    np.testing.assert_allclose(linear(times, points).position(t), expected, atol=MATH)


def test_kochanek_bartels_defaults_are_catmull_rom_and_tension_is_cardinal():
    times, points = _keys()
    t = _dense(times)
    np.testing.assert_allclose(
        kochanek_bartels(times, points).position(t), catmull_rom(times, points).position(t), atol=MATH
    )
    for closed in (False, True):  # the same tangents, bit for bit, open and closed
        key_times, key_points = _keys(closed=closed)
        np.testing.assert_array_equal(
            kochanek_bartels(key_times, key_points, closed=closed).control_points,
            catmull_rom(key_times, key_points, closed=closed).control_points,
        )
    np.testing.assert_allclose(
        kochanek_bartels(times, points, tension=0.6).position(t),
        cardinal(times, points, tension=0.6).position(t),
        atol=MATH,
    )


def _published_tcb(points, i, tension, continuity, bias):
    """Kochanek & Bartels (1984) tangents at inner key i for unit spacing, per frame, written out as published:
    source (outgoing, start of segment i) and destination (incoming, end of segment i-1)."""
    t, c, b = tension, continuity, bias
    d_prev, d_next = points[i] - points[i - 1], points[i + 1] - points[i]
    source = (1 - t) * (1 + b) * (1 + c) / 2 * d_prev + (1 - t) * (1 - b) * (1 - c) / 2 * d_next
    destination = (1 - t) * (1 + b) * (1 - c) / 2 * d_prev + (1 - t) * (1 - b) * (1 + c) / 2 * d_next
    return source, destination


def test_kochanek_bartels_uniform_spacing_is_the_classic_tcb():
    """Unit spacing: the paper's per-frame tangents (no spacing adjustment) are per-second tangents."""
    times = np.arange(6.0)
    _, points = _keys(n=6)
    tt, cc, bb = 0.3, 0.5, -0.2
    curve = kochanek_bartels(times, points, tension=tt, continuity=cc, bias=bb)
    cp = curve.control_points
    for i in range(1, len(times) - 1):
        source, destination = _published_tcb(points, i, tt, cc, bb)
        np.testing.assert_allclose(3 * (cp[i, 1] - cp[i, 0]), source, atol=MATH)  # leaving key i
        np.testing.assert_allclose(3 * (cp[i - 1, 3] - cp[i - 1, 2]), destination, atol=MATH)  # arriving at key i


def _angle_deg(u, v):
    return float(np.degrees(np.arctan2(abs(u[0] * v[1] - u[1] * v[0]), u @ v)))


@pytest.mark.parametrize(("tension", "bias"), [(0.0, 0.0), (0.3, -0.4)])
@pytest.mark.parametrize("continuity", [-1.0, 1.0])
def test_kochanek_bartels_continuity_minus_one_is_a_corner(continuity, tension, bias):
    """C = -1: arrive at key 1 along the previous chord, leave along the next one; C = +1: the inverted corner."""
    times = np.array([0.0, 1.0, 2.5, 3.2])  # non-uniform: the directions do not depend on the spacing
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.5]])
    curve = kochanek_bartels(times, points, continuity=continuity, tension=tension, bias=bias)
    prev_chord, next_chord = points[1] - points[0], points[2] - points[1]
    leaving = curve.velocity([times[1] + CORNER_STEP])[0]
    arriving = curve.velocity([times[1] - CORNER_STEP])[0]
    if continuity < 0:
        assert _angle_deg(leaving, next_chord) < CORNER_ANGLE_TOL_DEG
        assert _angle_deg(arriving, prev_chord) < CORNER_ANGLE_TOL_DEG
    else:
        assert _angle_deg(leaving, prev_chord) < CORNER_ANGLE_TOL_DEG
        assert _angle_deg(arriving, next_chord) < CORNER_ANGLE_TOL_DEG
    assert abs(curve.continuity()[0].direction_angle_deg - 90.0) < CORNER_ANGLE_TOL_DEG  # the chords' angle


def test_bezier_curve_is_one_bezier_over_the_span():
    times, points = _keys(n=6)
    curve = bezier_curve(times, points)
    assert isinstance(curve, BezierCurve) and curve.family == "bezier" and not curve.passes_through_keys
    t = _dense(times)
    span = times[-1] - times[0]
    np.testing.assert_allclose(curve.position(t), bezier(points, (t - times[0]) / span), atol=MATH)
    inner = t[1:-1]
    fd = _fd_velocity_at(curve, inner)  # smooth inside: error O(step^2) + rounding
    np.testing.assert_allclose(curve.velocity(inner), fd, atol=FD_ROUNDING * np.abs(fd).max())


# ---------------------------------------------------------------------------------------------------------------------
# passing through keys, continuity, seams


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("family", sorted(INTERPOLATING))
def test_interpolating_passes_through_keys(family, closed):
    times, points = _keys(closed=closed)
    curve = _curve(family, times, points, closed)
    assert curve.passes_through_keys and curve.family == family and curve.closed == closed
    assert key_distances(curve, times, points).max() < MATH


def _fd_velocity_at(curve, t):
    return (curve.position(t + FD_STEP) - curve.position(t - FD_STEP)) / (2 * FD_STEP)


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("family", C1_FAMILIES)
def test_c1_reported_and_measured(family, closed):
    times, points = _keys(closed=closed)
    curve = _curve(family, times, points, closed)
    junctions = curve.continuity()
    inner = curve.times[1:-1]
    assert len(junctions) == len(inner) + (1 if closed else 0)
    vscale = np.abs(curve.velocity(_dense(times))).max()
    fd_tol = FD_STEP * np.abs(curve.acceleration(_dense(times))).max() + FD_ROUNDING * vscale
    for j in junctions:
        assert j.position_gap < MATH
        assert j.velocity_jump < MATH * vscale
        assert j.direction_angle_deg < 1e-6
    # measured: the central difference across a junction equals the one-sided (right-piece) velocity only if C1
    probe = inner if not closed else np.append(inner, times[0] + 1e-12)  # seam probed through the wrap
    np.testing.assert_allclose(_fd_velocity_at(curve, probe), curve.velocity(probe), atol=fd_tol)


@pytest.mark.parametrize("family", ["natural", "bspline"])
@pytest.mark.parametrize("closed", [False, True])
def test_c2_families_have_continuous_acceleration(family, closed):
    times, points = _keys(closed=closed)
    curve = make_curve(family, times, points, closed=closed)
    cp, h = curve.control_points, np.diff(curve.times)[:, None]
    acc_end = 6 * (cp[:, 3] - 2 * cp[:, 2] + cp[:, 1]) / h**2
    acc_start = 6 * (cp[:, 0] - 2 * cp[:, 1] + cp[:, 2]) / h**2
    scale = np.abs(acc_end).max()
    np.testing.assert_allclose(acc_end[:-1], acc_start[1:], atol=MATH * scale)
    if closed:
        np.testing.assert_allclose(acc_end[-1], acc_start[0], atol=MATH * scale)


@pytest.mark.parametrize("family", sorted(INTERPOLATING) + sorted(APPROXIMATING))
def test_closed_seam_continuous_and_periodic(family):
    times, points = _keys(closed=True)
    curve = _curve(family, times, points, closed=True)
    seam = curve.continuity()[-1]
    assert seam.time == pytest.approx(times[-1])
    assert seam.position_gap < MATH
    if family in C1_FAMILIES:
        assert seam.velocity_jump < MATH * np.abs(curve.velocity(_dense(times))).max()
    period = times[-1] - times[0]
    t = np.linspace(times[0], times[-1], 301)
    np.testing.assert_allclose(curve.position(t + period), curve.position(t), atol=MATH)
    np.testing.assert_allclose(curve.position(t - 3 * period), curve.position(t), atol=MATH)
    # just before and just after the seam are close (C0 across the seam, through the wrap)
    eps = 1e-7
    gap = np.linalg.norm(curve.position(times[-1] - eps) - curve.position(times[-1] + eps))
    assert gap < 2 * eps * np.abs(curve.velocity(_dense(times))).max() + MATH


@pytest.mark.parametrize("closed", [False, True])
def test_kochanek_bartels_continuity_breaks_c1(closed):
    times, points = _keys(closed=closed)
    smooth = kochanek_bartels(times, points, closed=closed)
    broken = kochanek_bartels(times, points, closed=closed, continuity=0.6)
    assert max(j.velocity_jump for j in smooth.continuity()) < MATH * 100
    jumps = [j.velocity_jump for j in broken.continuity()]
    assert min(jumps) > JUMP_MIN
    assert key_distances(broken, times, points).max() < MATH  # still interpolating
    inner = broken.times[1:-1]
    # measured: the central difference is the mean of the two one-sided velocities, not the right-hand one
    gap = np.linalg.norm(_fd_velocity_at(broken, inner) - broken.velocity(inner), axis=1)
    fd_tol = FD_STEP * np.abs(broken.acceleration(_dense(times))).max() + FD_ROUNDING * np.abs(points).max()
    assert fd_tol < JUMP_MIN / 10
    assert gap.min() > JUMP_MIN / 2 - fd_tol


def test_linear_reports_velocity_jumps():
    times, points = _keys()
    assert min(j.velocity_jump for j in linear(times, points).continuity()) > JUMP_MIN


@pytest.mark.parametrize("family", sorted(APPROXIMATING))
def test_approximating_hits_ends_and_misses_inner_keys(family):
    times, points = _keys(n=7)
    curve = make_curve(family, times, points)
    assert not curve.passes_through_keys
    dist = key_distances(curve, times, points)
    assert dist[0] < MATH and dist[-1] < MATH
    assert dist[1:-1].min() > AWAY_MIN


def test_bspline_fewer_keys_hit_ends():
    for n in (2, 3):
        times, points = _keys(n=n)
        dist = key_distances(bspline(times, points), times, points)
        assert dist[0] < MATH and dist[-1] < MATH


@settings(derandomize=True, deadline=None, max_examples=40)
@given(
    family=st.sampled_from(sorted(INTERPOLATING)),
    n=st.integers(2, 12),
    d=st.integers(1, 3),
    closed=st.booleans(),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_random_keys_pass_through_and_c1(family, n, d, closed, seed):
    if closed and n < 3:
        n = 3
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.05, 3.0, n))
    points = rng.uniform(-100, 100, size=(n, d))
    if closed:
        points[-1] = points[0]
    curve = _curve(family, times, points, closed)
    scale = np.abs(points).max()
    assert key_distances(curve, times, points).max() < MATH * scale
    if family in C1_FAMILIES:
        vscale = max(np.abs(curve.velocity(_dense(times, 501))).max(), 1.0)
        assert all(j.velocity_jump < MATH * vscale for j in curve.continuity())


@settings(derandomize=True, deadline=None, max_examples=25)
@given(n=st.integers(4, 20), seed=st.integers(0, 2**31 - 1))
def test_property_bspline_matches_scipy(n, seed):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.05, 3.0, n))
    points = rng.uniform(-10, 10, size=(n, 2))
    interior = (times[1:-3] + times[2:-2] + times[3:-1]) / 3
    oracle = BSpline(np.r_[[times[0]] * 4, interior, [times[-1]] * 4], points, 3)
    t = _dense(times, 301)
    np.testing.assert_allclose(bspline(times, points).position(t), oracle(t), atol=MATH * 10)


@settings(derandomize=True, deadline=None, max_examples=30)
@given(
    pieces=st.integers(1, 40),
    uneven=st.booleans(),
    derivative=st.integers(0, 3),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_evaluation_paths_agree(pieces, uneven, derivative, seed):
    """Sorted t (piece slices), unsorted t (bucket lookup, or binary search for very uneven pieces) and a per-piece
    reference from the control points agree, also exactly at and one ulp around the piece times."""
    rng = np.random.default_rng(seed)
    spans = rng.uniform(0.1, 1.0, pieces)
    if uneven and pieces >= 12:  # a run of 10 tiny pieces: more boundaries in one bucket than the lookup steps
        start = rng.integers(pieces - 10)
        spans[start : start + 10] *= 1e-7
    times = np.concatenate([[0.0], np.cumsum(spans)])
    points = rng.uniform(-5, 5, size=(pieces + 1, 2))
    curve = catmull_rom(times, points)
    assert (curve._buckets is None) == (uneven and pieces >= 12)  # both lookups are exercised
    around = [times, np.nextafter(times[1:], -np.inf), np.nextafter(times[:-1], np.inf)]
    t = np.concatenate([rng.uniform(times[0], times[-1], 512 * pieces + 7), *around])  # enough for the slice path
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, pieces - 1)
    u = (t - times[k]) / np.diff(times)[k]
    cp = curve.control_points[k]
    # reference: the hodograph of each piece, evaluated in u, scaled by 1 / h^derivative
    q = cp
    for _ in range(derivative):
        q = (q.shape[1] - 1) * np.diff(q, axis=1)
    deg = q.shape[1] - 1
    ref = sum(comb(deg, i) * (u**i * (1 - u) ** (deg - i))[:, None] * q[:, i] for i in range(deg + 1))
    ref = ref / np.diff(times)[k][:, None] ** derivative
    scale = max(np.abs(ref).max(), 1.0)
    order = np.argsort(t, kind="stable")
    sorted_eval = np.empty_like(ref)
    sorted_eval[order] = curve.evaluate(t[order], derivative=derivative)
    np.testing.assert_allclose(curve.evaluate(t, derivative=derivative), ref, rtol=0, atol=MATH * scale)
    np.testing.assert_allclose(sorted_eval, ref, rtol=0, atol=MATH * scale)


# ---------------------------------------------------------------------------------------------------------------------
# interface


def test_registries_and_options():
    assert set(INTERPOLATING) == {"linear", "catmull_rom", "cardinal", "kochanek_bartels", "natural"}
    assert set(APPROXIMATING) == {"bezier", "bspline"}
    assert set(FAMILY_OPTIONS) == set(INTERPOLATING) | set(APPROXIMATING)
    assert FAMILY_OPTIONS["kochanek_bartels"] == {"tension", "continuity", "bias"}
    times, points = _keys()
    alias = make_curve("bezier_curve", times, points)
    np.testing.assert_allclose(alias.control_points, make_curve("bezier", times, points).control_points)


def test_make_curve_errors_list_valid_names():
    times, points = _keys()
    with pytest.raises(ValueError, match=r"unknown curve family 'spiral'.*catmull_rom.*bspline"):
        make_curve("spiral", times, points)
    with pytest.raises(ValueError, match=r"unknown option\(s\) bias for curve family 'cardinal' \(valid: tension\)"):
        make_curve("cardinal", times, points, bias=0.2)
    with pytest.raises(ValueError, match=r"valid: none"):
        make_curve("natural", times, points, tension=0.2)


def test_evaluate_shapes_and_span():
    times, points = _keys(d=2)
    curve = catmull_rom(times, points)
    assert curve.position(times[2]).shape == (1, 2)
    assert curve.evaluate(_dense(times, 7), derivative=5).shape == (7, 2)
    assert np.all(curve.evaluate(_dense(times, 7), derivative=4) == 0)
    np.testing.assert_allclose(curve.position(times[-1] + 5e-10), points[-1:], atol=MATH)  # clamped within 1e-9
    with pytest.raises(ValueError, match="outside the curve's time span"):
        curve.position(times[-1] + 1e-6)
    with pytest.raises(ValueError, match="outside the curve's time span"):
        bezier_curve(times, points).position(times[0] - 1.0)
    with pytest.raises(ValueError, match="derivative must be a non-negative integer"):
        curve.evaluate(times, derivative=-1)
    with pytest.raises(ValueError, match="t contains NaN"):
        curve.position([np.nan])
    with pytest.raises(ValueError, match="t is empty"):
        curve.position([])
    with pytest.raises(AttributeError):
        curve.closed = True  # frozen
    assert not curve.control_points.flags.writeable


BAD_KEYS = [
    (np.array([0.0]), np.zeros((1, 3)), "at least 2 keys"),
    (np.array([0.0, 1.0, 1.0]), np.zeros((3, 3)), "strictly increasing"),
    (np.array([0.0, 2.0, 1.0]), np.zeros((3, 3)), "strictly increasing"),
    (np.array([0.0, np.nan]), np.zeros((2, 3)), "times contain NaN or inf"),
    (np.array([0.0, 1.0]), np.array([[0.0, 0, 0], [np.inf, 0, 0]]), "points contain NaN or inf"),
    (np.array([0.0, 1.0, 2.0]), np.zeros((2, 3)), "mismatched shapes"),
    (np.array([0.0, 1.0]), np.zeros(2), "points must be a 2-D"),
    (np.zeros((2, 2)), np.zeros((2, 3)), "times must be a 1-D"),
]


@pytest.mark.parametrize("family", sorted(INTERPOLATING) + sorted(APPROXIMATING))
@pytest.mark.parametrize(("times", "points", "match"), BAD_KEYS)
def test_bad_keys(family, times, points, match):
    with pytest.raises(ValueError, match=match):
        make_curve(family, times, points)


@pytest.mark.parametrize("family", sorted(INTERPOLATING) + sorted(APPROXIMATING))
def test_bad_closed_keys(family):
    times, points = _keys()
    with pytest.raises(ValueError, match=r"points\[-1\] != points\[0\]"):
        make_curve(family, times, points, closed=True)
    with pytest.raises(ValueError, match="closed curve needs at least 3 keys"):
        make_curve(family, times[:2], np.zeros((2, 3)), closed=True)


@pytest.mark.parametrize("option", ["tension", "continuity", "bias"])
@pytest.mark.parametrize("value", [np.nan, np.inf, "soft"])
def test_bad_options(option, value):
    times, points = _keys()
    match = f"{option} must be (finite|a number)"
    with pytest.raises(ValueError, match=match):
        kochanek_bartels(times, points, **{option: value})
    if option == "tension":
        with pytest.raises(ValueError, match=match):
            cardinal(times, points, tension=value)


def test_bad_chain_construction():
    with pytest.raises(ValueError, match="strictly increasing"):
        CubicBezierChain(np.array([0.0, 0.0]), np.zeros((1, 4, 2)))
    with pytest.raises(ValueError, match=r"must have shape \(2, 4, d\)"):
        CubicBezierChain(np.array([0.0, 1.0, 2.0]), np.zeros((1, 4, 2)))
    with pytest.raises(ValueError, match="t0 < t1"):
        BezierCurve(np.zeros((3, 2)), 1.0, 1.0)
    with pytest.raises(ValueError, match="last control point must equal the first"):
        BezierCurve(np.eye(3), 0.0, 1.0, closed=True)
    assert splines.TIME_TOLERANCE == 1e-9
