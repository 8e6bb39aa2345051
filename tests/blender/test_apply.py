"""blender.apply: a canned animation on any objects, checked by Blender's own evaluation of the keys.

Oracles: the object's ``matrix_basis`` after ``scene.frame_set`` (Blender evaluating our keys in the object's own
rotation mode) against the closed form of the relative placement composed independently with mathutils; closed-form
Euler angles of spins past a turn and through gimbal lock; the offsets' own definition; a save and reload.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from mathutils import Euler, Matrix, Quaternion, Vector  # noqa: E402

from canned_animations.blender import apply, bake, compat, guides, keys  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402

pytestmark = pytest.mark.blender

#: Blender's evaluation of float32 keys (LINEAR, whole frames) vs the float64 closed form: metres, radians, ratio.
LOCATION_TOL = 2e-5
ANGLE_TOL = 2e-5
SCALE_TOL = 2e-5
#: Consecutive Euler / axis-angle keys of the test motions differ by less than this (radians): a jump by a turn, or to
#: the other Euler branch, is more than 2 rad.
STEP_TOL = 0.5

TURN = {
    "format": "canned-animation",
    "version": 1,
    "name": "turn",
    "fps": 24,
    "keys": [
        {"time": 0, "location": [0.5, 0, 0.2], "rotation": {"euler": [10, 0, 30]}, "scale": [1, 2, 1]},
        {"time": 0.5, "location": [1, 1, 0.5], "rotation": {"euler": [0, 80, 120]}, "scale": [1.5, 1, 1]},
        {"time": 1.0, "location": [2, 0, 1], "rotation": {"euler": [40, 100, 250]}, "scale": [1, 1, 0.5]},
        {"time": 1.5, "location": [1, -1, 0], "rotation": {"euler": [0, 0, 400]}, "scale": [1, 1, 1]},
    ],
}


def animation(data: dict) -> core_animation.Animation:
    return core_animation.from_dict(data, source="test")


def spin(axis: int, degrees: float, steps: int, *, name: str = "spin") -> core_animation.Animation:
    """A slerp spin about one axis by ``degrees`` in ``steps`` equal keys of less than 180° (so each segment takes
    the same way round): the angle is linear in time, a closed form."""
    keys = []
    for i in range(steps + 1):
        euler = [0.0, 0.0, 0.0]
        euler[axis] = degrees * i / steps
        keys.append({"time": i * 0.5, "location": [0, 0, 0], "rotation": {"euler": euler}})
    return animation({"format": "canned-animation", "version": 1, "name": name, "fps": 24, "keys": keys})


@pytest.fixture
def make(scene):
    """``make(name, kind="EMPTY", mode="QUATERNION", location, rotation, scale)``: an object of that kind."""

    def build(name="Ob", kind="EMPTY", mode="QUATERNION", location=(0, 0, 0), rotation=None, scale=(1, 1, 1)):
        data = None
        if kind == "MESH":
            data = bpy.data.meshes.new(name)
        elif kind == "CURVE":
            data = bpy.data.curves.new(name, "CURVE")
        elif kind == "ARMATURE":
            data = bpy.data.armatures.new(name)
        obj = bpy.data.objects.new(name, data)
        scene.collection.objects.link(obj)
        obj.rotation_mode = mode
        obj.location = location
        obj.scale = scale
        if rotation is not None:
            setattr(obj, keys.rotation_path(mode), rotation)
        return obj

    return build


def basis_at(obj, frame: int) -> tuple[Vector, Quaternion, Vector]:
    bpy.context.scene.frame_set(frame)
    return obj.matrix_basis.decompose()


def pose_at(motion: core_motion.Motion, t: float, variant: str = "interpolating"):
    s = motion.sample([t])[variant]
    return Vector(s.location[0]), Quaternion(s.rotation[0]), Vector(s.scale[0])


def expected_relative(motion, t: float, base: tuple, variant: str = "interpolating"):
    """The closed form, composed with mathutils: rigid B · M0⁻¹ · M(t), scale S * s(t) / s0."""
    p0, q0, s0 = pose_at(motion, motion.key_times[0])
    p, q, s = pose_at(motion, t, variant)
    L, R, S = base
    rigid = lambda loc, rot: Matrix.Translation(loc) @ rot.to_matrix().to_4x4()  # noqa: E731
    placed = rigid(L, R) @ rigid(p0, q0).inverted() @ rigid(p, q)
    return placed.to_translation(), placed.to_quaternion(), Vector([S[i] * s[i] / s0[i] for i in range(3)])


def angle_between(a: Quaternion, b: Quaternion) -> float:
    """The rotation angle between two orientations (q and -q are one), in [0, π]: 4 atan2(|a - b|, |a + b|) for unit
    a, b on the same side (accurate near 0, where an arccos of the float32 dot product is not)."""
    a, b = (np.array(q.normalized(), dtype=float) for q in (a, b))
    near, far = sorted((np.linalg.norm(a - b), np.linalg.norm(a + b)))
    return 4.0 * math.atan2(near, far)


def assert_pose(got, want, where: str):
    (gl, gq, gs), (wl, wq, ws) = got, want
    assert (gl - wl).length < LOCATION_TOL, f"{where}: location {tuple(gl)} != {tuple(wl)}"
    assert angle_between(gq, wq) < ANGLE_TOL, f"{where}: rotation {tuple(gq)} != {tuple(wq)}"
    assert (gs - ws).length < SCALE_TOL, f"{where}: scale {tuple(gs)} != {tuple(ws)}"


def channel(obj, path: str, width: int) -> np.ndarray:
    """``(N, width)`` key values of ``obj``'s active action at ``path``."""
    fcurves = compat.action_fcurves(obj.animation_data.action, obj)
    curves = {fc.array_index: fc for fc in fcurves if fc.data_path == path}
    assert sorted(curves) == list(range(width)), f"{path}: F-curves {sorted(curves)}"
    columns = []
    for index in range(width):
        co = np.empty(2 * len(curves[index].keyframe_points), dtype=np.float32)
        curves[index].keyframe_points.foreach_get("co", co)
        columns.append(co[1::2])
    return np.stack(columns, axis=1).astype(float)


# --------------------------------------------------------------------------------------------------------------------
# relative placement on every kind of object and rotation mode

KINDS = [
    ("EMPTY", "XYZ", (10.0, -20.0, 30.0)),
    ("MESH", "ZXY", (-40.0, 15.0, 100.0)),
    ("EMPTY", "QUATERNION", None),
    ("CURVE", "AXIS_ANGLE", None),
    ("ARMATURE", "YZX", (5.0, 5.0, -170.0)),
    ("MESH", "QUATERNION", None),
]


@pytest.mark.parametrize(("kind", "mode", "euler"), KINDS, ids=[f"{k}-{m}" for k, m, _ in KINDS])
def test_relative_matches_the_closed_form(make, kind, mode, euler):
    motion = core_motion.compile(animation(TURN))
    base_rotation = Quaternion((0.3, -0.5, 0.8), 1.1)
    obj = make("Thing", kind, mode, location=(2.0, -1.0, 0.5), scale=(0.5, 1.5, 2.0))
    if mode == "QUATERNION":
        obj.rotation_quaternion = -base_rotation  # the other sign: the keys must start on it
    elif mode == "AXIS_ANGLE":
        axis, angle = base_rotation.to_axis_angle()
        obj.rotation_axis_angle = (angle + 2 * math.pi, *axis)  # a turn more: the keys must start there
    else:
        obj.rotation_euler = [math.radians(a) for a in euler]
        base_rotation = obj.rotation_euler.to_quaternion()
    base = (Vector(obj.location), base_rotation, Vector(obj.scale))
    result = apply.apply_motion(motion, [obj], relative=True)
    assert result.objects == [obj] and result.relative
    fps = bpy.context.scene.render.fps
    first, last = result.frame_range
    for frame in (first, first + 5, (first + last) // 2, last - 3, last, last + 4):
        assert_pose(basis_at(obj, frame), expected_relative(motion, min(frame / fps, 1.5), base), f"frame {frame}")


def test_relative_starts_at_the_objects_own_values(make):
    """At the first key the keys are the object's own values, in its own representation (sign, turns)."""
    motion = core_motion.compile(animation(TURN))
    euler = make("E", mode="XYZ", rotation=(math.radians(370), 0.2, math.radians(-725)))
    quat = make("Q", mode="QUATERNION", rotation=(-0.5, 0.5, -0.5, 0.5))
    axis = make("A", mode="AXIS_ANGLE", rotation=(-5.0, 0.0, 0.0, -1.0))
    apply.apply_motion(motion, [euler, quat, axis], relative=True)
    own_euler = (math.radians(370), 0.2, math.radians(-725))
    np.testing.assert_allclose(channel(euler, "rotation_euler", 3)[0], own_euler, atol=1e-5)
    np.testing.assert_allclose(channel(quat, "rotation_quaternion", 4)[0], (-0.5, 0.5, -0.5, 0.5), atol=1e-6)
    np.testing.assert_allclose(channel(axis, "rotation_axis_angle", 4)[0], (-5.0, 0.0, 0.0, -1.0), atol=1e-5)


def test_absolute_is_the_bake(make, scene):
    """Absolute, no offsets, at the animation's fps: the same samples the bake writes."""
    motion = core_motion.compile(animation(TURN))
    obj = make("Abs", "MESH", "QUATERNION", location=(5, 5, 5))
    result = apply.apply_motion(motion, [obj])
    samples = motion.sample_frames()["interpolating"]
    assert result.frame_range == (int(samples.frame[0]), int(samples.frame[-1]))
    np.testing.assert_allclose(channel(obj, "location", 3), samples.location, atol=1e-6)
    np.testing.assert_allclose(channel(obj, "scale", 3), samples.scale, atol=1e-6)
    quats = channel(obj, "rotation_quaternion", 4)
    np.testing.assert_allclose(np.abs(np.sum(quats * samples.rotation, axis=1)), 1.0, atol=1e-6)


def test_the_scenes_frame_rate_is_kept(make, scene):
    """A 30 fps scene plays a 24 fps animation in its own seconds."""
    scene.render.fps, scene.render.fps_base = 30, 1.0
    motion = core_motion.compile(animation(TURN))
    obj = make("Fps", mode="XYZ")
    result = apply.apply_motion(motion, [obj])
    assert (scene.render.fps, result.frame_range) == (30, (0, 45))
    for frame in (7, 22, 40):
        want = pose_at(motion, frame / 30)
        assert_pose(basis_at(obj, frame), want, f"frame {frame}")


# --------------------------------------------------------------------------------------------------------------------
# continuity in the object's own rotation mode


@pytest.mark.parametrize(("mode", "axis"), [("XYZ", 2), ("ZXY", 1), ("YXZ", 0)])
def test_euler_spins_on_past_a_turn(make, mode, axis):
    """A 600° spin: the angle about the spin axis runs 0 -> 600° linearly, never wrapped."""
    motion = core_motion.compile(spin(axis, 600.0, 5))
    obj = make("Spin", mode=mode, rotation=(0, 0, 0))
    apply.apply_motion(motion, [obj])
    values = channel(obj, "rotation_euler", 3)
    frames = np.arange(len(values))
    want = np.radians(600.0) * np.clip(frames / (24 * 2.5), 0, 1)
    np.testing.assert_allclose(values[:, axis], want, atol=1e-5)
    np.testing.assert_allclose(np.delete(values, axis, axis=1), 0.0, atol=1e-5)


@pytest.mark.parametrize(("mode", "middle"), [("XYZ", 1), ("ZXY", 0), ("YZX", 2)])
def test_euler_passes_gimbal_lock_on_one_branch(make, mode, middle):
    """A turn about the middle axis through 90° and on to 180°: the principal branch flips there (two angles jump by
    180°); the keys stay on the branch they are on, so the middle angle runs on linearly and the others stay 0."""
    motion = core_motion.compile(spin(middle, 180.0, 3))
    obj = make("Gimbal", mode=mode, rotation=(0, 0, 0))
    apply.apply_motion(motion, [obj])
    values = channel(obj, "rotation_euler", 3)
    want = np.radians(180.0) * np.clip(np.arange(len(values)) / (24 * 1.5), 0, 1)
    np.testing.assert_allclose(values[:, middle], want, atol=1e-5)
    np.testing.assert_allclose(np.delete(values, middle, axis=1), 0.0, atol=1e-4)


def test_every_mode_is_continuous_and_right(make):
    """The tumbling cube (it passes through gimbal lock of several Euler orders) on objects of every rotation mode:
    every frame's rotation the animation's; quaternion keys sign-continuous; the axis-angle axis on one side; Euler
    keys never a turn from the previous frame and as close to it as Blender's own compatible Euler (``to_euler(order,
    previous)``) wherever the middle angle is off ±90°."""
    motion = core_motion.compile(core_animation.load(core_animation.shipped_presets_dir() / "tumbling_cube.json"))
    modes = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "QUATERNION", "AXIS_ANGLE"]
    objects = [make(f"M{i}", mode=m) for i, m in enumerate(modes)]
    result = apply.apply_motion(motion, objects)
    fps = bpy.context.scene.render.fps
    for obj in objects:
        mode = obj.rotation_mode
        width = keys.rotation_width(mode)
        values = channel(obj, keys.rotation_path(mode), width)
        if mode == "QUATERNION":
            assert np.sum(values[1:] * values[:-1], axis=1).min() > 0, "quaternion keys change sign"
        elif mode == "AXIS_ANGLE":
            assert np.sum(values[1:, 1:] * values[:-1, 1:], axis=1).min() > 0, "the axis flips"
            assert np.abs(np.diff(values[:, 0])).max() < STEP_TOL
        else:
            assert_euler_as_compatible_as_blenders(values, mode)
        for frame in range(result.frame_range[0], result.frame_range[1] + 1, 7):
            _l, got, _s = basis_at(obj, frame)
            assert angle_between(got, pose_at(motion, frame / fps)[1]) < ANGLE_TOL, (obj.name, frame)


def assert_euler_as_compatible_as_blenders(values: np.ndarray, order: str) -> None:
    steps = np.abs(np.diff(values, axis=0))
    assert steps.max() <= math.pi + 1e-5, f"{order}: a key is a turn from the previous one"
    for i in range(1, len(values)):
        previous = Euler(values[i - 1], order)
        ours = Euler(values[i], order)
        middle = "XYZ".index(order[1])
        if abs(math.cos(values[i][middle])) < 1e-3 or abs(math.cos(values[i - 1][middle])) < 1e-3:
            continue  # at gimbal lock the split of the outer angles is free
        blenders = ours.to_quaternion().to_euler(order, previous)
        ours_step = np.abs(np.array(ours) - np.array(previous)).sum()
        blenders_step = np.abs(np.array(blenders) - np.array(previous)).sum()
        assert ours_step <= blenders_step + 1e-4, f"{order} frame {i}: {tuple(ours)} vs Blender's {tuple(blenders)}"


# --------------------------------------------------------------------------------------------------------------------
# offsets


def test_stagger_by_name(make):
    motion = core_motion.compile(animation(TURN))
    names = ["c", "a", "b10", "b2"]
    objects = [make(n) for n in names]
    result = apply.apply_motion(motion, objects, stagger=0.3)
    assert result.offsets == pytest.approx({"a": 0.0, "b10": 0.3, "b2": 0.6, "c": 0.9})
    assert [o.name for o in result.objects] == ["a", "b10", "b2", "c"]
    for obj in objects:
        offset = result.offsets[obj.name]
        for frame in (0, 9, 17, 30, 50):
            t = float(np.clip(frame / 24 - offset, 0, 1.5))
            assert_pose(basis_at(obj, frame), pose_at(motion, t), f"{obj.name} frame {frame}")


def test_stagger_by_distance_from_the_active_object(make):
    motion = core_motion.compile(animation(TURN))
    objects = [make("near", location=(1, 0, 0)), make("far", location=(0, 5, 0)), make("mid", location=(0, 0, -2))]
    active = make("hub", location=(0, 0, 0))
    result = apply.apply_motion(motion, objects + [active], stagger=0.25, order="distance", active=active)
    assert result.offsets == pytest.approx({"hub": 0.0, "near": 0.25, "mid": 0.5, "far": 0.75})
    with pytest.raises(ValueError, match="needs the active object"):
        apply.apply_motion(motion, objects, order="distance")


def test_random_offset_is_deterministic_per_seed(make):
    motion = core_motion.compile(animation(TURN))
    objects = [make(f"R{i}") for i in range(6)]
    other = apply.apply_motion(motion, objects, stagger=0.1, random_offset=0.4, seed=8).offsets
    again = apply.apply_motion(motion, list(reversed(objects)), stagger=0.1, random_offset=0.4, seed=7).offsets
    first = apply.apply_motion(motion, objects, stagger=0.1, random_offset=0.4, seed=7).offsets  # the keys now
    assert first == again
    assert first != other
    extra = np.array([first[f"R{i}"] - 0.1 * i for i in range(6)])
    assert extra.min() >= 0 and extra.max() < 0.4 and np.ptp(extra) > 0.05
    obj = objects[3]
    for frame in (3, 11, 20, 33):  # offsets between frames: the keys show the animation at frame / fps - offset
        t = float(np.clip(frame / 24 - first[obj.name], 0, 1.5))
        assert_pose(basis_at(obj, frame), pose_at(motion, t), f"frame {frame}")


# --------------------------------------------------------------------------------------------------------------------
# the object's own animation, re-applying, names


def test_previous_action_survives_a_save(make, tmp_path):
    obj = make("Keyed", "MESH", "XYZ")
    obj.location = (1, 2, 3)
    obj.keyframe_insert("location", frame=1)
    obj.location = (4, 5, 6)
    obj.keyframe_insert("location", frame=20)
    own = obj.animation_data.action
    own_name = own.name
    own.use_fake_user = False
    result = apply.apply_motion(core_motion.compile(animation(TURN)), [obj], relative=True)
    assert result.kept == [own_name]
    assert obj.animation_data.action.name == "turn.keyed.interpolating"
    path = tmp_path / "applied.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    reloaded = bpy.data.objects["Keyed"]
    kept = bpy.data.actions.get(own_name)
    assert kept is not None and reloaded[apply.PREVIOUS_PROPERTY] == own_name
    fcurve = next(fc for fc in compat.action_fcurves(kept) if fc.data_path == "location" and fc.array_index == 2)
    assert fcurve.evaluate(20) == pytest.approx(6.0)
    assert reloaded.animation_data.action.name == "turn.keyed.interpolating"


def test_reapply_replaces(make):
    motion = core_motion.compile(animation(TURN))
    objects = [make(f"Re{i}", "MESH", "XYZ", location=(i, 0, 0)) for i in range(3)]
    apply.apply_motion(motion, objects, relative=True, variant="both")
    actions = len(bpy.data.actions)
    result = apply.apply_motion(motion, objects, relative=True, variant="both", stagger=0.5)
    assert len(bpy.data.actions) == actions == 6
    assert result.replaced == 6
    for i, obj in enumerate(objects):
        assert len(compat.action_fcurves(obj.animation_data.action, obj)) == 9
        assert [t.name for t in obj.animation_data.nla_tracks] == ["canim.approximating"]
        # relative to the first apply's basis (its own transform is the animation's meanwhile)
        base = (Vector((i, 0, 0)), Quaternion(), Vector((1, 1, 1)))
        frame = 30
        t = float(np.clip(frame / 24 - result.offsets[obj.name], 0, 1.5))
        assert_pose(basis_at(obj, frame), expected_relative(motion, t, base), f"{obj.name} frame {frame}")
    assert bake.set_playing(objects[0], "approximating").name == "turn.re0.approximating"
    apply.apply_motion(motion, objects, variant="interpolating")
    assert len(bpy.data.actions) == 6
    assert all(len(o.animation_data.nla_tracks) == 0 for o in objects)


def test_action_names_and_collisions(make):
    motion = core_motion.compile(animation(TURN))
    bpy.data.actions.new("turn.taken.interpolating")  # someone's own action under the name we would choose
    objects = [make("Cube.001"), make("cube_001"), make("Ünïcode Thing"), make("Taken")]
    result = apply.apply_motion(motion, objects)
    names = {name: actions["interpolating"].name for name, actions in result.actions.items()}
    assert names == {
        "Cube.001": "turn.cube_001.interpolating",
        "cube_001": "turn.cube_001_2.interpolating",
        "Ünïcode Thing": "turn._n_code_thing.interpolating",
        "Taken": "turn.taken_2.interpolating",
    }
    apply.apply_motion(motion, objects)  # again: the same actions, none numbered further
    assert {n: a["interpolating"].name for n, a in apply.apply_motion(motion, objects).actions.items()} == names


def test_reapply_after_another_animation_and_a_rename(make):
    """An object's actions of an animation are found again after another animation replaced them (by the name they
    were applied to); a renamed object keeps its own, and the newcomer under its old name gets new ones."""
    turn = core_motion.compile(animation(TURN))
    other = core_motion.compile(spin(2, 90.0, 1, name="other"))
    obj = make("Crate")
    first = apply.apply_motion(turn, [obj]).actions["Crate"]["interpolating"]
    apply.apply_motion(other, [obj])
    assert apply.apply_motion(turn, [obj]).actions["Crate"]["interpolating"] == first
    obj.name = "Renamed"
    newcomer = make("Crate")
    again = apply.apply_motion(turn, [obj, newcomer]).actions
    assert again["Renamed"]["interpolating"] == first
    assert first.name == "turn.renamed.interpolating", "the reused action takes the object's new name"
    assert again["Crate"]["interpolating"] != first
    assert again["Crate"]["interpolating"].name == "turn.crate.interpolating"


def test_a_renamed_objects_action_keeps_its_name_where_the_new_one_is_taken(make):
    turn = core_motion.compile(animation(TURN))
    obj = make("Cube")
    action = apply.apply_motion(turn, [obj], variant="both").actions["Cube"]
    bpy.data.actions.new("turn.ball.interpolating")  # someone's own action under the name the rename would take
    obj.name = "Ball"
    again = apply.apply_motion(turn, [obj], variant="both").actions["Ball"]
    assert again == action
    assert again["interpolating"].name == "turn.cube.interpolating"
    assert again["approximating"].name == "turn.ball.approximating"
    assert [s.action for t in obj.animation_data.nla_tracks for s in t.strips] == [again["approximating"]]


def test_long_names_fit(make):
    long_name = "a" * core_animation.NAME_MAX
    data = dict(TURN, name=long_name)
    obj = make("O" * 60)
    result = apply.apply_motion(core_motion.compile(animation(data)), [obj], variant="both")
    for action in result.actions[obj.name].values():
        assert len(action.name.encode()) <= apply.MAX_ID_NAME
        assert action.name.endswith(action[bake.VARIANT_PROPERTY])


def test_guides_in_the_selection_are_skipped(make, scene):
    """Key markers and the other guides can be selected with the objects: they are left alone and named."""
    motion = core_motion.compile(animation(TURN))
    drawn = guides.show_guides(scene, motion)
    marker, path = drawn.markers[1], drawn.paths["interpolating"]
    stray = make("Stray")  # the user's own object moved into the guides collection: a guide too
    drawn.collection.objects.link(stray)
    scene.collection.objects.unlink(stray)
    obj = make("Crate")
    result = apply.apply_motion(motion, [marker, obj, path, stray], relative=True)
    assert result.skipped == [marker.name, path.name, "Stray"]
    assert [o.name for o in result.objects] == ["Crate"] and obj.animation_data.action is not None
    assert "skipped 3 guides (key 2 @ 0.500 s, CANIM_guides.path.turn.interpolating, Stray)" in result.summary()
    for guide in (marker, path, stray):
        assert guide.animation_data is None and apply.BASE_PROPERTY not in guide
    with pytest.raises(ValueError, match=r"objects: 2 guides \(key 1 @ 0.000 s, key 2 @ 0.500 s\) and nothing"):
        apply.apply_motion(motion, drawn.markers[:2])


@pytest.mark.parametrize("stage", ["poses", "rotation"])
def test_a_failing_apply_changes_nothing(make, monkeypatch, stage):
    """Everything is computed before the first write: a failure while placing the poses (a first pose of zero
    scale has no scale ratio) or turning them into rotation channels leaves no stored basis and no action."""
    motion = core_motion.compile(animation(TURN))
    keyed = make("Keyed", "MESH", "XYZ")
    keyed.keyframe_insert("location", frame=1)
    own = keyed.animation_data.action
    own.use_fake_user = False
    objects = [keyed, make("Plain")]
    if stage == "poses":
        first_pose = apply._first_pose
        monkeypatch.setattr(apply, "_first_pose", lambda m: (*first_pose(m)[:2], np.array([1.0, 0.0, 1.0])))
        failure = "the first pose's scale has a zero component"
    else:

        def broken(*_args):
            raise RuntimeError("rotation channels failed")

        monkeypatch.setattr(apply, "_rotation_channels", broken)
        failure = "rotation channels failed"
    actions = set(bpy.data.actions)
    with pytest.raises((ValueError, RuntimeError), match=failure):
        apply.apply_motion(motion, objects, relative=True, variant="both")
    assert set(bpy.data.actions) == actions
    for obj in objects:
        assert apply.BASE_PROPERTY not in obj and apply.PREVIOUS_PROPERTY not in obj
    assert keyed.animation_data.action == own and not own.use_fake_user
    assert objects[1].animation_data is None


def test_refusals(make):
    motion = core_motion.compile(animation(TURN))
    obj = make()
    for options, message in (
        ({"variant": "all"}, "variant must be one of"),
        ({"stagger": -1.0}, "stagger must be"),
        ({"random_offset": float("nan")}, "random_offset must be"),
        ({"seed": -2}, "seed must be"),
        ({"order": "selection"}, "order must be one of"),
        ({"stagger": 1e6}, "Blender's frames end"),
    ):
        with pytest.raises(ValueError, match=message):
            apply.apply_motion(motion, [obj, make(f"x{len(message)}")], **options)
    with pytest.raises(ValueError, match="none given"):
        apply.apply_motion(motion, [])
    assert obj.animation_data is None  # nothing was written by a refused call
