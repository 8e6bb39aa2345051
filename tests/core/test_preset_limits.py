"""Hostile and careless presets: each limit refused at its field with ``FILE: JSON.PATH: reason``, never a crash."""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from canned_animations.core import animation as anim
from canned_animations.core import limits, motion

SOURCE = "presets/x.json"


def preset(**top):
    data = {
        "format": "canned-animation",
        "version": 1,
        "name": "hop",
        "keys": [
            {"time": 0.0, "location": [0, 0, 0]},
            {"time": 1.0, "location": [1, 0, 0], "scale": [1, 1, 1]},
            {"time": 2.0, "location": [2, 0, 0]},
        ],
    }
    data.update(top)
    return data


def with_key(index, **fields):
    data = preset()
    data["keys"][index].update(fields)
    return data


def refusal(text_or_data) -> anim.PresetError:
    text = text_or_data if isinstance(text_or_data, str) else json.dumps(text_or_data)
    with pytest.raises(anim.PresetError) as info:
        anim.loads(text, source=SOURCE)
    return info.value


def many_keys(count, *, spacing=1.0, fps=24, **top):
    keys = [{"time": i * spacing, "location": [i, 0, 0]} for i in range(count)]
    return preset(keys=keys, fps=fps, **top)


CASES = [
    (preset(name="con"), "name", "device name on Windows"),
    (preset(name="lpt9"), "name", "device name on Windows"),
    (preset(name="com1"), "name", "device name on Windows"),
    (preset(avatar={"shape": "cube", "size": 1e308}), "avatar.size", "out of range"),
    (preset(avatar={"shape": "cube", "size": 1e-5}), "avatar.size", "out of range"),
    (preset(fps=1e-300), "fps", "out of range"),
    (preset(fps=1001), "fps", "out of range"),
    (preset(fps=True), "fps", "must be a number, got a boolean"),
    (preset(loop=1), "loop", "true or false"),
    (with_key(1, location=[1e39, 0, 0]), "keys[1].location[0]", "out of range"),
    (with_key(1, location=[0, 2e6, 0]), "keys[1].location[1]", "out of range"),
    (with_key(1, scale=[1, 1e-300, 1]), "keys[1].scale[1]", "too small"),
    (with_key(1, scale=[1, 1, 1e7]), "keys[1].scale[2]", "out of range"),
    (with_key(1, rotation={"euler": [0, 1e6, 0]}), "keys[1].rotation.euler[1]", "out of range"),
    (with_key(0, time=1e9), "keys[0].time", "past Blender's last frame"),
    (with_key(2, time=1e15), "keys[2].time", "past Blender's last frame"),
    (with_key(2, time=1e308), "keys[2].time", "past Blender's last frame"),
    (with_key(2, time=1.0 + 1e-12), "keys[2].time", "at least 0.00521 s apart"),
    (
        preset(fps=1000, keys=[{"time": 0, "location": [0, 0, 0]}, {"time": 200, "location": [1, 0, 0]}]),
        "keys[1].time",
        "spans 200,001 frames",
    ),
    (
        preset(position={"options": {"tension": 5}, "interpolating": "cardinal"}),
        "position.options.tension",
        "out of range",
    ),
    (many_keys(limits.MAX_KEYS + 1, spacing=0.01, fps=1000), "keys", "more than the cap"),
    (many_keys(1031, position={"approximating": "bezier"}), "position.approximating", "order 1030"),
]


@pytest.mark.parametrize(("data", "path", "reason"), CASES, ids=[c[1] + ":" + c[2] for c in CASES])
def test_each_limit_is_refused_at_its_field(data, path, reason):
    error = refusal(data)
    assert (error.file, error.path) == (SOURCE, path), str(error)
    assert reason in error.reason, str(error)


def test_a_duplicate_field_is_refused_naming_it():
    text = json.dumps(preset(fps=24))[:-1] + ', "fps": 30}'
    assert refusal(text).path == "fps"
    inner = json.dumps(preset()).replace('"time": 1.0,', '"time": 1.0, "time": 1.5,')
    error = refusal(inner)
    assert error.path == "keys[1].time" and "more than once" in error.reason


def test_deep_nesting_is_refused_before_parsing():
    error = refusal('{"a": ' * 10_000 + "1" + "}" * 10_000)
    assert error.path == "(top level)" and "nested 10000 levels" in error.reason
    # brackets inside strings do not count
    assert anim.loads(json.dumps(preset(description="[[[[{{{{" * 100)), source=SOURCE).name == "hop"


def test_an_integer_with_thousands_of_digits_is_refused_at_its_field():
    text = json.dumps(preset()).replace('"location": [1, 0, 0]', '"location": [1, ' + "9" * 5000 + ", 0]")
    error = refusal(text)
    assert error.path == "keys[1].location[1]" and "5000 digits" in error.reason


def test_a_huge_or_tiny_quaternion_is_a_rotation():
    for factor in (1e200, 1e-300):
        data = with_key(1, rotation={"quaternion": [factor, factor, 0, 0]})
        key = anim.from_dict(data, source=SOURCE).keys[1]
        np.testing.assert_allclose(key.rotation, [2**-0.5, 2**-0.5, 0, 0], atol=1e-15)
    assert "zero quaternion" in refusal(with_key(1, rotation={"quaternion": [0, 0, 0, 0]})).reason


def test_only_regular_files_are_read(tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)  # opening it would block until a writer comes: it must not be opened
    for path, kind in ((fifo, "a FIFO"), (tmp_path, "a folder"), ("/dev/zero", "a character device")):
        with pytest.raises(anim.PresetError, match=re.escape(kind)):
            anim.load(path)


def test_a_file_over_the_size_cap_is_refused(tmp_path):
    path = tmp_path / "big.json"
    text = json.dumps(preset(description="x" * (limits.MAX_FILE_BYTES + 10)))
    path.write_text(text)
    with pytest.raises(anim.PresetError, match="larger than 8 MiB"):
        anim.load(path)


def test_the_largest_allowed_preset_loads_and_samples():
    """The cap on keys and frames together: 10,000 keys over 100,000 frames samples to finite, unit results."""
    fps = 1000
    count = limits.MAX_KEYS
    spacing = (limits.MAX_FRAMES - 1) / fps / (count - 1)
    rng = np.random.default_rng(7)
    keys = [
        {"time": i * spacing, "location": list(rng.uniform(-1e6, 1e6, 3)), "rotation": {"quaternion": list(q)}}
        for i, q in enumerate(rng.normal(size=(count, 4)))
    ]
    animation = anim.from_dict(preset(keys=keys, fps=fps), source=SOURCE)
    samples = motion.sample(animation)
    for s in samples.values():
        assert len(s) == limits.MAX_FRAMES
        assert np.isfinite(s.location).all() and np.isfinite(s.rotation).all()
        np.testing.assert_allclose(np.linalg.norm(s.rotation, axis=1), 1.0, atol=1e-12)


# --------------------------------------------------------------------------------------------------------------------
# Limits over the whole motion (core.motion.check_limits): what the keys make of the sampled curves


def _checked(data: dict) -> None:
    motion.compile_checked(anim.from_dict(data, source=SOURCE))


def _motion_refusal(data: dict) -> anim.PresetError:
    with pytest.raises(anim.PresetError) as info:
        _checked(data)
    return info.value


@pytest.mark.parametrize(("repeat", "field"), [(3, "repeat"), (300, "repeat")])
def test_an_offset_loop_that_walks_past_the_coordinate_limit_is_refused_at_repeat(repeat, field):
    data = preset(version=2, loop="offset", repeat=repeat)
    data["keys"] = [{"time": 0.0, "location": [0, 0, 0]}, {"time": 1.0, "location": [4e5, 0, 0]}]
    error = _motion_refusal(data)
    assert (error.file, error.path) == (SOURCE, field)
    assert "offset loop" in error.reason and f"±{limits.MAX_COORDINATE:g} m" in error.reason


def test_an_offset_loop_that_stays_inside_passes():
    data = preset(version=2, loop="offset", repeat=2)
    data["keys"] = [{"time": 0.0, "location": [0, 0, 0]}, {"time": 1.0, "location": [4e5, 0, 0]}]
    _checked(data)  # 8e5 m after two cycles: inside


@pytest.mark.parametrize(("field", "index"), [("velocity", 1), ("in_velocity", 1), ("out_velocity", 1)])
def test_a_velocity_that_throws_the_curve_past_the_limit_is_refused_at_it(field, index):
    data = with_key(index, **{field: [0, 0, 9e6]})
    data["version"] = 2
    data["keys"][1]["time"], data["keys"][2]["time"] = 15.0, 30.0  # long segments: the velocity carries the curve out
    error = _motion_refusal(data)
    assert error.path == f"keys[{index}].{field}", error


def test_the_limit_check_samples_every_frame_of_both_variants():
    """The offending sample is found whichever variant and frame it is in: a NaN is past any limit."""
    data = preset()
    compiled = motion.compile(anim.from_dict(data, source=SOURCE))
    samples = compiled.sample_frames()
    samples["approximating"].location[5, 1] = np.nan
    with pytest.raises(anim.PresetError, match=r"approximating motion's location\[1\] reaches nan"):
        motion.check_limits(compiled, samples)


@pytest.mark.parametrize(
    ("index", "field", "refused"),
    [
        (0, "in_velocity", True),
        (2, "out_velocity", True),
        (0, "out_velocity", False),
        (2, "in_velocity", False),
        (0, "velocity", False),  # its outgoing side shapes the path
    ],
)
def test_a_velocity_on_an_open_end_is_refused_at_its_field(index, field, refused):
    data = with_key(index, **{field: [1, 0, 0]})
    data["version"] = 2
    if refused:
        assert refusal(data).path == f"keys[{index}].{field}"
    else:
        anim.from_dict(data, source=SOURCE)
