"""Preset format version 2: per-key control of the curves, the monotone family and Blender's easing set."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from canned_animations.core import animation as anim
from canned_animations.core import motion, rotations

PRESETS = Path(__file__).resolve().parents[2] / "presets"

SOURCE = "presets/v2.json"
G = 9.81
#: Second differences of float64 samples of a parabola recover g to this (m/s²).
ACCELERATION_TOL = 1e-6
#: Positions that should be exact (a hold, a chord, a key) to float64 rounding.
EXACT = 1e-12


def preset(keys, **top):
    data = {"format": "canned-animation", "version": 2, "name": "v2", "fps": 50, "keys": keys}
    data.update(top)
    return data


def load(keys, **top) -> anim.Animation:
    return anim.from_dict(preset(keys, **top), source=SOURCE)


def refusal(keys, **top) -> anim.PresetError:
    with pytest.raises(anim.PresetError) as info:
        load(keys, **top)
    return info.value


def key(time, location, **fields):
    return {"time": time, "location": list(location), **fields}


THREE = [key(0, (0, 0, 0)), key(1, (1, 1, 0)), key(2, (2, 0, 0))]


def test_a_thrown_ball_is_an_exact_parabola():
    v0, vx = 4.0, 0.5
    times = [0.0, 0.2, 0.55, 0.8]
    keys = [key(t, (vx * t, 0, v0 * t - G * t * t / 2), velocity=[vx, 0, v0 - G * t]) for t in times]
    samples = motion.sample(load(keys))["interpolating"]
    dt = 1 / 50
    z = samples.location[:, 2]
    np.testing.assert_allclose(np.diff(z, 2) / dt**2, -G, atol=ACCELERATION_TOL)
    np.testing.assert_allclose(samples.location[:, 0], vx * samples.time, atol=EXACT)


def test_a_step_holds_the_whole_pose_and_the_approximating_curve_holds_its_own():
    keys = [
        key(0, (0, 0, 0)),
        key(1, (1, 0, 0), interpolation="step", rotation={"euler": [0, 0, 90]}, scale=[2, 2, 2]),
        key(2, (2, 3, 0), rotation={"euler": [0, 0, 180]}, scale=[1, 1, 1]),
        key(3, (3, 0, 0)),
    ]
    both = motion.sample(load(keys))
    s = both["interpolating"]
    hold = (s.time >= 1.0) & (s.time < 2.0)
    np.testing.assert_allclose(s.location[hold], [[1, 0, 0]] * hold.sum(), atol=EXACT)
    np.testing.assert_allclose(s.scale[hold], 2.0, atol=EXACT)
    angles = np.degrees(rotations.to_euler(s.rotation[hold]))
    np.testing.assert_allclose(angles[:, 2], 90.0, atol=1e-9)
    after = s.time == 2.0
    np.testing.assert_allclose(s.location[after], [[2, 3, 0]], atol=EXACT)  # and jumps at the next key
    a = both["approximating"]
    held = a.location[hold]
    np.testing.assert_allclose(held, held[:1].repeat(len(held), 0), atol=EXACT)


def test_a_linear_segment_is_straight_at_constant_speed_with_slerp_and_lerp():
    keys = [
        key(0, (0, 0, 0), rotation={"euler": [0, 0, 0]}),
        key(1, (1, 2, 0), interpolation="linear", rotation={"euler": [0, 0, 60]}, scale=[1, 1, 1]),
        key(3, (3, 2, 2), rotation={"euler": [0, 0, 120]}, scale=[2, 1, 1]),
        key(4, (3, 0, 0), rotation={"euler": [0, 0, 100]}),
    ]
    s = motion.sample(load(keys, rotation={"interpolation": "squad"}))["interpolating"]
    inside = (s.time >= 1) & (s.time <= 3)
    u = ((s.time[inside] - 1) / 2)[:, None]
    np.testing.assert_allclose(s.location[inside], (1 - u) * [1, 2, 0] + u * [3, 2, 2], atol=EXACT)
    np.testing.assert_allclose(s.scale[inside][:, 0], 1 + u[:, 0], atol=EXACT)
    angles = np.degrees(rotations.to_euler(s.rotation[inside]))[:, 2]
    np.testing.assert_allclose(angles, 60 + 60 * u[:, 0], atol=1e-9)  # slerp about one axis: linear in angle


def test_corner_and_broken_keys_kink_and_velocities_are_the_final_motion():
    keys = [
        key(0, (0, 0, 0)),
        key(1, (1, 1, 0), tangent="corner"),
        key(2, (2, 0, 0), in_velocity=[3, 0, 0], out_velocity=[0, -2, 0]),
        key(3, (3, 0, 0)),
    ]
    compiled = motion.compile(load(keys))
    chain = compiled.curves["interpolating"]
    np.testing.assert_allclose(chain.velocity([1 - 1e-9])[0], [1, 1, 0], atol=1e-6)
    np.testing.assert_allclose(chain.velocity([1.0])[0], [1, -1, 0], atol=1e-9)
    np.testing.assert_allclose(chain.velocity([2 - 1e-9])[0], [3, 0, 0], atol=1e-6)
    np.testing.assert_allclose(chain.velocity([2.0])[0], [0, -2, 0], atol=1e-9)
    corners = compiled.native_channels("interpolating")["location"].corners
    assert corners == (False, True, True, False)


def test_the_monotone_family_never_overshoots_and_is_pchip():
    times = [0, 0.4, 1.0, 1.3, 2.2, 3.0]
    zs = [0, 1, 1, 0.2, 0.25, 3]
    keys = [key(t, (0, 0, z)) for t, z in zip(times, zs, strict=True)]
    s = motion.sample(load(keys, position={"interpolating": "monotone"}))["interpolating"]
    np.testing.assert_allclose(s.location[:, 2], PchipInterpolator(times, zs)(s.time), atol=EXACT)


def test_per_key_tcb_and_clamped_tangents():
    keys = [
        key(0, (0, 0, 0)),
        key(1, (1, 2, 0), tension=0.5, bias=-0.2),
        key(2, (2, 2.1, 0), tangent="clamped"),
        key(3, (3, 0, 0)),
    ]
    compiled = motion.compile(load(keys, position={"interpolating": "kochanek_bartels", "options": {"tension": 0.1}}))
    chain = compiled.curves["interpolating"]
    pchip = PchipInterpolator([0, 1, 2, 3], [[0, 0, 0], [1, 2, 0], [2, 2.1, 0], [3, 0, 0]]).derivative()([2.0])[0]
    np.testing.assert_allclose(chain.velocity([2.0])[0], pchip, atol=1e-12)


def test_an_overshooting_easing_runs_past_the_end_key():
    keys = [key(0, (0, 0, 0), interpolation="linear", easing={"kind": "back_out", "overshoot": 3.0}), key(1, (1, 0, 0))]
    s = motion.sample(load(keys))["interpolating"]
    assert s.location[:, 0].max() > 1.05 and s.location[-1, 0] == pytest.approx(1.0, abs=EXACT)
    eased = [key(0, (0, 0, 0), easing="elastic_out"), key(1, (1, 0, 0)), key(2, (1, 1, 0))]
    s = motion.sample(load(eased))["interpolating"]
    assert np.isfinite(s.location).all() and s.location[:, 0].max() > 1.0  # the piece's own cubic, past key 1


def test_native_channels_say_how_each_piece_is_written():
    keys = [
        key(0, (0, 0, 0), interpolation="step"),
        key(1, (1, 0, 0), interpolation="linear", easing="bounce_out"),
        key(2, (2, 1, 0), interpolation="linear"),
        key(3, (3, 0, 0)),
        key(4, (4, 1, 0), easing="quad_in"),
        key(5, (5, 0, 0)),
    ]
    compiled = motion.compile(load(keys))
    dense = compiled.native_channels("interpolating")["location"]  # a curve segment with an easing: keys at frames
    fps = compiled.animation.fps
    inside = int(fps) - 1  # the whole frames strictly inside 4 s .. 5 s
    assert dense.dense and dense.kinds == ("step", "eased", "linear", "curve", *["linear"] * (inside + 1))
    np.testing.assert_allclose(dense.chain.times[4:-1] * fps, np.arange(4 * fps, 5 * fps))
    assert compiled.exact_location_chains()["interpolating"] is None
    keys[4].pop("easing")
    native = motion.compile(load(keys)).native_channels("interpolating")["location"]
    assert native.kinds == ("step", "eased", "linear", "curve", "curve")
    assert native.easings[1].kind == "bounce_out"
    assert motion.compile(load(keys)).native_channels("approximating")["location"] is None  # it holds a step


def test_dump_writes_version_1_when_no_version_2_field_is_used(tmp_path):
    plain = load(THREE)
    assert anim.to_dict(plain)["version"] == 1
    shaped = load([key(0, (0, 0, 0), tangent="clamped"), *THREE[1:]])
    text = anim.dumps(shaped)
    assert json.loads(text)["version"] == 2
    assert anim.to_dict(anim.loads(text, source=SOURCE)) == anim.to_dict(shaped)


EVERY_FIELD = [
    key(0, (0, 0, 0), easing={"kind": "elastic_out", "amplitude": 0.5, "period": 0.25}, interpolation="linear"),
    key(1, (1, 1, 0), tangent="corner"),
    key(2, (2, 0, 0), velocity=[1, 0, 0], scale=[1, 1, 1], scale_velocity=[0.1, 0, 0]),
    key(3, (3, 1, 0), in_velocity=[1, 0, 0], out_velocity=[0, 1, 0], tension=0.2, continuity=-0.1, bias=0.3),
    key(4, (4, 0, 0), interpolation="step", tangent="clamped"),
    key(5, (5, 0, 0)),
]


def test_every_field_round_trips():
    animation = load(EVERY_FIELD, position={"interpolating": "kochanek_bartels"})
    again = anim.loads(anim.dumps(animation), source=SOURCE)
    assert anim.to_dict(again) == anim.to_dict(animation)
    assert anim.to_dict(animation)["keys"][0]["easing"] == {"kind": "elastic_out", "amplitude": 0.5, "period": 0.25}
    samples = motion.sample(animation)
    assert all(np.isfinite(s.location).all() for s in samples.values())


REFUSALS = [
    ([key(0, (0, 0, 0), tangent="smooth"), *THREE[1:]], {}, "keys[0].tangent", "valid: auto, clamped, corner"),
    ([key(0, (0, 0, 0), interpolation="bezier"), *THREE[1:]], {}, "keys[0].interpolation", "valid: curve, linear"),
    ([key(0, (0, 0, 0), velocity=[1, 0]), *THREE[1:]], {}, "keys[0].velocity", "must have 3 numbers"),
    ([key(0, (0, 0, 0), velocity=[1, "a", 0]), *THREE[1:]], {}, "keys[0].velocity[1]", "must be a number"),
    ([key(0, (0, 0, 0), velocity=[1e8, 0, 0]), *THREE[1:]], {}, "keys[0].velocity[0]", "out of range"),
    (
        [key(0, (0, 0, 0), tension=1.5), *THREE[1:]],
        {"position": {"interpolating": "kochanek_bartels"}},
        "keys[0].tension",
        "out of range",
    ),
    ([key(0, (0, 0, 0), bias=0.5), *THREE[1:]], {}, "keys[0].bias", "per-key TCB needs kochanek_bartels"),
    ([key(0, (0, 0, 0), tangent="corner", velocity=[1, 0, 0]), *THREE[1:]], {}, "keys[0].tangent", "replaces"),
    ([key(0, (0, 0, 0), velocity=[1, 0, 0], in_velocity=[1, 0, 0]), *THREE[1:]], {}, "keys[0].in_velocity", "not both"),
    ([key(0, (0, 0, 0), velocity=[1, 0, 0], easing="quad_in"), *THREE[1:]], {}, "keys[0].velocity", "easing quad_in"),
    (
        [THREE[0], key(1, (1, 1, 0), velocity=[1, 0, 0]), THREE[2]],
        {"timing": {"easing": "sine_in_out"}},
        "keys[1].velocity",
        "would change it",
    ),
    (
        [key(0, (0, 0, 0), tangent="clamped"), *THREE[1:]],
        {"position": {"interpolating": "natural"}},
        "keys[0].tangent",
        "natural takes its tangents",
    ),
    (
        [key(0, (0, 0, 0), tangent="clamped"), *THREE[1:]],
        {"position": {"interpolating": "monotone"}},
        "keys[0].tangent",
        "monotone clamps",
    ),
    ([*THREE[:2], key(2, (2, 0, 0), interpolation="linear")], {}, "keys[2].interpolation", "last key starts no"),
    (
        [key(0, (0, 0, 0), interpolation="step"), *THREE[1:]],
        {"position": {"constant_speed": True}},
        "keys[0].interpolation",
        "constant_speed",
    ),
    ([key(0, (0, 0, 0), easing={"kind": "back_in", "overshoot": 11}), *THREE[1:]], {}, "keys[0].easing", "overshoot"),
    ([key(0, (0, 0, 0), easing={"kind": "back_in", "amplitude": 1}), *THREE[1:]], {}, "keys[0].easing", "amplitude"),
    (
        [key(0, (0, 0, 0), easing={"kind": "back_in", "overshot": 1}), *THREE[1:]],
        {},
        "keys[0].easing.overshot",
        "unknown field",
    ),
    ([key(0, (0, 0, 0), easing="wobble_out"), *THREE[1:]], {}, "keys[0].easing", "valid: linear, ease_in"),
    (
        [THREE[0], key(1, (1, 1, 0), velocity=[5, 0, 0], interpolation="linear"), THREE[2]],
        {},
        "keys[1].velocity",
        "outgoing segment (keys[1] to keys[2]) is linear",
    ),
    (
        [key(0, (0, 0, 0), interpolation="step"), key(1, (1, 1, 0), in_velocity=[5, 0, 0]), THREE[2]],
        {},
        "keys[1].in_velocity",
        "incoming segment (keys[0] to keys[1]) is step",
    ),
]


@pytest.mark.parametrize(("keys", "top", "path", "reason"), REFUSALS, ids=[r[2] + ":" + r[3] for r in REFUSALS])
def test_each_new_field_is_refused_at_its_path(keys, top, path, reason):
    error = refusal(keys, **top)
    assert (error.file, error.path) == (SOURCE, path), str(error)
    assert reason in error.reason, str(error)


@pytest.mark.parametrize(
    ("field", "value", "path"),
    [
        ("tangent", "clamped", "keys[0].tangent"),
        ("easing", "bounce_out", "keys[0].easing"),
        ("easing", {"kind": "ease_in"}, "keys[0].easing"),
        ("velocity", [1, 0, 0], "keys[0].velocity"),
    ],
)
def test_a_version_1_file_with_a_version_2_field_is_refused(field, value, path):
    keys = [key(0, (0, 0, 0), **{field: value}), *THREE[1:]]
    error = refusal(keys, version=1)
    assert error.path == path and "needs format version 2" in error.reason
    error = refusal(THREE, version=1, position={"interpolating": "monotone"})
    assert error.path == "position.interpolating"


# --------------------------------------------------------------------------------------------------------------------
# problems(data): every problem, not just the first; the version the fields need


def test_problems_lists_every_rule_a_preset_breaks_each_at_its_field():
    data = {
        "format": "canned-animation",
        "version": 2,
        "name": "many",
        "loop": False,
        "repeat": 3,
        "position": {"interpolating": "natural"},
        "keys": [
            {"time": 0, "location": [0, 0, 0], "in_velocity": [1, 0, 0]},
            {"time": 1, "location": [1, 0, 0], "tangent": "clamped", "tension": 0.3},
            {"time": 2, "location": [1, 0, 0], "interpolation": "step"},
        ],
    }
    found = {(e.path, e.reason.split(":")[0]) for e in anim.problems(data, source="many.json")}
    assert {path for path, _ in found} == {
        "repeat",
        "keys[0].in_velocity",
        "keys[1].tangent",
        "keys[1].tension",
        "keys[2].interpolation",
    }
    with pytest.raises(anim.PresetError) as first:
        anim.from_dict(data, source="many.json")
    assert first.value.path in {path for path, _ in found}  # the loader refuses at one of them


def test_problems_ends_with_the_problem_that_stops_reading():
    data = {"format": "canned-animation", "version": 2, "name": "x", "repeat": 2, "keys": [{"time": 0}, {"time": 1}]}
    found = anim.problems(data)
    assert [e.path for e in found] == ["repeat", "keys[0].location"]


def test_problems_of_a_good_preset_is_empty():
    assert anim.problems(anim.to_dict(anim.load(PRESETS / "bouncing_ball.json"))) == []


@pytest.mark.parametrize(
    ("extra", "version"),
    [({}, 1), ({"loop": "offset"}, 2), ({"timing": {"easing": "back_out"}}, 2), ({"repeat": 2}, 2)],
)
def test_format_version_is_the_loaders_own_rule(extra, version):
    data = {"format": "canned-animation", "version": 2, "name": "v", "loop": True, **extra}
    data["keys"] = [{"time": t, "location": [x, 0, 0]} for t, x in ((0, 0), (1, 1), (2, 0))]
    assert anim.format_version(data) == version
    anim.from_dict({**data, "version": version})  # the version chosen reads back
