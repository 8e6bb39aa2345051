"""The oracle of core.timeline: the same clips as NLA strips in real Blender (blender.nla), evaluated by Blender's NLA
at every frame (``scene.frame_set`` then the object's ``matrix_world``), against the composed samples.

Replace and Combine, influence below 1 (the strip's animated influence), blend in / out, repeat (whole and
fractional), speed (the strip's scale), reverse, Hold / Hold Forward, gaps and overlaps, both variants; the object's
own transform before the first evaluation is not the rest pose (the NLA mixes over the properties' defaults)."""

from __future__ import annotations

import json

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures.layering import evaluated  # noqa: E402

from canned_animations.blender import nla  # noqa: E402
from canned_animations.core import animation, motion, rotations  # noqa: E402
from canned_animations.core import timeline as core_timeline  # noqa: E402

#: What Blender's float32 NLA reproduces of the composed poses.
LOCATION_TOL = 1e-5  # metres
ROTATION_TOL_DEG = 0.01
SCALE_TOL = 1e-5

BASE = {"format": "canned-animation", "version": 3, "name": "layered", "fps": 24}


def turned_by(w: float) -> dict:
    """A still clip whose keys give the quaternion (w, 0, 0, 0): the identity, as +1 or as -1."""
    keys = [{"time": t, "location": [0.0, 0.0, 1.0], "rotation": {"quaternion": [w, 0.0, 0.0, 0.0]}} for t in (0, 1)]
    return {"animation": {"format": "canned-animation", "version": 1, "name": "still", "keys": keys}}


CASES = {
    "single_replace": [{"generator": "hover"}],
    # halfway between q and -q the replace mixes to a zero quaternion: Blender's normalize_qt makes it (0, 1, 0, 0)
    "replace_halfway_between_q_and_minus_q": [turned_by(1.0), {**turned_by(-1.0), "at": 0, "influence": 0.5}],
    "combine_half_blend_in": [
        {"generator": "hover"},
        {"generator": "spin", "blend": "combine", "at": "<+0.5", "influence": 0.5, "blend_in": 0.25},
    ],
    "replace_influence_speed_reverse_blends": [
        {"generator": "hover", "influence": 0.7},
        {"preset": "bouncing_ball", "at": ">-0.3", "speed": 1.7, "reverse": True, "blend_in": 0.2, "blend_out": 0.3},
    ],
    "fractional_repeat_combine_and_replace_over_it": [
        {"generator": "hover"},
        {"generator": "shake_position", "blend": "combine", "at": 0.3, "repeat": 2.5, "influence": 0.8},
        {"preset": "tumbling_cube", "at": "<", "influence": 0.4, "blend_out": 0.5},
    ],
    "slow_combine_whole_repeat_gap_label": [
        {"generator": "jump", "label": "jump"},
        {"generator": "spin", "blend": "combine", "at": "jump+0.2", "speed": 0.6, "blend_out": 0.4},
        {"preset": "figure_eight", "at": ">+0.5", "speed": 3, "repeat": 2},
        {"generator": "pulse", "blend": "combine", "at": "<-0.2", "reverse": True, "influence": 0.9, "blend_in": 0.1},
    ],
}


@pytest.mark.parametrize("variant", ["interpolating", "approximating"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_nla_evaluates_to_the_composed_motion(scene, new_object, case, variant):
    tl = animation.from_dict({**BASE, "timeline": CASES[case]})
    composed = motion.compile(tl)
    assert isinstance(composed, core_timeline.TimelineMotion)
    scene.render.fps = int(tl.fps)
    obj = new_object()
    obj.location, obj.scale = (3.0, -2.0, 1.0), (2.0, 2.0, 2.0)  # not the rest pose the NLA mixes over
    result = nla.build_tracks(composed, obj, variant=variant)
    samples = composed.sample_frames()[variant]
    location, rotation, scale = evaluated(scene, obj, samples.frame)
    errors = {
        "location": float(np.abs(location - samples.location).max()),
        "rotation": float(np.degrees(rotations.angle_between(rotations.normalize(rotation), samples.rotation)).max()),
        "scale": float(np.abs(scale - samples.scale).max()),
    }
    print(f"{bpy.app.version_string} {case} {variant}: " + ", ".join(f"{k} {v:.3g}" for k, v in errors.items()))
    assert errors["location"] <= LOCATION_TOL, errors
    assert errors["rotation"] <= ROTATION_TOL_DEG, errors
    assert errors["scale"] <= SCALE_TOL, errors
    # one track per clip, bottom first, each strip as the clip says
    clips = composed.timeline.clips
    assert len(result.tracks) == len(clips) == len(obj.animation_data.nla_tracks)
    for index, (clip, strip) in enumerate(zip(clips, result.strips, strict=True)):
        assert strip.blend_type == clip.blend.upper()
        assert strip.extrapolation == ("HOLD" if index == 0 else "HOLD_FORWARD")
        assert strip.frame_start == pytest.approx(clip.start * tl.fps, abs=1e-4)
        assert strip.frame_end == pytest.approx(clip.end * tl.fps, abs=1e-3)
        assert strip.scale == pytest.approx(1 / clip.speed, rel=1e-6)
        assert strip.repeat == pytest.approx(clip.repeat, rel=1e-6)
        assert strip.use_reverse == clip.reverse
        assert strip.blend_in == pytest.approx(clip.blend_in * tl.fps, abs=1e-4)
        assert strip.blend_out == pytest.approx(clip.blend_out * tl.fps, abs=1e-4)
        assert strip.use_animated_influence == (clip.influence < 1)


def test_a_wrong_blend_is_seen(scene, new_object):
    """The comparison can fail: the combine clip's strip switched to Replace no longer matches."""
    tl = animation.from_dict({**BASE, "timeline": CASES["combine_half_blend_in"]})
    composed = motion.compile(tl)
    scene.render.fps = int(tl.fps)
    obj = new_object()
    result = nla.build_tracks(composed, obj)
    result.strips[1].blend_type = "REPLACE"
    samples = composed.sample_frames()["interpolating"]
    _, rotation, _ = evaluated(scene, obj, samples.frame)
    worst = float(np.degrees(rotations.angle_between(rotations.normalize(rotation), samples.rotation)).max())
    assert worst > 1.0


def test_rebuilding_replaces_the_tracks(scene, new_object):
    tl = animation.from_dict({**BASE, "timeline": CASES["combine_half_blend_in"]})
    composed = motion.compile(tl)
    obj = new_object()
    nla.build_tracks(composed, obj)
    nla.build_tracks(composed, obj)
    assert len(obj.animation_data.nla_tracks) == 2


def test_refuses_a_preset_motion_and_an_euler_object(scene, new_object):
    obj = new_object()
    plain = motion.compile(animation.load(animation.shipped_presets_dir() / "bouncing_ball.json"))
    with pytest.raises(ValueError, match="timeline"):
        nla.build_tracks(plain, obj)
    obj.rotation_mode = "XYZ"
    composed = motion.compile(animation.from_dict({**BASE, "timeline": CASES["single_replace"]}))
    with pytest.raises(ValueError, match="rotation_quaternion"):
        nla.build_tracks(composed, obj)


# --------------------------------------------------------------------------------------------------------------------
# bake_preset.py --nla


def test_bake_preset_nla_writes_the_strips_into_the_blend(tmp_path, scene):
    from fixtures.script_output import message, run_bake_preset

    preset = tmp_path / "layered.json"
    preset.write_text(json.dumps({**BASE, "timeline": CASES["replace_influence_speed_reverse_blends"]}))
    out = tmp_path / "out"
    proc = run_bake_preset(preset, "--out-dir", out, "--formats", "blend,csv", "--nla")
    assert proc.returncode == 0, message(proc)
    assert "NLA track(s)" in proc.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out / "layered.blend"))
    scene = bpy.context.scene
    obj = next(o for o in scene.objects if o.animation_data and len(o.animation_data.nla_tracks) >= 2)
    assert obj.animation_data.action is None  # the strips play; the baked action stays in the file
    assert bpy.data.actions.get("layered.interpolating").use_fake_user
    composed = motion.compile(animation.load(preset))
    samples = composed.sample_frames()["interpolating"]
    location, rotation, scale = evaluated(scene, obj, samples.frame)
    assert np.abs(location - samples.location).max() <= LOCATION_TOL
    worst = np.degrees(rotations.angle_between(rotations.normalize(rotation), samples.rotation)).max()
    assert worst <= ROTATION_TOL_DEG
    assert np.abs(scale - samples.scale).max() <= SCALE_TOL


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["PRESET", "--formats", "csv", "--nla"], "--nla: the NLA strips are written into the .blend"),
        (["BALL", "--formats", "blend", "--nla"], "bouncing_ball.json: --nla: not a timeline"),
    ],
)
def test_bake_preset_nla_refusals(tmp_path, args, words):
    from fixtures.script_output import message, run_bake_preset

    preset = tmp_path / "layered.json"
    preset.write_text(json.dumps({**BASE, "timeline": CASES["single_replace"]}))
    ball = animation.shipped_presets_dir() / "bouncing_ball.json"
    args = [{"PRESET": preset, "BALL": ball}.get(a, a) for a in args]
    proc = run_bake_preset(*args, "--out-dir", tmp_path / "out")
    assert proc.returncode == 2
    assert words in message(proc)
    assert not (tmp_path / "out").exists()
