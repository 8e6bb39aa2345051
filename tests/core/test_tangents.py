"""Per-key tangents (core.tangents) against scipy and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

from canned_animations.core import splines, tangents

#: PCHIP tangents and curves equal scipy's to this (relative to the data's size), the issue's figure.
PCHIP_TOL = 1e-12
#: A Hermite piece with the true end velocities reproduces a parabola to float64 rounding.
EXACT_TOL = 1e-12


def keys(seed: int, n: int, d: int = 3):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.05, 2.0, n))
    points = rng.normal(size=(n, d)) * rng.uniform(0.1, 10.0)
    points[rng.uniform(size=(n, d)) < 0.15] = 0.0  # flat chords and repeated values: the harmonic mean's zero cases
    return times, points


@settings(max_examples=200, derandomize=True, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 40))
def test_pchip_tangents_are_scipys_on_non_uniform_times(seed, n):
    times, points = keys(seed, n)
    ours = tangents.pchip_tangents(times, points)
    theirs = PchipInterpolator(times, points).derivative()(times)
    scale = max(1.0, np.abs(theirs).max())
    np.testing.assert_allclose(ours, theirs, atol=PCHIP_TOL * scale, rtol=0)


@settings(max_examples=60, derandomize=True, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 30))
def test_the_monotone_family_is_scipys_pchip(seed, n):
    times, points = keys(seed, n)
    chain = tangents.shaped_chain("monotone", times, points)
    t = np.linspace(times[0], times[-1], 997)
    expected = PchipInterpolator(times, points)(t)
    np.testing.assert_allclose(chain.position(t), expected, atol=PCHIP_TOL * max(1.0, np.abs(points).max()), rtol=0)


def test_a_closed_monotone_curve_uses_the_seams_neighbours():
    times = np.array([0.0, 1.0, 2.5, 3.0, 4.0])
    points = np.array([[0.0], [2.0], [1.0], [3.0], [0.0]])
    m = tangents.pchip_tangents(times, points, closed=True)
    # the seam (key 0 = key 4) sits between the chords (0 - 3) / 1 and (2 - 0) / 1: signs differ, a local extremum
    assert m[0, 0] == 0.0 and m[-1, 0] == 0.0
    chain = tangents.shaped_chain("monotone", times, points, closed=True)
    assert chain.closed and np.allclose(chain.position([0.0, 4.0]), [[0.0], [0.0]])


def test_known_velocities_reproduce_a_parabola_exactly():
    """A ball thrown up at 5 m/s under g = 9.81: each Hermite piece with the true velocities is the parabola."""
    g, v0 = 9.81, 5.0
    times = np.array([0.0, 0.3, 0.51, 0.9, 1.0])
    height = v0 * times - g * times**2 / 2
    speed = v0 - g * times
    points = np.column_stack([times * 0.8, np.zeros_like(times), height])
    velocity = np.column_stack([np.full_like(times, 0.8), np.zeros_like(times), speed])
    n = len(times)
    controls = tangents.KeyControls((None,) * n, velocity, velocity, np.full((n, 3), np.nan), ("curve",) * (n - 1))
    chain = tangents.shaped_chain("catmull_rom", times, points, controls=controls)
    t = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(chain.position(t)[:, 2], v0 * t - g * t**2 / 2, atol=EXACT_TOL, rtol=0)
    np.testing.assert_allclose(chain.acceleration(t)[:, 2], -g, atol=1e-9, rtol=0)
    # the same as scipy's Hermite spline with those slopes
    np.testing.assert_allclose(chain.position(t), CubicHermiteSpline(times, points, velocity)(t), atol=EXACT_TOL)


def test_corner_and_broken_keys_kink_the_curve():
    times = np.array([0.0, 1.0, 2.0, 3.0])
    points = np.array([[0.0, 0, 0], [1.0, 1, 0], [2.0, 0, 0], [3.0, 1, 0]])
    n = len(times)
    blank = np.full((n, 3), np.nan)
    controls = tangents.KeyControls((None, "corner", None, None), blank, blank, np.full((n, 3), np.nan), ("curve",) * 3)
    chain = tangents.shaped_chain("catmull_rom", times, points, controls=controls)
    junction = chain.continuity()[0]
    assert junction.position_gap < 1e-12 and junction.velocity_jump > 1.0  # C0, not C1
    np.testing.assert_allclose(chain.velocity([1.0 - 1e-9])[0], [1, 1, 0], atol=1e-6)  # arrives along the chord
    np.testing.assert_allclose(chain.velocity([1.0])[0], [1, -1, 0], atol=1e-9)  # leaves along the next one
    out = blank.copy()
    out[2] = [0.0, 4.0, 0.0]
    inn = blank.copy()
    inn[2] = [2.0, 0.0, 0.0]
    broken = tangents.KeyControls((None,) * n, inn, out, np.full((n, 3), np.nan), ("curve",) * 3)
    chain = tangents.shaped_chain("catmull_rom", times, points, controls=broken)
    np.testing.assert_allclose(chain.velocity([2.0 - 1e-9])[0], [2, 0, 0], atol=1e-6)
    np.testing.assert_allclose(chain.velocity([2.0])[0], [0, 4, 0], atol=1e-9)


def test_linear_and_step_segments_are_straight_and_the_neighbours_keep_their_tangents():
    times, points = keys(3, 6)
    n = len(times)
    blank = np.full((n, 3), np.nan)
    segments = ("curve", "linear", "curve", "step", "curve")
    controls = tangents.KeyControls((None,) * n, blank, blank, np.full((n, 3), np.nan), segments)
    chain = tangents.shaped_chain("catmull_rom", times, points, controls=controls)
    plain = splines.catmull_rom(times, points)
    t = np.linspace(times[1], times[2], 50)
    u = ((t - times[1]) / (times[2] - times[1]))[:, None]
    np.testing.assert_allclose(chain.position(t), (1 - u) * points[1] + u * points[2], atol=1e-12)
    # the curve segment before the linear one keeps its own tangent where it leaves key 0
    np.testing.assert_allclose(chain.velocity([times[0]]), plain.velocity([times[0]]), atol=1e-12)


def test_per_key_tcb_overrides_the_options_only_at_that_key():
    times, points = keys(5, 7)
    tcb = np.full((7, 3), np.nan)
    tcb[3] = [0.5, -0.5, 0.25]
    n = len(times)
    blank = np.full((n, 3), np.nan)
    controls = tangents.KeyControls((None,) * n, blank, blank, tcb, ("curve",) * (n - 1))
    ours = tangents.shaped_chain("kochanek_bartels", times, points, controls=controls, options={"tension": 0.2})
    everywhere = splines.kochanek_bartels(times, points, tension=0.5, continuity=-0.5, bias=0.25)
    default = splines.kochanek_bartels(times, points, tension=0.2)
    cp = ours.control_points
    np.testing.assert_allclose(cp[3, 1], everywhere.control_points[3, 1], atol=1e-12)  # leaving key 3
    np.testing.assert_allclose(cp[2, 2], everywhere.control_points[2, 2], atol=1e-12)  # arriving at key 3
    np.testing.assert_allclose(cp[0], default.control_points[0], atol=1e-12)
    np.testing.assert_allclose(cp[5], default.control_points[5], atol=1e-12)


@pytest.mark.parametrize("family", ["catmull_rom", "cardinal", "kochanek_bartels", "linear", "natural"])
def test_without_controls_the_shaped_chain_is_the_family(family):
    times, points = keys(11, 9)
    options = {"tension": 0.3} if family in ("cardinal", "kochanek_bartels") else {}
    ours = tangents.shaped_chain(family, times, points, options=options)
    theirs = splines.make_curve(family, times, points, **options)
    np.testing.assert_allclose(ours.control_points, theirs.control_points, atol=1e-12, rtol=1e-12)


def test_pieces_evaluate_past_their_ends():
    times, points = keys(2, 4)
    chain = splines.catmull_rom(times, points)
    inside = tangents.evaluate_pieces(chain, np.array([1, 1]), np.array([0.0, 0.5]))
    np.testing.assert_allclose(inside, chain.position([times[1], (times[1] + times[2]) / 2]), atol=1e-12)
    beyond = tangents.evaluate_pieces(chain, np.array([1]), np.array([1.1]))
    assert not np.allclose(beyond, chain.position([times[2] + 0.1 * (times[2] - times[1])]))  # its own cubic


# --------------------------------------------------------------------------------------------------------------------
# Blender's own tangents (format 3): auto_clamped and vector (tests/blender/test_blender_tangents.py checks them
# against keyframe_insert-ed keys)


def _blender_preset(tangent_of, *, loop=False, **fields):
    from canned_animations.core import animation

    points = [[0, 0, 0], [1, 2, 0], [2, -1, 1], [3, 0.5, 0], [0, 0, 0]] if loop else [[0, 0, 0], [1, 2, 0], [2, -1, 1]]
    times = [0, 0.5, 1.25, 2.0, 2.5][: len(points)]
    keys = [animation.key_dict(t, p) for t, p in zip(times, points, strict=True)]
    for i, key in enumerate(keys):
        if tangent_of(i):
            key["tangent"] = tangent_of(i)
    return animation.preset_dict("blender_tangents", keys, loop=loop, **fields)


def test_vector_on_every_key_is_the_straight_chords_at_constant_speed():
    from canned_animations.core import animation, motion

    t = np.linspace(0.0, 1.25, 61)
    vector = motion.compile(animation.from_dict(_blender_preset(lambda i: "vector")))
    linear = motion.compile(animation.from_dict(_blender_preset(lambda i: None, interpolating="linear")))
    np.testing.assert_allclose(
        vector.sample(t)["interpolating"].location, linear.sample(t)["interpolating"].location, atol=1e-12
    )


def test_blender_tangents_need_format_3_and_dump_as_it():
    from canned_animations.core import animation

    data = _blender_preset(lambda i: "auto_clamped" if i == 1 else None)
    assert animation.format_version(data) == 3 and data["version"] == 3
    with pytest.raises(animation.PresetError, match=r'keys\[1\]\.tangent: needs format version 3 .*"version": 2'):
        animation.from_dict({**data, "version": 2})
    loaded = animation.from_dict(data)
    assert animation.dumps(animation.loads(animation.dumps(loaded))) == animation.dumps(loaded)
    assert animation.format_version(_blender_preset(lambda i: "clamped")) == 2


def test_a_closed_curve_of_auto_clamped_keys_is_smooth_across_its_seam():
    from canned_animations.core import animation, motion

    m = motion.compile(animation.from_dict(_blender_preset(lambda i: "auto_clamped", loop=True)))
    curve = m.curves["interpolating"]
    np.testing.assert_allclose(curve.position([0.0]), curve.position([2.5]), atol=1e-12)
    np.testing.assert_allclose(curve.velocity([1e-9]), curve.velocity([2.5 - 1e-9]), atol=1e-5)
    assert m.artist_channels("interpolating")["location"][0].spec["cycles"]["after"] == "repeat"


def test_an_auto_clamped_key_is_flat_at_an_extreme_and_leaves_the_family_keys_their_pieces():
    from canned_animations.core import animation, motion

    m = motion.compile(animation.from_dict(_blender_preset(lambda i: "auto_clamped" if i == 1 else None)))
    velocity = m.curves["interpolating"].velocity([0.5])  # key 1 is the extreme in y: Blender clamps it flat
    assert abs(velocity[0, 1]) < 1e-9 and velocity[0, 0] > 0.1
    handles = m.handle_curves.location[0].fcurve
    assert handles.handle_left_type[0] == "free" and handles.handle_left_type[1] == "auto_clamped"
