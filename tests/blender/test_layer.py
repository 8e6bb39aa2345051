"""A canned clip layered over an object's own animation (blender.nla.apply_as_layer): Blender's evaluation of the
object (``scene.frame_set``, then its ``matrix_world``) at every frame against the base pose (what the object's
action alone showed, evaluated before the layer) mixed with the clip by the NLA's Combine / Replace math, the base
action's keys untouched; the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures.layering import FPS, errors, euler_of, evaluated, expected, key_snapshot, keyed_object  # noqa: E402

from canned_animations.blender import nla  # noqa: E402
from canned_animations.core import animation, motion  # noqa: E402

LOCATION_TOL = 1e-5  # metres: float32 keys of a few metres
ROTATION_TOL_DEG = 0.01
#: Combine in quaternion mode: Blender raises the strip's rotation to the influence even at 1
#: (pow_qt_fl_normalized: acos of w in float32), so a change's angle is resolved to 2 acos(1 - 2^-24) = 0.0396 deg.
COMBINE_ROTATION_TOL_DEG = 0.045
SCALE_TOL = 1e-5

TIMELINE = {
    "format": "canned-animation",
    "version": 3,
    "name": "hover_spin",
    "fps": FPS,
    "timeline": [{"generator": "hover"}, {"generator": "spin", "blend": "combine", "at": "<+0.5"}],
}


@pytest.mark.parametrize("start", [None, 0.3])
@pytest.mark.parametrize("mode", ["QUATERNION", "XYZ"])
@pytest.mark.parametrize("blend", ["combine", "replace"])
def test_the_layer_evaluates_to_the_base_mixed_with_the_clip(scene, new_object, blend, mode, start):
    scene.render.fps = FPS
    obj = keyed_object(new_object, mode)
    compiled = motion.compile(animation.from_dict(TIMELINE))
    base_action = obj.animation_data.action
    before = key_snapshot(base_action)
    anim = compiled.animation
    start_frame = scene.frame_start if start is None else start * FPS
    last = math.ceil(start_frame + (anim.clip_end - anim.keys[0].time) * FPS) + 5
    frames = np.arange(scene.frame_start - 2, last + 1)
    base = evaluated(scene, obj, frames)
    euler_base = euler_of(scene, obj, frames) if mode != "QUATERNION" else None

    strip = nla.apply_as_layer(obj, compiled, blend=blend, start=start, scene=scene)

    got = evaluated(scene, obj, frames)
    want = expected(compiled, obj, base, frames, blend=blend, start_frame=start_frame, euler_base=euler_base)
    found = errors(got, want)
    print(
        f"{bpy.app.version_string} layer {blend} {mode} start {start}: "
        + ", ".join(f"{k} {v:.3g}" for k, v in found.items())
    )
    assert found["location"] <= LOCATION_TOL, found
    tolerance = COMBINE_ROTATION_TOL_DEG if blend == "combine" and mode == "QUATERNION" else ROTATION_TOL_DEG
    assert found["rotation"] <= tolerance, found
    assert found["scale"] <= SCALE_TOL, found
    # the base is untouched and kept; the layer is the top track, its strip as said
    assert key_snapshot(base_action) == before
    assert base_action.use_fake_user and base_action.users >= 2
    adt = obj.animation_data
    assert adt.action is None
    assert adt.nla_tracks[-1].strips[0] == strip
    assert strip.blend_type == blend.upper() and strip.extrapolation == "HOLD_FORWARD"
    assert strip.frame_start == pytest.approx(start_frame, abs=1e-4)
    # the layer moved the object: the comparison can fail
    assert errors(got, base)["rotation"] > 10 or errors(got, base)["location"] > 0.05


def test_layering_again_replaces_the_layer(scene, new_object):
    scene.render.fps = FPS
    obj = keyed_object(new_object, "QUATERNION")
    compiled = motion.compile(animation.from_dict(TIMELINE))
    nla.apply_as_layer(obj, compiled, blend="combine", scene=scene)
    tracks = [t.name for t in obj.animation_data.nla_tracks]
    frames = np.arange(1, 60)
    first = evaluated(scene, obj, frames)
    nla.apply_as_layer(obj, compiled, blend="combine", scene=scene)
    assert [t.name for t in obj.animation_data.nla_tracks] == tracks
    again = evaluated(scene, obj, frames)
    assert max(errors(again, first).values()) < 1e-6


def test_a_muted_layer_leaves_the_base(scene, new_object):
    scene.render.fps = FPS
    obj = keyed_object(new_object, "QUATERNION")
    frames = np.arange(1, 50)
    base = evaluated(scene, obj, frames)
    nla.apply_as_layer(obj, motion.compile(animation.from_dict(TIMELINE)), blend="combine", mute=True)
    found = errors(evaluated(scene, obj, frames), base)
    assert max(found.values()) < 1e-5, found


def test_refusals_change_nothing(scene, new_object):
    compiled = motion.compile(animation.from_dict(TIMELINE))
    bare = new_object("Bare")
    with pytest.raises(ValueError, match="Bare: has no action of its own"):
        nla.apply_as_layer(bare, compiled, blend="combine")
    with pytest.raises(ValueError, match="Bare: has no action of its own"):
        nla.apply_as_layer(bare, compiled, blend="replace")
    assert bare.animation_data is None
    obj = keyed_object(new_object, "QUATERNION")
    with pytest.raises(ValueError, match="blend must be one of combine, replace, got 'add'"):
        nla.apply_as_layer(obj, compiled, blend="add")
    with pytest.raises(ValueError, match="start: -1 must be a finite number"):
        nla.apply_as_layer(obj, compiled, blend="combine", start=-1)
    obj.rotation_mode = "AXIS_ANGLE"
    with pytest.raises(ValueError, match="AXIS_ANGLE"):
        nla.apply_as_layer(obj, compiled, blend="combine")
    assert obj.animation_data.action.name == "keyed_own" and len(obj.animation_data.nla_tracks) == 0
