"""Numeric limits of the core (issue 15, items 4 and 7): finite input never gives NaN / inf, OverflowError or a
non-unit quaternion; non-numeric input is a TypeError, unrepresentable results a ValueError; high orders stay
accurate; constructors and arc length stay linear in the number of keys. Public API only."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from canned_animations.core import rotations as R
from canned_animations.core.bezier import bernstein_basis, bezier, bezier_derivative, de_casteljau, hodograph
from canned_animations.core.splines import INTERPOLATING, bezier_curve, bspline, catmull_rom, make_curve
from canned_animations.core.timing import arc_length, constant_speed_times, ease, retime_segments

UNIT_TOL = 1e-12  # |norm - 1| of normalised results, and agreement with the result on the pre-scaled input
HEMISPHERE_MIN = 1e-9  # |q0 . q1| below this leaves slerp's short-arc choice to rounding: not a well-posed case
CASTELJAU_RTOL = 1e-12  # bezier vs de_casteljau at order 200, relative to the largest control point
EXACT_RTOL = 1e-9  # bezier at order 1000 vs exact rational evaluation, relative to the largest control point
BASIS_SUM_TOL = 1e-12  # partition of unity of a high-order Bernstein basis
SPLINE_RTOL = 1e-12  # bspline vs scipy's BSpline, relative to the largest key coordinate
KEY_RTOL = 1e-9  # interpolating curves through their keys at extreme scales, relative to the key scale
# Arc length of a curve near t = 1.1e6 s with keys 1e-4 s apart, against the same curve moved to t = 0: the times
# themselves are only known to eps * 1.1e6 = 2.4e-10 s, i.e. ~1e-6 of a key spacing.
OFFSET_LENGTH_RTOL = 1e-6
LINEAR_WORK_RATIO = 12.0  # 10x the keys may cost at most this much more work (linear, with a little slack)
SEED = 15_007

EXTREME_T0 = 1.1e6 - 1.0  # seconds: keys near the largest times, ...
EXTREME_SPACING = (1e-4, 2e-4)  # ... the shortest spacings ...
EXTREME_COORD = 1e6  # ... and the largest coordinates of the audit


def _extreme_keys(n, *, d=3, closed=False, seed=SEED):
    rng = np.random.default_rng(seed + n)
    times = EXTREME_T0 + np.cumsum(rng.uniform(*EXTREME_SPACING, n))
    points = rng.uniform(-EXTREME_COORD, EXTREME_COORD, (n, d))
    if closed:
        points[-1] = points[0]
    return times, points


# ---------------------------------------------------------------------------------------------------------------------
# rotations: components anywhere in float64's range

_MANTISSA = st.tuples(st.sampled_from([-1.0, 1.0]), st.floats(1e-3, 1.0)).map(lambda sm: sm[0] * sm[1])
_EXPONENT = st.integers(-300, 300)
_QUAT = st.tuples(*[st.tuples(_MANTISSA, _EXPONENT)] * 4).map(lambda c: np.array([m * 10.0**e for m, e in c]))


def _prescaled(q):
    return q / np.abs(q).max(axis=-1, keepdims=True)


def _assert_unit(q):
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=UNIT_TOL)


@settings(derandomize=True, deadline=None, max_examples=300)
@given(q0=_QUAT, q1=_QUAT, t=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=5))
def test_property_slerp_of_any_magnitude_is_unit_and_scale_free(q0, q1, t):
    assume(abs(R.dot(R.normalize(q0), R.normalize(q1))) > HEMISPHERE_MIN)
    out = R.slerp(q0, q1, t)
    _assert_unit(out)
    np.testing.assert_allclose(out, R.slerp(_prescaled(q0), _prescaled(q1), t), rtol=0, atol=UNIT_TOL)


@settings(derandomize=True, deadline=None, max_examples=200)
@given(q=_QUAT)
def test_property_normalising_functions_are_scale_free(q):
    unit = R.normalize(_prescaled(q))
    _assert_unit(R.normalize(q))
    np.testing.assert_allclose(R.normalize(q), unit, rtol=0, atol=UNIT_TOL)
    np.testing.assert_allclose(R.to_matrix(q), R.to_matrix(unit), rtol=0, atol=UNIT_TOL)
    np.testing.assert_allclose(R.log(q)[1:], R.log(unit)[1:], rtol=0, atol=UNIT_TOL)
    axis, angle = R.to_axis_angle(q)
    axis_u, angle_u = R.to_axis_angle(unit)
    np.testing.assert_allclose(np.append(axis, angle), np.append(axis_u, angle_u), rtol=0, atol=UNIT_TOL)
    back = R.from_matrix(R.to_matrix(q))
    _assert_unit(back)
    assert R.angle_between(back, unit) < math.sqrt(UNIT_TOL)  # atan2 of a ~1e-16 residue: sqrt-sized at worst


@settings(derandomize=True, deadline=None, max_examples=60)
@given(seed=st.integers(0, 2**31 - 1), mode=st.sampled_from(["slerp", "squad", "euler", "euler_shortest"]))
def test_property_key_series_of_any_magnitude(seed, mode):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.1, 1.0, 6))
    keys = rng.normal(size=(6, 4))
    scaled = keys * 10.0 ** rng.integers(-300, 301, size=(6, 1)).astype(float)
    t = np.linspace(times[0], times[-1], 41)
    out = R.interpolate_keys(times, scaled, t, mode=mode)
    _assert_unit(out)
    np.testing.assert_allclose(out, R.interpolate_keys(times, keys, t, mode=mode), rtol=0, atol=UNIT_TOL)


@pytest.mark.parametrize("scale", [1e-300, 1e-200, 1e-160, 1e154, 1e160, 1e200, 1e300, 1.7e308])
def test_slerp_at_extreme_scales(scale):
    """Components from 5e-324 to 1.7e308: the norm used to overflow from 1e154 on (NaN) and underflow below 1e-154."""
    half_turn = np.array([math.cos(math.pi / 8), math.sin(math.pi / 8), 0.0, 0.0])  # halfway from 1 to (1, 1, 0, 0)
    out = R.slerp(np.array([scale, 0.0, 0.0, 0.0]), np.array([scale, scale, 0.0, 0.0]), [0.5])
    np.testing.assert_allclose(out[0], half_turn, rtol=0, atol=UNIT_TOL)
    for fn in (R.normalize, lambda q: R.slerp_keys([0.0, 1.0], np.stack([q, q]), [0.5])[0]):
        np.testing.assert_allclose(fn(np.array([scale, scale, 0.0, 0.0])), [2**-0.5, 2**-0.5, 0, 0], atol=UNIT_TOL)


def test_unrepresentable_rotation_results_raise_value_errors():
    cases = [
        (lambda: R.normalize(np.zeros(4)), "zero quaternion"),
        (lambda: R.slerp([0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], 0.5), "zero quaternion"),
        (lambda: R.slerp_keys([0.0, 1.0], [[1.0, 0, 0, 0], [0.0, 0, 0, 0]], [0.5]), "zero quaternion at key 1"),
        (lambda: R.inverse([1e-320, 0.0, 0.0, 0.0]), "too small to invert"),
        (lambda: R.norm([1.7e308] * 4), "norm exceeds"),
        (lambda: R.exp([800.0, 1.0, 0.0, 0.0]), "exp overflows"),
        (lambda: R.power([1e300, 1.0, 0.0, 0.0], 2.0), "overflows"),
        (lambda: R.multiply([1e200] * 4, [1e200] * 4), "overflows"),
        (lambda: R.dot([1e200] * 4, [1e200] * 4), "overflows"),
        (lambda: R.from_matrix(1.7e308 * np.eye(3)), "entries of magnitude"),
        (lambda: R.rotate_vectors(R.from_axis_angle([0, 0, 1.0], math.pi / 4), [1.7e308, 1.7e308, 0.0]), "overflow"),
        (lambda: R.angular_velocity([[1.0, 0, 0, 0], [0.0, 1, 0, 0]], 1e-310), "overflows"),
        (lambda: R.euler_keys_lerp([0.0, 1.0], [[0, 0, -1.7e308], [0, 0, 1.7e308]], [0.5]), "overflow"),
        (lambda: R.gimbal_proximity([0.0, 1e308, 0.0], "XYZ"), "too large"),
    ]
    for fn, match in cases:
        with pytest.raises(ValueError, match=match):
            fn()


def test_large_but_representable_rotation_results_are_exact():
    np.testing.assert_allclose(R.norm([3e200, 4e200, 0.0, 0.0]), 5e200, rtol=UNIT_TOL)
    np.testing.assert_allclose(R.inverse([2e300, 0.0, 0.0, 0.0]), [5e-301, 0, 0, 0], rtol=UNIT_TOL)
    np.testing.assert_allclose(R.log([1e300, 0.0, 0.0, 0.0])[0], 300 * math.log(10), rtol=UNIT_TOL)
    np.testing.assert_allclose(R.from_axis_angle([1e300, 0.0, 0.0], math.pi), [0, 1, 0, 0], atol=UNIT_TOL)
    flips = R.sign_continuity_flips([[1e200, 2e200, 0, 0], [1e200, -1e200, 0, 0], [1e-200, 0, 0, 0]])
    np.testing.assert_array_equal(flips, [1.0, -1.0, -1.0])  # dots of 1e400 / 1e-400 magnitude: signs still seen


@pytest.mark.parametrize(
    ("bad", "error", "match"),
    [
        ("abcd", TypeError, "strings"),
        ([1.0, 0.0, 0.0, None], TypeError, "None"),
        ([1.0, 0.0, 0.0, object()], TypeError, "object"),
        ([1.0, 0.0, 0.0, 1j], TypeError, "complex"),
        ([10**400, 0, 0, 0], ValueError, "float64"),
    ],
)
def test_rotations_refuse_non_numeric_and_huge_ints(bad, error, match):
    for fn in (
        R.normalize,
        lambda q: R.slerp(q, [1.0, 0, 0, 0], 0.5),
        lambda q: R.slerp_keys([0.0, 1.0], [q, q], [0.5]),
        R.to_matrix,
    ):
        with pytest.raises(error, match=match):
            fn(bad)


# ---------------------------------------------------------------------------------------------------------------------
# Bezier: high orders


def _exact_bezier(cp: np.ndarray, t: float) -> np.ndarray:
    """The Bezier polynomial at float t in exact rational arithmetic, rounded once: t = p / 2^k, 1 - t = q / 2^k and
    sum C(n, i) p^i q^(n-i) P_i in Python integers (the control points share one power-of-two denominator)."""
    n = cp.shape[0] - 1
    tf = Fraction(t)
    p, den = tf.numerator, tf.denominator
    q = den - p
    exact = [[Fraction(float(x)) for x in row] for row in cp]
    cden = max(x.denominator for row in exact for x in row)
    nums = [[int(x * cden) for x in row] for row in exact]
    acc = [0] * cp.shape[1]
    p_pow = [1]
    for _ in range(n):
        p_pow.append(p_pow[-1] * p)
    q_pow, binom = 1, 1  # q^(n-i), C(n, i) for i running down from n
    for i in range(n, -1, -1):
        w = binom * p_pow[i] * q_pow
        for k in range(cp.shape[1]):
            acc[k] += w * nums[i][k]
        q_pow *= q
        binom = binom * i // (n - i + 1)
    return np.array([float(Fraction(a, den**n * cden)) for a in acc])


def test_order_1000_with_coordinates_1e10_matches_exact_rationals():
    """Used to return inf / NaN: C(1000, 500) * 1e10 overflows and the power products underflow."""
    cp = np.random.default_rng(SEED).uniform(-1e10, 1e10, size=(1001, 2))
    t = np.array([0.0, 2.0**-20, 0.3, 0.5, 0.8125, 1.0])
    expected = np.array([_exact_bezier(cp, x) for x in t])
    got = bezier(cp, t)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, expected, rtol=0, atol=EXACT_RTOL * np.abs(cp).max())
    np.testing.assert_array_equal(got[[0, -1]], cp[[0, -1]])  # the end points exactly


@settings(derandomize=True, deadline=None, max_examples=10)
@given(seed=st.integers(0, 2**31 - 1), magnitude=st.sampled_from([1.0, 1e10, 1e100, 1e300]))
def test_property_order_200_matches_de_casteljau(seed, magnitude):
    rng = np.random.default_rng(seed)
    cp = rng.uniform(-magnitude, magnitude, size=(201, 3))
    t = np.concatenate([[0.0, 1.0, 1e-300, 1.0 - 2**-53], rng.uniform(size=12)])
    got = bezier(cp, t)
    np.testing.assert_allclose(got, de_casteljau(cp, t), rtol=0, atol=CASTELJAU_RTOL * np.abs(cp).max())
    q = hodograph(cp)
    np.testing.assert_allclose(
        bezier_derivative(cp, t), de_casteljau(q, t), rtol=0, atol=CASTELJAU_RTOL * np.abs(q).max()
    )


@pytest.mark.parametrize("n", [129, 1000, 5000])
def test_high_order_basis_is_a_partition_of_unity(n):
    basis = bernstein_basis(n, np.linspace(0.0, 1.0, 101))
    assert np.all(np.isfinite(basis)) and np.all(basis >= 0.0)
    np.testing.assert_allclose(basis.sum(axis=1), 1.0, rtol=0, atol=BASIS_SUM_TOL)
    np.testing.assert_array_equal(basis[0, :2], [1.0, 0.0])  # t = 0 and 1 exactly: no 0 * log 0 = NaN
    np.testing.assert_array_equal(basis[-1, -2:], [0.0, 1.0])


def test_coordinates_near_the_float64_limit():
    cp = np.array([[1.7e308, -1.7e308], [-1.7e308, 1.7e308], [1.7e308, 1.7e308]])
    out = bezier(cp, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(out[[0, 2]], cp[[0, 2]])
    np.testing.assert_allclose(out[1], [0.0, 0.85e308], rtol=1e-15)
    with pytest.raises(ValueError, match="overflows float64"):
        bezier_derivative(cp, 0.5)  # 2 (P1 - P0) is beyond float64


@pytest.mark.parametrize(
    ("cp", "error", "match"),
    [
        ([[10**400, 0], [0, 1]], ValueError, "float64"),
        ([[-(10**309), 0], [0, 1]], ValueError, "float64"),
        ([["a", 0], [1, 1]], TypeError, "strings"),
        ([[None, 0], [1, 1]], TypeError, "None"),
        ([[object(), 0], [1, 1]], TypeError, "object"),
    ],
)
def test_bezier_refuses_huge_ints_and_non_numbers(cp, error, match):
    for fn in (lambda c: bezier(c, 0.5), lambda c: bezier_derivative(c, 0.5), lambda c: de_casteljau(c, 0.5)):
        with pytest.raises(error, match=match):
            fn(cp)
    with pytest.raises(TypeError, match="strings"):
        bezier([[0.0], [1.0]], "0.5")


def test_ints_beyond_int64_but_within_float64_are_numbers():
    np.testing.assert_array_equal(bezier([[2**70, 0], [0, 1]], [0.0, 1.0]), [[2.0**70, 0.0], [0.0, 1.0]])


# ---------------------------------------------------------------------------------------------------------------------
# splines


def _averaged_knot_oracle(times, points):
    interior = (times[1:-3] + times[2:-2] + times[3:-1]) / 3.0
    return BSpline(np.r_[[times[0]] * 4, interior, [times[-1]] * 4], points, 3)


def _periodic_oracle(times, points):
    q, period = times.size - 1, times[-1] - times[0]
    j = np.arange(-3, q + 4)
    return BSpline(times[j % q] + period * (j // q), points[np.arange(-1, q + 2) % q], 3)


@pytest.mark.parametrize("closed", [False, True])
def test_bspline_of_200_000_keys(closed):
    """Knot insertion was O(n^2): 40,000 keys took 20 s and 200,000 never finished; by blossoming it is linear."""
    n = 200_000
    rng = np.random.default_rng(SEED)
    times = np.cumsum(rng.uniform(1e-3, 1e-2, n))
    points = rng.uniform(-EXTREME_COORD, EXTREME_COORD, (n, 3))
    if closed:
        points[-1] = points[0]
    curve = bspline(times, points, closed=closed)
    oracle = (_periodic_oracle if closed else _averaged_knot_oracle)(times, points)
    assert curve.control_points.shape == ((n - 1) if closed else (n - 3), 4, 3)
    # not the closed curve's last time: scipy's knots there are times[:4] + period, rounded (~1e-11 off periodic),
    # while the curve ends exactly where it starts
    t = np.concatenate([times[:3], rng.uniform(times[0], times[-1], 200), times[-3:-1]])
    np.testing.assert_allclose(curve.position(t), oracle(t), rtol=0, atol=SPLINE_RTOL * EXTREME_COORD)
    if closed:
        np.testing.assert_array_equal(curve.control_points[-1, 3], curve.control_points[0, 0])


@settings(derandomize=True, deadline=None, max_examples=40)
@given(n=st.integers(4, 40), seed=st.integers(0, 2**31 - 1), closed=st.booleans())
def test_property_bspline_at_extreme_scales_matches_scipy(n, seed, closed):
    times, points = _extreme_keys(n, closed=closed, seed=seed)
    oracle = (_periodic_oracle if closed else _averaged_knot_oracle)(times, points)
    t = np.linspace(times[0], times[-1], 97)
    curve = bspline(times, points, closed=closed)
    np.testing.assert_allclose(curve.position(t), oracle(t), rtol=0, atol=SPLINE_RTOL * EXTREME_COORD)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("family", [*INTERPOLATING, "bezier", "bspline"])
@pytest.mark.parametrize("closed", [False, True])
def test_families_at_the_audit_limits(family, closed):
    """10,000 keys near t = 1.1e6 s, 1e-4 s apart, coordinates up to 1e6: finite everywhere, no warnings, keys hit."""
    n = 1001 if family == "bezier" else 10_000  # bezier: one curve of order n - 1 (the preset limit is 1000)
    times, points = _extreme_keys(n, closed=closed)
    curve = make_curve(family, times, points, closed=closed)
    t = np.linspace(times[0], times[-1], 5001)
    for k in range(3):
        assert np.all(np.isfinite(curve.evaluate(t, derivative=k)))
    if curve.passes_through_keys:
        np.testing.assert_allclose(curve.position(times), points, rtol=0, atol=KEY_RTOL * EXTREME_COORD)


def test_bezier_curve_of_order_1000_matches_de_casteljau():
    times, points = _extreme_keys(1001)
    curve = bezier_curve(times, points)
    u = np.linspace(0.0, 1.0, 7)
    t = times[0] + u * (times[-1] - times[0])
    np.testing.assert_allclose(curve.position(t), de_casteljau(points, u), rtol=0, atol=CASTELJAU_RTOL * 1e7)


def test_spline_inputs_refuse_huge_ints_and_non_numbers():
    times, points = [0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]]
    with pytest.raises(TypeError, match="times must hold real numbers, got strings"):
        catmull_rom(["0", "1", "2"], points)
    with pytest.raises(TypeError, match="points must hold real numbers, got None"):
        catmull_rom(times, [[0.0], [None], [0.0]])
    with pytest.raises(ValueError, match="points must hold numbers within float64"):
        catmull_rom(times, [[0], [10**400], [0]])
    with pytest.raises(ValueError, match="tension must be finite"):
        make_curve("cardinal", times, points, tension=10**400)
    with pytest.raises(ValueError, match="overflow"):
        catmull_rom(times, [[-1.7e308], [1.7e308], [-1.7e308]])  # slopes beyond float64


# ---------------------------------------------------------------------------------------------------------------------
# timing


class _CountingCurve:
    """A curve as timing sees it (times, closed, velocity) that counts the velocity samples asked for."""

    def __init__(self, curve):
        self.curve, self.times, self.closed, self.samples = curve, curve.times, curve.closed, 0

    def velocity(self, t):
        self.samples += np.size(t)
        return self.curve.velocity(t)


def _back_and_forth(n, seed=SEED):
    """1-D motion reversing at most keys: the speed touches 0 (a cusp of |P'|) in most pieces."""
    rng = np.random.default_rng(seed + n)
    times = np.cumsum(rng.uniform(0.05, 0.1, n))
    points = np.zeros((n, 3))
    points[:, 2] = rng.uniform(-1.0, 1.0, n)
    return times, points


def test_arc_length_work_is_linear_in_keys():
    """The length table refined every piece whenever one cusp had not converged (10,000 reversing keys: 70 s);
    now only the cusp's own cells are halved."""
    work = []
    for n in (300, 3000):
        curve = _CountingCurve(catmull_rom(*_back_and_forth(n)))
        length = arc_length(curve)
        assert math.isfinite(length) and length > 0
        work.append(curve.samples)
    assert work[1] <= LINEAR_WORK_RATIO * work[0], work


@pytest.mark.filterwarnings("error")
def test_timing_far_from_zero_with_short_keys():
    """Near t = 1.1e6 s with keys 1e-4 s apart the times carry ~1e-6 of a spacing of rounding: the refinement used
    to chase it (20 s for 10 keys); now it stops at that floor, and the answers agree with the curve moved to 0."""
    times, points = _extreme_keys(50)
    curve = catmull_rom(times, points)
    shifted = catmull_rom(times - EXTREME_T0, points)  # exact shift: the same key spacings, the same pieces
    length = arc_length(curve)
    np.testing.assert_allclose(length, arc_length(shifted), rtol=OFFSET_LENGTH_RTOL)
    tol = 1e-5
    t = np.linspace(times[0], times[-1], 11)
    retimed = constant_speed_times(curve, t, tol=tol)
    assert np.all(np.isfinite(retimed)) and np.all(np.diff(retimed) >= 0)
    walked = np.array([arc_length(shifted, shifted.start, x - EXTREME_T0) for x in retimed])
    target = length * (t - times[0]) / (times[-1] - times[0])
    np.testing.assert_allclose(walked, target, rtol=0, atol=(tol + OFFSET_LENGTH_RTOL) * length)


def test_retime_segments_at_the_audit_limits():
    times, _ = _extreme_keys(10_000)
    t = np.linspace(times[0], times[-1], 100_001)
    out = retime_segments(t, times, ["ease_in_out", "smoothstep"] * 4999 + ["ease_in"])
    assert np.all(np.isfinite(out)) and np.all(np.diff(out) >= 0)
    np.testing.assert_array_equal(retime_segments(times, times, ["linear"] * 9999), times)  # keys keep their times


def test_timing_refuses_huge_ints_and_non_numbers():
    with pytest.raises(TypeError, match="u must hold real numbers"):
        ease(["0.5"], "smoothstep")
    with pytest.raises(ValueError, match="float64"):
        ease([10**400], "smoothstep")
    with pytest.raises(TypeError, match="times must hold real numbers"):
        retime_segments([0.5], [0, None], ["linear"])
    curve = catmull_rom([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]])
    with pytest.raises(TypeError, match="t1 must hold real numbers"):
        arc_length(curve, 0.0, "1")
    with pytest.raises(ValueError, match="t0 must hold numbers within float64"):
        arc_length(curve, 10**400)
    with pytest.raises(TypeError, match="tol must hold real numbers"):
        constant_speed_times(curve, [0.5], tol="fine")
