"""The artist's curves of a preset (format 3, ``core.channels``): every bad field refused at its place, whichever
reader (the bulk one for plain keys, key by key otherwise) takes it; what is read is written back the same."""

from __future__ import annotations

import copy
import json

import pytest

from canned_animations.core import animation as core_animation
from canned_animations.core import limits


def key(time, value, **fields) -> dict:
    return {"time": time, "value": value, "interpolation": "bezier", **fields}


def preset(*location_channels) -> dict:
    channels = list(location_channels) or [{"keys": [key(0.0, 0.0), key(1.0, 2.0)]}]
    channels += [{"keys": [key(0.0, 0.0)]}] * (3 - len(channels))
    keys = [{"time": 0.0, "location": [0.0, 0.0, 0.0]}, {"time": 1.0, "location": [2.0, 0.0, 0.0]}]
    curves = {"rotation_mode": "XYZ", "location": channels}
    return {"format": "canned-animation", "version": 3, "name": "artist", "keys": keys, "curves": curves}


def refusal(data) -> str:
    with pytest.raises(core_animation.PresetError) as info:
        core_animation.from_dict(data, source="f.json")
    return str(info.value)


FREE = {"handle_left_type": "free", "handle_right_type": "free"}


@pytest.mark.parametrize(
    ("keys", "message"),
    [
        ([key(0.0, 0.0, interpolation="back", back=None)], "keys[0].back: must be a number, got null"),
        ([key(0.0, 0.0, interpolation="elastic", period=None)], "keys[0].period: must be a number, got null"),
        ([key(0.0, True)], "keys[0].value: must be a number, got"),
        ([key(0.0, "1.0")], "keys[0].value: must be a number, got"),
        ([key(0.0, 2e6)], "keys[0].value: 2e+06 is out of range"),
        ([key(0.0, 0.0, interpolation="smooth")], "keys[0].interpolation"),
        ([key(0.0, 0.0, interpolation=["bezier"])], "keys[0].interpolation: unknown value"),
        ([key(0.0, 0.0, handle_left_type={"free": 1})], "keys[0].handle_left_type: unknown value"),
        ([key(0.0, 0.0, handle_left=[-0.1, 0.0], **FREE)], "keys[0].handle_right: a free handle needs"),
        ([key(0.0, 0.0, handle_left=[-0.1, 0.0, 1.0], handle_right=[0.1, 0.0], **FREE)], "keys[0].handle_left"),
        ([key(0.0, 0.0, handle_left=["a", 0.0], handle_right=[0.1, 0.0], **FREE)], "keys[0].handle_left[0]"),
        ([key(0.0, 0.0, handle_left=[0.2, 0.0], handle_right=[0.1, 0.0], **FREE)], "handle_left[0]: x 0.2 is after"),
        ([key(0.0, 0.0), key(0.0, 1.0)], "keys[1].time: 0 s is not after the previous key's 0 s"),
        ([], "keys: must be a list of at least one key object"),
    ],
)
def test_every_bad_key_field_is_refused_at_its_place(keys, message):
    text = refusal(preset({"keys": keys}))
    assert text.startswith("f.json: curves.location[0]") and message in text, text


def test_the_caps_and_the_cycle_counts_are_refused():
    many = [key(i * 1e-3, 0.0) for i in range(limits.MAX_KEYS + 1)]
    assert f"keys: {limits.MAX_KEYS + 1} keys is more than the cap" in refusal(preset({"keys": many}))
    cycles = {"keys": [key(0.0, 0.0), key(1.0, 1.0)], "cycles": {"before_count": 20000}}
    assert "curves.location[0].cycles.before_count: 20000 is out of range" in refusal(preset(cycles))


def test_plain_and_key_by_key_readers_give_the_same_curves():
    plain = preset({"keys": [key(0.0, 0.0, **FREE, handle_left=[-0.2, 0.0], handle_right=[0.3, 0.5]), key(1.0, 2)]})
    odd = copy.deepcopy(plain)
    odd["curves"]["location"][0]["keys"][0]["extra_field_free"] = None  # not plain: read key by key, then refused
    assert "extra_field_free" in refusal(odd)
    data = core_animation.to_dict(core_animation.from_dict(plain))
    again = core_animation.to_dict(core_animation.from_dict(json.loads(json.dumps(data))))
    assert json.dumps(again) == json.dumps(data)
    written = data["curves"]["location"][0]["keys"]
    assert written[0]["handle_right"] == [0.3, 0.5] and written[1]["value"] == 2.0
