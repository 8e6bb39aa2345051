"""The sidebar add-on driven through ``bpy.ops.canim.*`` in the bpy module (no window: EXEC only, no undo here;
undo is checked in the real window by blender_scripts/ui_check.py)."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures.panel import assert_json_close, draw, list_row, write_preset  # noqa: E402

import canned_animations  # noqa: E402
from canned_animations.blender import bake, guides  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion  # noqa: E402
from canned_animations.ui import operators, panel, preset_conversion, presets_ui, properties  # noqa: E402

#: The panels, in the order they stack in the sidebar.
PANELS = (
    "VIEW3D_PT_canim_main",
    "VIEW3D_PT_canim_about",
    "VIEW3D_PT_canim_avatar",
    "VIEW3D_PT_canim_keys",
    "VIEW3D_PT_canim_curves",
    "VIEW3D_PT_canim_guides",
    "VIEW3D_PT_canim_bake",
)
OPERATORS = (
    "avatar_create",
    "avatar_use_active",
    "key_add",
    "key_remove",
    "key_move",
    "keys_from_action",
    "bake",
    "set_playing",
    "preset_load",
    "preset_save",
    "preset_import",
    "preset_export",
)

# Every per-key variant the format has: Euler keys in their own order and in the default one, a quaternion key, a key
# that holds the previous orientation and scale, per-key easing, family options (only the ones given).
RICH = {
    "format": "canned-animation",
    "version": 1,
    "name": "rich_round_trip",
    "description": "every per-key variant",
    "avatar": {"shape": "cube", "size": 0.5},
    "fps": 30,
    "loop": False,
    "position": {
        "interpolating": "kochanek_bartels",
        "approximating": "bezier",
        "options": {"tension": 0.25, "bias": -0.5},
        "constant_speed": False,
    },
    "rotation": {"interpolation": "squad", "euler_order": "ZXY"},
    "timing": {"easing": "ease_in_out"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0], "rotation": {"euler": [10, 20, 359], "order": "YZX"}, "scale": [1, 1, 1]},
        {"time": 0.1, "location": [1.5, -2.25, 0.125], "rotation": {"quaternion": [1, 1, 1, 1]}, "easing": "ease_out"},
        {"time": 0.75, "location": [3, 1, 0]},
        {"time": 1.3, "location": [4, 0, 2], "rotation": {"euler": [0, 90, 0]}, "scale": [2, 2, 0.5]},
    ],
}
#: Where the baked avatar stands at a key's frame vs the key (float32 keys), metres.
LOCATION_TOL = 1e-5

LOOP = {
    "format": "canned-animation",
    "version": 1,
    "name": "loop_round_trip",
    "fps": 29.97,
    "loop": True,
    "position": {"interpolating": "natural", "approximating": "bspline", "constant_speed": True},
    "rotation": {"interpolation": "euler_shortest"},
    "keys": [
        # A loop starts and ends on whole frames: 6 and 60 frames at 29.97 fps.
        {"time": 0.2002002, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
        {"time": 0.7, "location": [1, 0.3, 0], "rotation": {"euler": [0, 0, 170]}},
        {"time": 1.45, "location": [0, 1, 0.5], "rotation": {"quaternion": [0.2, 0.1, -0.3, 0.9]}},
        {"time": 2.002002, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
    ],
}

# Every version-2 field: explicit defaults ("curve", "auto", "linear"), clamped / corner tangents, one velocity, broken
# in-only / out-only velocities, scale velocity, partial and full per-key TCB, easing kinds of v1 and v2 with and
# without parameters, an object-form default easing. Velocities sit between linear easings (the loader's rule).
V2 = {
    "format": "canned-animation",
    "version": 2,
    "name": "v2_round_trip",
    "description": "every version-2 field",
    "avatar": {"shape": "cube", "size": 0.5},
    "fps": 24,
    "loop": False,
    "position": {
        "interpolating": "kochanek_bartels",
        "approximating": "bspline",
        "options": {"continuity": 0.125},
        "constant_speed": False,
    },
    "rotation": {"interpolation": "slerp", "euler_order": "XYZ"},
    "timing": {"easing": {"kind": "back_out", "overshoot": 1.25}},
    "keys": [
        {
            "time": 0.0,
            "location": [0, 0, 0],
            "rotation": {"euler": [0, 0, 0], "order": "XYZ"},
            "scale": [1, 1, 1],
            "interpolation": "curve",
            "easing": "linear",
        },
        {
            "time": 0.5,
            "location": [1, 1, 0.5],
            "tangent": "clamped",
            "easing": {"kind": "back_in_out", "overshoot": 2.5},
        },
        {"time": 1.0, "location": [2, 0.5, 0], "tangent": "auto", "tension": 0.5, "easing": "linear"},
        {"time": 1.5, "location": [3, 0, 1], "velocity": [1.5, -0.5, 0.25], "easing": "linear"},
        {
            "time": 2.0,
            "location": [4, 1, 1],
            "scale": [1.5, 1.5, 0.75],
            "in_velocity": [0, -2, 0],
            "scale_velocity": [0.5, 0.5, -0.25],
            "easing": "linear",
        },
        {"time": 2.5, "location": [5, 0, 0.5], "out_velocity": [-2, 0, 1], "easing": "linear"},
        {
            "time": 3.0,
            "location": [6, -1, 0.5],
            "tension": 0.25,
            "continuity": 0.375,
            "bias": -0.5,
            "easing": {"kind": "elastic_out", "amplitude": 0.75, "period": 0.375},
        },
        {
            "time": 3.5,
            "location": [5, -2, 0.75],
            "rotation": {"euler": [0, 0, 45], "order": "XYZ"},
            "interpolation": "step",
        },
        {
            "time": 4.0,
            "location": [4.5, -2, 0.5],
            "rotation": {"quaternion": [1, 0, 0, 1]},
            "interpolation": "linear",
            "easing": "expo_in",
        },
        {"time": 4.5, "location": [3, -2, 0.5], "tangent": "corner", "easing": "linear"},
        {"time": 5.0, "location": [2, -1, 0], "in_velocity": [-1, 1, 0], "out_velocity": [0, 0, 0], "easing": "linear"},
        {"time": 5.5, "location": [1, 0, 0]},
        {"time": 6.0, "location": [0, 1, 0]},
    ],
}


def error_of(call, **props) -> str:
    """Run ``bpy.ops.canim.<call>`` expecting an ERROR report; bpy raises it as RuntimeError("Error: ...")."""
    with pytest.raises(RuntimeError) as info:
        getattr(bpy.ops.canim, call)(**props)
    message = str(info.value).strip()
    assert message.startswith("Error: "), message
    return message.removeprefix("Error: ")


class _Reporter:
    """Stands in for the operator instance, to see the return value next to the report (bpy.ops raises instead)."""

    def __init__(self):
        self.reports = []

    def report(self, kind, message):
        self.reports.append((set(kind), message))


def execute_directly(operator_class):
    stub = _Reporter()
    result = operator_class.execute(stub, bpy.context)
    return result, stub.reports


def add_key(scene, frame, location, *, euler=None, mode="XYZ"):
    avatar = scene.canim.avatar
    scene.frame_set(frame)
    avatar.location = location
    if euler is not None:
        avatar.rotation_mode = mode
        avatar.rotation_euler = [math.radians(a) for a in euler]
    assert bpy.ops.canim.key_add() == {"FINISHED"}


def three_keys(canim):
    scene = canim.id_data
    scene.render.fps = 24
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    add_key(scene, 0, (0, 0, 0))
    add_key(scene, 12, (1, 0, 2), euler=(0, 0, 45))
    add_key(scene, 24, (2, 0, 0), euler=(0, 0, 90))
    return canim.avatar


# --------------------------------------------------------------------------------------------------------------------
# Registration and naming


def test_register_unregister_twice():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    for _ in range(2):
        canned_animations.register()
        assert hasattr(bpy.types.Scene, "canim")
        assert all(hasattr(bpy.types, name) for name in PANELS)
        assert isinstance(bpy.context.scene.canim, properties.CANIM_PG_settings)
        canned_animations.unregister()
        assert not hasattr(bpy.types.Scene, "canim")
        assert not any(hasattr(bpy.types, name) for name in PANELS)
        assert not hasattr(bpy.types, "CANIM_OT_bake")


def test_classes_follow_the_house_rules(canim):
    from canned_animations import ui

    for cls in ui.classes:
        if issubclass(cls, bpy.types.Panel):
            assert re.fullmatch(r"VIEW3D_PT_canim_\w+", cls.__name__)
            assert (cls.bl_space_type, cls.bl_region_type, cls.bl_category) == ("VIEW_3D", "UI", "Canned")
        elif issubclass(cls, bpy.types.Operator):
            assert re.fullmatch(r"CANIM_OT_\w+", cls.__name__)
            assert cls.bl_idname == "canim." + cls.__name__.removeprefix("CANIM_OT_")
            assert "REGISTER" in cls.bl_options
        elif issubclass(cls, bpy.types.PropertyGroup):
            assert cls.__name__.startswith("CANIM_PG_")
        elif issubclass(cls, bpy.types.UIList):
            assert cls.__name__.startswith("CANIM_UL_")
        elif issubclass(cls, bpy.types.Menu):
            assert cls.__name__.startswith("CANIM_MT_")
    for name in OPERATORS:
        assert getattr(bpy.ops.canim, name).idname() == f"CANIM_OT_{name}"
    # Operators that change the .blend can be undone; saving / exporting a file changes nothing in it.
    for name in OPERATORS:
        options = getattr(bpy.types, f"CANIM_OT_{name}").bl_options
        assert ("UNDO" in options) == (name not in {"preset_save", "preset_export"}), name
    assert bpy.types.VIEW3D_PT_canim_avatar.bl_parent_id == "VIEW3D_PT_canim_main"
    assert hasattr(bpy.types, "CANIM_UL_keys") and hasattr(bpy.types, "CANIM_MT_presets")
    assert canim.show_guides is False
    canim.show_guides = True  # the hook exists and does nothing yet


# --------------------------------------------------------------------------------------------------------------------
# Avatar and keys


def test_create_avatar_at_the_3d_cursor(canim):
    scene = canim.id_data
    scene.cursor.location = (1, 2, 3)
    canim.avatar_shape, canim.avatar_size, canim.name = "cube", 2.0, "hop"
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    obj = canim.avatar
    assert obj.name == "hop_avatar" and obj.type == "MESH"
    assert tuple(obj.location) == pytest.approx((1, 2, 3))
    assert tuple(obj.dimensions) == pytest.approx((2, 2, 2))
    assert bpy.context.view_layer.objects.active == obj


def test_use_active_object(canim):
    assert "no active object" in error_of("avatar_use_active")
    obj = bpy.data.objects.new("Target", None)
    canim.id_data.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.canim.avatar_use_active() == {"FINISHED"}
    assert canim.avatar == obj


def test_add_keys_from_the_avatar(canim):
    scene = canim.id_data
    canim.fps = 30  # the animation's rate: key time = frame / 30
    assert "no avatar" in error_of("key_add")
    bpy.ops.canim.avatar_create()
    add_key(scene, 15, (1, 2, 3), euler=(10, 20, 30), mode="ZYX")
    add_key(scene, 0, (0, 0, 0))  # added before: the list stays sorted
    canim.avatar.scale = (2, 2, 2)
    canim.avatar.rotation_mode = "QUATERNION"
    canim.avatar.rotation_quaternion = (0, 0, 0, 2)  # normalised on the way in
    add_key(scene, 45, (3, 0, 0))
    keys = canim.keys
    assert [k.time for k in keys] == pytest.approx([0.0, 0.5, 1.5])
    assert canim.key_index == 2
    assert tuple(keys[1].location) == pytest.approx((1, 2, 3))
    assert (keys[1].rotation_input, keys[1].euler_order) == ("EULER", "ZYX")
    assert tuple(keys[1].euler) == pytest.approx((10, 20, 30))
    assert keys[2].rotation_input == "QUATERNION" and tuple(keys[2].quaternion) == pytest.approx((0, 0, 0, 1))
    assert keys[2].use_scale and not keys[1].use_scale


def test_duplicate_time_is_refused(canim):
    avatar = three_keys(canim)
    scene = canim.id_data
    scene.frame_set(12)
    avatar.location = (9, 9, 9)
    message = error_of("key_add")
    assert message == "key 2 is at 0.500 s (frame 12 at 24 fps) already: go to another frame first"
    assert len(canim.keys) == 3 and tuple(canim.keys[1].location) == pytest.approx((1, 0, 2))
    result, reports = execute_directly(operators.CANIM_OT_key_add)
    assert result == {"CANCELLED"} and reports == [({"ERROR"}, message)]


def test_editing_a_time_resorts_and_move_swaps_poses(canim):
    three_keys(canim)
    keys = canim.keys
    keys[0].time = 2.0  # the first key becomes the last
    assert [k.time for k in keys] == pytest.approx([0.5, 1.0, 2.0])
    assert tuple(keys[2].location) == pytest.approx((0, 0, 0)) and canim.key_index == 2
    # Moving up trades poses with the previous key; the times stay sorted where they were.
    assert bpy.ops.canim.key_move(direction="UP") == {"FINISHED"}
    assert [k.time for k in keys] == pytest.approx([0.5, 1.0, 2.0])
    assert tuple(keys[1].location) == pytest.approx((0, 0, 0)) and tuple(keys[2].location) == pytest.approx((2, 0, 0))
    assert tuple(keys[2].euler) == pytest.approx((0, 0, 90)) and canim.key_index == 1
    canim.key_index = 0
    assert error_of("key_move", direction="UP") == "key 1 is the first key already"
    assert bpy.ops.canim.key_remove() == {"FINISHED"}
    assert len(keys) == 2
    canim.key_index = 5
    assert error_of("key_remove") == "there is no key 6"


@pytest.mark.parametrize("mode", core_animation.EULER_ORDERS)
def test_euler_degrees_are_stored_as_blenders_quaternion(canim, mode):
    from mathutils import Euler

    key = canim.keys.add()
    key.euler_order = mode
    key.euler = (30, -45, 60)
    want = Euler([math.radians(a) for a in (30, -45, 60)], mode).to_quaternion()
    got = np.array(tuple(key.quaternion))
    assert min(np.abs(got - np.array(want)).max(), np.abs(got + np.array(want)).max()) < 1e-6
    # Changing the mode keeps the orientation (as Blender does) and re-expresses the angles.
    key.euler_order = "XYZ" if mode != "XYZ" else "ZYX"
    assert np.array(tuple(key.quaternion)) == pytest.approx(got, abs=1e-6)
    again = Euler([math.radians(a) for a in key.euler], key.euler_order).to_quaternion()
    assert abs(abs(np.dot(np.array(again), got)) - 1) < 1e-6


# --------------------------------------------------------------------------------------------------------------------
# Bake and which variant plays


def test_bake_rebake_and_set_playing(canim):
    avatar = three_keys(canim)
    canim.name = "hop"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert canim.last_report.startswith(f"baked hop.interpolating and hop.approximating on {avatar.name}: ")
    assert re.search(r": \d+ keys, 25 frames$", canim.last_report)
    for _ in range(2):  # re-baking replaces: still two actions, one muted track
        assert bpy.ops.canim.bake() == {"FINISHED"}
    assert sorted(a.name for a in bpy.data.actions) == ["hop.approximating", "hop.interpolating"]
    tracks = avatar.animation_data.nla_tracks
    assert [(t.name, t.mute) for t in tracks] == [("canim.approximating", True)]
    assert bake.playing_variant(avatar) == "interpolating"
    assert bpy.ops.canim.set_playing() == {"FINISHED"}  # toggle
    assert bake.playing_variant(avatar) == "approximating"
    assert bpy.ops.canim.set_playing() == {"FINISHED"}
    assert bake.playing_variant(avatar) == "interpolating"
    assert bpy.ops.canim.set_playing(variant="approximating") == {"FINISHED"}
    assert bake.playing_variant(avatar) == "approximating"
    assert [(t.name, t.mute) for t in avatar.animation_data.nla_tracks] == [("canim.interpolating", True)]
    # The baked key reproduces the panel's key at its frame.
    bpy.context.scene.frame_set(12)
    assert bpy.ops.canim.set_playing(variant="interpolating") == {"FINISHED"}
    bpy.context.scene.frame_set(12)
    assert tuple(avatar.location) == pytest.approx((1, 0, 2), abs=1e-5)


def test_bake_refuses_bad_input_with_a_report(canim):
    assert error_of("bake") == "cannot bake: no avatar: create one or use the active object (Avatar panel)"
    bpy.ops.canim.avatar_create()
    add_key(canim.id_data, 0, (0, 0, 0))
    message = error_of("bake")
    assert message == "cannot bake: keys: at least 2 keys are needed, got 1"
    result, reports = execute_directly(operators.CANIM_OT_bake)
    assert result == {"CANCELLED"} and reports == [({"ERROR"}, message)]
    add_key(canim.id_data, 10, (1, 0, 0))
    add_key(canim.id_data, 20, (2, 0, 0))
    canim.keys[2].time = canim.keys[1].time  # edited into a duplicate
    assert "key 3.time" in error_of("bake") and "times must strictly increase" in error_of("bake")
    canim.keys[2].time = 1.0
    canim.name = "Bad Name"
    assert "cannot bake: name: 'Bad Name' must match [a-z0-9_]+" in error_of("bake")
    canim.name = "ok"
    canim.loop = "cycle"
    assert "in a loop the last key is the seam" in error_of("bake")
    canim.loop = "none"
    assert "plays no baked animation" in error_of("set_playing")
    assert not bpy.data.actions
    assert bpy.ops.canim.bake() == {"FINISHED"}


def test_avatar_removed_from_the_scene_is_refused(canim):
    avatar = three_keys(canim)
    canim.id_data.collection.objects.unlink(avatar)
    assert error_of("bake") == f"cannot bake: the avatar {avatar.name} is not in the scene {canim.id_data.name}"


# --------------------------------------------------------------------------------------------------------------------
# Presets


@pytest.mark.parametrize("data", [RICH, LOOP, V2], ids=["rich", "loop", "v2"])
def test_preset_load_save_round_trip(canim, user_presets, tmp_path, data):
    source = write_preset(tmp_path, data)
    want = core_animation.to_dict(core_animation.load(source))
    assert bpy.ops.canim.preset_load(filepath=str(source)) == {"FINISHED"}
    assert canim.last_preset == data["name"] and len(canim.keys) == len(data["keys"])
    assert bpy.ops.canim.preset_save() == {"FINISHED"}
    saved = json.loads((user_presets / f"{data['name']}.json").read_text(encoding="utf-8"))
    assert_json_close(saved, want)
    if data is not LOOP:  # short decimals survive float32 exactly
        assert saved == want
    if data is V2:  # a version-2 file, and every field of it came back
        assert saved["version"] == 2
        fields = {name for key in saved["keys"] for name in key} | {"timing.easing"}
        assert set(core_animation.CONTROL_FIELDS) <= fields
    # The panel bakes what the headless path bakes.
    panel = motion.sample(preset_conversion.animation_from_settings(canim))
    direct = motion.sample(core_animation.load(source))
    for variant in core_animation.VARIANTS:
        np.testing.assert_allclose(panel[variant].location, direct[variant].location, atol=1e-5)
        np.testing.assert_allclose(panel[variant].rotation, direct[variant].rotation, atol=1e-5)
        np.testing.assert_allclose(panel[variant].scale, direct[variant].scale, atol=1e-5)


def test_shipped_presets_round_trip(canim, user_presets):
    shipped = presets_ui.preset_files(presets_ui.shipped_presets_dir())
    if not shipped:
        pytest.skip("no shipped presets yet")
    for path in shipped:
        loaded = core_animation.load(path)
        if loaded.timeline is not None:  # the panel holds keys: a timeline loads as its composed keys
            loaded = dataclasses.replace(loaded, timeline=None)
        want = core_animation.to_dict(loaded)
        assert bpy.ops.canim.preset_load(filepath=str(path)) == {"FINISHED"}
        assert bpy.ops.canim.preset_save(overwrite=True) == {"FINISHED"}
        saved = json.loads((user_presets / f"{want['name']}.json").read_text(encoding="utf-8"))
        assert_json_close(saved, want, path.name)


def test_preset_save_asks_before_overwriting(canim, user_presets, tmp_path):
    bpy.ops.canim.preset_load(filepath=str(write_preset(tmp_path, RICH)))
    assert bpy.ops.canim.preset_save() == {"FINISHED"}
    target = user_presets / "rich_round_trip.json"
    first = target.read_text(encoding="utf-8")
    canim.description = "changed"
    assert "exists" in error_of("preset_save") and "overwrite" in error_of("preset_save")
    assert target.read_text(encoding="utf-8") == first
    assert bpy.ops.canim.preset_save(overwrite=True) == {"FINISHED"}
    assert json.loads(target.read_text(encoding="utf-8"))["description"] == "changed"
    assert bpy.ops.canim.preset_save(name="other_name") == {"FINISHED"}
    assert json.loads((user_presets / "other_name.json").read_text(encoding="utf-8"))["name"] == "other_name"
    assert "must match [a-z0-9_]+" in error_of("preset_save", name="../escape")
    assert sorted(p.name for p in user_presets.iterdir()) == ["other_name.json", "rich_round_trip.json"]


def test_import_of_a_broken_preset_reports_the_validator(canim, tmp_path):
    broken = json.loads(json.dumps(RICH))
    broken["keys"][2]["time"] = 0.1
    path = write_preset(tmp_path, broken, name="broken")
    with pytest.raises(core_animation.PresetError) as info:
        core_animation.load(path)
    assert error_of("preset_import", filepath=str(path)) == str(info.value)
    assert "keys[2].time" in str(info.value)
    not_json = tmp_path / "not_json.json"
    not_json.write_text("{ nope", encoding="utf-8")
    assert error_of("preset_import", filepath=str(not_json)).startswith(f"{not_json}: (top level): invalid JSON")
    assert error_of("preset_load", filepath=str(tmp_path / "missing.json")).endswith(
        "cannot read the file (No such file or directory)"
    )
    assert len(canim.keys) == 0  # nothing half-loaded


def test_import_and_export(canim, tmp_path):
    source = write_preset(tmp_path, RICH)
    assert bpy.ops.canim.preset_import(filepath=str(source)) == {"FINISHED"}
    out = tmp_path / "elsewhere" / "exported.json"
    out.parent.mkdir()
    assert bpy.ops.canim.preset_export(filepath=str(out)) == {"FINISHED"}
    assert json.loads(out.read_text(encoding="utf-8")) == core_animation.to_dict(core_animation.load(source))


def test_preset_folders(canim):
    # Not an extension here (the package is canned_animations): the legacy folder under the user scripts.
    assert presets_ui.addon_package() == "canned_animations"
    shipped = presets_ui.shipped_presets_dir()
    assert shipped.name == "presets"
    assert all(p.suffix == ".json" and p.name != "schema.json" for p in presets_ui.preset_files(shipped))


def test_rebake_after_switching_keeps_one_muted_track(canim):
    avatar = three_keys(canim)
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert bpy.ops.canim.set_playing() == {"FINISHED"}
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert [(t.name, t.mute) for t in avatar.animation_data.nla_tracks] == [("canim.approximating", True)]
    assert bake.playing_variant(avatar) == "interpolating"


def test_guides_follow_the_panel_and_rebakes_and_go_with_one_click(canim):
    three_keys(canim)
    scene = bpy.context.scene
    assert bpy.ops.canim.bake() == {"FINISHED"}
    objects_before = {o.name for o in bpy.data.objects}
    scene.canim.show_guides = True
    guides = bpy.data.collections.get("CANIM_guides")
    assert guides is not None and len(guides.all_objects) > 0
    before = sorted(o.name for o in guides.all_objects)
    scene.canim.show_handles = True  # handles join the guides, and go again when switched off
    with_handles = sorted(o.name for o in bpy.data.collections["CANIM_guides"].all_objects)
    assert set(with_handles) > set(before)
    scene.canim.show_handles = False
    assert sorted(o.name for o in bpy.data.collections["CANIM_guides"].all_objects) == before
    scene.canim.show_frames = True  # so does the path frame (the avatar's axes along the path)
    with_frames = {o.name for o in bpy.data.collections["CANIM_guides"].all_objects}
    assert with_frames - set(before) == {
        f"CANIM_guides.frame_{axis}.{scene.canim.name}" for axis in canned_animations.blender.guides.FRAME_AXIS_NAMES
    }
    assert bpy.ops.canim.bake() == {"FINISHED"}  # a re-bake redraws them too
    assert {o.name for o in bpy.data.collections["CANIM_guides"].all_objects} == with_frames
    scene.canim.show_frames = False
    assert sorted(o.name for o in bpy.data.collections["CANIM_guides"].all_objects) == before
    assert bpy.ops.canim.bake() == {"FINISHED"}  # a re-bake redraws: same guides, not stacked
    assert sorted(o.name for o in bpy.data.collections["CANIM_guides"].all_objects) == before
    assert bpy.ops.canim.remove_guides() == {"FINISHED"}
    assert bpy.data.collections.get("CANIM_guides") is None
    assert not scene.canim.show_guides
    assert {o.name for o in bpy.data.objects} == objects_before


# --------------------------------------------------------------------------------------------------------------------
# The panel's drawing (draw() called with a recording layout: the bpy module has no window to draw into)


def test_keys_and_frames_count_at_the_animations_fps_not_the_scenes(canim, tmp_path):
    """A 30 fps preset in a 24 fps scene: a key added at frame 15 is at 0.5 s, and the bake plays it at frame 15."""
    scene = canim.id_data
    scene.render.fps, scene.render.fps_base = 24, 1.0
    assert bpy.ops.canim.preset_load(filepath=str(write_preset(tmp_path, RICH))) == {"FINISHED"}
    assert canim.fps == 30 and properties.scene_fps(scene) == 24
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    add_key(scene, 15, (7, 7, 7))
    added = next(k for k in canim.keys if tuple(k.location) == pytest.approx((7, 7, 7)))
    assert added.time == pytest.approx(0.5)  # 15 / 30, not 15 / 24 = 0.625 (frame 18.75 after the bake)
    number = canim.key_index + 1
    # The list, the key's box and the reports all count frames at 30 fps and say so.
    assert list_row(canim, canim.key_index)[:3] == [f"{number}", "0.500", "f 15"]  # then the orientation's icon
    assert list_row(canim, 3)[:3] == ["4", "0.750", "f 22.50"]
    labels = draw(panel.VIEW3D_PT_canim_keys)
    assert "frame 15 at 30 fps (animation)" in [text for text, _ in labels.labels]
    assert "Frames at the animation's 30 fps (scene: 24)" in labels.text("INFO")
    scene.frame_set(3)  # 0.1 s at 30 fps: the second key's time (at 24 fps it would be 0.125 s)
    assert error_of("key_add") == "key 2 is at 0.100 s (frame 3 at 30 fps) already: go to another frame first"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert properties.scene_fps(scene) == 30
    scene.frame_set(15)
    assert np.abs(np.array(canim.avatar.location) - 7).max() < LOCATION_TOL
    assert "Frames at the animation's" not in draw(panel.VIEW3D_PT_canim_keys).text("INFO")


def test_frame_labels_are_one_helper():
    assert properties.frame_label(0.5, 24) == "frame 12"
    assert properties.frame_label(0.625, 30, prefix="f") == "f 18.75"
    assert properties.frame_label(1 / 3, 30) == "frame 10"  # within WHOLE_FRAME_TOL of a whole frame
    assert not hasattr(panel, "_frame_label") and not hasattr(operators, "_frame_text")


def test_show_guides_with_bad_keys_says_why_in_the_guides_panel(canim):
    scene = canim.id_data
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    add_key(scene, 0, (0, 0, 0))
    canim.show_guides = True
    assert guides.guides_collection(scene) is None
    assert canim.guides_error == "keys: at least 2 keys are needed, got 1"
    assert draw(panel.VIEW3D_PT_canim_guides).text("ERROR") == "No guides: keys: at least 2 keys are needed, got 1"
    add_key(scene, 10, (1, 0, 0))
    add_key(scene, 20, (2, 0, 1))
    canim.keys[2].time = canim.keys[1].time  # edited into a duplicate: the error names key 3, as the list does
    canim.show_handles = True  # redraws the guides (same update callback)
    assert "key 3.time" in canim.guides_error and "strictly increase" in canim.guides_error
    assert guides.guides_collection(scene) is None
    canim.keys[2].time = 1.0
    canim.show_handles = False  # valid keys: the guides draw and the error goes
    assert guides.guides_collection(scene) is not None
    assert canim.guides_error == ""
    assert draw(panel.VIEW3D_PT_canim_guides).text("ERROR") == ""
    # Switching off clears it too; so does a bake that redraws the guides.
    canim.name = "Bad Name"
    canim.show_guides = False
    canim.show_guides = True
    assert canim.guides_error.startswith("name: ")
    canim.show_guides = False
    assert canim.guides_error == ""
    canim.show_guides = True
    canim.name = "ok"
    assert canim.guides_error.startswith("name: ")
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert guides.guides_collection(scene) is not None and canim.guides_error == ""


def test_the_sidebar_layout(canim):
    """Guides open and above Bake; the key mode is a bake choice, in Bake as "Key Mode"; labels fit the sidebar."""
    assert [cls.__name__ for cls in panel.CLASSES if issubclass(cls, bpy.types.Panel)] == list(PANELS)
    assert "DEFAULT_CLOSED" not in getattr(panel.VIEW3D_PT_canim_guides, "bl_options", set())
    assert "key_mode" in [name for name, _ in draw(panel.VIEW3D_PT_canim_bake).props]
    assert "key_mode" not in [name for name, _ in draw(panel.VIEW3D_PT_canim_curves).props]
    rna = properties.CANIM_PG_settings.bl_rna.properties
    assert rna["key_mode"].name == "Key Mode"
    key_rna = properties.CANIM_PG_key.bl_rna.properties
    assert key_rna["euler"].name == "Euler °" and "degrees" in key_rna["euler"].description
    # Enough digits for keyed values: 4 decimals of location (read as significant digits with a unit: 6 gives 4
    # decimals up to 99.9999 m) and scale, 3 of degrees, 4 of seconds.
    assert key_rna["location"].precision == 6 and key_rna["location"].unit == "LENGTH"
    assert (key_rna["scale"].precision, key_rna["euler"].precision, key_rna["time"].precision) == (4, 3, 4)


def test_the_description_reads_in_full_wrapped(canim, tmp_path):
    assert bpy.ops.canim.preset_load(filepath=str(core_animation.shipped_presets_dir() / "crawling_bug.json"))
    text = canim.description
    assert len(text) > 200
    layout = draw(panel.VIEW3D_PT_canim_about, width=280)
    lines = [line for line, _ in layout.labels]
    assert len(lines) > 3 and max(map(len, lines)) <= 40
    assert layout.text("INFO") == " ".join(text.split())  # every word, none cut
    assert ("description", "") in layout.props  # and edited in the same panel
    assert "description" not in [name for name, _ in draw(panel.VIEW3D_PT_canim_main).props]
    canim.description = ""
    assert draw(panel.VIEW3D_PT_canim_about).labels == []


def test_an_unexpected_core_error_is_one_clear_bake_failed_report(canim, monkeypatch):
    """What the validator accepts the core samples (a property test says so); should the core still refuse, the panel
    says "bake failed" once, with the core's message, and bakes nothing."""
    three_keys(canim)

    def refuse(*_args, **_kwargs):
        raise ValueError("a closed curve needs at least 3 keys (the last one is the seam), got 2")

    monkeypatch.setattr(bake, "bake_animation", refuse)
    assert error_of("bake") == (
        "bake failed (ValueError: a closed curve needs at least 3 keys (the last one is the seam), got 2); "
        "see the console"
    )
