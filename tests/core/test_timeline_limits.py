"""A timeline whose clips, each within the limits, compose past them: the refusal names the clip that carries it
there (``timeline[i]``), not one of the composed keys (which are no field of the file)."""

from __future__ import annotations

import pytest

from canned_animations.core import animation, motion

NUDGE = {
    "format": "canned-animation",
    "version": 1,
    "name": "far",
    "keys": [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [0, 0, 999999.5]}],
}


def _timeline(clips):
    return {"format": "canned-animation", "version": 3, "name": "far_out", "fps": 24, "timeline": clips}


def test_a_combine_clip_past_the_coordinate_limit_is_named():
    data = _timeline([{"generator": "hover"}, {"animation": NUDGE, "at": 0.5, "blend": "combine"}])
    tl = animation.from_dict(data, source="far_out.json")
    with pytest.raises(animation.PresetError) as caught:
        motion.compile_checked(tl)
    assert caught.value.path == "timeline[1]"
    assert str(caught.value).startswith("far_out.json: timeline[1]: the interpolating motion's location[2] reaches")
    assert "(the clip far, combine, from 0.5 s)" in str(caught.value)


def test_the_bottom_clip_is_named_when_it_carries_it():
    big = {**NUDGE, "keys": [{"time": 0, "location": [0, 0, 999999.0]}, {"time": 1, "location": [0, 0, 999999.9]}]}
    data = _timeline([{"animation": big}, {"animation": NUDGE, "at": 0.5, "blend": "combine", "influence": 0.1}])
    with pytest.raises(animation.PresetError) as caught:
        motion.compile_checked(animation.from_dict(data, source="far_out.json"))
    assert caught.value.path == "timeline[0]"


def test_a_timeline_within_the_limits_passes():
    motion.compile_checked(animation.from_dict(_timeline([{"generator": "hover"}, {"animation": NUDGE, "at": 0.5}])))
