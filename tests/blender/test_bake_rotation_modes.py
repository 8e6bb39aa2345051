"""A bake keeps the object's rotation mode (issue 16): an artist's Euler (any order), axis-angle or quaternion object
gets its own rotation channel keyed, the angles continuous from frame to frame and next to what the object showed at
the first frame; an avatar we create stays QUATERNION. Oracles: Blender's pose (``matrix_basis`` after
``frame_set``) against the core's samples, Blender's own nearest-Euler conversion (``Quaternion.to_euler`` with a
compatible Euler) for the continuity, and the Euler chart's stretch bound for the size of a frame's step."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
import mathutils  # noqa: E402

from canned_animations.blender import bake, compat, keys, rebake  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.core import rotations  # noqa: E402

pytestmark = pytest.mark.blender

#: Quaternion components of Blender's pose from float32 keys vs the core's samples (angles of a few turns).
ROT_TOL = 1e-5
#: Metres and scale factors of Blender's pose vs the samples.
POSE_TOL = 1e-5
#: Radians a frame's Euler step may exceed its bound by (float32 keys of angles up to a few turns).
STEP_TOL = 1e-6
#: A step over one frame follows the motion's path, a little longer than the arc between its ends.
PATH_SLACK = 1.01
#: A middle Euler angle this close to ±90° (|cos|) is gimbal lock: the outer angles' split is the bake's choice.
LOCK_COS = 1e-6
PRESETS = ("tumbling_cube", "gimbal_lock", "crawling_bug", "pendulum")
MODES = ("XYZ", "ZXY", "AXIS_ANGLE", "QUATERNION")


def load(name: str) -> core_animation.Animation:
    return core_animation.load(core_animation.shipped_presets_dir() / f"{name}.json")


def user_object(scene, mode: str, name: str = "Artist"):
    """A mesh of the artist's (not our avatar) in rotation ``mode``."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(obj)
    obj.rotation_mode = mode
    return obj


def curves(action, obj) -> dict:
    """``{(data_path, index): (n, 2) float64 keyframe co}``."""
    found = {}
    for fcurve in compat.action_fcurves(action, obj):
        co = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
        fcurve.keyframe_points.foreach_get("co", co)
        found[(fcurve.data_path, fcurve.array_index)] = co.reshape(-1, 2).astype(np.float64)
    return found


def channel(found: dict, path: str) -> np.ndarray:
    """``(n, k)`` the values of ``path``'s components, in order."""
    width = 1 + max(i for p, i in found if p == path)
    return np.column_stack([found[(path, i)][:, 1] for i in range(width)])


def quaternion_error(got: np.ndarray, want: np.ndarray) -> float:
    """Largest component difference of unit quaternions ``(n, 4)``, up to sign per row."""
    return float(np.minimum(np.abs(got - want).max(axis=1), np.abs(got + want).max(axis=1)).max())


def blender_poses(scene, obj, frames) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blender's ``matrix_basis`` at each whole frame: ``(translation (n, 3), rotation wxyz (n, 4), scale (n, 3))``."""
    parts = []
    for frame in frames:
        scene.frame_set(int(frame))
        location, rotation, scale = obj.matrix_basis.decompose()
        parts.append((tuple(location), tuple(rotation), tuple(scale)))
    return tuple(np.array(p, dtype=np.float64) for p in zip(*parts, strict=True))


def blender_nearest_steps(rotation: np.ndarray, euler: np.ndarray, order: str) -> np.ndarray:
    """Per frame i >= 1, the summed angle change to Blender's own Euler of ``rotation[i]`` nearest ``euler[i - 1]``
    (``Quaternion.to_euler(order, compatible)``: both branches and whole turns tried)."""
    steps = []
    for i in range(1, len(euler)):
        nearest = mathutils.Quaternion(rotation[i]).to_euler(order, mathutils.Euler(euler[i - 1], order))
        steps.append(np.abs(np.array(nearest) - euler[i - 1]).sum())
    return np.array(steps)


# --------------------------------------------------------------------------------------------------------------------
# The object's own mode and pose


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", PRESETS)
def test_a_bake_keeps_the_mode_and_plays_the_samples(scene, name, mode):
    obj = user_object(scene, mode)
    result = bake.bake_animation(load(name), obj=obj)
    assert result.object == obj and obj.rotation_mode == mode
    path, width = keys.rotation_path(mode), keys.rotation_width(mode)
    for variant in core_animation.VARIANTS:
        found = curves(result.actions[variant], obj)
        assert set(found) == {(p, i) for p, k in (("location", 3), (path, width), ("scale", 3)) for i in range(k)}
        samples = result.samples[variant]
        bake.set_playing(obj, variant)
        location, rotation, scale = blender_poses(scene, obj, samples.frame)
        assert quaternion_error(rotation, samples.rotation) < ROT_TOL, variant
        np.testing.assert_allclose(location, samples.location, rtol=0, atol=POSE_TOL, err_msg=variant)
        np.testing.assert_allclose(scale, samples.scale, rtol=0, atol=POSE_TOL, err_msg=variant)
        if mode == "QUATERNION":  # as before: the samples themselves, float32
            np.testing.assert_array_equal(channel(found, path), samples.rotation.astype(np.float32))


def test_an_avatar_we_create_stays_quaternion(scene):
    result = bake.bake_animation(load("tumbling_cube"))
    assert result.object.rotation_mode == "QUATERNION"
    assert {p for p, _ in curves(result.actions["interpolating"], result.object)} == {
        "location",
        "rotation_quaternion",
        "scale",
    }


# --------------------------------------------------------------------------------------------------------------------
# Continuity


@pytest.mark.parametrize("order", ["XYZ", "ZXY"])
@pytest.mark.parametrize("name", PRESETS)
def test_euler_keys_are_continuous(scene, name, order):
    """Each frame's angles are as near the previous frame's as Blender's own nearest Euler (no turn, no branch
    flip), and no step is larger than the rotation's own change stretched by the Euler chart: with ω the angular
    velocity, |ω|² = ȧ² + ḃ² + ċ² ± 2ȧċ·sin(b) >= (1 - |sin b|)·|ė|², b the middle angle (a single-axis turn: the
    step is the rotation's angle)."""
    obj = user_object(scene, order)
    result = bake.bake_animation(load(name), obj=obj)
    for variant in core_animation.VARIANTS:
        euler = channel(curves(result.actions[variant], obj), "rotation_euler")
        q = result.samples[variant].rotation
        steps = np.diff(euler, axis=0)
        assert np.abs(steps).max() < math.pi / 2, f"{variant}: a jump of {np.abs(steps).max():.3g} rad"
        middle = euler[:, "XYZ".index(order[1])]
        locked = np.abs(np.cos(middle)) < LOCK_COS
        free = ~(locked[1:] | locked[:-1])  # steps next to a locked frame: the outer split is ours, not Blender's
        excess = np.abs(steps).sum(axis=1) - blender_nearest_steps(q, euler, order)
        assert excess[free].max() <= STEP_TOL, f"{variant}: {excess[free].max():.3g} rad farther than Blender's"
        sine = np.maximum(np.abs(np.sin(middle[1:])), np.abs(np.sin(middle[:-1])))
        crosses = np.sign(np.cos(middle[1:])) != np.sign(np.cos(middle[:-1]))  # through the lock: no bound
        bound = PATH_SLACK * rotations.angle_between(q[1:], q[:-1]) / np.sqrt(np.maximum(1.0 - sine, 1e-300))
        over = np.linalg.norm(steps, axis=1) - bound
        assert over[~crosses].max() <= STEP_TOL, f"{variant}: a step {over[~crosses].max():.3g} rad over its bound"


@pytest.mark.parametrize("name", ["pendulum", "crawling_bug"])
def test_a_single_axis_turn_steps_by_the_rotations_angle(scene, name):
    """The pendulum swings about y, the bug turns about z: each frame's largest Euler step is the rotation's own
    change between the frames' quaternions (the brief's bound, exact where the middle angle stays 0)."""
    obj = user_object(scene, "XYZ")
    result = bake.bake_animation(load(name), obj=obj)
    for variant in core_animation.VARIANTS:
        euler = channel(curves(result.actions[variant], obj), "rotation_euler")
        q = result.samples[variant].rotation
        over = np.abs(np.diff(euler, axis=0)).max(axis=1) - rotations.angle_between(q[1:], q[:-1])
        assert over.max() <= STEP_TOL, f"{variant}: {over.max():.3g}"


@pytest.mark.parametrize("name", PRESETS)
def test_axis_angle_keys_are_continuous(scene, name):
    """The angle changes by at most the rotation's own change (|Δθ| <= the arc between the quaternions: θ/2 is
    the distance from the identity on the sphere of unit quaternions), and the axis stays on one side."""
    obj = user_object(scene, "AXIS_ANGLE")
    result = bake.bake_animation(load(name), obj=obj)
    for variant in core_animation.VARIANTS:
        values = channel(curves(result.actions[variant], obj), "rotation_axis_angle")
        q = result.samples[variant].rotation
        over = np.abs(np.diff(values[:, 0])) - rotations.angle_between(q[1:], q[:-1])
        assert over.max() <= STEP_TOL, f"{variant}: the angle steps {over.max():.3g} rad over the rotation's"
        turned = np.abs(np.sin(values[:, 0] / 2)) > 1e-6  # the identity has no axis
        dots = np.einsum("ij,ij->i", values[1:, 1:], values[:-1, 1:])[turned[1:] & turned[:-1]]
        assert dots.min() > 0, variant


# --------------------------------------------------------------------------------------------------------------------
# Where the angles start


def test_the_first_frame_is_next_to_the_objects_own_angles(scene):
    """An object two turns round z before the bake: the baked angles start two turns round as well (the same
    rotation, the object's own numbers), within half a turn of each of its angles."""
    obj = user_object(scene, "XYZ")
    obj.rotation_euler = (0.1, -0.2, 4 * math.pi + 0.3)
    result = bake.bake_animation(load("crawling_bug"), obj=obj)
    for variant in core_animation.VARIANTS:
        euler = channel(curves(result.actions[variant], obj), "rotation_euler")
        assert np.abs(euler[0] - (0.1, -0.2, 4 * math.pi + 0.3)).max() < math.pi
        assert 3.5 * math.pi < euler[0, 2] < 4.5 * math.pi


def test_a_re_bake_starts_where_the_last_one_did_wherever_the_playhead_is(scene):
    """The second bake's reference is what the first bake's action shows at the first frame, not the angles at
    the playhead (half a spin later): the same keys again."""
    obj = user_object(scene, "ZXY")
    animation = load("crawling_bug")
    first = bake.bake_animation(animation, obj=obj)
    before = {v: curves(a, obj) for v, a in first.actions.items()}
    scene.frame_set(sum(first.frame_range) // 2 + 30)
    assert abs(obj.rotation_euler[2] - before["interpolating"][("rotation_euler", 2)][0, 1]) > math.pi
    second = bake.bake_animation(animation, obj=obj)
    for variant, action in second.actions.items():
        after = curves(action, obj)
        assert set(after) == set(before[variant])
        for key, co in after.items():
            np.testing.assert_array_equal(co, before[variant][key], err_msg=f"{variant} {key}")


def test_a_re_bake_after_a_mode_change_keeps_only_the_new_modes_rotation(scene):
    obj = user_object(scene, "XYZ")
    animation = load("tumbling_cube")
    bake.bake_animation(animation, obj=obj)
    for mode, path in (("AXIS_ANGLE", "rotation_axis_angle"), ("QUATERNION", "rotation_quaternion")):
        obj.rotation_mode = mode
        result = bake.bake_animation(animation, obj=obj)
        for variant, action in result.actions.items():
            assert {p for p, _ in curves(action, obj)} == {"location", path, "scale"}, (mode, variant)
            bake.set_playing(obj, variant)
            _, rotation, _ = blender_poses(scene, obj, result.samples[variant].frame)
            assert quaternion_error(rotation, result.samples[variant].rotation) < ROT_TOL


# --------------------------------------------------------------------------------------------------------------------
# Cycles


def cycles_modes(action, obj) -> dict:
    return {
        (f.data_path, f.array_index): (m.mode_before, m.mode_after)
        for f in compat.action_fcurves(action, obj)
        for m in f.modifiers
        if m.type == "CYCLES"
    }


@pytest.mark.parametrize(
    ("name", "mode", "turning"),
    [
        ("crawling_bug", "XYZ", {("rotation_euler", 2)}),  # the bug turns once round z per loop
        ("crawling_bug", "ZXY", {("rotation_euler", 2)}),
        ("crawling_bug", "AXIS_ANGLE", {("rotation_axis_angle", 0)}),
        ("pendulum", "XYZ", set()),  # swings back: every angle ends where it started
        ("crawling_bug", "QUATERNION", set()),  # as before: q ends at -q, the same rotation
    ],
)
def test_a_cycle_plays_on_seamlessly_in_the_objects_mode(scene, name, mode, turning):
    """Past the baked range (two more loops) Blender's pose is the sample of the wrapped time, and an angle that
    turns whole turns over a loop repeats with that offset (REPEAT_OFFSET), so its values go on without jumping
    back a turn at the seam."""
    obj = user_object(scene, mode)
    animation = load(name)
    motion = core_motion.compile(animation)
    result = bake.bake_animation(motion, obj=obj)
    first, last = result.frame_range
    period = last - first
    frames = np.arange(first, last + 2 * period + 1, 3)
    wrapped = first + np.mod(frames - first, period)
    for variant in core_animation.VARIANTS:
        action = result.actions[variant]
        modes = cycles_modes(action, obj)
        assert len(modes) == len(compat.action_fcurves(action, obj))  # every F-curve cycles
        assert {k for k, v in modes.items() if v == ("REPEAT_OFFSET", "REPEAT_OFFSET")} == turning
        assert {v for k, v in modes.items() if k not in turning} == {("REPEAT", "REPEAT")}
        bake.set_playing(obj, variant)
        _, rotation, _ = blender_poses(scene, obj, frames)
        want = motion.sample(wrapped / animation.fps)[variant].rotation
        assert quaternion_error(rotation, want) < ROT_TOL, variant
        if mode == "QUATERNION":
            continue
        path = keys.rotation_path(mode)
        fcurves = sorted(
            (f for f in compat.action_fcurves(action, obj) if f.data_path == path), key=lambda f: f.array_index
        )
        # the values go on: one loop later each angle is where it was plus the loop's whole turns
        inside = np.array([[f.evaluate(float(x)) for f in fcurves] for x in range(first, last + 1)])
        later = np.array([[f.evaluate(float(x + period)) for f in fcurves] for x in range(first, last + 1)])
        turns = np.round((later - inside) / (2 * math.pi))
        np.testing.assert_allclose(later - inside, 2 * math.pi * turns, rtol=0, atol=1e-5)
        assert np.all(turns == turns[0]), "one offset for the whole loop: no jump at the seam"


def test_an_in_place_re_bake_of_a_turning_cycle_keeps_its_offset_mode(scene):
    """Live's in-place re-bake on an Euler object: the same F-curves, the spinning angle still REPEAT_OFFSET, the
    keys a full bake's."""
    obj = user_object(scene, "XYZ")
    animation = load("crawling_bug")
    bake.bake_animation(animation, obj=obj)
    fcurves = [f.as_pointer() for f in compat.action_fcurves(obj.animation_data.action, obj)]
    result, in_place = rebake.rebake(animation, scene=scene, obj=obj)
    assert in_place
    assert [f.as_pointer() for f in compat.action_fcurves(obj.animation_data.action, obj)] == fcurves
    for variant, action in result.actions.items():
        assert cycles_modes(action, obj)[("rotation_euler", 2)] == ("REPEAT_OFFSET", "REPEAT_OFFSET")
        bake.set_playing(obj, variant)
        _, rotation, _ = blender_poses(scene, obj, result.samples[variant].frame)
        assert quaternion_error(rotation, result.samples[variant].rotation) < ROT_TOL


# --------------------------------------------------------------------------------------------------------------------
# write_samples


def test_write_samples_refuses_a_bad_rotation_mode_or_reference_and_leaves_the_action(scene):
    obj = user_object(scene, "XYZ")
    samples = core_motion.compile(load("pendulum")).sample_frames()["interpolating"]
    action = compat.new_action("test")
    written = keys.write_samples(action, obj, samples, fps=24, rotation_mode="XYZ")
    assert written == 9 * len(samples.frame)
    before = curves(action, obj)
    bad = [
        ({"rotation_mode": "EULER"}, "rotation_mode must be one of QUATERNION, AXIS_ANGLE, XYZ"),
        ({"rotation_mode": "XYZ", "rotation_reference": (0.0, 0.0)}, "rotation_reference for XYZ: expected 3"),
        ({"rotation_mode": "AXIS_ANGLE", "rotation_reference": (0.0, math.nan, 0, 1)}, "expected 4 finite"),
        ({"rotation_mode": "QUATERNION", "rotation_reference": (1.0, 0, 0, 0)}, "rotation_reference: a quaternion"),
    ]
    for options, message in bad:
        with pytest.raises(ValueError, match=message):
            keys.write_samples(action, obj, samples, fps=24, **options)
    after = curves(action, obj)
    assert set(after) == set(before) and all(np.array_equal(after[k], before[k]) for k in before)


def test_write_samples_in_an_euler_order_without_a_reference_starts_at_the_principal_angles(scene):
    obj = user_object(scene, "YZX")
    samples = core_motion.compile(load("tumbling_cube")).sample_frames()["approximating"]
    action = compat.new_action("test")
    keys.write_samples(action, obj, samples, fps=24, rotation_mode="YZX")
    euler = channel(curves(action, obj), "rotation_euler")
    np.testing.assert_allclose(euler[0], mathutils.Quaternion(samples.rotation[0]).to_euler("YZX"), atol=1e-6)
    q = np.array([mathutils.Euler(e, "YZX").to_quaternion() for e in euler])
    assert quaternion_error(q, samples.rotation) < ROT_TOL
