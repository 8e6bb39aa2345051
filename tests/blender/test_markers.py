"""Key markers you can grab (issue 16): each key's marker stands at its pose as the key gives it; moving, rotating or
scaling the marker object writes that into its key (through the depsgraph handler, as the viewport's G / R / S do),
only what changed, in the key's own representation; markers follow keys added, removed and re-sorted; never
exported."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures import readers  # noqa: E402
from fixtures.panel import load  # noqa: E402

from canned_animations.blender import bake, export, guides  # noqa: E402
from canned_animations.core import rotations  # noqa: E402
from canned_animations.ui import live, live_queue, preset_conversion, properties  # noqa: E402

pytestmark = pytest.mark.blender

#: Object transforms and key fields are float32: metres, radians, scale factors.
F32_TOL = 1e-6
#: Degrees read back from float32 radians.
DEGREE_TOL = 1e-4

# Every way a key gives its orientation and scale: Euler in the animation's order and in its own, a quaternion, a
# held orientation, a given scale and a held one.
MIXED = {
    "format": "canned-animation",
    "version": 2,
    "name": "mixed_keys",
    "fps": 24,
    "rotation": {"interpolation": "slerp", "euler_order": "XYZ"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0], "rotation": {"euler": [10, 20, 30], "order": "XYZ"}},
        {"time": 0.5, "location": [1, 0.5, 0], "rotation": {"euler": [0, 45, 200], "order": "ZXY"}, "scale": [2, 1, 1]},
        {"time": 1.0, "location": [2, 0, 1], "rotation": {"quaternion": [0.5, 0.5, 0.5, 0.5]}},
        {"time": 1.5, "location": [3, -1, 0]},
        {"time": 2.0, "location": [4, 0, 0], "rotation": {"euler": [0, 0, 90], "order": "XYZ"}, "scale": [1, 1, 3]},
    ],
}


@pytest.fixture
def shown(canim):
    """The mixed keys in the panel with their guides shown (no avatar: the markers stand in world space)."""
    load(canim, copy.deepcopy(MIXED))
    canim.show_guides = True
    return canim


def markers(scene) -> list:
    collection = guides.guides_collection(scene)
    found = [o for o in collection.objects if guides.MARKER_PROPERTY in o]
    return sorted(found, key=lambda o: o[guides.MARKER_PROPERTY])


def new_object(name: str, data=None):
    """An object linked to the scene (the shared new_object fixture would reset the scene the panel is in)."""
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    return obj


def update() -> None:
    """What the viewport does after a transform step: evaluate the depsgraph (the handler runs after it)."""
    bpy.context.view_layer.update()


def test_each_marker_stands_at_its_keys_pose_as_the_key_gives_it(shown):
    scene = bpy.context.scene
    found = markers(scene)
    assert [m[guides.MARKER_PROPERTY] for m in found] == list(range(len(shown.keys)))
    expected_modes = ["XYZ", "ZXY", "QUATERNION", "XYZ", "XYZ"]  # the held key shows its held angles in XYZ
    assert [m.rotation_mode for m in found] == expected_modes
    for marker, key in zip(found, shown.keys, strict=True):
        np.testing.assert_allclose(marker.location, key.location, atol=F32_TOL)
        np.testing.assert_allclose(marker.scale, key.scale, atol=F32_TOL)
        assert not marker.hide_select and marker.hide_render is False
    np.testing.assert_allclose(np.degrees(found[1].rotation_euler), [0, 45, 200], atol=DEGREE_TOL)  # as typed
    np.testing.assert_allclose(found[2].rotation_quaternion, [0.5, 0.5, 0.5, 0.5], atol=F32_TOL)
    # The held key (key 4) shows the orientation it holds: key 3's quaternion.
    held = rotations.from_euler(np.asarray(found[3].rotation_euler, dtype=float), order="XYZ")
    assert abs(abs(float(np.dot(held, [0.5, 0.5, 0.5, 0.5]))) - 1.0) < 1e-6
    # Their own size is delta_scale (the key's scale multiplies it), the marker radii of the guides.
    radii = guides.marker_radii(preset_conversion.animation_from_settings(shown))
    np.testing.assert_allclose([m.delta_scale[0] for m in found], radii, rtol=1e-6)


def test_the_handler_is_registered_with_the_add_on(canim):
    import canned_animations

    assert live.on_depsgraph_update in bpy.app.handlers.depsgraph_update_post
    assert live.on_undo in bpy.app.handlers.undo_post and live.on_undo in bpy.app.handlers.redo_post
    canned_animations.unregister()
    try:
        assert live.on_depsgraph_update not in bpy.app.handlers.depsgraph_update_post
        assert live.on_undo not in bpy.app.handlers.undo_post
    finally:
        canned_animations.register()  # the fixture unregisters
    assert bpy.app.handlers.depsgraph_update_post[:].count(live.on_depsgraph_update) == 1


def test_moving_a_marker_moves_its_key_and_nothing_else(shown):
    key = shown.keys[1]
    before = {name: tuple(getattr(key, name)) for name in ("euler", "quaternion", "scale")}
    marker = markers(bpy.context.scene)[1]
    marker.location = (1.25, -2.5, 0.75)
    update()
    np.testing.assert_allclose(key.location, (1.25, -2.5, 0.75), atol=F32_TOL)
    assert {name: tuple(getattr(key, name)) for name in before} == before
    assert key.rotation_input == "EULER" and key.euler_order == "ZXY" and key.use_scale
    assert guides.marker_edits(marker) is None, "the marker's pose is remembered: the next update writes nothing"
    update()
    np.testing.assert_allclose(key.location, (1.25, -2.5, 0.75), atol=F32_TOL)


def test_rotating_an_euler_key_marker_sets_its_angles_in_its_order(shown):
    key = shown.keys[1]  # ZXY, 200 degrees about Z: kept past 180 (the angles as the marker holds them)
    marker = markers(bpy.context.scene)[1]
    marker.rotation_euler = [math.radians(a) for a in (5.0, 45.0, 250.0)]
    update()
    np.testing.assert_allclose(key.euler, (5.0, 45.0, 250.0), atol=DEGREE_TOL)
    assert key.euler_order == "ZXY"
    # The quaternion follows through the key's own Euler sync, and is Blender's rotation of the marker.
    blender = np.array(marker.rotation_euler.to_quaternion())
    assert abs(abs(float(np.dot(key.quaternion, blender))) - 1.0) < 1e-6


def test_rotating_a_quaternion_key_marker_sets_its_quaternion(shown):
    key = shown.keys[2]
    marker = markers(bpy.context.scene)[2]
    q = rotations.from_axis_angle(np.array([1.0, 2.0, 2.0]), 0.7)
    marker.rotation_quaternion = q.tolist()
    update()
    assert key.rotation_input == "QUATERNION"
    np.testing.assert_allclose(key.quaternion, q, atol=F32_TOL)


def test_a_marker_switched_to_another_rotation_mode_converts_to_the_keys_order(shown):
    """The user sets the marker's rotation mode to Quaternion in the N panel and rotates it: the Euler key gets the
    angles of that orientation in its own order (Blender's own conversion as the oracle)."""
    key = shown.keys[1]
    marker = markers(bpy.context.scene)[1]
    marker.rotation_mode = "QUATERNION"
    q = rotations.from_axis_angle(np.array([0.0, 1.0, 1.0]), 1.1)
    marker.rotation_quaternion = q.tolist()
    update()
    from mathutils import Quaternion

    want = Quaternion(q.tolist()).to_euler("ZXY")
    assert key.rotation_input == "EULER" and key.euler_order == "ZXY"
    got = rotations.from_euler(np.radians(tuple(key.euler)), order="ZXY")
    assert abs(abs(float(np.dot(got, rotations.from_euler(np.array(want), order="ZXY")))) - 1.0) < 1e-6


def test_rotating_a_held_keys_marker_gives_the_key_an_orientation(shown):
    key = shown.keys[3]
    assert key.rotation_input == "HOLD"
    marker = markers(bpy.context.scene)[3]
    marker.rotation_euler = [0.0, 0.0, math.radians(33.0)]
    update()
    assert key.rotation_input == "EULER"
    np.testing.assert_allclose(key.euler, (0.0, 0.0, 33.0), atol=DEGREE_TOL)
    assert preset_conversion.animation_from_settings(shown).keys[3].rotation_given


def test_scaling_a_marker_sets_its_keys_scale(shown):
    key = shown.keys[0]
    assert not key.use_scale
    marker = markers(bpy.context.scene)[0]
    marker.scale = (1.5, 1.5, 0.5)
    update()
    assert key.use_scale
    np.testing.assert_allclose(key.scale, (1.5, 1.5, 0.5), atol=F32_TOL)
    np.testing.assert_allclose(key.location, (0, 0, 0), atol=F32_TOL)


def test_a_stale_marker_writes_only_what_the_user_changed(shown):
    """The key is edited in the list (Live off: its marker stays where it was); moving the marker then writes the
    location alone, not the marker's old orientation over the list's new one."""
    key = shown.keys[0]
    key.euler = (0.0, 0.0, 77.0)
    marker = markers(bpy.context.scene)[0]
    np.testing.assert_allclose(np.degrees(marker.rotation_euler), (10, 20, 30), atol=DEGREE_TOL)  # stale
    marker.location.x = 0.5
    update()
    np.testing.assert_allclose(key.location, (0.5, 0, 0), atol=F32_TOL)
    np.testing.assert_allclose(key.euler, (0.0, 0.0, 77.0), atol=DEGREE_TOL)


def test_markers_of_another_scene_or_not_ours_are_left_alone(shown):
    """An object that only looks like a marker (a copy outside the guides collection) writes nothing."""
    marker = markers(bpy.context.scene)[2]
    copy_ = marker.copy()
    bpy.context.scene.collection.objects.link(copy_)
    copy_.location = (9.0, 9.0, 9.0)
    update()
    np.testing.assert_allclose(shown.keys[2].location, (2, 0, 1), atol=F32_TOL)


@pytest.mark.parametrize("how", ["action", "nla"])
def test_an_animated_marker_writes_nothing(shown, how):
    """A marker keyed by the user (its action, or a strip on an unmuted NLA track) moves every frame: no edit."""
    scene = bpy.context.scene
    marker = markers(scene)[1]
    marker.keyframe_insert("location", frame=1)
    marker.location = (9.0, 9.0, 9.0)
    marker.keyframe_insert("location", frame=11)
    if how == "nla":
        action = marker.animation_data.action
        marker.animation_data.nla_tracks.new().strips.new("moved", 1, action)
        marker.animation_data.action = None
    scene.frame_set(6)  # halfway: the marker stands between the two keys
    np.testing.assert_allclose(marker.location, (5.0, 4.75, 4.5), atol=F32_TOL)
    assert guides.marker_edits(marker) is None
    np.testing.assert_allclose(shown.keys[1].location, (1, 0.5, 0), atol=F32_TOL)
    marker.animation_data_clear()  # not animated any more: the same transform is an edit again
    marker.location = (9.0, 9.0, 9.0)
    update()
    np.testing.assert_allclose(shown.keys[1].location, (9.0, 9.0, 9.0), atol=F32_TOL)


def test_redrawing_keeps_the_markers_and_places_them_in_place(shown):
    """Guides drawn again with the same number of keys keep every marker object (a marker under the user's
    transform is never deleted), placed at the keys' new poses."""
    scene = bpy.context.scene
    before = [m.as_pointer() for m in markers(scene)]
    shown.keys[1].location = (5.0, 5.0, 5.0)
    properties.on_show_guides_changed(shown, bpy.context)
    after = markers(scene)
    assert [m.as_pointer() for m in after] == before
    np.testing.assert_allclose(after[1].location, (5.0, 5.0, 5.0), atol=F32_TOL)
    assert guides.marker_edits(after[1]) is None


def test_keys_added_removed_and_resorted_rebuild_the_markers(shown):
    scene = bpy.context.scene
    shown.avatar = bake.bake_animation(preset_conversion.animation_from_settings(shown), scene=scene).object
    scene.frame_set(60)  # 2.5 s: after the last key
    assert bpy.ops.canim.key_add() == {"FINISHED"}
    assert len(markers(scene)) == len(shown.keys) == 6
    assert [m.name for m in markers(scene)][-1] == "key 6 @ 2.500 s"
    shown.key_index = 1
    assert bpy.ops.canim.key_remove() == {"FINISHED"}
    found = markers(scene)
    assert [m[guides.MARKER_PROPERTY] for m in found] == list(range(5))
    np.testing.assert_allclose(found[1].location, shown.keys[1].location, atol=F32_TOL)
    # A time that re-sorts the list renumbers the keys: the guides are redrawn once the timer runs.
    shown.keys[0].time = 1.75  # now between keys 3 and 4
    assert bpy.app.timers.is_registered(live_queue._tick)
    live_queue._tick()
    found = markers(scene)
    times = [k.time for k in shown.keys]
    assert times == sorted(times)
    assert [m.name for m in found] == [f"key {i + 1} @ {t:.3f} s" for i, t in enumerate(times)]
    for marker, key in zip(found, shown.keys, strict=True):
        np.testing.assert_allclose(marker.location, key.location, atol=F32_TOL)


def test_markers_follow_the_avatars_parent(shown):
    """Under a parent the markers take the avatar's parent relation: their transform is the key's, in the space the
    avatar's keys are in, and a move reads back as the key's location there."""
    scene = bpy.context.scene
    obj = bake.bake_animation(preset_conversion.animation_from_settings(shown), scene=scene).object
    shown.avatar = obj
    rig = new_object("rig")
    rig.location = (10.0, 0.0, 0.0)
    rig.rotation_quaternion = rotations.from_axis_angle(np.array([0.0, 0.0, 1.0]), math.pi / 2).tolist()
    update()
    obj.parent = rig
    properties.on_show_guides_changed(shown, bpy.context)
    marker = markers(scene)[2]
    assert marker.parent == rig
    update()
    # The key's (2, 0, 1) turned a quarter about Z and moved 10 m along X: where the avatar is at the key's time.
    np.testing.assert_allclose(marker.matrix_world.translation, (10.0, 2.0, 1.0), atol=1e-5)
    marker.location = (0.0, 1.0, 0.0)
    update()
    np.testing.assert_allclose(shown.keys[2].location, (0.0, 1.0, 0.0), atol=F32_TOL)


def test_markers_never_export(shown, tmp_path):
    """The markers, selected with the avatar and a parent mesh they share with it, are in no .glb node."""
    scene = bpy.context.scene
    obj = bake.bake_animation(preset_conversion.animation_from_settings(shown), scene=scene).object
    shown.avatar = obj
    base = new_object("base", bpy.data.meshes.new("base"))
    obj.parent = base
    properties.on_show_guides_changed(shown, bpy.context)
    found = markers(scene)
    assert all(m.parent == base for m in found)
    for marker in found:
        marker.select_set(True)  # tempt the exporter
    path = export.export_glb(tmp_path / "markers.glb", [base, obj, *found])
    doc, _ = readers.load_glb(path)
    names = [n.get("name", "") for n in doc["nodes"]]
    assert obj.name in names
    assert not [n for n in names if n.startswith("key ") or n.startswith(guides.GUIDES_PREFIX)], names
