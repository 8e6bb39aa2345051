"""A canned clip layered over an object's own animation (blender.nla.apply_as_layer): Blender's evaluation of the
object (``scene.frame_set``, then its ``matrix_world``) at every frame against the base pose (what the object's
action alone showed, evaluated before the layer) mixed with the clip by the NLA's Combine / Replace math, the base
action's keys untouched; the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import compat, nla  # noqa: E402
from canned_animations.core import animation, motion, placement, rotations  # noqa: E402

LOCATION_TOL = 1e-5  # metres: float32 keys of a few metres
ROTATION_TOL_DEG = 0.01
#: Combine in quaternion mode: Blender raises the strip's rotation to the influence even at 1
#: (pow_qt_fl_normalized: acos of w in float32), so a change's angle is resolved to 2 acos(1 - 2^-24) = 0.0396 deg.
COMBINE_ROTATION_TOL_DEG = 0.045
SCALE_TOL = 1e-5
FPS = 24

TIMELINE = {
    "format": "canned-animation",
    "version": 3,
    "name": "hover_spin",
    "fps": FPS,
    "timeline": [{"generator": "hover"}, {"generator": "spin", "blend": "combine", "at": "<+0.5"}],
}


def evaluated(scene, obj, frames):
    location, rotation, scale = [], [], []
    for frame in frames:
        scene.frame_set(int(frame))
        l, q, s = obj.matrix_world.decompose()
        location.append(tuple(l))
        rotation.append(tuple(q))
        scale.append(tuple(s))
    return np.array(location), rotations.normalize(np.array(rotation)), np.array(scale)


def keyed_object(new_object, mode: str):
    """An object whose own action keys location (3 keys) and rotation (2 keys), not its scale (1.5 everywhere)."""
    obj = new_object("Keyed")
    obj.rotation_mode = mode
    obj.scale = (1.5, 1.5, 1.5)
    for frame, x, angle in ((1, 0.0, 0.0), (20, 2.0, 0.6), (40, 1.0, 1.2)):
        obj.location = (x, 0.5 * x, 0.2)
        if mode == "QUATERNION":
            obj.rotation_quaternion = rotations.from_axis_angle([0.3, 0.2, 1.0], angle)
            obj.keyframe_insert("rotation_quaternion", frame=frame)
        else:
            obj.rotation_euler = (0.1 * angle, -0.3, angle)
            obj.keyframe_insert("rotation_euler", frame=frame)
        obj.keyframe_insert("location", frame=frame)
    obj.animation_data.action.name = "keyed_own"
    return obj


def key_snapshot(action) -> list:
    return [
        (f.data_path, f.array_index, tuple(k.co), tuple(k.handle_left), tuple(k.handle_right), k.interpolation)
        for f in compat.action_fcurves(action)
        for k in f.keyframe_points
    ]


def expected(compiled, obj, base, frames, *, blend, start_frame, euler_base=None):
    """The NLA's mix of the clip (its interpolating motion from its first key, the strip from ``start_frame``,
    Hold Forward) over the base poses at ``frames``, at full influence."""
    anim = compiled.animation
    first, duration = anim.keys[0].time, anim.clip_end - anim.keys[0].time
    tau = np.clip((frames - start_frame) / FPS, 0.0, duration)
    clip = compiled.sample(first + tau, fps=FPS)["interpolating"]
    plays = frames >= start_frame
    lb, qb, sb = base
    if blend == "replace":
        location, rotation, scale = clip.location, clip.rotation, clip.scale
        if obj.rotation_mode != "QUATERNION":  # the strip's Euler keys are the clip's angles
            rotation = rotations.normalize(rotation)
    else:
        location = lb + clip.location - clip.location[0]
        scale = sb * clip.scale / clip.scale[0]
        change = rotations.multiply(rotations.conjugate(clip.rotation[0]), clip.rotation)
        if obj.rotation_mode == "QUATERNION":  # Blender's nla_combine_quaternion at influence 1
            rotation = rotations.multiply(qb, change)
        else:  # Combine adds Euler angles: the base's angles plus the clip's change in angles
            delta = placement.continuous_euler(change[None], obj.rotation_mode, np.zeros((1, 3)))[0]
            rotation = rotations.from_euler(euler_base + delta - delta[0], order=obj.rotation_mode)
    pick = plays[:, None]
    return (
        np.where(pick, location, lb),
        np.where(pick, rotations.normalize(rotation), qb),
        np.where(pick, scale, sb),
    )


def errors(got, want) -> dict:
    return {
        "location": float(np.abs(got[0] - want[0]).max()),
        "rotation": float(np.degrees(rotations.angle_between(got[1], want[1])).max()),
        "scale": float(np.abs(got[2] - want[2]).max()),
    }


def euler_of(scene, obj, frames) -> np.ndarray:
    values = []
    for frame in frames:
        scene.frame_set(int(frame))
        values.append(tuple(obj.rotation_euler))
    return np.array(values)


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
