"""core.fcurves without Blender: closed forms, the Cycles modifier by construction, derivatives against finite
differences, the refusals' words, hypothesis properties. tests/blender/test_fcurve_model.py checks against Blender."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from canned_animations.core import fcurves
from canned_animations.core.fcurves import INTERPOLATIONS, Cycles, FCurve

#: Closed forms hold to float64 rounding of the solve (Cardano plus Newton polish).
EXACT = 1e-9
#: Central differences with step H: truncation ~ H^2 |f'''|, cancellation ~ eps / H; both well under this.
H = 1e-4
FD_TOL = 1e-5


def bezier(x, y, **options):
    return FCurve(x, y, interpolation="bezier", **options)


def test_linear_and_constant_segments():
    curve = FCurve([0.0, 2.0, 4.0], [1.0, 3.0, -1.0], interpolation=["linear", "constant", "linear"])
    t = np.array([0.5, 1.0, 1.5, 2.5, 3.9])
    assert np.allclose(curve.evaluate(t), [1.5, 2.0, 2.5, 3.0, 3.0], atol=EXACT)
    assert np.allclose(curve.evaluate(t, derivative=1), [1.0, 1.0, 1.0, 0.0, 0.0], atol=EXACT)


def test_a_bezier_with_thirds_handles_is_the_cubic_hermite():
    x0, x1, y0, y1, m0, m1 = 1.0, 4.0, 2.0, -1.0, 0.7, -2.0
    third = (x1 - x0) / 3.0
    curve = bezier(
        [x0, x1],
        [y0, y1],
        handle_left_type="free",
        handle_right_type="free",
        handle_left=[[x0 - third, y0 - m0 * third], [x1 - third, y1 - m1 * third]],
        handle_right=[[x0 + third, y0 + m0 * third], [x1 + third, y1 + m1 * third]],
    )
    t = np.linspace(x0 + 0.01, x1 - 0.01, 50)
    u, h = (t - x0) / (x1 - x0), x1 - x0
    hermite = ((2 * u**3 - 3 * u**2 + 1) * y0 + (u**3 - 2 * u**2 + u) * h * m0 + (-2 * u**3 + 3 * u**2) * y1) + (
        u**3 - u**2
    ) * h * m1
    assert np.abs(curve.evaluate(t) - hermite).max() < EXACT
    assert curve.native_cubic(0)
    assert np.allclose(curve.segment_bezier(0)[1], [x0 + third, y0 + m0 * third])


def test_vector_handles_point_a_third_of_the_way_to_the_neighbours():
    curve = bezier([0.0, 3.0, 9.0], [0.0, 3.0, 0.0], handle_left_type="vector", handle_right_type="vector")
    assert np.allclose(curve.handle_right[0], [1.0, 1.0])
    assert np.allclose(curve.handle_left[1], [2.0, 2.0])
    assert np.allclose(curve.handle_right[1], [5.0, 2.0])
    assert np.allclose(curve.evaluate(np.array([1.5])), [1.5], atol=EXACT)  # vector handles: straight lines


def test_auto_handles_are_blenders_formula():
    # x offset = interval / 2.5614, slope = mean of the neighbour chords; the end keys flat (constant extrapolation)
    curve = bezier([0.0, 2.0, 6.0], [0.0, 1.0, 5.0], handle_left_type="auto", handle_right_type="auto")
    slope = (0.5 + 1.0) / 2.0
    assert np.allclose(curve.handle_left[1], [2.0 - 2.0 / 2.5614, 1.0 - slope * 2.0 / 2.5614])
    assert np.allclose(curve.handle_right[1], [2.0 + 4.0 / 2.5614, 1.0 + slope * 4.0 / 2.5614])
    assert curve.handle_left[0][1] == curve.handle_right[0][1] == 0.0


def test_linear_extrapolation_follows_the_end_handles():
    curve = bezier(
        [0.0, 1.0],
        [0.0, 1.0],
        handle_left_type="free",
        handle_right_type="free",
        handle_left=[[-0.5, -1.0], [0.5, 0.0]],
        handle_right=[[0.5, 0.0], [2.0, 4.0]],
        extrapolation="linear",
    )
    assert np.allclose(curve.evaluate(np.array([-2.0, 3.0])), [-4.0, 1.0 + 3.0 * 2.0], atol=EXACT)
    flat = bezier([0.0, 1.0], [0.0, 1.0])
    assert np.allclose(flat.evaluate(np.array([-2.0, 3.0])), [0.0, 1.0])


def _ramp(cycles):
    return FCurve([0.0, 1.0, 2.0], [0.0, 1.0, 3.0], interpolation="linear", cycles=cycles)


def test_cycles_repeat_offset_and_mirror_by_construction():
    t = np.array([2.5, 3.5, -0.5, 4.25])
    base = _ramp(None).evaluate(np.array([0.5, 1.5, 1.5, 0.25]))
    assert np.allclose(_ramp(Cycles()).evaluate(t), base)
    offset = _ramp(Cycles("repeat_offset", "repeat_offset")).evaluate(t)
    assert np.allclose(offset, base + np.array([3.0, 3.0, -3.0, 6.0]))
    mirror = _ramp(Cycles("mirror", "mirror")).evaluate(np.array([2.5, 4.5, -0.5]))
    assert np.allclose(mirror, _ramp(None).evaluate(np.array([1.5, 0.5, 0.5])))
    counted = _ramp(Cycles(after_count=1)).evaluate(np.array([3.0, 5.0]))
    assert np.allclose(counted, [1.0, 3.0])  # one cycle, then the plain (constant) extrapolation


def test_cyclic_auto_handles_see_the_keys_over_the_seam():
    x, y = [0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 3.0, 0.0]
    curve = bezier(x, y, handle_left_type="auto", handle_right_type="auto", cycles=Cycles())
    assert curve.handle_right[0][1] < 0.0  # smoothed through the cycle (chords -3 and 1), not flattened as an end
    assert np.allclose(curve.handle_right[0] - [0.0, 0.0], curve.handle_right[3] - [3.0, 0.0])


def _finite_difference(curve, t, order):
    if order == 1:
        return (curve.evaluate(t + H) - curve.evaluate(t - H)) / (2 * H)
    return (curve.evaluate(t + H) - 2 * curve.evaluate(t) + curve.evaluate(t - H)) / H**2


@pytest.mark.parametrize("interpolation", [i for i in INTERPOLATIONS if i not in ("constant",)])
@pytest.mark.parametrize("easing", ["ease_in", "ease_out", "ease_in_out"])
def test_derivatives_match_finite_differences(interpolation, easing):
    x, y = [0.0, 3.0, 7.0], [1.0, -2.0, 4.0]
    curve = FCurve(x, y, interpolation=interpolation, easing=easing, amplitude=1.0, period=1.3, auto_smoothing="none")
    t = np.linspace(0.05, 6.95, 300)
    t = t[np.min(np.abs(t[:, None] - np.array([0.0, 1.5, 3.0, 5.0, 7.0])), axis=1) > 0.01]  # off keys and kinks
    if interpolation == "bounce":  # parabolas meet with a kink: keep off their breakpoints
        t = t[np.min(np.abs(((t % 3.0) / 3.0)[:, None] - np.linspace(0, 1, 23)), axis=1) > 0.01]
    for order in (1, 2):
        ours, fd = curve.evaluate(t, derivative=order), _finite_difference(curve, t, order)
        tol = FD_TOL * max(1.0, np.abs(fd).max()) * (100.0 if order == 2 else 1.0)  # H^2 in the denominator
        assert np.abs(ours - fd).max() <= tol, f"order {order}"


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"x": [0.0, 0.0], "y": [1.0, 2.0]}, "x[1]: 0.0 is not after x[0] = 0.0"),
        ({"x": [0.0, np.nan], "y": [1.0, 2.0]}, "x[1]: must be finite"),
        ({"x": [0.0, 1.0], "y": [1.0, np.inf]}, "y[1]: must be finite"),
        ({"interpolation": ["bezier", "spline"]}, "interpolation[1]: unknown 'spline'"),
        ({"handle_left_type": "free"}, "handle_left[0]: needed for a 'free' handle"),
        ({"handle_right_type": "free", "handle_right": [[0.5, 0.0], [0.5, 0.0]]}, "handle_right[1]: x 0.5 is before"),
        ({"handle_left_type": "free", "handle_left": [[0.5, 0.0], [0.5, 0.0]]}, "handle_left[0]: x 0.5 is after"),
        ({"amplitude": -1.0}, "amplitude[0]: must be a finite number >= 0"),
        ({"extrapolation": "cyclic"}, "extrapolation: unknown 'cyclic'"),
        ({"cycles": "repeat"}, "cycles: expected a Cycles"),
    ],
)
def test_refusals_name_the_argument_and_the_key(kwargs, words):
    args = {"x": [0.0, 1.0], "y": [0.0, 1.0], "interpolation": "bezier", **kwargs}
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]").replace(".", r"\.")):
        FCurve(args.pop("x"), args.pop("y"), **args)


def test_cycles_refuses_unknown_modes():
    with pytest.raises(ValueError, match="cycles.after: unknown mode"):
        Cycles(after="pingpong")


def test_results_are_read_only():
    curve = bezier([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(ValueError):
        curve.handle_left[0, 0] = 5.0


@settings(max_examples=200, deadline=None)
@given(
    gaps=st.lists(st.floats(0.05, 20.0), min_size=2, max_size=10),
    data=st.data(),
    smoothing=st.sampled_from(["none", "continuous_acceleration"]),
)
def test_auto_clamped_never_overshoots_its_neighbours(gaps, data, smoothing):
    x = np.r_[0.0, np.cumsum(gaps)]
    y = np.array(data.draw(st.lists(st.floats(-50.0, 50.0), min_size=x.size, max_size=x.size)))
    curve = bezier(x, y, auto_smoothing=smoothing)
    for i in range(x.size - 1):
        t = np.linspace(x[i], x[i + 1], 101)
        values = curve.evaluate(t)
        lo, hi = min(y[i], y[i + 1]), max(y[i], y[i + 1])
        slack = 1e-9 * max(1.0, abs(lo), abs(hi))
        assert values.min() >= lo - slack and values.max() <= hi + slack


@settings(max_examples=100, deadline=None)
@given(gaps=st.lists(st.floats(0.05, 20.0), min_size=1, max_size=8), data=st.data())
def test_the_curve_passes_through_its_keys(gaps, data):
    x = np.r_[0.0, np.cumsum(gaps)]
    y = np.array(data.draw(st.lists(st.floats(-50.0, 50.0), min_size=x.size, max_size=x.size)))
    kinds = data.draw(st.lists(st.sampled_from(INTERPOLATIONS), min_size=x.size, max_size=x.size))
    curve = FCurve(x, y, interpolation=kinds)
    assert np.allclose(curve.evaluate(x), y, atol=1e-9)


#: A call of many times reads the value table (core.fcurves._Table): its polynomials agree with the exact evaluation
#: (the same curve at fewer times per call) to 1e-12 of the channel's scale, plus what rounding the time itself moves
#: the value by (a few ulps of t times the slope).
TABLE_REL = 1e-12
TABLE_ULPS = 16


def _exact(curve, t, per_call=1000):
    return np.concatenate([curve.evaluate(t[i : i + per_call]) for i in range(0, t.size, per_call)])


@settings(max_examples=60, deadline=None)
@given(
    gaps=st.lists(st.floats(0.05, 30.0), min_size=1, max_size=30),
    start=st.floats(-100.0, 100.0),
    data=st.data(),
    extrapolation=st.sampled_from(["constant", "linear"]),
    smoothing=st.sampled_from(["none", "continuous_acceleration"]),
)
def test_many_times_at_once_are_the_exact_values(gaps, start, data, extrapolation, smoothing):
    x = start + np.r_[0.0, np.cumsum(gaps)]
    n = x.size
    y = np.array(data.draw(st.lists(st.floats(-50.0, 50.0), min_size=n, max_size=n)))
    room = np.r_[gaps[0], gaps, gaps[-1]]
    fractions = st.lists(st.floats(0.0, 1.5), min_size=2 * n, max_size=2 * n)
    dx = np.array(data.draw(fractions)).reshape(2, n) * np.stack([room[:-1], room[1:]])
    dy = np.array(data.draw(st.lists(st.floats(-30.0, 30.0), min_size=2 * n, max_size=2 * n))).reshape(2, n)
    kinds = data.draw(st.lists(st.sampled_from(["bezier"] * 4 + list(INTERPOLATIONS)), min_size=n, max_size=n))
    types = st.lists(st.sampled_from(["free", "aligned", "vector", "auto", "auto_clamped"]), min_size=n, max_size=n)
    curve = FCurve(
        x,
        y,
        interpolation=kinds,
        handle_left=np.column_stack([x - dx[0], y + dy[0]]),
        handle_right=np.column_stack([x + dx[1], y + dy[1]]),
        handle_left_type=data.draw(types),
        handle_right_type=data.draw(types),
        extrapolation=extrapolation,
        auto_smoothing=smoothing,
        cycles=data.draw(st.none() | st.just(Cycles("repeat_offset", "mirror"))),
    )
    span = x[-1] - x[0]
    many = max(fcurves._TABLE_MIN_SAMPLES, fcurves._TABLE_SAMPLES_PER_CELL * fcurves._CELLS_PER_SPAN * (n - 1))
    t = np.r_[x, np.linspace(x[0] - 0.3 * span, x[-1] + 0.3 * span, many)]
    fast, exact = curve.evaluate(t), _exact(curve, t)
    assert curve._table is not None  # the call above read the table
    scale = max(float(np.ptp(exact)), float(np.abs(exact).max()), 1.0)
    slope = np.nan_to_num(np.abs(curve.evaluate(t, derivative=1)), nan=0.0, posinf=0.0)
    ulp = np.spacing(np.maximum(np.abs(t), np.abs(x).max()))
    limit = TABLE_REL * scale + TABLE_ULPS * ulp * slope
    worst = int(np.argmax(np.abs(fast - exact) - limit))
    assert abs(fast[worst] - exact[worst]) <= limit[worst], f"t={t[worst]!r}: {fast[worst]!r} vs {exact[worst]!r}"
    assert np.array_equal(fast[:n], exact[:n])  # at the keys themselves: the exact evaluation (their cells)
