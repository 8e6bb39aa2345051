"""The panel keeps the artist's curves (issue 22): Keys from Action in the panel, then Bake (exact and sampled) from
the panel, gives the artist's motion; the curves survive a save and a reopen, undo brings the previous panel back,
an edited key stops the bake with the reason, Drop Curves goes back to the keys' own curves, and a preset file with
curves loaded into the panel keeps them.

The artist's object has weighted (FREE, uneven length) and aligned handles, VECTOR handles, and BEZIER, LINEAR,
CONSTANT and an easing between keys, on location, Euler rotation and scale."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from canned_animations.blender import compat  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.ui import preset_conversion  # noqa: E402

pytestmark = pytest.mark.blender

FPS = 24
LOCATION_TOL = 1e-4  # metres
ANGLE_TOL = math.radians(0.01)
SCALE_TOL = 1e-4
PATHS = ("location", "rotation_euler", "scale")


def _fcurve(action, obj, path, index):
    return next(fc for fc in compat.action_fcurves(action, obj) if fc.data_path == path and fc.array_index == index)


def weighted_object(scene, name="Weighted"):
    """An empty keyed by hand: location x with FREE handles of uneven length (a weighted curve), y with VECTOR
    handles, z BEZIER then LINEAR then CONSTANT; rotation z with ALIGNED long handles, rotation x with a BACK easing;
    scale keyed on two frames with a FREE handle."""
    obj = bpy.data.objects.new(name, None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = "XYZ"
    for (
        frame,
        loc,
        rot,
    ) in zip(
        (1, 9, 20, 31),
        ((0.0, 0.0, 0.0), (2.0, 1.0, 0.5), (1.0, -1.5, 2.0), (3.0, 0.5, 1.0)),
        ((0.0, 0.0, 0.0), (0.4, 0.1, 1.2), (0.2, -0.3, 2.9), (0.9, 0.0, 0.4)),
        strict=True,
    ):
        obj.location, obj.rotation_euler = loc, rot
        obj.keyframe_insert("location", frame=frame)
        obj.keyframe_insert("rotation_euler", frame=frame)
    for frame, scale in ((5, (1.0, 1.0, 1.0)), (26, (1.6, 0.7, 1.2))):
        obj.scale = scale
        obj.keyframe_insert("scale", frame=frame)
    action = obj.animation_data.action

    x = _fcurve(action, obj, "location", 0)
    handles = {
        0: (None, (7.0, 2.5)),
        1: ((6.5, 3.0), (10.0, 0.2)),
        2: ((13.0, -0.5), (27.0, 2.5)),
        3: ((22.0, 1.0), None),
    }
    for i, (left, right) in handles.items():
        point = x.keyframe_points[i]
        point.handle_left_type = point.handle_right_type = "FREE"
        if left:
            point.handle_left = left
        if right:
            point.handle_right = right
    y = _fcurve(action, obj, "location", 1)
    for point in y.keyframe_points:
        point.handle_left_type = point.handle_right_type = "VECTOR"
    z = _fcurve(action, obj, "location", 2)
    z.keyframe_points[1].interpolation = "LINEAR"
    z.keyframe_points[2].interpolation = "CONSTANT"
    rz = _fcurve(action, obj, "rotation_euler", 2)
    point = rz.keyframe_points[1]
    point.handle_left_type = point.handle_right_type = "ALIGNED"
    point.handle_left, point.handle_right = (3.0, 0.6), (17.0, 1.9)
    rx = _fcurve(action, obj, "rotation_euler", 0)
    rx.keyframe_points[0].interpolation = "BACK"
    rx.keyframe_points[0].easing = "EASE_OUT"
    sx = _fcurve(action, obj, "scale", 0)
    point = sx.keyframe_points[0]
    point.handle_right_type = "FREE"
    point.handle_right = (17.0, 1.9)
    for fcurve in compat.action_fcurves(action, obj):
        fcurve.update()
    return obj


def artist_values(action, obj, frames) -> dict:
    """``{data path: (m, 3)}``: the artist's F-curves evaluated by Blender at ``frames``."""
    return {
        path: np.array([[_fcurve(action, obj, path, j).evaluate(f) for j in range(3)] for f in frames])
        for path in PATHS
    }


def assert_artists_motion(got: dict, want: dict, where: str) -> None:
    location = np.abs(got["location"] - want["location"]).max()
    assert location <= LOCATION_TOL, f"{where}: location off by {location:.3g} m"
    angles = [
        bpy_euler(a).rotation_difference(bpy_euler(b)).angle
        for a, b in zip(got["rotation_euler"], want["rotation_euler"], strict=True)
    ]
    assert max(angles) <= ANGLE_TOL, f"{where}: rotation off by {math.degrees(max(angles)):.3g}°"
    scale = np.abs(got["scale"] - want["scale"]).max()
    assert scale <= SCALE_TOL, f"{where}: scale off by {scale:.3g}"


def bpy_euler(angles):
    import mathutils

    return mathutils.Euler(tuple(angles), "XYZ").to_quaternion()


def keys_from_action(obj):
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.canim.keys_from_action() == {"FINISHED"}


def bake(canim, key_mode: str):
    canim.key_mode = key_mode
    assert bpy.ops.canim.bake() == {"FINISHED"}
    obj = canim.avatar
    return obj, obj.animation_data.action


@pytest.fixture
def artist(canim):
    scene = canim.id_data
    scene.render.fps = FPS
    obj = weighted_object(scene)
    action = obj.animation_data.action
    quarter = np.arange(1.0, 31.0 + 1e-9, 0.25)
    return obj, action, quarter, artist_values(action, obj, quarter)


@pytest.mark.parametrize("key_mode", ["exact", "sampled"])
def test_keys_from_action_then_bake_from_the_panel_is_the_artists_motion(canim, artist, key_mode):
    obj, action, quarter, want = artist
    keys_from_action(obj)
    held = json.loads(canim.artist_curves)
    assert {"location", "rotation", "scale"} <= set(held) and held["rotation_mode"] == "XYZ"
    assert canim.artist_source == f"{obj.name} (action {action.name})"
    assert preset_conversion.curves_summary(canim) == "9 channels: location, rotation (XYZ), scale"
    data = preset_conversion.settings_to_dict(canim)
    assert data["version"] == 3 and data["curves"] == held  # Bake, Live, export and the preset use them

    baked_obj, baked = bake(canim, key_mode)
    assert baked_obj == obj and baked.name.endswith(".interpolating") and action.use_fake_user
    if key_mode == "exact":  # the artist's own keys written back: every quarter frame
        assert_artists_motion(artist_values(baked, obj, quarter), want, "exact bake")
        x = _fcurve(baked, obj, "location", 0)
        assert [p.handle_right_type for p in x.keyframe_points][:3] == ["FREE"] * 3
    else:  # one key per frame: every frame
        frames = np.arange(1.0, 32.0)
        assert_artists_motion(artist_values(baked, obj, frames), artist_values(action, obj, frames), "sampled bake")
    # without the curves the keys' own curves (Catmull-Rom through the poses) miss the artist's weighted handles
    assert bpy.ops.canim.curves_drop() == {"FINISHED"}
    assert canim.artist_curves == "" and "curves" not in preset_conversion.settings_to_dict(canim)
    _, plain = bake(canim, key_mode)
    frames = np.arange(1.0, 32.0)
    off = np.abs(artist_values(plain, obj, frames)["location"] - artist_values(action, obj, frames)["location"]).max()
    assert off > 0.05


def test_the_curves_survive_save_and_reopen(canim, artist, tmp_path):
    obj, action, quarter, want = artist
    keys_from_action(obj)
    held, source, poses = canim.artist_curves, canim.artist_source, canim.artist_keys
    path = tmp_path / "weighted.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    canim = bpy.context.scene.canim
    assert (canim.artist_curves, canim.artist_source, canim.artist_keys) == (held, source, poses)
    assert preset_conversion.curves_mismatch(canim) is None
    obj = bpy.data.objects["Weighted"]
    _, baked = bake(canim, "exact")
    assert_artists_motion(artist_values(baked, obj, quarter), want, "exact bake after reopening")


def test_undo_restores_the_panel_before_keys_from_action(canim, artist):
    obj, *_ = artist
    canim.name = "before"
    for time in (0.0, 1.0):
        canim.keys.add().time = time
    bpy.ops.ed.undo_push(message="before keys from action")
    keys_from_action(obj)
    assert canim.artist_curves and len(canim.keys) == 6
    bpy.ops.ed.undo_push(message="after keys from action")
    bpy.ops.ed.undo()
    canim = bpy.context.scene.canim
    assert canim.artist_curves == "" and canim.artist_source == "" and canim.name == "before"
    assert [k.time for k in canim.keys] == [0.0, 1.0]
    bpy.ops.ed.redo()
    canim = bpy.context.scene.canim
    assert canim.artist_curves and len(canim.keys) == 6 and preset_conversion.curves_mismatch(canim) is None


def test_an_edited_key_stops_the_bake_until_undone_or_dropped(canim, artist):
    obj, *_ = artist
    keys_from_action(obj)
    assert preset_conversion.curves_mismatch(canim) is None
    bpy.ops.ed.undo_push(message="curves taken")
    canim.keys[2].location[0] += 0.5
    reason = preset_conversion.curves_mismatch(canim)
    assert reason == (
        "key 3's location was edited after the artist's curves were taken: undo the edit, or Drop Curves to "
        "interpolate the keys with the panel's curves"
    )
    with pytest.raises(RuntimeError, match=r"cannot bake: curves: key 3's location was edited"):
        bpy.ops.canim.bake()
    canim.keys[2].location[0] -= 0.5  # back as it was: the curves go with the keys again
    assert preset_conversion.curves_mismatch(canim) is None
    canim.keys[1].time += 0.01
    assert preset_conversion.curves_mismatch(canim).startswith("key 2's time was edited")
    bpy.ops.ed.undo_push(message="time edited")
    bpy.ops.ed.undo()
    canim = bpy.context.scene.canim
    assert preset_conversion.curves_mismatch(canim) is None
    canim.key_index = 0
    assert bpy.ops.canim.key_remove() == {"FINISHED"}
    assert "taken with 6 keys, the list has 5" in preset_conversion.curves_mismatch(canim)
    # a per-key shaping field next to the curves: the loader's refusal, said under the key
    bpy.ops.ed.undo_push(message="removed")
    bpy.ops.ed.undo()
    canim = bpy.context.scene.canim
    canim.keys[1].tangent = "clamped"
    problems = preset_conversion.key_problems(canim, 1)
    assert problems and "the curves give the interpolating motion its own interpolation" in problems[0]
    assert bpy.ops.canim.curves_drop() == {"FINISHED"}
    assert preset_conversion.key_problems(canim, 1) == []
    assert bpy.ops.canim.bake() == {"FINISHED"}


def test_a_preset_file_with_curves_keeps_them_in_the_panel(canim, artist, tmp_path):
    obj, action, quarter, want = artist
    from canned_animations.blender import from_action

    data = from_action.keys_from_action(obj, name="from_file")
    path = tmp_path / "from_file.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert bpy.ops.canim.preset_load(filepath=str(path)) == {"FINISHED"}
    assert canim.artist_source == "from_file.json"
    assert json.loads(canim.artist_curves) == core_animation.to_dict(core_animation.load(path))["curves"]
    canim.avatar = obj
    assert bpy.ops.canim.preset_save() == {"FINISHED"}  # the panel's preset is written as format 3, curves and all
    _, baked = bake(canim, "exact")
    assert_artists_motion(artist_values(baked, obj, quarter), want, "exact bake of the loaded preset")


def test_the_key_frames_panel_says_the_curves_interpolate_and_why_an_edit_stops_the_bake(canim, artist):
    from fixtures.panel import draw

    from canned_animations.ui import panel

    obj, action, *_ = artist
    keys_from_action(obj)
    layout = draw(panel.VIEW3D_PT_canim_keys)
    assert layout.text("FCURVE") == "Interpolating motion: the artist's curves"
    said = " ".join(text for text, _icon in layout.labels)
    assert f"From {obj.name} (action {action.name}), 9 channels: location, rotation (XYZ), scale" in said
    assert "stops the bake until undone or dropped" in layout.text("INFO")
    assert layout.text("ERROR") == ""
    canim.keys[0].location[1] = 5.0
    assert layout_error(panel) == (
        "Cannot bake: key 1's location was edited after the artist's curves were taken: undo the edit, or Drop "
        "Curves to interpolate the keys with the panel's curves"
    )
    assert bpy.ops.canim.curves_drop() == {"FINISHED"}
    assert "artist's curves" not in " ".join(text for text, _icon in draw(panel.VIEW3D_PT_canim_keys).labels)


def layout_error(panel) -> str:
    from fixtures.panel import draw

    return draw(panel.VIEW3D_PT_canim_keys).text("ERROR")
