"""Live (issue 16): with the toggle on, a key change (from the list or a marker) re-bakes the sampled actions and
redraws the guides once the timer runs, many changes making one re-bake; in place where the avatar holds a sampled
bake of the same frames (same actions, F-curves, track and current frame), the same keys as a full bake."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
import mathutils  # noqa: E402
from fixtures.panel import load  # noqa: E402

from canned_animations.blender import bake, compat, guides, rebake  # noqa: E402
from canned_animations.core import library  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.ui import live, live_queue, preset_conversion  # noqa: E402

pytestmark = pytest.mark.blender

#: Keys are float32 in Blender: metres, quaternion components, scale factors.
KEY_TOL = 2e-5
#: Quaternion components of Blender's own conversion of float32 Euler keys (radians of a few turns at most).
EULER_TOL = 1e-5


@pytest.fixture
def baked(canim):
    """The figure eight (a cycle) in the panel, an avatar baked by the Bake button (sampled keys), Live off."""
    load(canim, library.shipped_preset("figure_eight"))
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    assert bpy.ops.canim.bake() == {"FINISHED"}
    return canim


def channel_keys(action, obj) -> dict:
    """``{(data_path, index): (n, 2) keyframe co}`` of the action's F-curves for ``obj``."""
    found = {}
    for fcurve in compat.action_fcurves(action, obj):
        co = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
        fcurve.keyframe_points.foreach_get("co", co)
        found[(fcurve.data_path, fcurve.array_index)] = co.reshape(-1, 2)
    return found


def assert_plays(canim, animation=None) -> None:
    """Both actions hold the core's samples of the panel's keys at every frame (the oracle: the core sampler), the
    rotation in the avatar's rotation mode (an Euler one: Blender's own conversion of the keys to quaternions)."""
    obj = canim.avatar
    animation = animation or preset_conversion.animation_from_settings(canim)
    samples = core_motion.compile(animation).sample_frames()
    actions = rebake.baked_actions(obj)
    mode = obj.rotation_mode
    for variant, s in samples.items():
        keys = channel_keys(actions[variant], obj)
        rotation = ("rotation_quaternion", s.rotation) if mode == "QUATERNION" else ("rotation_euler", None)
        assert {path for path, _ in keys} == {"location", rotation[0], "scale"}
        for path, values in (("location", s.location), rotation, ("scale", s.scale)):
            for i in range(3 if values is None else values.shape[1]):
                co = keys[(path, i)]
                np.testing.assert_array_equal(co[:, 0], s.frame)
                if values is not None:
                    np.testing.assert_allclose(co[:, 1], values[:, i], atol=KEY_TOL, err_msg=f"{variant} {path}[{i}]")
        if values is None:
            euler = np.column_stack([keys[("rotation_euler", i)][:, 1] for i in range(3)]).astype(float)
            q = np.array([mathutils.Euler(e, mode).to_quaternion() for e in euler])
            off = np.minimum(np.abs(q - s.rotation).max(axis=1), np.abs(q + s.rotation).max(axis=1)).max()
            assert off < EULER_TOL, f"{variant} rotation_euler is {off:.2g} off the samples"


def test_toggling_live_on_re_bakes_at_once(baked):
    baked.keys[2].location = (0.0, 0.0, 3.0)  # Live off: nothing follows
    assert not bpy.app.timers.is_registered(live_queue._tick)
    with pytest.raises(AssertionError):
        assert_plays(baked)
    baked.live = True
    assert_plays(baked)
    assert baked.live_report.startswith("Live: re-baked")


def test_a_key_change_re_bakes_in_place_when_the_timer_runs(baked):
    baked.live = True
    obj = baked.avatar
    before = {v: a.as_pointer() for v, a in rebake.baked_actions(obj).items()}
    fcurves = [f.as_pointer() for f in compat.action_fcurves(obj.animation_data.action, obj)]
    tracks = [t.as_pointer() for t in obj.animation_data.nla_tracks]
    bpy.context.scene.frame_set(17)
    baked.keys[2].location = (0.5, -1.0, 2.0)
    assert bpy.app.timers.is_registered(live_queue._tick), "a change asks for a re-bake; the timer makes it"
    live_queue._tick()
    assert_plays(baked)
    assert {v: a.as_pointer() for v, a in rebake.baked_actions(obj).items()} == before
    assert [f.as_pointer() for f in compat.action_fcurves(obj.animation_data.action, obj)] == fcurves
    assert [t.as_pointer() for t in obj.animation_data.nla_tracks] == tracks
    assert bpy.context.scene.frame_current == 17, "a live re-bake leaves the playhead where it is"
    # The cycle still plays on past its range: the Cycles modifiers are those the bake made.
    assert all(any(m.type == "CYCLES" for m in f.modifiers) for f in compat.action_fcurves(obj.animation_data.action))


def test_the_in_place_keys_are_a_full_bakes(baked):
    """The oracle for the in-place path: bake_animation of the same keys (under another name, so into actions of
    their own) onto a fresh object: the same frames, values and interpolations on every F-curve."""
    baked.live = True
    baked.keys[1].location = (2.0, 2.0, 0.5)
    baked.keys[3].euler = (0.0, 30.0, 0.0)
    live_queue._tick()
    ours = {v: channel_keys(a, baked.avatar) for v, a in rebake.baked_actions(baked.avatar).items()}
    animation = dataclasses.replace(preset_conversion.animation_from_settings(baked), name="oracle")
    fresh = bpy.data.objects.new("oracle", None)
    bpy.context.scene.collection.objects.link(fresh)
    fresh.rotation_mode = baked.avatar.rotation_mode  # a bake keys the object's own rotation mode
    full = bake.bake_animation(animation, scene=bpy.context.scene, obj=fresh)
    for variant, action in full.actions.items():
        want = channel_keys(action, fresh)
        assert set(ours[variant]) == set(want)
        for channel, co in want.items():
            np.testing.assert_array_equal(ours[variant][channel], co, err_msg=f"{variant} {channel}")
    interpolations = {
        f.keyframe_points[0].interpolation
        for a in rebake.baked_actions(baked.avatar).values()
        for f in compat.action_fcurves(a, baked.avatar)
    }
    assert interpolations == {"LINEAR"}


def test_an_euler_avatar_re_bakes_in_place_in_its_own_mode(baked):
    """An avatar the artist turned to ZXY: the Bake button keys rotation_euler, and Live re-bakes those F-curves in
    place, the same keys as a full bake onto a ZXY object that shows the same angles at the first frame."""
    obj = baked.avatar
    obj.rotation_mode = "ZXY"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    assert obj.rotation_mode == "ZXY"
    assert_plays(baked)
    fcurves = [f.as_pointer() for f in compat.action_fcurves(obj.animation_data.action, obj)]
    baked.live = True
    baked.keys[3].euler = (0.0, 30.0, 0.0)
    result = live.refresh(bpy.context.scene)
    assert result.in_place is True
    assert_plays(baked)
    assert [f.as_pointer() for f in compat.action_fcurves(obj.animation_data.action, obj)] == fcurves
    ours = {v: channel_keys(a, obj) for v, a in rebake.baked_actions(obj).items()}
    animation = dataclasses.replace(preset_conversion.animation_from_settings(baked), name="oracle")
    fresh = bpy.data.objects.new("oracle", None)
    bpy.context.scene.collection.objects.link(fresh)
    fresh.rotation_mode = "ZXY"
    fresh.rotation_euler = [ours["interpolating"][("rotation_euler", i)][0, 1] for i in range(3)]
    full = bake.bake_animation(animation, scene=bpy.context.scene, obj=fresh)
    for variant, action in full.actions.items():
        want = channel_keys(action, fresh)
        assert set(ours[variant]) == set(want)
        for channel, co in want.items():
            np.testing.assert_array_equal(ours[variant][channel], co, err_msg=f"{variant} {channel}")


def test_a_rotation_mode_change_re_bakes_in_full(baked):
    """The avatar's quaternion bake on an object since turned Euler: its F-curves are not the ones the mode needs,
    so Live bakes in full, and the actions then hold rotation_euler keys only."""
    obj = baked.avatar
    baked.live = True  # re-bakes at once, in place (still quaternion)
    animation = preset_conversion.animation_from_settings(baked)
    samples = core_motion.compile(animation).sample_frames()
    assert rebake.baked_layout(obj, animation, samples, scene=bpy.context.scene) is not None
    obj.rotation_mode = "XYZ"
    assert rebake.baked_layout(obj, animation, samples, scene=bpy.context.scene) is None
    baked.keys[2].location = (0.0, 1.0, 0.0)
    assert live.refresh(bpy.context.scene).in_place is False
    assert obj.rotation_mode == "XYZ"
    assert_plays(baked)
    baked.keys[2].location = (0.0, 2.0, 0.0)
    assert live.refresh(bpy.context.scene).in_place is True  # the new layout is kept from then on
    assert_plays(baked)


def test_many_changes_make_one_re_bake(baked, monkeypatch):
    baked.live = True
    calls = []
    real = live.refresh
    monkeypatch.setattr(live, "refresh", lambda scene, **kw: calls.append(scene.name) or real(scene, **kw))
    for i in range(5):  # the writes of a drag's steps before a redraw, and each Euler write's quaternion sync
        baked.keys[1].location = (0.1 * i, 1.0, 0.0)
        baked.keys[1].euler = (0.0, 0.0, 10.0 * i)
    live_queue._tick()
    assert calls == [bpy.context.scene.name]
    live_queue._tick()  # nothing asked for since
    assert calls == [bpy.context.scene.name]
    assert_plays(baked)


def test_a_marker_move_re_bakes_and_redraws_the_guides(baked):
    baked.show_guides = True
    baked.live = True
    scene = bpy.context.scene
    collection = guides.guides_collection(scene)
    marker = next(o for o in collection.objects if o.get(guides.MARKER_PROPERTY) == 3)
    path = next(
        o for o in collection.objects if o.get(guides.ROLE_PROPERTY, "").startswith(f"{guides.GUIDES_PREFIX}.path")
    )
    marker.location = (1.0, 2.0, 3.0)
    bpy.context.view_layer.update()  # the handler writes the key; the key asks for the re-bake
    np.testing.assert_allclose(baked.keys[3].location, (1.0, 2.0, 3.0), atol=1e-6)
    live_queue._tick()
    assert_plays(baked)
    # The guides were redrawn in place: the same marker and path objects, the path through the new key.
    assert guides.guides_collection(scene).objects.get(marker.name) == marker
    spline = path.data.splines[0]
    co = np.empty(4 * len(spline.points))
    spline.points.foreach_get("co", co)
    assert np.min(np.linalg.norm(co.reshape(-1, 4)[:, :3] - (1.0, 2.0, 3.0), axis=1)) < 1e-5


def test_a_re_bake_before_the_depsgraph_saw_a_marker_move_keeps_the_move(baked):
    """A drag's last step can reach the marker before the depsgraph (and the marker handler) does, while the re-bake
    the step before asked for runs: the re-bake reads the move into the key first, so the redrawn guides leave the
    marker where the user put it (it used to snap back to its key, one step behind the pointer)."""
    baked.show_guides = True
    baked.live = True
    marker = next(o for o in guides.key_markers_in(bpy.context.scene) if o[guides.MARKER_PROPERTY] == 3)
    marker.location = (1.0, 2.0, 3.0)  # no view_layer.update(): the handler has not run
    live.refresh(bpy.context.scene)
    np.testing.assert_allclose(baked.keys[3].location, (1.0, 2.0, 3.0), atol=1e-6)
    np.testing.assert_allclose(marker.location, (1.0, 2.0, 3.0), atol=1e-6)
    assert_plays(baked)


def test_a_change_of_frames_re_bakes_in_full(baked):
    baked.live = True
    last = baked.keys[len(baked.keys) - 1]
    last.time = last.time + 1.0  # the range grows: actions, NLA strip and scene range all change
    result = live.refresh(bpy.context.scene)
    assert result.in_place is False
    assert_plays(baked)
    assert bpy.context.scene.frame_end == round(last.time * baked.fps)
    # The next change keeps that layout: in place again.
    baked.keys[1].location = (0.0, 0.0, 1.0)
    assert live.refresh(bpy.context.scene).in_place is True


def test_an_exact_bake_is_replaced_by_a_sampled_one(baked):
    baked.key_mode = "exact"
    assert bpy.ops.canim.bake() == {"FINISHED"}
    obj = baked.avatar
    animation = preset_conversion.animation_from_settings(baked)
    samples = core_motion.compile(animation).sample_frames()
    assert rebake.baked_layout(obj, animation, samples, scene=bpy.context.scene) is None
    baked.live = True
    assert_plays(baked)  # sampled keys, one per frame


def test_the_other_variant_playing_stays_so(baked):
    assert bpy.ops.canim.set_playing(variant="approximating") == {"FINISHED"}
    baked.live = True
    baked.keys[2].location = (0.0, 1.0, 0.0)
    assert live.refresh(bpy.context.scene).in_place is True
    assert bake.playing_variant(baked.avatar) == "approximating"
    assert_plays(baked)


def test_keys_the_validator_refuses_keep_the_last_bake_and_say_why(baked):
    baked.show_guides = True
    baked.live = True
    before = channel_keys(baked.avatar.animation_data.action, baked.avatar)
    baked.keys[2].time = baked.keys[1].time  # two keys at one time
    live_queue._tick()
    assert baked.live_report.startswith("Live: cannot bake: key 3.time")
    after = channel_keys(baked.avatar.animation_data.action, baked.avatar)
    assert after.keys() == before.keys() and all(np.array_equal(after[k], before[k]) for k in before)
    assert guides.guides_collection(bpy.context.scene) is not None, "a marker may be under the user's transform"


def test_live_off_asks_for_nothing_and_forgets(baked):
    baked.live = True
    baked.keys[1].location = (0.0, 0.0, 0.0)
    assert live_queue._pending
    baked.live = False
    assert not live_queue._pending and baked.live_report == ""
    baked.keys[1].location = (1.0, 0.0, 0.0)
    assert not live_queue._pending


def test_undo_and_redo_re_bake_from_the_keys_that_came_back(baked):
    baked.live = True
    live_queue._pending.clear()
    live.on_undo(bpy.context.scene)
    assert live_queue._pending == {bpy.context.scene.name: True}
    baked.live = False
    live.on_undo(bpy.context.scene)
    assert not live_queue._pending


def test_without_an_avatar_live_redraws_the_guides(canim):
    load(canim, library.shipped_preset("figure_eight"))
    canim.show_guides = True
    canim.live = True
    result = live.refresh(bpy.context.scene)
    assert result.in_place is None and set(result.seconds) == {"compile", "guides"}
    assert "no avatar" in canim.live_report


def _broken_rebake(*_args, **_kwargs):
    raise RuntimeError("a bug in the re-bake")


@pytest.mark.parametrize(
    ("operator", "keys"),
    [
        (lambda: bpy.ops.canim.key_remove(index=1), -1),
        (lambda: bpy.ops.canim.key_move(direction="DOWN"), 0),
        (lambda: bpy.ops.canim.library_generate(), None),
    ],
    ids=["remove", "move", "generate"],
)
def test_a_bug_in_live_never_fails_a_key_operator(baked, monkeypatch, capsys, operator, keys):
    """Live's re-bake inside a key operator: a bug there is printed and reported, the operator still finishes."""
    baked.live = True
    baked.key_index = 2  # a key inside the loop: moving it keeps the seam (the keys still validate)
    count = len(baked.keys)
    monkeypatch.setattr(rebake, "rebake", _broken_rebake)
    assert operator() == {"FINISHED"}
    assert baked.live_report == "Live failed (RuntimeError: a bug in the re-bake); see the console"
    assert "Traceback" in capsys.readouterr().err
    if keys is not None:
        assert len(baked.keys) == count + keys


def test_a_file_load_forgets_what_the_scenes_asked_for(baked, tmp_path):
    """The queue holds scene names: the next file's scene of that name never gets the old file's re-bake."""
    import canned_animations

    path = tmp_path / "live.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    baked.live = True
    baked.keys[1].location = (0.0, 0.0, 2.0)
    assert live_queue._pending == {bpy.context.scene.name: True}
    assert bpy.app.handlers.load_pre[:].count(live.on_load) == 1
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert not live_queue._pending
    canned_animations.unregister()
    try:
        assert live.on_load not in bpy.app.handlers.load_pre
    finally:
        canned_animations.register()  # the fixture unregisters
