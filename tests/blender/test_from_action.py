"""Keys from an artist's action (canned_animations.blender.from_action, the canim.keys_from_action operator) checked
against Blender's own evaluation: the object's pose (``matrix_basis`` after ``frame_set``) under the artist's action
and under our baked ``NAME.interpolating`` at every key frame; the artist's action left as it was, also after a bake,
a save and a reopen."""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import bake, compat, from_action  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import limits  # noqa: E402

pytestmark = pytest.mark.blender

#: Blender's pose from our float32 keys vs from the artist's (matrix entries; locations of a few metres).
POSE_TOL = 1e-5
#: Radians of our float32 Euler keys vs the artist's own angles (a few radians).
ANGLE_TOL = 1e-5
#: Key times * fps vs the artist's frames (float64 arithmetic on float32 frames).
FRAME_TOL = 1e-9
FPS = 24
ROTATION_KEYS = {  # frame -> the rotation channel's value, per rotation mode (keyed at 1 and 15)
    "euler": {1: (0.0, 0.0, 0.0), 15: (0.5, 1.0, 4.4)},  # z turns 252°: more than half a turn in one segment
    "QUATERNION": {1: (1.0, 0.0, 0.0, 0.0), 15: (0.3, 0.5, -0.6, 0.55)},  # not unit: Blender normalises
    "AXIS_ANGLE": {1: (0.2, 0.0, 0.0, 1.0), 15: (2.5, 1.0, 2.0, -0.5)},  # the axis not unit either
}


def key(obj, path: str, frames: dict, *, index: int = -1, interpolation: str | None = None) -> None:
    """Keyframes of ``obj.path`` (all components, or ``index``) at ``frames`` ({frame: value}), set by hand."""
    for frame, value in frames.items():
        if index < 0:
            setattr(obj, path, value)
        else:
            getattr(obj, path)[index] = value
        obj.keyframe_insert(path, index=index, frame=frame)
    if interpolation:
        for fcurve in artist_fcurves(obj):
            if fcurve.data_path == path and index in (-1, fcurve.array_index):
                for point in fcurve.keyframe_points:
                    point.interpolation = interpolation


def artist_fcurves(obj, action=None):
    return compat.action_fcurves(action or obj.animation_data.action, obj)


def keyed_object(scene, mode: str, name: str = "Artist"):
    """Location keys at 1, 10, 20 (and z alone at 13), rotation at 1 and 15, scale at 5 and 20."""
    obj = bpy.data.objects.new(name, None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = mode
    key(obj, "location", {1: (0.0, 0.0, 0.0), 10: (2.0, 1.0, -1.0), 20: (1.0, 3.0, 2.0)})
    key(obj, "location", {13: 0.5}, index=2)
    rotation = ROTATION_KEYS["euler" if mode not in ROTATION_KEYS else mode]
    key(obj, from_action.rotation_path(obj), rotation)
    key(obj, "scale", {5: (1.0, 1.0, 1.0), 20: (2.0, 0.5, 1.5)})
    return obj


def key_frames(obj, action=None) -> np.ndarray:
    """Every frame any of the artist's F-curves has a keyframe at, read straight from the keyframes."""
    return np.unique([p.co[0] for fc in artist_fcurves(obj, action) for p in fc.keyframe_points])


def snapshot(obj, action=None) -> dict:
    """The artist's keyframes: co, handles, interpolation and easing of every F-curve."""
    return {
        (fc.data_path, fc.array_index): [
            (tuple(p.co), tuple(p.handle_left), tuple(p.handle_right), p.interpolation, p.easing)
            for p in fc.keyframe_points
        ]
        for fc in artist_fcurves(obj, action)
    }


def poses(scene, obj, frames) -> np.ndarray:
    """Blender's local transform of ``obj`` at each frame (fractional frames through the subframe)."""
    out = []
    for frame in frames:
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=float(frame - whole))
        out.append(np.array(obj.matrix_basis))
    return np.array(out)


def bake_keys(obj, **options):
    animation = core_animation.from_dict(from_action.keys_from_action(obj), source="test")
    return animation, bake.bake_animation(animation, obj=obj, **options)


# --------------------------------------------------------------------------------------------------------------------
# Through every key, the action untouched


@pytest.mark.parametrize("mode", ["XYZ", "ZXY", "QUATERNION", "AXIS_ANGLE"])
def test_the_bake_passes_through_every_artist_key_and_the_action_survives(scene, tmp_path, mode):
    obj = keyed_object(scene, mode)
    action = obj.animation_data.action
    frames = key_frames(obj)
    np.testing.assert_array_equal(frames, [1, 5, 10, 13, 15, 20])
    before = snapshot(obj)
    expected = poses(scene, obj, frames)

    animation, result = bake_keys(obj)
    np.testing.assert_allclose(animation.times * FPS, frames, rtol=0, atol=FRAME_TOL)
    assert obj.animation_data.action == result.actions["interpolating"]
    assert obj.rotation_mode == mode  # kept: the baked rotation is keyed in the artist's own channel
    channels = {"location", from_action.rotation_path(obj), "scale"}
    assert all({f.data_path for f in artist_fcurves(obj, a)} == channels for a in result.actions.values())
    assert result.frame_range == (1, 20)  # the artist's frames
    np.testing.assert_allclose(poses(scene, obj, frames), expected, rtol=0, atol=POSE_TOL)
    assert snapshot(obj, action) == before
    assert action.use_fake_user

    path, name = str(tmp_path / "artist.blend"), action.name
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    action, obj = bpy.data.actions[name], bpy.data.objects["Artist"]
    assert snapshot(obj, action) == before
    assert {f"{animation.name}.{v}" for v in core_animation.VARIANTS} <= set(bpy.data.actions.keys())
    assert obj.rotation_mode == mode  # the bake kept it: the artist's action turns the object as before
    compat.assign_action(obj, action)
    np.testing.assert_allclose(poses(bpy.context.scene, obj, frames), expected, rtol=0, atol=POSE_TOL)


@pytest.mark.parametrize("mode", ["XYZ", "ZXY"])
def test_an_euler_bake_holds_the_artists_own_angles(scene, mode):
    """Baked with the playhead at frame 15 (z turned 4.4 rad, past half a turn): the bake's Euler keys start next
    to the artist's angles at the first frame, not at the playhead's, and hold the artist's own numbers at every
    key frame (z reaches 4.4, not 4.4 - 2π); reassigning the artist's action then plays it as before."""
    obj = keyed_object(scene, mode)
    action = obj.animation_data.action
    frames = key_frames(obj)
    expected = poses(scene, obj, frames)
    angles = [[fc.evaluate(f) for fc in artist_fcurves(obj) if fc.data_path == "rotation_euler"] for f in frames]
    scene.frame_set(15)
    _, result = bake_keys(obj)
    assert obj.rotation_mode == mode
    baked = sorted((f for f in artist_fcurves(obj) if f.data_path == "rotation_euler"), key=lambda f: f.array_index)
    np.testing.assert_allclose([[fc.evaluate(f) for fc in baked] for f in frames], angles, rtol=0, atol=ANGLE_TOL)
    compat.assign_action(obj, action)
    np.testing.assert_allclose(poses(scene, obj, frames), expected, rtol=0, atol=POSE_TOL)


def test_fractional_frames_survive_as_exact_keys(scene):
    obj = bpy.data.objects.new("Artist", None)
    scene.collection.objects.link(obj)
    obj.rotation_euler = (0.1, 0.2, 0.3)  # not animated: every key holds it
    key(obj, "location", {1: (0.0, 0.0, 0.0), 7.5: (1.0, 2.0, 0.5), 20.25: (3.0, -1.0, 1.0)})
    key(obj, "scale", {3.5: (1.0, 1.0, 1.0), 12: (1.5, 2.0, 0.5)})
    frames = key_frames(obj)
    np.testing.assert_array_equal(frames, [1, 3.5, 7.5, 12, 20.25])
    expected = poses(scene, obj, frames)
    animation, result = bake_keys(obj, key_mode="exact")
    np.testing.assert_allclose(animation.times * FPS, frames, rtol=0, atol=FRAME_TOL)
    assert not result.sampled_fallback
    np.testing.assert_allclose(poses(scene, obj, frames), expected, rtol=0, atol=POSE_TOL)


def test_the_scene_rate_makes_the_times(scene):
    scene.render.fps, scene.render.fps_base = 30, 1.001  # 29.97 fps
    obj = keyed_object(scene, "XYZ")
    rate = scene.render.fps / scene.render.fps_base  # the base is float32: 1.00100004673
    data = from_action.keys_from_action(obj)
    assert data["fps"] == rate == pytest.approx(30 / 1.001, rel=1e-7)
    times = np.array([k["time"] for k in data["keys"]])
    np.testing.assert_allclose(times * rate, [1, 5, 10, 13, 15, 20], rtol=0, atol=FRAME_TOL)


def test_reading_changes_nothing_and_takes_an_unassigned_action(scene):
    obj = keyed_object(scene, "ZXY")
    action = obj.animation_data.action
    before, location = snapshot(obj), tuple(obj.location)
    data = from_action.keys_from_action(obj)
    assert snapshot(obj) == before and tuple(obj.location) == location and obj.animation_data.action == action
    compat.assign_action(obj, None)  # the action given explicitly: found through the object's slot of it
    assert from_action.keys_from_action(obj, action=action) == data


def test_every_key_gives_the_pose_in_the_objects_own_terms(scene):
    obj = keyed_object(scene, "ZXY")
    data = from_action.keys_from_action(obj)
    assert data["name"] == "artist" and data["rotation"] == {"interpolation": "euler", "euler_order": "ZXY"}
    assert all(k["rotation"]["order"] == "ZXY" for k in data["keys"])
    # frame 15 is a rotation key: its angles as keyed (252° stays 252°, not -108°)
    assert data["keys"][4]["rotation"]["euler"] == pytest.approx(np.degrees(ROTATION_KEYS["euler"][15]), abs=1e-4)
    # frame 13 is a key of location[2] only: the other channels as Blender evaluates them there
    frame13 = data["keys"][3]
    fcurves = {(fc.data_path, fc.array_index): fc for fc in artist_fcurves(obj)}
    assert frame13["location"] == pytest.approx([fcurves["location", i].evaluate(13) for i in range(3)])
    assert frame13["scale"] == pytest.approx([fcurves["scale", i].evaluate(13) for i in range(3)])

    obj = keyed_object(scene, "AXIS_ANGLE", name="Spinner")
    keys = from_action.keys_from_action(obj)["keys"]
    angle, *axis = ROTATION_KEYS["AXIS_ANGLE"][15]
    axis = np.array(axis) / np.linalg.norm(axis)
    assert keys[4]["rotation"]["quaternion"] == pytest.approx([math.cos(angle / 2), *(math.sin(angle / 2) * axis)])


def test_a_zero_axis_is_the_identity_as_in_blender(scene):
    obj = bpy.data.objects.new("Artist", None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = "AXIS_ANGLE"
    key(obj, "rotation_axis_angle", {1: (1.0, 0.0, 0.0, 0.0), 10: (1.0, 0.0, 0.0, 1.0)})
    expected = poses(scene, obj, [1, 10])
    keys = from_action.keys_from_action(obj)["keys"]
    assert keys[0]["rotation"]["quaternion"] == [1.0, 0.0, 0.0, 0.0]
    bake_keys(obj)
    np.testing.assert_allclose(poses(scene, obj, [1, 10]), expected, rtol=0, atol=POSE_TOL)


# --------------------------------------------------------------------------------------------------------------------
# How the segments move


def one_channel_object(scene, frames: dict, kinds: dict[int, tuple]):
    """location[0] keyed at ``frames``; ``kinds``: frame -> (interpolation, easing, {parameter: value})."""
    obj = bpy.data.objects.new("Artist", None)
    scene.collection.objects.link(obj)
    key(obj, "location", frames, index=0)
    (fcurve,) = artist_fcurves(obj)
    for point in fcurve.keyframe_points:
        interpolation, easing, params = kinds.get(round(point.co[0]), ("BEZIER", "AUTO", {}))
        point.interpolation, point.easing = interpolation, easing
        for name, value in params.items():
            setattr(point, name, value)
    return obj


def artist_channel(data: dict, prop: str, index: int) -> dict:
    return data["curves"][prop][index]


def test_constant_linear_and_easing_keys_move_as_the_artists(scene):
    """Every key's interpolation, easing and parameters are the artist's own, and the bake moves as the action at
    every quarter frame (between the keys too)."""
    frames = {1: 0.0, 5: 1.0, 9: 3.0, 15: 2.0, 21: 4.0, 27: 1.0, 35: 3.0, 40: 2.5}
    kinds = {
        1: ("CONSTANT", "AUTO", {}),
        5: ("LINEAR", "AUTO", {}),
        9: ("SINE", "AUTO", {}),
        15: ("BACK", "EASE_OUT", {"back": 2.5}),
        21: ("BOUNCE", "AUTO", {}),
        27: ("ELASTIC", "EASE_IN_OUT", {"amplitude": 3.0, "period": 2.0}),
        35: ("EXPO", "EASE_IN_OUT", {}),
    }
    obj = one_channel_object(scene, frames, kinds)
    data = from_action.keys_from_action(obj)
    keys = artist_channel(data, "location", 0)["keys"]
    assert [k["interpolation"] for k in keys] == [
        "constant",
        "linear",
        "sine",
        "back",
        "bounce",
        "elastic",
        "expo",
        "bezier",
    ]
    assert [k["easing"] for k in keys[:7]] == ["auto", "auto", "auto", "ease_out", "auto", "ease_in_out", "ease_in_out"]
    assert keys[3]["back"] == 2.5 and keys[5]["amplitude"] == 3.0 and keys[5]["period"] == pytest.approx(2.0 / FPS)
    assert all("interpolation" not in k and "easing" not in k for k in data["keys"])  # the curves carry them
    quarter_frames = np.arange(1, 40.01, 0.25)
    expected = poses(scene, obj, quarter_frames)
    animation, _ = bake_keys(obj)  # sampled: one key a frame, the artist's pose at each
    np.testing.assert_allclose(poses(scene, obj, quarter_frames[::4]), expected[::4], rtol=0, atol=POSE_TOL)
    bake.bake_animation(animation, obj=obj, key_mode="exact")  # the artist's own keys: every quarter frame too
    np.testing.assert_allclose(poses(scene, obj, quarter_frames), expected, rtol=0, atol=POSE_TOL)


def test_an_easing_split_by_another_channels_key_stays_the_artists(scene):
    obj = one_channel_object(scene, {1: 0.0, 21: 2.0}, {1: ("SINE", "EASE_OUT", {})})
    key(obj, "location", {1: 0.0, 11: 1.0, 21: 0.0}, index=1, interpolation="LINEAR")
    data = from_action.keys_from_action(obj)
    assert len(artist_channel(data, "location", 0)["keys"]) == 2 and len(data["keys"]) == 3
    frames = np.arange(1, 21.01, 0.25)
    expected = poses(scene, obj, frames)
    bake_keys(obj, key_mode="exact")
    np.testing.assert_allclose(poses(scene, obj, frames), expected, rtol=0, atol=POSE_TOL)


def test_euler_turns_of_half_a_turn_or_more_keep_the_angles(scene):
    """A linear spin of a whole turn: the artist's angles, lerped as Blender does, not slerp (which would not move)."""
    obj = bpy.data.objects.new("Spinner", None)
    scene.collection.objects.link(obj)
    key(obj, "rotation_euler", {1: 0.0, 25: 2 * math.pi, 31: 2 * math.pi + 1.0}, index=2, interpolation="LINEAR")
    every_frame = np.arange(1, 31.01, 0.25)
    expected = poses(scene, obj, every_frame)
    bake_keys(obj, key_mode="exact")
    np.testing.assert_allclose(poses(scene, obj, every_frame), expected, rtol=0, atol=POSE_TOL)


def test_two_angles_turning_in_one_linear_segment_keep_the_angles(scene):
    obj = bpy.data.objects.new("Tumbler", None)
    scene.collection.objects.link(obj)
    key(obj, "rotation_euler", {1: (0.0, 0.0, 0.0), 13: (1.0, 0.0, 2.0)}, interpolation="LINEAR")
    every_frame = np.arange(1, 13.01, 0.25)
    expected = poses(scene, obj, every_frame)
    bake_keys(obj, key_mode="exact")
    np.testing.assert_allclose(poses(scene, obj, every_frame), expected, rtol=0, atol=POSE_TOL)


def test_quaternion_objects_turn_by_squad_with_bezier_keys_else_slerp(scene):
    """The keys' own rotation (the approximating motion's) turns by squad where the artist's keys are Bezier."""
    obj = keyed_object(scene, "QUATERNION")
    assert from_action.keys_from_action(obj)["rotation"]["interpolation"] == "squad"
    for fcurve in artist_fcurves(obj):
        for point in fcurve.keyframe_points:
            point.interpolation = "LINEAR"
    data = from_action.keys_from_action(obj)
    assert data["rotation"]["interpolation"] == "slerp"
    assert all(k["interpolation"] == "linear" for k in artist_channel(data, "rotation", 0)["keys"])


# --------------------------------------------------------------------------------------------------------------------
# Refusals


def plain_object(scene, mode="XYZ"):
    obj = bpy.data.objects.new("Artist", None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = mode
    return obj


def refusal(obj) -> str:
    with pytest.raises(from_action.ActionKeysError) as info:
        from_action.keys_from_action(obj)
    return str(info.value)


def test_refusals_name_the_object_the_action_and_the_reason(scene):
    obj = plain_object(scene)
    assert refusal(obj) == "Artist has no action"

    key(obj, "rotation_quaternion", {1: (1, 0, 0, 0), 5: (0, 1, 0, 0)})  # not the channel an XYZ object turns by
    message = refusal(obj)
    assert "has no location, rotation_euler (rotation mode XYZ) or scale keys" in message
    assert "it has rotation_quaternion keys" in message

    obj = plain_object(scene)
    key(obj, "location", {3: (0, 0, 0)})
    assert "every key is at frame 3" in refusal(obj)

    obj = plain_object(scene)
    key(obj, "location", {-2: (0, 0, 0), 5: (1, 0, 0)})
    assert "location[0] has a key at frame -2; a preset starts at frame 0" in refusal(obj)

    obj = plain_object(scene)
    key(obj, "location", {1: 0.0, 10: 1.0, 20: 0.5}, index=0)
    fcurve = artist_fcurves(obj)[0]
    fcurve.modifiers.new("NOISE")
    assert "Action: location[0]: has a Noise modifier, which the preset cannot follow" in refusal(obj)
    fcurve.modifiers.remove(fcurve.modifiers[0])
    cycles = fcurve.modifiers.new("CYCLES")
    cycles.use_restricted_range = True
    assert "location[0]: has a Cycles modifier with a restricted frame range or influence" in refusal(obj)
    cycles.mute = True  # a muted modifier does nothing
    from_action.keys_from_action(obj)
    fcurve.modifiers.remove(cycles)
    fcurve.keyframe_points[1].co = (10.0, math.nan)
    assert "Action: location[0]: key 1 (frame 10): co is not finite" in refusal(obj)
    fcurve.keyframe_points[1].co = (10.0, 1.0)
    driver = obj.driver_add("scale", 2)
    driver.driver.expression = "1.0"
    assert ": scale[2] is driven (a driver), which keys cannot hold; remove it first" in refusal(obj)

    obj = plain_object(scene)  # a Cycles count past the format's, as a preset's cycles are checked
    key(obj, "location", {1: 0.0, 10: 1.0}, index=0)
    artist_fcurves(obj)[0].modifiers.new("CYCLES").cycles_before = 20000
    assert "curves.location[0].cycles.before_count: 20000 is out of range" in refusal(obj)

    obj = plain_object(scene)  # more keys in one channel than a preset holds (the poses merge them: still refused)
    points = compat.ensure_fcurve(compat.new_action("Many"), obj, "location", 0).keyframe_points
    compat.assign_action(obj, points.id_data)
    points.add(limits.MAX_KEYS + 1)
    points.foreach_set(
        "co", np.column_stack([np.arange(limits.MAX_KEYS + 1) * 0.1, np.zeros(limits.MAX_KEYS + 1)]).ravel()
    )
    with pytest.raises(from_action.ActionKeysError, match=rf"curves.location\[0\].keys: {limits.MAX_KEYS + 1} keys"):
        from_action.animation_from_action(obj)

    obj = plain_object(scene)  # a value past the format's range: the key and the field named, as in a preset
    key(obj, "location", {1: 0.0, 10: 2e7, 20: 1.0}, index=0)
    assert refusal(obj).endswith(
        "Action: curves.location[0].keys[1].value: 2e+07 is out of range: at most 1e+06 in magnitude"
    )
    with pytest.raises(from_action.ActionKeysError, match=r"keys\[1\]\.value: 2e\+07 is out of range"):
        from_action.animation_from_action(obj)


def test_keys_close_together_on_different_channels_are_all_kept_in_the_curves(scene):
    """location[0] at frame 10 and scale[1] at 10.05: one key of the preset there (the approximating motion's), and
    both channels' own keys in the curves, so the bake moves as the action between them too."""
    obj = plain_object(scene)
    key(obj, "location", {1: 0.0, 10: 1.0, 19: -1.0}, index=0)
    key(obj, "scale", {10.05: 1.0, 20: 2.0}, index=1)
    data = from_action.keys_from_action(obj)
    np.testing.assert_allclose([k["time"] * FPS for k in data["keys"]], [1, 10, 19, 20], atol=1e-5)
    assert artist_channel(data, "scale", 1)["keys"][0]["time"] * FPS == pytest.approx(10.05, abs=1e-5)
    frames = np.arange(1, 20.01, 0.25)
    expected = poses(scene, obj, frames)
    bake_keys(obj, key_mode="exact")
    np.testing.assert_allclose(poses(scene, obj, frames), expected, rtol=0, atol=POSE_TOL)


def test_a_muted_channel_is_not_read_and_keys_a_frame_apart_merge(scene):
    obj = plain_object(scene)
    key(obj, "location", {1: 0.0, 10: 1.0}, index=0)
    key(obj, "location", {4: 5.0, 7: 6.0}, index=1)
    key(obj, "scale", {1.0004: 1.0, 10: 2.0}, index=0)  # float noise next to frame 1: the same key
    next(fc for fc in artist_fcurves(obj) if fc.data_path == "location" and fc.array_index == 1).mute = True
    obj.location[1] = 0.25
    keys = from_action.keys_from_action(obj)["keys"]
    np.testing.assert_allclose([k["time"] * FPS for k in keys], [1, 10], atol=FRAME_TOL)
    assert [k["location"][1] for k in keys] == [0.25, 0.25]


def test_names_from_objects():
    assert from_action.preset_name("Ball.001") == "ball_001"
    assert from_action.preset_name("  Über Ball!  ") == "ber_ball"
    assert from_action.preset_name("***") == "action"
    assert from_action.preset_name("CON") == "con_keys"
    assert len(from_action.preset_name("x" * 200)) == core_animation.NAME_MAX
    for text in ("Ball.001", "  Über Ball!  ", "***", "CON", "x" * 200, "nul"):
        name = from_action.preset_name(text)
        assert core_animation.NAME_PATTERN.fullmatch(name) and name not in core_animation.limits.WINDOWS_RESERVED


# --------------------------------------------------------------------------------------------------------------------
# The operator


def poll_message(context_object) -> str:
    bpy.context.view_layer.objects.active = context_object
    with pytest.raises(RuntimeError) as info:
        bpy.ops.canim.keys_from_action()
    return str(info.value)


def test_the_operator_fills_the_key_list_and_a_bake_keeps_the_action(canim, tmp_path):
    scene = canim.id_data
    assert "no active object" in poll_message(None)
    obj = plain_object(scene)
    assert "the active object Artist has no action" in poll_message(obj)
    obj = keyed_object(scene, "ZXY", name="Hopper")
    bpy.context.view_layer.objects.active = obj
    action = obj.animation_data.action
    before, expected = snapshot(obj), poses(scene, obj, [1, 5, 10, 13, 15, 20])

    assert bpy.ops.canim.keys_from_action() == {"FINISHED"}
    assert canim.name == "hopper" and canim.avatar == obj  # no avatar before: the artist's object
    np.testing.assert_allclose([k.time * FPS for k in canim.keys], [1, 5, 10, 13, 15, 20], atol=1e-4)
    assert {k.rotation_input for k in canim.keys} == {"EULER"} and canim.rotation_mode == "euler"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert obj.animation_data.action.name == "hopper.interpolating"
    # the panel holds float32 times: the bake's keys sit on the artist's frames to float32 rounding
    np.testing.assert_allclose(poses(scene, obj, [1, 5, 10, 13, 15, 20]), expected, rtol=0, atol=POSE_TOL)
    assert snapshot(obj, action) == before and action.use_fake_user
    assert obj.rotation_mode == "ZXY"  # the artist's mode: their own action still turns the object
    compat.assign_action(obj, action)
    np.testing.assert_allclose(poses(scene, obj, [1, 5, 10, 13, 15, 20]), expected, rtol=0, atol=POSE_TOL)
    compat.assign_action(obj, bpy.data.actions["hopper.interpolating"])

    other = keyed_object(scene, "XYZ", name="Other")
    bpy.context.view_layer.objects.active = other
    assert bpy.ops.canim.keys_from_action() == {"FINISHED"}
    assert canim.avatar == obj and canim.name == "other"  # a chosen avatar stays


def test_the_operator_says_why_it_cannot(canim):
    scene = canim.id_data
    obj = plain_object(scene)
    key(obj, "rotation_quaternion", {1: (1, 0, 0, 0), 5: (0, 1, 0, 0)})
    bpy.context.view_layer.objects.active = obj
    with pytest.raises(RuntimeError, match="cannot read keys: the action .* has no location, rotation_euler"):
        bpy.ops.canim.keys_from_action()
    obj = plain_object(scene)
    key(obj, "scale", {1: (1, 1, 1), 5: (0, 1, 1)})  # a zero scale: the preset loader refuses it
    bpy.context.view_layer.objects.active = obj
    with pytest.raises(RuntimeError, match=r"cannot use the keys of .*: key 2\.scale\[0\]: a zero scale factor"):
        bpy.ops.canim.keys_from_action()
    assert len(canim.keys) == 0
