"""Easing kinds (core.easing): ends, the v1 five as timing has them, mirror / halves algebra, closed forms,
parameter validation, JSON forms and the mapping to Blender's keyframe properties (tests/blender checks the values
against Blender itself)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from canned_animations.core import timing
from canned_animations.core.easing import (
    DIRECTIONS,
    FAMILIES,
    KINDS,
    LINEAR,
    PARAMETERS,
    V1_KINDS,
    Easing,
    blender_easing,
)

MATH = 1e-12
U = np.linspace(0.0, 1.0, 10_001)
# a few non-default parameter sets per family (the rest have none)
VARIANTS = {
    "back": [{"overshoot": 0.0}, {"overshoot": 0.5}, {"overshoot": 3.0}],
    "elastic": [
        {"amplitude": 0.0, "period": 0.3},
        {"amplitude": 0.5, "period": 0.15},
        {"amplitude": 1.0, "period": 1.0},
        {"amplitude": 2.5, "period": 0.4},
    ],
}


def _all_easings():
    for kind in KINDS:
        yield Easing(kind)
        family = Easing(kind).family
        for params in VARIANTS.get(family, []):
            yield Easing(kind, **params)


ALL = list(_all_easings())


def _ids(easing):
    return str(easing.to_json())


def test_kinds_are_the_v1_five_then_every_family_and_direction():
    assert KINDS[:5] == V1_KINDS == timing.EASINGS
    assert len(KINDS) == 5 + len(FAMILIES) * len(DIRECTIONS) == 35
    assert KINDS[5:8] == ("sine_in", "sine_out", "sine_in_out")
    assert set(PARAMETERS) == {"back", "elastic"}


@pytest.mark.parametrize("easing", ALL, ids=_ids)
def test_every_easing_maps_0_to_0_and_1_to_1_exactly(easing):
    assert easing(0.0) == 0.0
    assert easing(1.0) == 1.0
    y = easing(U)
    assert y.shape == U.shape and y.dtype == np.float64 and np.all(np.isfinite(y))


@pytest.mark.parametrize("easing", ALL, ids=_ids)
def test_only_overshooting_easings_leave_the_unit_interval(easing):
    y = easing(U)
    if not easing.overshoots:
        assert y.min() >= 0.0 and y.max() <= 1.0
    elif easing.family == "back":
        assert y.min() < 0.0 or y.max() > 1.0


@pytest.mark.parametrize("kind", V1_KINDS)
def test_the_v1_five_are_timing_ease(kind):
    np.testing.assert_array_equal(Easing(kind)(U), timing.ease(U, kind))


@pytest.mark.parametrize("easing", [e for e in ALL if e.direction == "out" and e.family], ids=_ids)
def test_out_is_the_mirror_of_in(easing):
    ease_in = Easing(easing.kind.replace("_out", "_in"), **easing.params)
    np.testing.assert_allclose(easing(U), 1.0 - ease_in(1.0 - U), atol=MATH, rtol=0)


@pytest.mark.parametrize("easing", [e for e in ALL if e.direction == "in_out" and e.family], ids=_ids)
def test_in_out_is_in_then_out_on_the_halves(easing):
    params = dict(easing.params)
    if easing.family == "back":  # Penner's in-out back uses 1.525 times the overshoot
        params["overshoot"] *= 1.525
    ease_in = Easing(f"{easing.family}_in", **params)
    ease_out = Easing(f"{easing.family}_out", **params)
    expected = np.where(U < 0.5, 0.5 * ease_in(2.0 * U), 0.5 + 0.5 * ease_out(2.0 * U - 1.0))
    np.testing.assert_allclose(easing(U), expected, atol=MATH, rtol=0)


def _at(kind, u, **params):
    return float(Easing(kind, **params)(u))


def test_closed_forms_of_the_polynomial_and_trigonometric_families():
    assert _at("quad_in", 0.5) == 0.25
    assert _at("quad_in_out", 0.25) == 0.125
    assert _at("cubic_out", 0.5) == 0.875
    assert _at("quart_in", 0.5) == 0.0625
    assert _at("quint_out", 0.5) == 1.0 - 0.5**5
    assert math.isclose(_at("sine_in", 0.5), 1.0 - math.cos(math.pi / 4), abs_tol=MATH)
    assert math.isclose(_at("sine_out", 1 / 3), 0.5, abs_tol=MATH)
    assert math.isclose(_at("sine_in_out", 0.25), (1.0 - math.cos(math.pi / 4)) / 2, abs_tol=MATH)
    assert math.isclose(_at("circ_out", 0.5), math.sqrt(0.75), abs_tol=MATH)
    assert math.isclose(_at("circ_in_out", 0.25), (1.0 - math.sqrt(0.75)) / 2, abs_tol=MATH)


def test_expo_is_blenders_rescaled_form_exact_at_both_ends():
    for kind in ("expo_in", "expo_out", "expo_in_out"):
        assert _at(kind, 0.0) == 0.0 and _at(kind, 1.0) == 1.0
    lo = 2.0**-10
    assert math.isclose(_at("expo_in", 0.5), (2.0**-5 - lo) / (1 - lo), abs_tol=MATH)
    assert math.isclose(_at("expo_out", 0.1), 1.0 - (0.5 - lo) / (1 - lo), abs_tol=MATH)
    assert math.isclose(_at("expo_in_out", 0.5), 0.5, abs_tol=MATH)
    assert Easing("expo_in")(1e-9) < 1e-9  # no 2^-10 jump at the start (Penner's unscaled form has one)


def test_bounce_out_touches_1_at_each_bounce_and_dips_to_its_heights():
    u = np.array([1.0, 1.5, 2.0, 2.25, 2.5, 2.625]) / 2.75
    np.testing.assert_allclose(Easing("bounce_out")(u), [1.0, 0.75, 1.0, 0.9375, 1.0, 0.984375], atol=MATH, rtol=0)
    assert math.isclose(_at("bounce_out", 0.2), 7.5625 * 0.04, abs_tol=MATH)


def test_back_overshoots_by_its_closed_form_about_ten_percent_by_default():
    s = 1.70158
    u_min = 2 * s / (3 * (s + 1))  # where (s + 1) u^3 - s u^2 is least
    assert math.isclose(_at("back_in", u_min), -4 * s**3 / (27 * (s + 1) ** 2), abs_tol=MATH)
    peak = 4 * s**3 / (27 * (s + 1) ** 2)
    assert math.isclose(Easing("back_out")(U).max() - 1.0, peak, abs_tol=1e-7) and abs(peak - 0.1) < 1e-3
    np.testing.assert_allclose(Easing("back_in", overshoot=0.0)(U), U**3, atol=MATH, rtol=0)
    assert not Easing("back_out", overshoot=0.0).overshoots


def test_elastic_closed_forms_for_amplitudes_at_below_and_above_1():
    # amplitude 1: out is 1 - 2^(-10u) cos(2 pi u / period)
    for u in (0.05, 0.3, 0.45, 0.8):
        assert math.isclose(_at("elastic_out", u), 1 - 2 ** (-10 * u) * math.cos(2 * math.pi * u / 0.3), abs_tol=MATH)
    # below 1: damped to that fraction once a quarter period away from the resting end; full at the end
    expected = 1 - 0.5 * 2**-6 * math.cos(2 * math.pi * 0.6 / 0.3)
    assert math.isclose(_at("elastic_out", 0.6, amplitude=0.5), expected, abs_tol=MATH)
    near = 0.02  # within period / 4 = 0.075 of the start: the damping ramps (linearly) back to none
    ramp = 0.5 + 0.5 * (1 - near / 0.075)
    assert math.isclose(
        _at("elastic_out", near, amplitude=0.5), 1 - ramp * 2 ** (-10 * near) * math.cos(2 * math.pi * near / 0.3)
    )
    # above 1: a wider wave, shifted by period / 12 (asin(1/2)) so it passes through 1 at the end; its crest 0.05
    # before the end is amplitude * 2^(-0.5)
    assert math.isclose(_at("elastic_in", 0.95, amplitude=2.0), math.sqrt(2.0), abs_tol=MATH)
    # the resting end holds the key exactly; the formula is off there by about amplitude * 2^-10
    assert _at("elastic_in", 0.0) == 0.0 and 0 < abs(_at("elastic_in", 1e-9)) < 2.0**-10


def test_u_is_clamped_vectorised_and_must_be_finite():
    back = Easing("back_in_out")
    np.testing.assert_array_equal(back([-5.0, 0.0, 1.0, 7.0]), [0.0, 0.0, 1.0, 1.0])
    assert back(np.full((2, 3), 0.25)).shape == (2, 3)
    assert back(0.5).shape == ()
    with pytest.raises(ValueError, match="NaN or inf"):
        back([0.5, math.nan])
    with pytest.raises(TypeError, match="u must hold real numbers"):
        back("half")


@settings(max_examples=200, deadline=None)
@given(
    direction=st.sampled_from(DIRECTIONS),
    amplitude=st.floats(0.0, 10.0),
    period=st.floats(0.02, 1.0),
    u=st.floats(0.0, 1.0),
)
def test_elastic_is_finite_and_within_its_amplitude_of_the_nearer_key(direction, amplitude, period, u):
    y = float(Easing(f"elastic_{direction}", amplitude=amplitude, period=period)(u))
    key = {"in": 0.0, "out": 1.0, "in_out": float(u >= 0.5)}[direction]
    bound = max(amplitude, 1.0) * (0.5 if direction == "in_out" else 1.0)  # the wave is 2^(10 tau) <= 1 of it
    assert math.isfinite(y) and abs(y - key) <= bound + MATH


# ---------------------------------------------------------------------------------------------------------------------
# construction and validation


def test_left_out_parameters_take_their_defaults_and_others_stay_none():
    assert Easing("back_out") == Easing("back_out", overshoot=1.70158)
    assert Easing("elastic_in").params == {"amplitude": 1.0, "period": 0.3}
    assert Easing("quad_in").params == {} and Easing("quad_in").overshoot is None
    assert Easing("back_in", overshoot=2).overshoot == 2.0 and isinstance(
        Easing("back_in", overshoot=2).overshoot, float
    )
    assert hash(Easing("back_out")) == hash(Easing("back_out", overshoot=1.70158))


def test_family_direction_and_flags():
    e = Easing("back_in_out")
    assert (e.family, e.direction, e.is_linear, e.overshoots, e.is_v1) == ("back", "in_out", False, True, False)
    assert LINEAR == Easing("linear") and LINEAR.is_v1
    assert (Easing("linear").family, Easing("linear").direction, Easing("linear").is_linear) == (None, None, True)
    assert Easing("ease_out").direction == "out" and Easing("smoothstep").direction == "in_out"
    assert Easing("ease_in").is_v1 and not Easing("bounce_in").overshoots
    assert Easing("elastic_out", amplitude=0.0).overshoots  # "may": elastic is always treated as overshooting


def test_unknown_kind_lists_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown easing 'bounce' \(valid: linear, ease_in, .*elastic_in_out\)"):
        Easing("bounce")
    with pytest.raises(ValueError, match="unknown easing 3"):
        Easing(3)


def test_parameters_are_checked_and_named():
    with pytest.raises(ValueError, match=r"amplitude is not a parameter of back_in \(its parameters: overshoot\)"):
        Easing("back_in", amplitude=1.0)
    with pytest.raises(ValueError, match=r"overshoot is not a parameter of quad_out \(quad_out has none\)"):
        Easing("quad_out", overshoot=1.0)
    with pytest.raises(ValueError, match=r"overshoot is not a parameter of ease_in \(ease_in has none\)"):
        Easing("ease_in", overshoot=1.0)
    with pytest.raises(ValueError, match=r"overshoot must be in \[0, 10\], got -1"):
        Easing("back_out", overshoot=-1)
    with pytest.raises(ValueError, match=r"period must be in \[0.02, 1\], got 0"):
        Easing("elastic_out", period=0)
    with pytest.raises(ValueError, match=r"amplitude must be in \[0, 10\], got nan"):
        Easing("elastic_out", amplitude=math.nan)
    with pytest.raises(ValueError, match=r"amplitude must be in \[0, 10\], got inf"):
        Easing("elastic_out", amplitude=10**400)
    for bad in (True, "1.0", [1.0]):
        with pytest.raises(ValueError, match="overshoot must be a number, got"):
            Easing("back_out", overshoot=bad)
    with pytest.raises(TypeError):
        Easing("back_out", 2.0)  # the parameters are keyword-only


def test_parameter_ranges_hold_their_defaults():
    for params in PARAMETERS.values():
        for default, lo, hi in params.values():
            assert lo <= default <= hi


# ---------------------------------------------------------------------------------------------------------------------
# JSON


@pytest.mark.parametrize("easing", ALL, ids=_ids)
def test_json_round_trip(easing):
    value = easing.to_json()
    assert Easing.from_json(value) == easing
    assert isinstance(value, str) == all(v == PARAMETERS[easing.family][k][0] for k, v in easing.params.items())


def test_json_forms():
    assert Easing("back_in").to_json() == "back_in"
    assert Easing("back_in", overshoot=3).to_json() == {"kind": "back_in", "overshoot": 3.0}
    assert Easing("elastic_out", period=0.5).to_json() == {"kind": "elastic_out", "amplitude": 1.0, "period": 0.5}
    assert Easing.from_json({"kind": "elastic_out", "period": 0.5}) == Easing("elastic_out", period=0.5)
    assert Easing.from_json({"kind": "linear"}) == Easing("linear")


def test_json_errors_read_after_the_fields_path():
    cases = [
        (3, r'expected an easing name or an object with "kind", got 3'),
        ({"overshoot": 1.0}, r'an easing object needs "kind"'),
        (
            {"kind": "back_in", "overshot": 1.0},
            r"unknown field 'overshot' \(valid: kind, overshoot, amplitude, period\)",
        ),
        ({"kind": "back_in", "period": 1.0}, r"period is not a parameter of back_in"),
        ({"kind": "back_in", "overshoot": "big"}, r"overshoot must be a number, got 'big'"),
        ({"kind": None}, r"unknown easing None"),
        ("elastic", r"unknown easing 'elastic'"),
    ]
    for value, message in cases:
        with pytest.raises(ValueError, match=message):
            Easing.from_json(value)


# ---------------------------------------------------------------------------------------------------------------------
# Blender mapping (values checked against Blender in tests/blender/test_easing_blender.py)


def test_blender_mapping_of_the_v1_five():
    assert blender_easing("linear", frames=10, change=1) == {"interpolation": "LINEAR"}
    assert blender_easing("ease_in", frames=10, change=1) == {"interpolation": "QUAD", "easing": "EASE_IN"}
    assert blender_easing("ease_out", frames=10, change=1) == {"interpolation": "QUAD", "easing": "EASE_OUT"}
    assert blender_easing("ease_in_out", frames=10, change=1) == {"interpolation": "CUBIC", "easing": "EASE_IN_OUT"}
    assert blender_easing("smoothstep", frames=10, change=1) is None


def test_blender_mapping_scales_elastic_and_never_says_auto():
    props = blender_easing(Easing("elastic_in_out", amplitude=0.5, period=0.2), frames=40, change=-3.0)
    assert props == {"interpolation": "ELASTIC", "easing": "EASE_IN_OUT", "amplitude": 1.5, "period": 8.0}
    assert blender_easing(Easing("back_out", overshoot=3), frames=5, change=-2) == {
        "interpolation": "BACK",
        "easing": "EASE_OUT",
        "back": 3.0,
    }
    names = {"LINEAR", *(family.upper() for family in FAMILIES)}
    for easing in ALL:
        props = blender_easing(easing, frames=24, change=1.0)
        if props is not None:
            assert props["interpolation"] in names
            assert props.get("easing") in (None, "EASE_IN", "EASE_OUT", "EASE_IN_OUT")  # AUTO differs per type


def test_blender_has_no_wide_elastic_wave_on_a_falling_channel():
    wide = Easing("elastic_out", amplitude=1.5)
    assert blender_easing(wide, frames=24, change=2.0) is not None
    assert blender_easing(wide, frames=24, change=-2.0) is None
    assert blender_easing(Easing("elastic_out", amplitude=1.0), frames=24, change=-2.0) is not None


def test_blender_mapping_checks_its_arguments():
    with pytest.raises(ValueError, match="frames must be a positive finite number, got 0"):
        blender_easing("quad_in", frames=0, change=1)
    with pytest.raises(ValueError, match="change must be a finite number, got nan"):
        blender_easing("quad_in", frames=1, change=math.nan)
    with pytest.raises(ValueError, match="unknown easing 'nope'"):
        blender_easing("nope", frames=1, change=1)
