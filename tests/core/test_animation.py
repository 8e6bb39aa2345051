"""The preset format: validation (every refusal names file, JSON path and reason), round trips, sampling."""

import copy
import json
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from canned_animations.core import animation as anim
from canned_animations.core import motion, rotations
from canned_animations.formats.samples_csv import HEADER, read_csv, to_csv_text, write_csv

THROUGH_KEYS_TOL = 1e-9  # interpolating curves hit their keys (pure math)
HOLD_TOL = 1e-12  # a held orientation does not move (radians)
MISS_MIN = 1e-3  # approximating curves miss inner keys by at least this (m) in the base preset
SIGN_DOT_TOL = 1e-12  # |q_sampled · q_key| = 1 at the keys
UNIT_TOL = 1e-12
CSV_ROUND_TRIP_TOL = 0.0  # %.17g is exact for float64

BASE = {
    "format": "canned-animation",
    "version": 1,
    "name": "test_anim",
    "description": "a test",
    "avatar": {"shape": "cube", "size": 0.5},
    "fps": 24,
    "loop": False,
    "position": {"interpolating": "catmull_rom", "approximating": "bspline", "options": {}},
    "rotation": {"interpolation": "slerp"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 2], "rotation": {"quaternion": [1, 0, 0, 0]}, "scale": [1, 1, 1]},
        {"time": 0.5, "location": [1, 0, 0], "rotation": {"euler": [0, 0, 90], "order": "XYZ"}},
        {"time": 1.25, "location": [2, 1, 1], "rotation": {"quaternion": [0, 0, 0, 2]}, "scale": [1, 1, 0.5]},
        {"time": 2.0, "location": [3, 0, 0]},
    ],
}


def preset(**changes):
    data = copy.deepcopy(BASE)
    data.update(changes)
    return data


def with_key(index, **changes):
    data = copy.deepcopy(BASE)
    data["keys"][index].update(changes)
    return data


def refuse(data, path, reason_pattern, source="presets/x.json"):
    with pytest.raises(anim.PresetError) as info:
        anim.from_dict(data, source=source)
    error = info.value
    assert error.file == source
    assert error.path == path, str(error)
    assert re.search(reason_pattern, error.reason), str(error)
    assert str(error).startswith(f"{source}: {path}: ")
    return error


def test_base_preset_loads_and_normalises():
    a = anim.from_dict(BASE, source="x.json")
    assert a.name == "test_anim" and a.avatar_shape == "cube" and a.avatar_size == 0.5
    assert np.allclose(a.keys[2].rotation, [0, 0, 0, 1], atol=UNIT_TOL)  # normalised on load
    expected = rotations.from_euler(np.radians([0, 0, 90]), order="XYZ")
    assert np.allclose(a.keys[1].rotation, expected, atol=UNIT_TOL)
    # A key without rotation / scale holds the previous key's.
    assert a.keys[3].rotation == a.keys[2].rotation and a.keys[3].scale == (1, 1, 0.5)
    assert not a.keys[3].rotation_given and not a.keys[3].scale_given


@pytest.mark.parametrize(
    ("data", "path", "reason"),
    [
        ({**BASE, "keys": BASE["keys"][:1]}, "keys", "at least 2 keys"),
        (with_key(2, time=0.5), "keys[2].time", "duplicates"),
        (with_key(2, time=0.25), "keys[2].time", "strictly increase"),
        (with_key(0, time=-1.0), "keys[0].time", "negative"),
        (with_key(1, time="0.5"), "keys[1].time", "must be a number"),
        (with_key(1, time=True), "keys[1].time", "must be a number"),
        (with_key(1, location=[1, 2]), "keys[1].location", "must have 3 numbers"),
        (with_key(1, location=[1, 2, None]), "keys[1].location[2]", "must be a number"),
        (with_key(0, rotation={"quaternion": [0, 0, 0, 0]}), "keys[0].rotation.quaternion", "zero quaternion"),
        (with_key(0, rotation={"quaternion": [1, 0, 0]}), "keys[0].rotation.quaternion", "must have 4 numbers"),
        (with_key(1, rotation={"euler": [0, 0, 90], "order": "XYX"}), "keys[1].rotation.order", "unknown value"),
        (with_key(1, rotation={"angles": [0, 0, 90]}), "keys[1].rotation", "either"),
        (with_key(1, rotation={"euler": [0, 0, 90], "quaternion": [1, 0, 0, 0]}), "keys[1].rotation", "not both"),
        (with_key(1, scale=[1, 0, 1]), "keys[1].scale[1]", "zero scale"),
        (with_key(1, easing="bouncy"), "keys[1].easing", "unknown value 'bouncy'"),
        (with_key(1, tme=1.0), "keys[1].tme", "unknown field"),
        (preset(colour="red"), "colour", "unknown field"),
        (preset(fps=0), "fps", "out of range: must be from 0.1 fps"),
        (preset(fps=-24), "fps", "out of range: must be from 0.1 fps"),
        (preset(version=4), "version", "unsupported version 4"),
        (preset(format="something"), "format", "must be 'canned-animation'"),
        (preset(name="../evil"), "name", r"\[a-z0-9_\]\+"),
        (preset(name="Ball"), "name", r"\[a-z0-9_\]\+"),
        (preset(name=""), "name", r"\[a-z0-9_\]\+"),
        (preset(name="a" * 50), "name", "at most 49"),
        (preset(avatar={"shape": "cone"}), "avatar.shape", "unknown value 'cone'"),
        (preset(avatar={"shape": "cube", "size": 0}), "avatar.size", "out of range"),
        (preset(position={"interpolating": "hermite"}), "position.interpolating", "unknown value 'hermite'"),
        (preset(position={"approximating": "nurbs"}), "position.approximating", "unknown value 'nurbs'"),
        (preset(position={"options": {"tension": 0.5}}), "position.options.tension", "unknown option"),
        (preset(rotation={"interpolation": "lerp"}), "rotation.interpolation", "unknown value 'lerp'"),
        (preset(loop="yes"), "loop", "true or false"),
        (preset(keys={"time": 0}), "keys", "must be a list"),
        (preset(keys=[1, 2]), "keys[0]", "must be a JSON object"),
        ({k: v for k, v in BASE.items() if k != "name"}, "name", "required field is missing"),
        (with_key(1, location=None), "keys[1].location", "must be a list"),
        ([], "(top level)", "must be a JSON object"),
    ],
)
def test_refusals_name_the_field_and_reason(data, path, reason):
    refuse(data, path, reason)


def test_loop_needs_a_seam():
    data = preset(loop=True)
    refuse(data, "keys[3].location", "seam")
    data["keys"][3] = dict(data["keys"][0], time=2.0)
    a = anim.from_dict(data, source="loop.json")
    assert a.closed


def test_a_loop_needs_three_keys():
    keys = [BASE["keys"][0], dict(BASE["keys"][0], time=1.0)]
    refuse(preset(loop=True, keys=keys), "keys", "at least 3 keys")


def test_a_held_orientation_holds_its_euler_angles():
    keys = [
        {"time": 0.0, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
        {"time": 1.0, "location": [1, 0, 0], "rotation": {"euler": [0, 0, 270]}},
        {"time": 2.0, "location": [2, 0, 0]},  # holds 270° (not −90°, which would spin a full turn back)
    ]
    for mode in ("euler", "euler_shortest", "slerp"):
        a = anim.from_dict(preset(keys=keys, rotation={"interpolation": mode}), source="hold.json")
        assert a.keys[2].euler == (0, 0, 270) and not a.keys[2].rotation_given
        s = motion.sample(a)["interpolating"]
        held = s.rotation[(s.time >= 1.0)]
        assert np.max(rotations.angle_between(held, held[0])) < HOLD_TOL, mode
    assert "rotation" not in anim.to_dict(a)["keys"][2]  # dumping gives the same JSON back


def test_constant_speed_keeps_each_pose_at_its_place_on_the_path():
    keys = [
        {"time": 0.0, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
        {"time": 0.2, "location": [4, 0, 0], "rotation": {"euler": [0, 0, 90]}},
        {"time": 2.0, "location": [5, 0, 0], "rotation": {"euler": [0, 0, 180]}},
    ]
    a = anim.from_dict(preset(keys=keys, position={"interpolating": "linear", "constant_speed": True}), source="c.json")
    s = motion.sample(a, fps=1000)["interpolating"]
    speed = np.linalg.norm(np.diff(s.location, axis=0), axis=1) * 1000
    assert np.ptp(speed) < 1e-6 * speed.mean()  # constant speed: 5 m in 2 s
    at_key = np.argmin(np.abs(s.location[:, 0] - 4))  # where the path passes key 1 (at 1.6 s, not 0.2 s)
    assert abs(s.time[at_key] - 1.6) < 2e-3
    expected = rotations.from_euler(np.radians([0, 0, 90]))
    assert rotations.angle_between(s.rotation[at_key], expected) < math.radians(0.2)  # the key's pose is there


def test_a_loop_lasts_a_whole_number_of_frames():
    data = preset(loop=True)
    data["keys"][3] = dict(data["keys"][0], time=2.01)  # 48.24 frames at 24 fps: the seam falls between frames
    error = refuse(data, "keys[3].time", "whole frames")
    assert "2.01 s is frame 48.24 at 24 fps (use 2 s or 2.04166667 s)" in error.reason
    data["keys"][3]["time"] = 2.0
    assert anim.from_dict(data, source="loop.json").closed


def test_constant_speed_and_easing_do_not_mix():
    data = preset(position={"constant_speed": True}, timing={"easing": "ease_in_out"})
    refuse(data, "position.constant_speed", "easing")


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("", "empty"),
        ("   \n", "empty"),
        ("{", "invalid JSON at line 1"),
    ],
)
def test_text_refusals(text, reason):
    with pytest.raises(anim.PresetError, match=reason):
        anim.loads(text, source="t.json")


@pytest.mark.parametrize(
    ("old", "new", "path"),
    [
        ('"location": [1, 0, 0]', '"location": [1, NaN, 0]', "keys[1].location[1]"),
        ('"fps": 24', '"fps": Infinity', "fps"),
        ('"time": 0.5', '"time": -Infinity', "keys[1].time"),
    ],
)
def test_nan_and_infinity_are_refused_at_their_field(old, new, path):
    text = json.dumps(BASE).replace(old, new)
    assert new in text
    with pytest.raises(anim.PresetError) as info:
        anim.loads(text, source="n.json")
    assert info.value.path == path and "finite" in info.value.reason and "NaN" in info.value.reason


def test_load_names_the_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{not json")
    with pytest.raises(anim.PresetError) as info:
        anim.load(path)
    assert info.value.file == str(path)
    with pytest.raises(anim.PresetError, match="cannot read"):
        anim.load(tmp_path / "missing.json")
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(anim.PresetError, match="UTF-8"):
        anim.load(tmp_path / "binary.json")


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=5),
    max_leaves=30,
)


@settings(derandomize=True, deadline=None, max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(json_values)
def test_arbitrary_json_never_crashes_the_validator(value):
    with pytest.raises(anim.PresetError):
        anim.from_dict(value, source="fuzz.json")


@settings(derandomize=True, deadline=None, max_examples=300)
@given(
    st.sampled_from(["format", "version", "name", "keys", "fps", "avatar", "position", "rotation", "loop", "timing"]),
    json_values,
)
def test_arbitrary_field_values_give_a_clear_error_or_a_valid_animation(field_name, value):
    data = preset(**{field_name: value})
    try:
        a = anim.from_dict(data, source="fuzz.json")
    except anim.PresetError as error:
        assert error.file == "fuzz.json" and error.reason
    else:
        both = motion.sample(a)  # what the loader accepts, the sampler can sample
        assert all(np.isfinite(s.location).all() and np.isfinite(s.rotation).all() for s in both.values())


@settings(derandomize=True, deadline=None, max_examples=300)
@given(st.text(max_size=60) | json_values.map(json.dumps))
def test_arbitrary_text_never_crashes_the_loader(text):
    try:
        anim.loads(text, source="fuzz.json")
    except anim.PresetError as error:
        assert error.file == "fuzz.json" and error.reason


def test_dump_round_trip_gives_the_same_json(tmp_path):
    a = anim.from_dict(BASE, source="x.json")
    path = anim.dump(a, tmp_path / "test_anim.json")
    again = anim.load(path)
    assert anim.to_dict(again) == anim.to_dict(a)
    assert again == anim.from_dict(anim.to_dict(a), source=str(path))
    with pytest.raises(FileExistsError):
        anim.dump(a, path)
    anim.dump(a, path, overwrite=True)


def test_sample_both_animations():
    a = anim.from_dict(BASE, source="x.json")
    both = motion.sample(a)
    assert set(both) == {"interpolating", "approximating"}
    inter, approx = both["interpolating"], both["approximating"]
    assert inter.name == "test_anim.interpolating" and approx.name == "test_anim.approximating"
    assert np.array_equal(inter.frame, np.arange(0, 49))
    assert np.allclose(inter.time, inter.frame / 24, atol=0)
    for s in both.values():
        assert s.location.shape == (49, 3) and s.rotation.shape == (49, 4) and s.scale.shape == (49, 3)
        assert np.allclose(np.linalg.norm(s.rotation, axis=1), 1, atol=UNIT_TOL)
        assert np.all(np.sum(s.rotation[1:] * s.rotation[:-1], axis=1) > 0)  # sign-continuous
    # Key times 0, 0.5, 1.25, 2.0 s are frames 0, 12, 30, 48: the interpolating path passes through every key there,
    # the approximating one through the first and last only.
    key_frames = [0, 12, 30, 48]
    keys = np.array([k.location for k in a.keys])
    assert np.allclose(inter.location[key_frames], keys, atol=THROUGH_KEYS_TOL)
    miss = np.linalg.norm(approx.location[key_frames] - keys, axis=1)
    assert miss[0] < THROUGH_KEYS_TOL and miss[-1] < THROUGH_KEYS_TOL and miss[1:-1].min() > MISS_MIN
    assert np.allclose(inter.scale[key_frames], [k.scale for k in a.keys], atol=THROUGH_KEYS_TOL)
    quats = np.array([k.rotation for k in a.keys])
    dots = np.abs(np.sum(inter.rotation[key_frames] * quats, axis=1))
    assert np.allclose(dots, 1, atol=SIGN_DOT_TOL)
    distances = motion.compile(a).key_distances()
    assert np.all(distances["interpolating"] < THROUGH_KEYS_TOL)
    assert np.allclose(distances["approximating"], miss, atol=THROUGH_KEYS_TOL)


def test_sample_fps_override_and_fractional_start():
    data = preset(fps=30)
    data["keys"][0]["time"] = 0.01
    a = anim.from_dict(data, source="x.json")
    s = motion.sample(a, fps=10)["interpolating"]
    # The first key (0.01 s) lies between frames 0 and 1: frame 0 covers it and shows its pose.
    assert s.frame[0] == 0 and s.frame[-1] == 20 and s.fps == 10
    assert np.allclose(s.time, s.frame / 10)
    assert np.allclose(s.location[0], a.keys[0].location, atol=THROUGH_KEYS_TOL)


def test_a_clip_comes_to_rest_on_its_last_key_between_frames():
    data = preset()
    data["keys"][-1]["time"] = 2.01  # frame 48.24 at 24 fps
    a = anim.from_dict(data, source="x.json")
    for s in motion.sample(a).values():
        assert s.frame[-1] == 49 and s.time[-1] == pytest.approx(49 / 24)
        assert np.allclose(s.location[-1], a.keys[-1].location, atol=THROUGH_KEYS_TOL)  # held, not cut short


@pytest.mark.parametrize("mode", ["euler", "euler_shortest", "slerp", "squad"])
def test_a_float32_loop_samples_in_every_rotation_mode(mode):
    """What the panel sends: every number rounded to float32 (413.346334° → 413.34634°); the seam still closes."""
    data = json.loads((anim.shipped_presets_dir() / "crawling_bug.json").read_text())

    def float32(value):
        if isinstance(value, float):
            return float(np.float32(value))
        if isinstance(value, list):
            return [float32(v) for v in value]
        if isinstance(value, dict):
            return {k: float32(v) for k, v in value.items()}
        return value

    data["keys"] = float32(data["keys"])
    data["rotation"] = {"interpolation": mode}
    a = anim.from_dict(data, source="float32.json")
    assert a.keys[-1].euler is None or np.allclose(
        np.mod(np.subtract(a.keys[-1].euler, a.keys[0].euler), 360), 0, atol=0
    )
    both = motion.sample(a)
    assert all(np.isfinite(s.rotation).all() for s in both.values())


def test_a_loop_seam_typed_with_few_decimals_is_the_first_pose_exactly():
    data = preset(loop=True)
    data["keys"][3] = dict(data["keys"][0], time=2.0)
    data["keys"][3]["location"] = [0, 0, 2 + 4e-7]  # within the seam tolerance, e.g. float32 from Blender's UI
    data["keys"][3]["rotation"] = {"quaternion": [-1, 0, 0, 1e-7]}  # the other sign, and a hair off
    a = anim.from_dict(data, source="loop.json")
    assert a.keys[-1].location == a.keys[0].location
    assert np.array_equal(np.negative(a.keys[-1].rotation), a.keys[0].rotation)
    assert set(motion.sample(a)) == {"interpolating", "approximating"}  # the closed curves accept the seam


def test_exact_chains_only_for_cubic_pieces_without_retiming():
    a = anim.from_dict(BASE, source="x.json")
    chains = motion.compile(a).exact_location_chains()
    assert chains["interpolating"] is not None and chains["approximating"] is not None
    eased = anim.from_dict(preset(timing={"easing": "ease_in_out"}), source="x.json")
    assert all(c is None for c in motion.compile(eased).exact_location_chains().values())
    single = anim.from_dict(preset(position={"approximating": "bezier"}), source="x.json")
    assert motion.compile(single).exact_location_chains()["approximating"] is None


def test_easing_stops_at_every_key():
    a = anim.from_dict(preset(timing={"easing": "ease_in_out"}, fps=240), source="x.json")
    s = motion.sample(a)["interpolating"]
    speed = np.linalg.norm(np.diff(s.location, axis=0), axis=1) * 240
    for key_time in a.times[1:-1]:
        i = int(round(key_time * 240))
        assert speed[i - 1] < 0.05 * speed.max() and speed[i] < 0.05 * speed.max()


def test_loop_is_continuous_across_the_seam():
    data = preset(loop=True, position={"interpolating": "catmull_rom", "approximating": "bspline"})
    data["keys"][3] = dict(data["keys"][0], time=2.0)
    a = anim.from_dict(data, source="loop.json")
    fps = 24000  # one-sided differences at h = 1/fps: the error is about h * |acceleration| (~1e-3 here)
    for s in motion.sample(a, fps=fps).values():
        assert np.allclose(s.location[0], s.location[-1], atol=THROUGH_KEYS_TOL)
        v_start = (s.location[1] - s.location[0]) * fps
        v_end = (s.location[-1] - s.location[-2]) * fps
        assert np.linalg.norm(v_start - v_end) < 0.01 * np.linalg.norm(v_start)


@pytest.mark.parametrize("mode", ["slerp", "squad", "euler", "euler_shortest"])
def test_every_rotation_mode_samples_unit_quaternions_through_the_keys(mode):
    a = anim.from_dict(preset(rotation={"interpolation": mode}), source="x.json")
    s = motion.sample(a)["interpolating"]
    assert np.allclose(np.linalg.norm(s.rotation, axis=1), 1, atol=UNIT_TOL)
    quats = np.array([k.rotation for k in a.keys])
    dots = np.abs(np.sum(s.rotation[[0, 12, 30, 48]] * quats, axis=1))
    assert np.allclose(dots, 1, atol=1e-9)


def test_naive_euler_goes_the_long_way_round():
    keys = [
        {"time": 0.0, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 1]}},
        {"time": 1.0, "location": [1, 0, 0], "rotation": {"euler": [0, 0, 359]}},
    ]
    naive = motion.sample(anim.from_dict(preset(keys=keys, rotation={"interpolation": "euler"}), source="e.json"))
    short = motion.sample(anim.from_dict(preset(keys=keys, rotation={"interpolation": "slerp"}), source="e.json"))
    middle = 12
    angle_naive = math.degrees(rotations.to_axis_angle(naive["interpolating"].rotation[middle])[1])
    angle_short = math.degrees(rotations.angle_between(short["interpolating"].rotation[middle], np.array([1, 0, 0, 0])))
    assert abs(angle_naive - 180) < 1e-6  # half way from 1° to 359° the long way is 180°
    assert abs(angle_short) < 1e-6  # the short way passes through 0°


def test_csv_round_trip(tmp_path):
    a = anim.from_dict(BASE, source="x.json")
    s = motion.sample(a)["approximating"]
    text = to_csv_text(s)
    assert text.splitlines()[0] == ",".join(HEADER) == "frame,time,x,y,z,qw,qx,qy,qz,sx,sy,sz"
    assert len(text.splitlines()) == len(s) + 1
    path = write_csv(s, tmp_path / "test_anim.approximating.csv")
    back = read_csv(path, variant="approximating")
    assert np.array_equal(back.frame, s.frame)
    for name in ("time", "location", "rotation", "scale"):
        assert np.max(np.abs(getattr(back, name) - getattr(s, name))) <= CSV_ROUND_TRIP_TOL
    assert back.fps == pytest.approx(24)
    with pytest.raises(FileExistsError):
        write_csv(s, path)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary file left behind


def test_schema_agrees_with_the_loader():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(anim.shipped_presets_dir().joinpath("schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    assert not list(validator.iter_errors(BASE))
    assert not list(validator.iter_errors(anim.to_dict(anim.from_dict(BASE, source="x.json"))))
    for bad in (preset(colour="red"), with_key(1, tme=1.0), preset(name="Bad Name"), preset(fps=0)):
        assert list(validator.iter_errors(bad))
