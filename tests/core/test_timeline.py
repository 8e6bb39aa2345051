"""core.timeline: timeline presets (format 3) read, placed and composed; closed forms and every refusal.

Blender's NLA is the oracle of the mixing (tests/blender/test_timeline_nla.py); here the closed forms the composition
must keep whatever the NLA does: a clip alone is the clip, a layer of influence 0 changes nothing, replace at w mixes
by w, combine adds the clip's change, speed / reverse / repeat re-time the clip."""

from __future__ import annotations

import json

import numpy as np
import pytest

from canned_animations.core import animation, limits, motion, rotations
from canned_animations.core import timeline as core_timeline
from canned_animations.core.animation import PresetError

BASE = {"format": "canned-animation", "version": 3, "name": "layered", "fps": 24}
TOL = 1e-12


def timeline(*clips, **header):
    return animation.from_dict({**BASE, **header, "timeline": list(clips)})


def generator(name, **params):
    return animation.from_dict({"format": "canned-animation", "version": 2, "generator": name, "params": params})


def sampled(anim, times):
    return motion.compile(anim).sample(times)


def angle(q0, q1):
    return float(np.max(rotations.angle_between(q0, q1)))


TIMES = np.linspace(-0.5, 6.0, 157)


@pytest.mark.parametrize("variant", animation.VARIANTS)
@pytest.mark.parametrize(
    "source", [{"generator": "hover"}, {"preset": "bouncing_ball"}, {"preset": "tumbling_cube.json"}]
)
def test_a_single_replace_clip_is_the_clip(source, variant):
    clip = (
        generator("hover")
        if "generator" in source
        else animation.load(animation.shipped_presets_dir() / (source["preset"].removesuffix(".json") + ".json"))
    )
    composed = sampled(timeline(source), TIMES)[variant]
    alone = sampled(clip, TIMES + clip.keys[0].time)[variant]
    np.testing.assert_allclose(composed.location, alone.location, atol=TOL)
    np.testing.assert_allclose(composed.scale, alone.scale, atol=TOL)
    assert angle(composed.rotation, alone.rotation) < 1e-7


@pytest.mark.parametrize("blend", core_timeline.BLENDS)
def test_a_layer_of_influence_zero_changes_nothing(blend):
    below = timeline({"generator": "hover"})
    layered = timeline({"generator": "hover"}, {"generator": "spin", "blend": blend, "at": 0.2, "influence": 0})
    a, b = sampled(below, TIMES), sampled(layered, TIMES)
    for variant in animation.VARIANTS:
        np.testing.assert_array_equal(a[variant].location, b[variant].location)
        np.testing.assert_array_equal(a[variant].rotation, b[variant].rotation)
        np.testing.assert_array_equal(a[variant].scale, b[variant].scale)


def test_combine_adds_the_clip_change_from_its_first_pose():
    hover, spin = generator("hover"), generator("spin")
    layered = timeline({"generator": "hover"}, {"generator": "spin", "blend": "combine", "at": 0})
    t = np.linspace(0, min(hover.clip_end, spin.clip_end), 50)
    got, h, s = sampled(layered, t), sampled(hover, t), sampled(spin, t)
    s0 = sampled(spin, [0.0])
    for variant in animation.VARIANTS:
        expected_location = h[variant].location + s[variant].location - s0[variant].location[0]
        np.testing.assert_allclose(got[variant].location, expected_location, atol=1e-12)
        change = rotations.multiply(rotations.conjugate(s0[variant].rotation[0]), s[variant].rotation)
        expected = rotations.multiply(h[variant].rotation, change)
        assert angle(got[variant].rotation, expected) < 1e-7
        np.testing.assert_allclose(
            got[variant].scale, h[variant].scale * s[variant].scale / s0[variant].scale[0], rtol=1e-12
        )


def test_combine_at_half_influence_turns_half_the_way():
    spin = generator("spin")
    layered = timeline({"generator": "spin", "blend": "combine", "influence": 0.5})
    t = np.linspace(0, 0.95 * spin.clip_end, 40)  # a whole turn (-1, 0, 0, 0) has no axis to turn half way about
    got, s = sampled(layered, t)["interpolating"], sampled(spin, t)["interpolating"]
    change = rotations.multiply(rotations.conjugate(s.rotation[0]), s.rotation)
    half = core_timeline.nla_power(rotations.make_sign_continuous(change), np.full(len(t), 0.5))
    assert angle(got.rotation, half) < 1e-7
    # half the turned angle about the same axis, however far the clip has turned (past half a turn: the long way)
    change = rotations.make_sign_continuous(change)
    turned = 2 * np.arccos(np.clip(change[:, 0], -1, 1))
    assert turned.max() > np.pi  # the spin turns more than half a turn: the power goes on the long way
    axis = change[len(t) // 4, 1:] / np.linalg.norm(change[len(t) // 4, 1:])  # the spin's axis
    expected = rotations.from_axis_angle(axis, turned / 2)
    assert angle(got.rotation, expected) < 1e-7


def test_replace_mixes_by_the_influence_and_ramps_in():
    hover, ball = generator("hover"), animation.load(animation.shipped_presets_dir() / "bouncing_ball.json")
    layered = timeline(
        {"generator": "hover"}, {"preset": "bouncing_ball", "at": 0.5, "influence": 0.5, "blend_in": 0.4}
    )
    t = np.array([0.5 + 0.1, 0.5 + 0.4, 1.5])
    got = sampled(layered, t)["interpolating"].location
    h = sampled(hover, t)["interpolating"].location
    b = sampled(ball, t - 0.5 + ball.keys[0].time)["interpolating"].location
    w = 0.5 * np.array([0.25, 1.0, 1.0])[:, None]
    np.testing.assert_allclose(got, h * (1 - w) + b * w, atol=1e-12)


def test_blend_out_fades_and_the_hold_after_is_nothing():
    layered = timeline({"generator": "hover"}, {"generator": "spin", "blend": "combine", "at": 0.1, "blend_out": 0.3})
    clip = layered.timeline.clips[1]
    t = np.array([clip.end - 0.15, clip.end, clip.end + 1.0])
    _, w = clip.local(t, holds_back=False)
    np.testing.assert_allclose(w, [0.5, 0.0, 0.0], atol=1e-12)


def test_holds_first_clip_both_ways_others_forward_only():
    layered = timeline({"generator": "hover", "at": 1.0}, {"generator": "spin", "at": 3.0, "blend": "combine"})
    hover, spin = layered.timeline.clips
    t = np.array([0.0, 0.5, 2.0, 10.0])
    tau0, w0 = hover.local(t, holds_back=True)
    tau1, w1 = spin.local(t, holds_back=False)
    np.testing.assert_allclose(w0, [1, 1, 1, 1])
    np.testing.assert_allclose(tau0, [0, 0, 1.0, hover.duration])
    np.testing.assert_allclose(w1, [0, 0, 0, 1])
    assert tau1[-1] == spin.duration
    # before the layer starts the timeline is the first clip alone
    alone = timeline({"generator": "hover", "at": 1.0})
    early = np.linspace(0, 2.9, 30)
    np.testing.assert_array_equal(
        sampled(layered, early)["interpolating"].location, sampled(alone, early)["interpolating"].location
    )


@pytest.mark.parametrize("variant", animation.VARIANTS)
def test_speed_reverse_and_repeat_retime_the_clip(variant):
    spin = generator("spin")
    d = spin.clip_end - spin.keys[0].time
    fast = sampled(timeline({"generator": "spin", "speed": 2}), np.linspace(0, d / 2, 20))[variant]
    ref = sampled(spin, np.linspace(0, d, 20))[variant]
    assert angle(fast.rotation, ref.rotation) < 1e-7
    back = sampled(timeline({"generator": "spin", "reverse": True}), np.linspace(0, d, 20))[variant]
    ref = sampled(spin, d - np.linspace(0, d, 20))[variant]
    assert angle(back.rotation, ref.rotation) < 1e-7
    t = np.linspace(0, 2.5 * d, 41)
    twice = sampled(timeline({"generator": "spin", "repeat": 2.5}), t)[variant]
    phase = np.where(t >= 2.5 * d, 0.5 * d, np.fmod(t, d))
    ref = sampled(spin, phase)[variant]
    assert angle(twice.rotation, ref.rotation) < 1e-7


def test_at_forms():
    layered = timeline(
        {"generator": "hover", "at": 0.5},  # hover lasts 2 s
        {"generator": "spin", "label": "spin"},  # ">" by default: when the previous ends
        {"generator": "pulse", "at": "<"},
        {"generator": "pulse", "at": ">+0.5"},
        {"generator": "pulse", "at": "<-0.25"},
        {"generator": "pulse", "at": "spin+0.1"},
        {"generator": "pulse", "at": 4},
        {"generator": "pulse", "at": "spin"},
    )
    c = layered.timeline.clips
    assert c[0].start == 0.5
    assert c[1].start == pytest.approx(c[0].end)
    assert c[2].start == c[1].start
    assert c[3].start == pytest.approx(c[2].end + 0.5)
    assert c[4].start == pytest.approx(c[3].start - 0.25)
    assert c[5].start == pytest.approx(c[1].start + 0.1)
    assert c[6].start == 4
    assert c[7].start == c[1].start
    first = timeline({"generator": "hover", "at": ">"})
    assert first.timeline.clips[0].start == 0


def test_the_animation_keys_and_the_motion_interface():
    layered = timeline({"generator": "hover"}, {"generator": "spin", "blend": "combine", "at": "<+0.5"})
    tl = layered.timeline
    times = layered.times
    assert times[0] == tl.start and times[-1] == tl.end and np.all(np.diff(times) > 0)
    m = motion.compile(layered)
    at_keys = m.sample(times)["interpolating"]
    np.testing.assert_allclose(np.array([k.location for k in layered.keys]), at_keys.location, atol=1e-12)
    frames = m.sample_frames()
    assert frames["interpolating"].frame[0] == 0 and frames["interpolating"].time[-1] >= tl.end - 1e-9
    assert all(c is None for c in m.native_channels("interpolating").values())
    assert m.exact_location_chains() == {"interpolating": None, "approximating": None}
    np.testing.assert_allclose(m.key_distances()["interpolating"], 0, atol=1e-9)
    assert set(m.control_polygons()) == set(animation.VARIANTS)
    chain = m.curves["interpolating"]
    np.testing.assert_allclose(chain.position(times), at_keys.location, atol=1e-12)
    assert motion.of(m) is m
    motion.compile_checked(layered)  # inside the limits
    assert m.sample_frames()["interpolating"].name == "layered.interpolating"


def test_dump_load_dump_is_byte_identical(tmp_path):
    layered = timeline(
        {"generator": "hover", "params": {"height": 0.5}, "label": "a"},
        {"preset": "bouncing_ball", "at": "a+0.25", "blend": "combine", "influence": 0.5, "speed": 1.5, "repeat": 2},
        {"animation": json.loads(animation.dumps(generator("pulse"))), "reverse": True, "blend_in": 0.1},
        description="three clips",
    )
    text = animation.dumps(layered)
    assert json.loads(text)["version"] == 3 and "keys" not in json.loads(text)
    again = animation.loads(text)
    assert animation.dumps(again) == text
    path = tmp_path / "layered.json"
    animation.dump(again, path)
    assert path.read_text() == text
    np.testing.assert_array_equal(
        sampled(again, TIMES)["approximating"].location, sampled(layered, TIMES)["approximating"].location
    )


def test_preset_files_next_to_the_timeline_and_nested_timelines(tmp_path):
    (tmp_path / "hop.json").write_text(animation.dumps(generator("jump")))
    inner = {**BASE, "name": "inner", "timeline": [{"preset": "hop.json"}, {"generator": "spin", "blend": "combine"}]}
    (tmp_path / "inner.json").write_text(json.dumps(inner))
    outer = {**BASE, "timeline": [{"preset": "inner.json"}, {"preset": "hop.json", "at": ">"}]}
    (tmp_path / "outer.json").write_text(json.dumps(outer))
    loaded = animation.load(tmp_path / "outer.json")
    inner_motion = motion.compile(animation.load(tmp_path / "inner.json"))
    t = np.linspace(0, 1.0, 20)
    np.testing.assert_allclose(
        motion.compile(loaded).sample(t)["interpolating"].location, inner_motion.sample(t)["interpolating"].location
    )


# --------------------------------------------------------------------------------------------------------------------
# refusals, each at its field


def refused(data, source="<memory>"):
    with pytest.raises(PresetError) as caught:
        animation.from_dict(data, source=source)
    return caught.value


@pytest.mark.parametrize(
    ("clips", "path", "words"),
    [
        ([{"generator": "nope"}], "timeline[0].generator", "unknown generator 'nope'"),
        ([{"generator": "hover", "params": {"height": -1}}], "timeline[0].params.height", ""),
        ([{"preset": "no_such_preset"}], "timeline[0].preset", "unknown clip source 'no_such_preset'"),
        ([{"generator": "hover"}, {"generator": "spin", "at": "landing+0.1"}], "timeline[1].at", "unknown label"),
        (
            [{"generator": "hover", "at": "later"}, {"generator": "spin", "label": "later"}],
            "timeline[0].at",
            "unknown label 'later'",
        ),
        ([{"generator": "hover", "at": "<-1"}], "timeline[0].at", "a timeline starts at 0 s or later"),
        ([{"generator": "hover", "at": "sometime!"}], "timeline[0].at", "is not a start"),
        ([{"generator": "hover", "speed": 0}], "timeline[0].speed", "must be greater than 0"),
        ([{"generator": "hover", "speed": -2}], "timeline[0].speed", "must be greater than 0"),
        ([{"generator": "hover", "speed": 5000}], "timeline[0].speed", "out of range"),
        ([{"generator": "hover", "repeat": 0}], "timeline[0].repeat", "must be greater than 0"),
        ([{"generator": "hover", "influence": 1.5}], "timeline[0].influence", "out of range"),
        ([{"generator": "hover", "influence": -0.1}], "timeline[0].influence", "out of range"),
        ([{"generator": "hover", "blend": "add"}], "timeline[0].blend", "unknown value 'add'"),
        ([{"generator": "hover", "blend_in": 1.5, "blend_out": 1.0}], "timeline[0].blend_out", "longer than the clip"),
        ([{"generator": "hover", "blend_in": 5}], "timeline[0].blend_in", "longer than the clip"),
        ([{"generator": "hover", "blend_in": -1}], "timeline[0].blend_in", "0 or more"),
        ([{"generator": "hover", "reverse": "yes"}], "timeline[0].reverse", "true or false"),
        ([{"generator": "hover", "preset": "bouncing_ball"}], "timeline[0]", "exactly one of"),
        ([{"at": 0}], "timeline[0]", "exactly one of"),
        ([{"generator": "hover", "lable": "x"}], "timeline[0].lable", "unknown field"),
        ([{"preset": "bouncing_ball", "params": {}}], "timeline[0].params", "unknown field"),
        ([{"generator": "hover", "label": "Bad Label"}], "timeline[0].label", "must match"),
        ([{"generator": "hover", "label": "a"}, {"generator": "spin", "label": "a"}], "timeline[1].label", "already"),
        ([{"generator": "hover", "at": 50_000}], "timeline[0]", "at most 100,000 frames"),
        ([{"animation": {"format": "canned-animation", "version": 1}}], "timeline[0].animation.keys", "missing"),
        ("not a list", "timeline", "non-empty list"),
        ([], "timeline", "non-empty list"),
    ],
)
def test_refusals_at_their_field(clips, path, words):
    error = refused({**BASE, "timeline": clips})
    assert error.path == path, str(error)
    assert words in error.reason, str(error)


def test_a_timeline_needs_version_3():
    error = refused({**BASE, "version": 2, "timeline": [{"generator": "hover"}]})
    assert error.path == "timeline" and "needs format version 3" in error.reason


def test_a_timeline_that_includes_itself(tmp_path):
    a = {**BASE, "name": "a", "timeline": [{"preset": "b.json"}]}
    b = {**BASE, "name": "b", "timeline": [{"generator": "hover"}, {"preset": "a.json"}]}
    (tmp_path / "a.json").write_text(json.dumps(a))
    (tmp_path / "b.json").write_text(json.dumps(b))
    with pytest.raises(PresetError) as caught:
        animation.load(tmp_path / "a.json")
    assert caught.value.path == "timeline[0].preset"
    assert "includes itself (a.json -> b.json -> a.json)" in caught.value.reason
    (tmp_path / "c.json").write_text(json.dumps({**BASE, "name": "c", "timeline": [{"preset": "c.json"}]}))
    with pytest.raises(PresetError, match=r"timeline\[0\].preset: 'c.json' includes itself \(c.json -> c.json\)"):
        animation.load(tmp_path / "c.json")


def test_nesting_past_the_cap():
    data = {**BASE, "timeline": [{"generator": "hover"}]}
    for _ in range(limits.MAX_TIMELINE_NESTING - 1):
        data = {**BASE, "timeline": [{"animation": data}]}
    animation.from_dict(data)  # at the cap
    error = refused({**BASE, "timeline": [{"animation": data}]})
    prefix = ".".join(["timeline[0].animation"] * limits.MAX_TIMELINE_NESTING)
    assert error.path == f"{prefix}.timeline"
    assert f"nested {limits.MAX_TIMELINE_NESTING + 1} deep" in error.reason


def test_past_the_key_cap():
    keys = [{"time": i / 50, "location": [i % 2, 0, 0]} for i in range(51)]
    clip = {"format": "canned-animation", "version": 1, "name": "zig", "keys": keys}
    error = refused({**BASE, "fps": 0.1, "timeline": [{"animation": clip, "repeat": 1000, "speed": 0.01}]})
    assert error.path == "timeline" and "more than the cap of 10,000" in error.reason


def test_a_nested_file_refusal_names_its_file(tmp_path):
    (tmp_path / "broken.json").write_text('{"format": "canned-animation"}')
    (tmp_path / "t.json").write_text(json.dumps({**BASE, "timeline": [{"preset": "broken.json"}]}))
    with pytest.raises(PresetError) as caught:
        animation.load(tmp_path / "t.json")
    assert caught.value.path == "timeline[0].preset"
    assert "broken.json" in caught.value.reason and "required field is missing" in caught.value.reason


def test_the_drawn_curve_bends_at_a_replaced_pose_instead_of_shooting_off():
    """A clip replacing the pose at full influence makes the composed motion jump; the curves drawn through the
    composed keys (guides, plots) stay within three chords of their keys there (a finite difference across the jump
    would put control points hundreds of metres away)."""
    hold = {"format": "canned-animation", "version": 1, "name": "hold"}
    low = {**hold, "keys": [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [0, 0, 0.5]}]}
    high = {**hold, "keys": [{"time": 0, "location": [2, 0, 3]}, {"time": 1, "location": [2, 1, 3]}]}
    anim = timeline({"animation": low}, {"animation": high})
    compiled = motion.compile(anim)
    poses = compiled.key_locations
    reach = np.abs(np.diff(poses, axis=0)).max()
    for variant, curve in compiled.curves.items():
        assert np.abs(curve.control_points).max() <= np.abs(poses).max() + 3 * reach, variant
