"""Bezier math: the seed's closed forms, Bernstein vs de Casteljau vs the fast form, derivatives, split, elevation."""

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BSpline
from scipy.spatial import ConvexHull, Delaunay

from canned_animations.core.bezier import (
    bernstein_basis,
    bezier,
    bezier_derivative,
    de_casteljau,
    elevate,
    hodograph,
    split,
)

EXACT = 1e-12  # agreement of exact evaluation methods (the brief: 1e-12 for n <= 10)
MATH = 1e-9  # pure-math identities that go through a few more operations
FD_STEP = 1e-6  # central finite-difference step (in t)
FD_TOL = 1e-6  # its error: O(step^2 |P'''|) + O(eps / step), relative to the control-point scale

RNG_SEED = 20240601
T = np.linspace(0.0, 1.0, 201)


def _cp(n, d=3, seed=RNG_SEED):
    return np.random.default_rng(seed + 31 * n + d).normal(size=(n + 1, d))


def _bernstein_reference(cp, t):
    """B_i^n(t) = C(n,i) t^i (1-t)^(n-i), summed term by term (the seed's formula, independent of the module)."""
    n = cp.shape[0] - 1
    return sum(comb(n, i) * np.outer(t**i * (1 - t) ** (n - i), cp[i]) for i in range(n + 1))


def test_linear_is_the_seed_lerp():
    cp = _cp(1)
    expected = np.outer(1 - T, cp[0]) + np.outer(T, cp[1])
    np.testing.assert_allclose(bezier(cp, T), expected, atol=EXACT)
    np.testing.assert_allclose(de_casteljau(cp, T), expected, atol=EXACT)


def test_quadratic_closed_form():
    cp = _cp(2)
    expected = np.outer((1 - T) ** 2, cp[0]) + np.outer(2 * T * (1 - T), cp[1]) + np.outer(T**2, cp[2])
    np.testing.assert_allclose(bezier(cp, T), expected, atol=EXACT)
    np.testing.assert_allclose(de_casteljau(cp, T), expected, atol=EXACT)


def test_cubic_closed_form():
    cp = _cp(3)
    expected = (
        np.outer((1 - T) ** 3, cp[0])
        + np.outer(3 * T * (1 - T) ** 2, cp[1])
        + np.outer(3 * T**2 * (1 - T), cp[2])
        + np.outer(T**3, cp[3])
    )
    np.testing.assert_allclose(bezier(cp, T), expected, atol=EXACT)
    np.testing.assert_allclose(de_casteljau(cp, T), expected, atol=EXACT)


@pytest.mark.parametrize("n", range(1, 11))
@pytest.mark.parametrize("d", [1, 2, 3, 5])
def test_three_methods_agree(n, d):
    cp = _cp(n, d)
    ref = _bernstein_reference(cp, T)
    np.testing.assert_allclose(bezier(cp, T), ref, rtol=0, atol=EXACT)
    np.testing.assert_allclose(de_casteljau(cp, T), ref, rtol=0, atol=EXACT)


def test_many_samples_cross_blocks():
    """More samples than one evaluation block, and an odd count: every block is filled."""
    cp = _cp(7)
    t = np.random.default_rng(RNG_SEED).uniform(size=20_001)
    np.testing.assert_allclose(bezier(cp, t), _bernstein_reference(cp, t), rtol=0, atol=EXACT)


def test_scipy_bspline_oracle():
    """A clamped B-spline with no interior knot is the Bezier curve of its control points."""
    cp = _cp(7)
    spl = BSpline(np.r_[[0.0] * 8, [1.0] * 8], cp, 7)
    np.testing.assert_allclose(bezier(cp, T), spl(T), rtol=0, atol=EXACT)
    np.testing.assert_allclose(bezier_derivative(cp, T, order=2), spl(T, 2), rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("n", [1, 2, 5, 10])
def test_partition_of_unity_and_nonnegative(n):
    b = bernstein_basis(n, T)
    assert b.shape == (T.size, n + 1)
    np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=EXACT)
    assert b.min() >= 0.0
    expected = np.array([[comb(n, i) * x**i * (1 - x) ** (n - i) for i in range(n + 1)] for x in T])
    np.testing.assert_allclose(b, expected, atol=EXACT)


def test_endpoints_interpolated():
    cp = _cp(6)
    np.testing.assert_allclose(bezier(cp, [0.0, 1.0]), cp[[0, -1]], atol=EXACT)


def test_convex_hull():
    cp = _cp(6, 3)
    hull = Delaunay(cp[ConvexHull(cp).vertices])
    assert np.all(hull.find_simplex(bezier(cp, np.linspace(0, 1, 2001))) >= 0)


@pytest.mark.parametrize("n", [1, 2, 3, 7])
def test_start_derivative_is_n_times_first_leg(n):
    cp = _cp(n)
    np.testing.assert_allclose(bezier_derivative(cp, 0.0)[0], n * (cp[1] - cp[0]), atol=MATH)
    np.testing.assert_allclose(bezier_derivative(cp, 1.0)[0], n * (cp[-1] - cp[-2]), atol=MATH)
    np.testing.assert_allclose(hodograph(cp)[0], n * (cp[1] - cp[0]), atol=EXACT)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivative_matches_finite_differences(order):
    cp = _cp(5)
    t = np.linspace(0.1, 0.9, 17)
    lower = bezier_derivative(cp, t - FD_STEP, order=order - 1) if order > 1 else bezier(cp, t - FD_STEP)
    upper = bezier_derivative(cp, t + FD_STEP, order=order - 1) if order > 1 else bezier(cp, t + FD_STEP)
    fd = (upper - lower) / (2 * FD_STEP)
    scale = np.abs(hodograph(cp, order=order)).max()
    np.testing.assert_allclose(bezier_derivative(cp, t, order=order), fd, rtol=0, atol=FD_TOL * scale)


def test_derivative_beyond_order_is_zero():
    cp = _cp(2)
    np.testing.assert_allclose(
        bezier_derivative(cp, T, order=2), np.repeat(2 * (cp[2] - 2 * cp[1] + cp[0])[None], T.size, 0)
    )
    assert np.all(bezier_derivative(cp, T, order=3) == 0.0)
    assert bezier_derivative(cp, T, order=5).shape == (T.size, 3)


def test_de_casteljau_levels():
    cp = _cp(4)
    t = np.array([0.0, 0.3, 1.0])
    points, levels = de_casteljau(cp, t, return_levels=True)
    assert [lv.shape for lv in levels] == [(3, 5 - k, 3) for k in range(5)]
    np.testing.assert_allclose(levels[0][1], cp)
    np.testing.assert_allclose(levels[1][1], 0.7 * cp[:-1] + 0.3 * cp[1:], atol=EXACT)
    np.testing.assert_allclose(levels[-1][:, 0], points)


@pytest.mark.parametrize("at", [0.0, 0.25, 0.5, 0.9, 1.0])
def test_split_halves_reproduce_the_curve(at):
    cp = _cp(5)
    left, right = split(cp, at)
    assert left.shape == right.shape == cp.shape
    u = np.linspace(0, 1, 101)
    np.testing.assert_allclose(bezier(left, u), bezier(cp, at * u), atol=MATH)
    np.testing.assert_allclose(bezier(right, u), bezier(cp, at + (1 - at) * u), atol=MATH)
    np.testing.assert_allclose(left[-1], right[0], atol=EXACT)


@pytest.mark.parametrize("times", [1, 2, 5])
def test_elevation_preserves_the_curve(times):
    cp = _cp(4)
    q = elevate(cp, times=times)
    assert q.shape == (cp.shape[0] + times, 3)
    np.testing.assert_allclose(bezier(q, T), bezier(cp, T), atol=MATH)


@settings(derandomize=True, deadline=None, max_examples=60)
@given(n=st.integers(1, 10), d=st.integers(1, 4), seed=st.integers(0, 2**31 - 1), at=st.floats(0, 1))
def test_property_methods_split_elevate(n, d, seed, at):
    cp = np.random.default_rng(seed).uniform(-10, 10, size=(n + 1, d))
    u = np.random.default_rng(seed + 1).uniform(size=50)
    ref = _bernstein_reference(cp, u)
    scale = np.abs(cp).max()
    np.testing.assert_allclose(bezier(cp, u), ref, rtol=0, atol=EXACT * scale)
    np.testing.assert_allclose(de_casteljau(cp, u), ref, rtol=0, atol=EXACT * scale)
    left, right = split(cp, at)
    np.testing.assert_allclose(bezier(left, u), bezier(cp, at * u), rtol=0, atol=MATH * scale)
    np.testing.assert_allclose(bezier(right, u), bezier(cp, at + (1 - at) * u), rtol=0, atol=MATH * scale)
    np.testing.assert_allclose(bezier(elevate(cp), u), ref, rtol=0, atol=MATH * scale)
    assert np.all(bernstein_basis(n, u) >= 0)


def test_scalar_t_is_shape_one():
    assert bezier(_cp(3), 0.5).shape == (1, 3)
    assert de_casteljau(_cp(3), 0.5).shape == (1, 3)


@pytest.mark.parametrize(
    ("t", "match"),
    [
        ([], "empty"),
        ([0.5, np.nan], "NaN or inf"),
        ([np.inf], "NaN or inf"),
        ([-0.1, 0.5], r"outside \[0, 1\]"),
        ([1.0000001], r"outside \[0, 1\]"),
        (np.zeros((2, 2)), "1-D"),
    ],
)
@pytest.mark.parametrize("fn", [bezier, de_casteljau, bezier_derivative])
def test_bad_t(fn, t, match):
    with pytest.raises(ValueError, match=match):
        fn(_cp(3), t)


@pytest.mark.parametrize(
    ("cp", "match"),
    [
        (np.zeros((1, 3)), "at least 2 rows"),
        (np.zeros(4), "2-D"),
        (np.zeros((2, 2, 2)), "2-D"),
        (np.array([[0.0, 0.0], [np.nan, 1.0]]), "NaN or inf"),
        (np.zeros((3, 0)), "dimension 0"),
    ],
)
@pytest.mark.parametrize("fn", [lambda cp: bezier(cp, T), lambda cp: de_casteljau(cp, T), hodograph, elevate])
def test_bad_control_points(fn, cp, match):
    with pytest.raises(ValueError, match=match):
        fn(cp)


def test_bad_counts():
    with pytest.raises(ValueError, match="order n must be >= 1"):
        bernstein_basis(0, T)
    with pytest.raises(ValueError, match="integer"):
        hodograph(_cp(3), order=1.5)
    with pytest.raises(ValueError, match="derivative order must be >= 0"):
        bezier_derivative(_cp(3), T, order=-1)
    with pytest.raises(ValueError, match="elevation times must be >= 0"):
        elevate(_cp(3), times=-2)
    with pytest.raises(ValueError, match="single parameter"):
        split(_cp(3), [0.2, 0.4])
