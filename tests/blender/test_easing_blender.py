"""core.easing against Blender itself: a two-key F-curve whose first key carries ``blender_easing(...)`` evaluates,
at 1,000 frames, to ``v0 + change * easing(u)`` (the oracle for every kind, direction and a spread of parameters)."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import compat  # noqa: E402
from canned_animations.core.easing import DIRECTIONS, FAMILIES, KINDS, Easing, blender_easing  # noqa: E402

# Blender evaluates easings in float32 (key values, frames, the formulas): ~1e-7 of the change; 1e-6 leaves room.
TOL = 1e-6
SAMPLES = 1000
# (first value, change, frames): the normalised segment, then a scaled, shifted one and a falling one
SEGMENTS = [(0.0, 1.0, 100.0), (-1.2, 2.5, 37.0), (0.5, -2.5, 37.0)]

BACKS = [0.5, 1.70158, 3.0]
ELASTICS = [(a, p) for a in (0.0, 0.5, 1.0, 1.5, 3.0) for p in (0.15, 0.3, 1.0)]


def _cases():
    for kind in KINDS:
        family = Easing(kind).family
        if family == "back":
            yield from (Easing(kind, overshoot=s) for s in BACKS)
        elif family == "elastic":
            yield from (Easing(kind, amplitude=a, period=p) for a, p in ELASTICS)
        elif kind != "smoothstep":  # the one kind Blender has no easing for
            yield Easing(kind)


def _tolerance(easing: Easing) -> float:
    # the elastic wave is up to `amplitude` tall, and its float32 phase error grows with the waves per segment
    if easing.family != "elastic":
        return TOL
    return TOL * max(1.0, easing.amplitude) * max(1.0, 0.3 / easing.period)


@pytest.fixture
def fcurve(new_object):
    """A location[0] F-curve with two keys, on a new action (slotted on 4.4+, through compat)."""
    obj = new_object()
    action = compat.new_action("easing")
    curve = compat.ensure_fcurve(action, obj, "location", 0)
    curve.keyframe_points.add(2)
    return curve


def _blender_curve(curve, v0: float, change: float, frames: float, props: dict):
    first, second = curve.keyframe_points
    first.co = (0.0, v0)
    second.co = (frames, v0 + change)
    for name, value in props.items():
        setattr(first, name, value)
    # frames as Blender holds them (float32), so both sides evaluate at the same times
    at = np.linspace(0.0, frames, SAMPLES).astype(np.float32).astype(np.float64)
    return at, np.array([curve.evaluate(f) for f in at])


@pytest.mark.parametrize("easing", list(_cases()), ids=lambda e: str(e.to_json()))
def test_blender_evaluates_our_easing(fcurve, easing):
    for v0, change, frames in SEGMENTS:
        props = blender_easing(easing, frames=frames, change=change)
        if props is None:  # only the wide elastic wave on a falling channel (see the test below)
            assert easing.family == "elastic" and easing.amplitude > 1.0 and change < 0.0
            continue
        at, got = _blender_curve(fcurve, v0, change, frames, props)
        ours = v0 + change * easing(at / frames)
        error = np.abs(got - ours).max() / abs(change)
        assert error <= _tolerance(easing), f"{easing} over {frames} frames by {change}: off by {error:.3g}"


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_a_wide_elastic_wave_on_a_falling_channel_is_not_the_mirror(fcurve, direction):
    """Why blender_easing returns None there: easing.cc's phase asinf(change / amplitude) changes sign with the
    change, so the falling wave is not the rising one turned over (amplitude <= |change| is, and is mapped)."""
    easing = Easing(f"elastic_{direction}", amplitude=1.5)
    props = blender_easing(easing, frames=37.0, change=2.5)
    at, got = _blender_curve(fcurve, 0.5, -2.5, 37.0, props)
    assert np.abs(got - (0.5 - 2.5 * easing(at / 37.0))).max() > 0.1


@pytest.mark.parametrize("family", FAMILIES)
def test_blenders_auto_easing_is_out_for_back_bounce_elastic_else_in(fcurve, family):
    """Why blender_easing always names the direction: AUTO means a different one per type."""
    params = {"back": 1.70158} if family == "back" else {}
    if family == "elastic":
        params = {"amplitude": 1.0, "period": 30.0}
    at, got = _blender_curve(fcurve, 0.0, 1.0, 100.0, {"interpolation": family.upper(), "easing": "AUTO", **params})
    direction = "out" if family in ("back", "bounce", "elastic") else "in"
    expected = Easing(f"{family}_{direction}")(at / 100.0)  # the defaults: overshoot 1.70158, amplitude 1, period 0.3
    assert np.abs(got - expected).max() <= _tolerance(Easing(f"{family}_{direction}"))


def test_keys_take_the_properties_blender_easing_gives(fcurve):
    props = blender_easing(Easing("elastic_in", amplitude=0.5, period=0.25), frames=40.0, change=-2.0)
    _blender_curve(fcurve, 1.0, -2.0, 40.0, props)
    first = fcurve.keyframe_points[0]
    assert (first.interpolation, first.easing) == ("ELASTIC", "EASE_IN")
    assert math.isclose(first.amplitude, 1.0, rel_tol=1e-7) and math.isclose(first.period, 10.0, rel_tol=1e-7)
