"""The panel's motion along the path and loop modes (issue 12): the loop mode (Off / Cycle / Ping-pong / Offset) and
its repeat, the rotation Follow Path with its path-frame options. They round-trip through the panel, are greyed out
with the reason where they do not apply, say what the loader refuses of them (Follow Path with Ping-pong), bake what
the core samples, and the guides draw the path frame on a toggle (never rendered, never exported)."""

from __future__ import annotations

import copy
import itertools

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures.panel import assert_json_close, assert_saves_as_loaded, draw, load, saved  # noqa: E402
from test_panel_v2 import capitalised, tree  # noqa: E402

from canned_animations.blender import export, guides  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.core import path_frames, rotations  # noqa: E402
from canned_animations.ui import panel, preset_conversion, properties  # noqa: E402
from canned_animations.viz import COLOURS  # noqa: E402

pytestmark = pytest.mark.blender

#: Where the baked avatar is vs the core's sample (float32 keys and values).
BAKE_TOL = 2e-5
#: Curve points are float32 in Blender: metres.
POINT_TOL = 1e-5

# Follow Path with every option away from its default, offsets given in the path's frame (Euler and quaternion keys),
# and an offset loop of three cycles: each cycle goes on from where the last one ended.
FOLLOW_OFFSET = {
    "format": "canned-animation",
    "version": 2,
    "name": "follow_offset",
    "description": "a wavy crawl along -X, banked, that goes on",
    "avatar": {"shape": "cube", "size": 0.5},
    "fps": 24,
    "loop": "offset",
    "repeat": 3,
    "position": {"interpolating": "catmull_rom", "approximating": "bspline", "options": {}, "constant_speed": False},
    "rotation": {
        "interpolation": "follow_path",
        "euler_order": "ZXY",
        "forward_axis": "-X",
        "up": [0, 0.25, 1],
        "frame": "up",
        "bank": 0.5,
        "max_bank": 30,
        "offset_interpolation": "squad",
    },
    "timing": {"easing": "linear"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0]},
        {"time": 0.5, "location": [-1, 1, 0], "rotation": {"euler": [0, 10, 0], "order": "ZXY"}},
        {"time": 1.0, "location": [-2, -1, 0.5], "rotation": {"quaternion": [0.8, 0, 0.6, 0]}},
        {"time": 1.5, "location": [-3, 0, 0], "rotation": {"euler": [0, 0, 0], "order": "ZXY"}},
    ],
}
# A vertical loop on the minimal frame (up only its start), forward along local Z, cycled twice ("loop": true).
LOOP_THE_LOOP = {
    "format": "canned-animation",
    "version": 2,
    "name": "loop_the_loop",
    "fps": 30,
    "loop": True,
    "repeat": 2,
    "position": {"interpolating": "catmull_rom", "approximating": "bspline"},
    "rotation": {"interpolation": "follow_path", "forward_axis": "Z", "frame": "minimal", "up": [0, -1, 0]},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0]},
        {"time": 0.5, "location": [1, 0, 1]},
        {"time": 1.0, "location": [0, 0, 2]},
        {"time": 1.5, "location": [-1, 0, 1]},
        {"time": 2.0, "location": [0, 0, 0]},
    ],
}
# A platform that goes up, across and back, twice: ping-pong with the keys' own rotations.
PING_PONG = {
    "format": "canned-animation",
    "version": 2,
    "name": "platform",
    "fps": 24,
    "loop": "ping_pong",
    "repeat": 2,
    "position": {"interpolating": "linear", "approximating": "bezier"},
    "rotation": {"interpolation": "slerp"},
    "timing": {"easing": "sine_in_out"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0], "rotation": {"euler": [0, 0, 0]}},
        {"time": 1.0, "location": [0, 0, 2], "rotation": {"euler": [0, 0, 90]}},
        {"time": 2.0, "location": [2, 0, 2]},
    ],
}
# Version 1, "loop": true: still a cycle.
LEGACY_LOOP = {
    "format": "canned-animation",
    "version": 1,
    "name": "legacy_loop",
    "fps": 24,
    "loop": True,
    "position": {"interpolating": "catmull_rom", "approximating": "bspline"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0]},
        {"time": 0.5, "location": [1, 0, 0]},
        {"time": 1.0, "location": [1, 1, 0]},
        {"time": 1.5, "location": [0, 0, 0]},
    ],
}
PRESETS = {p["name"]: p for p in (FOLLOW_OFFSET, LOOP_THE_LOOP, PING_PONG, LEGACY_LOOP)}


def bake_error() -> str:
    with pytest.raises(RuntimeError) as info:
        bpy.ops.canim.bake()
    return str(info.value).strip().removeprefix("Error: ")


# --------------------------------------------------------------------------------------------------------------------
# Properties and the round trip


def test_the_properties_cover_the_new_fields(canim):
    rna = properties.CANIM_PG_settings.bl_rna.properties
    loop = rna["loop"]
    assert [i.identifier for i in loop.enum_items] == list(core_animation.LOOP_MODES)
    assert [i.name for i in loop.enum_items] == ["Off", "Cycle", "Ping-pong", "Offset"]
    assert [i.value for i in loop.enum_items] == [0, 1, 2, 3]
    assert (rna["repeat"].default, rna["repeat"].hard_min) == (1, 1)
    modes = rna["rotation_mode"].enum_items
    assert [i.identifier for i in modes] == list(core_animation.ROTATION_MODES)
    assert modes["follow_path"].name == "Follow Path"
    assert [i.identifier for i in rna["forward_axis"].enum_items] == list(path_frames.AXES)
    assert [i.identifier for i in rna["frame"].enum_items] == list(path_frames.FRAMES)
    assert [i.identifier for i in rna["offset_interpolation"].enum_items] == list(rotations.ROTATION_MODES)
    assert rna["bank"].subtype == "FACTOR" and (rna["bank"].hard_min, rna["bank"].hard_max) == (0.0, 1.0)
    assert (rna["max_bank"].hard_min, rna["max_bank"].hard_max, rna["max_bank"].default) == (0.0, 90.0, 90.0)
    assert "degrees" in rna["max_bank"].description
    # The defaults are the core's: a switch to Follow Path starts from PathFrame().
    default = path_frames.PathFrame()
    assert tuple(rna["up"].default_array) == default.up
    assert (rna["forward_axis"].default, rna["frame"].default) == (default.forward_axis, default.frame)
    # Every new field says in its tooltip when it applies.
    for name in core_animation.PATH_FRAME_FIELDS:
        assert "Follow Path only" in rna[name].description, name
    assert "only with a loop" in rna["repeat"].description


def test_a_saved_blends_loop_toggle_reads_as_cycle(canim):
    """The v1 Loop was a BoolProperty, which a .blend stores as the integer 0 / 1: the enum's numbers 0 / 1 are Off /
    Cycle, so a file saved with Loop ticked opens as Cycle."""
    canim["loop"] = 1
    assert canim.loop == "cycle"
    canim["loop"] = 0
    assert canim.loop == "none"


@pytest.mark.parametrize("name", list(PRESETS))
def test_a_preset_round_trips_through_the_panel(canim, name):
    data = PRESETS[name]
    animation = load(canim, data)
    want = core_animation.to_dict(animation)
    assert saved(canim) == want  # short decimals survive float32 exactly
    assert_json_close(core_animation.to_dict(core_animation.from_dict(preset_conversion.settings_to_dict(canim))), want)
    assert canim.loop == animation.loop_mode and canim.repeat == animation.repeat
    if animation.path_frame is not None:
        for field_name in core_animation.PATH_FRAME_FIELDS:
            got = getattr(canim, field_name)
            assert (tuple(got) if field_name == "up" else got) == pytest.approx(
                getattr(animation.path_frame, field_name)
            )


@pytest.mark.parametrize("name", list(PRESETS))
def test_a_preset_loads_and_saves_through_the_operators(canim, user_presets, tmp_path, name):
    assert_saves_as_loaded(user_presets, tmp_path, PRESETS[name])


def test_loop_true_loads_as_cycle_and_saves_as_true(canim):
    load(canim, LEGACY_LOOP)
    assert canim.loop == "cycle" and canim.repeat == 1
    written = preset_conversion.settings_to_dict(canim)
    assert written["loop"] is True and "repeat" not in written
    assert saved(canim)["loop"] is True and saved(canim)["version"] == 1


def test_shipped_presets_with_the_new_options_round_trip(canim):
    """Any shipped preset on follow_path or a new loop mode (crawling_bug, loop_the_loop, a ping-pong platform, once
    they ship) round-trips too; every shipped one does in test_addon."""
    found = []
    for path in core_animation.preset_files(core_animation.shipped_presets_dir()):
        animation = core_animation.load(path)
        if (
            animation.rotation_mode != "follow_path"
            and animation.loop_mode in ("none", "cycle")
            and animation.repeat == 1
        ):
            continue
        found.append(path.name)
        preset_conversion.apply_animation(canim, animation)
        assert_json_close(saved(canim), core_animation.to_dict(animation), path.name)
    if not found:
        pytest.skip("no shipped preset uses follow_path, ping_pong, offset or repeat yet")


def test_what_does_not_apply_is_not_written(canim):
    load(canim, FOLLOW_OFFSET)
    canim.rotation_mode = "squad"  # the path-frame options stay in the panel, out of the preset
    canim.loop = "none"  # the repeat too
    written = preset_conversion.settings_to_dict(canim)
    assert set(written["rotation"]) == {"interpolation", "euler_order"}
    assert "repeat" not in written and written["loop"] is False
    assert preset_conversion.animation_from_settings(canim).path_frame is None
    canim.rotation_mode, canim.loop = "follow_path", "offset"  # back: as they were
    assert saved(canim) == core_animation.to_dict(core_animation.from_dict(copy.deepcopy(FOLLOW_OFFSET)))


# --------------------------------------------------------------------------------------------------------------------
# Disabled with the reason


def test_repeat_needs_a_loop(canim):
    load(canim, PING_PONG)
    canim.loop = "none"
    layout = tree(panel.VIEW3D_PT_canim_curves)
    assert not layout.drawn("repeat").enabled
    refusal = "repeats a loop: give loop cycle, ping_pong or offset"  # the loader's words
    assert layout.texts().count(capitalised(refusal)) == 1
    assert preset_conversion.curve_field_reasons(canim)["repeat"] == preset_conversion.Reason(refusal, True)
    for mode in ("cycle", "ping_pong", "offset"):
        canim.loop = mode
        layout = tree(panel.VIEW3D_PT_canim_curves)
        assert layout.drawn("repeat").enabled and layout.drawn("repeat").active
        assert capitalised(refusal) not in layout.texts()
        assert preset_conversion.LOOP_NOTES[mode] in layout.texts()


def test_the_path_frame_options_need_follow_path(canim):
    load(canim, FOLLOW_OFFSET)
    for mode in core_animation.ROTATION_MODES:
        canim.rotation_mode = mode
        layout = tree(panel.VIEW3D_PT_canim_curves)
        reasons = preset_conversion.curve_field_reasons(canim)
        for name in core_animation.PATH_FRAME_FIELDS:
            drawn = layout.drawn(name, canim)
            assert drawn is not None, name
            assert drawn.enabled == (mode == "follow_path"), (mode, name)
        refused = f"A path-frame option: needs rotation.interpolation follow_path, not {mode}"
        assert layout.texts().count(refused) == (mode != "follow_path"), "the reason, said once"
        assert all(n in reasons and reasons[n].refused for n in core_animation.PATH_FRAME_FIELDS) == (
            mode != "follow_path"
        )


def test_the_caps_and_offsets_without_effect_are_inactive(canim):
    load(canim, FOLLOW_OFFSET)  # banked, offsets given: everything applies
    layout = tree(panel.VIEW3D_PT_canim_curves)
    assert all(
        layout.drawn(n, canim).enabled and layout.drawn(n, canim).active for n in core_animation.PATH_FRAME_FIELDS
    )
    assert not preset_conversion.curve_field_reasons(canim)
    canim.bank = 0.0
    max_bank = tree(panel.VIEW3D_PT_canim_curves).drawn("max_bank", canim)
    assert max_bank.enabled and not max_bank.active  # no effect, still editable and written
    assert capitalised(preset_conversion.NO_BANK) in tree(panel.VIEW3D_PT_canim_curves).texts()
    assert preset_conversion.settings_to_dict(canim)["rotation"]["max_bank"] == 30.0
    load(canim, LOOP_THE_LOOP)  # no key turns the avatar: no offsets
    offsets = tree(panel.VIEW3D_PT_canim_curves).drawn("offset_interpolation", canim)
    assert offsets.enabled and not offsets.active
    assert preset_conversion.curve_field_reasons(canim)["offset_interpolation"] == preset_conversion.Reason(
        preset_conversion.NO_OFFSETS, False
    )


def test_the_minimal_frame_says_the_up_sets_only_the_start(canim):
    load(canim, LOOP_THE_LOOP)
    layout = tree(panel.VIEW3D_PT_canim_curves)
    up = layout.drawn("up", canim)
    assert up.enabled and up.active  # used: the start's reference
    assert preset_conversion.MINIMAL_UP_NOTE in layout.texts()
    canim.frame = "up"
    assert preset_conversion.MINIMAL_UP_NOTE not in tree(panel.VIEW3D_PT_canim_curves).texts()
    canim.frame, canim.rotation_mode = "minimal", "slerp"  # no Follow Path: the refusal, not the note
    assert preset_conversion.MINIMAL_UP_NOTE not in tree(panel.VIEW3D_PT_canim_curves).texts()


def test_follow_path_with_ping_pong_shows_the_loaders_refusal(canim):
    load(canim, FOLLOW_OFFSET)
    assert not tree(panel.VIEW3D_PT_canim_curves).texts("ERROR")
    canim.avatar = bpy.data.objects.new("avatar", None)
    canim.id_data.collection.objects.link(canim.avatar)
    canim.loop = "ping_pong"
    shown = tree(panel.VIEW3D_PT_canim_curves).texts("ERROR")
    error = bake_error()
    refusal = "loop: ping_pong with follow_path would turn the avatar round in one frame at each end; use cycle"
    assert error == f"cannot bake: {refusal}"
    assert "would turn the avatar round in one frame at each end" in error
    assert shown == [capitalised(error)]  # the Curves panel says what the bake reports, in the same words
    with pytest.raises(core_animation.PresetError) as info:
        preset_conversion.animation_from_settings(canim)
    assert preset_conversion.panel_error(info.value) == refusal
    canim.rotation_mode = "slerp"
    assert not tree(panel.VIEW3D_PT_canim_curves).texts("ERROR")
    assert bpy.ops.canim.bake() == {"FINISHED"}


@pytest.mark.parametrize("name", ["follow_offset", "platform"])
def test_every_panel_draws_for_every_loop_and_rotation_mode(canim, name):
    load(canim, PRESETS[name])
    panels = [cls for cls in panel.CLASSES if issubclass(cls, bpy.types.Panel)]
    for loop, mode, frame in itertools.product(
        core_animation.LOOP_MODES, core_animation.ROTATION_MODES, path_frames.FRAMES
    ):
        canim.loop, canim.rotation_mode, canim.frame = loop, mode, frame
        for cls in panels:
            draw(cls)
            tree(cls)
        curves = tree(panel.VIEW3D_PT_canim_curves)
        for field_name in ("loop", "repeat", "rotation_mode", *core_animation.PATH_FRAME_FIELDS):
            assert curves.drawn(field_name, canim) is not None, field_name
        assert bool(curves.texts("ERROR")) == (loop == "ping_pong" and mode == "follow_path")
    for key_index in range(len(canim.keys)):  # the key box's seam rules follow the cycle only
        canim.key_index = key_index
        for loop in core_animation.LOOP_MODES:
            canim.loop = loop
            tree(panel.VIEW3D_PT_canim_keys)
            seam = any(
                t.startswith("In a loop the last key is the seam") for t in tree(panel.VIEW3D_PT_canim_keys).texts()
            )
            assert seam == (loop == "cycle" and key_index == len(canim.keys) - 1)


# --------------------------------------------------------------------------------------------------------------------
# Bake and guides from the panel


@pytest.mark.parametrize("key_mode", ["sampled", "exact"])
@pytest.mark.parametrize("name", ["follow_offset", "loop_the_loop", "platform"])
def test_the_panels_bake_plays_the_cores_samples(canim, key_mode, name):
    data = PRESETS[name]
    direct = core_motion.compile(core_animation.from_dict(copy.deepcopy(data)))
    load(canim, data)
    canim.key_mode = key_mode
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    assert bpy.ops.canim.bake() == {"FINISHED"}
    obj, scene = canim.avatar, canim.id_data
    samples = direct.sample_frames()
    frames = samples["interpolating"].frame
    assert frames[-1] * 1.0 == pytest.approx(direct.animation.clip_end * direct.animation.fps)  # every cycle
    for variant in core_animation.VARIANTS:
        assert bpy.ops.canim.set_playing(variant=variant) == {"FINISHED"}
        want = samples[variant]
        got = {"location": [], "rotation": []}
        for frame in frames:
            scene.frame_set(int(frame))
            got["location"].append(tuple(obj.location))
            got["rotation"].append(tuple(obj.rotation_quaternion))
        np.testing.assert_allclose(got["location"], want.location, atol=BAKE_TOL, err_msg=variant)
        dots = np.abs(np.sum(np.array(got["rotation"]) * want.rotation, axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=BAKE_TOL, err_msg=variant)


def _segments(obj) -> np.ndarray:
    """A curve object's 2-point splines, ``(m, 2, 3)``."""
    found = []
    for spline in obj.data.splines:
        co = np.empty(len(spline.points) * 4)
        spline.points.foreach_get("co", co)
        found.append(co.reshape(-1, 4)[:, :3])
    return np.array(found)


def frame_objects(scene, name) -> dict:
    collection = guides.guides_collection(scene)
    if collection is None:
        return {}
    return {
        axis: collection.objects.get(f"{guides.GUIDES_PREFIX}.frame_{axis}.{name}") for axis in guides.FRAME_AXIS_NAMES
    }


def test_the_guides_draw_the_path_frame_when_toggled(canim):
    animation = load(canim, FOLLOW_OFFSET)
    scene = canim.id_data
    canim.show_guides = True
    assert all(obj is None for obj in frame_objects(scene, animation.name).values())
    before = {o.name for o in guides.guides_collection(scene).all_objects}
    canim.show_frames = True  # redraws, now with the path frame
    drawn = frame_objects(scene, animation.name)
    assert all(obj is not None for obj in drawn.values())
    numbers, want = guides.frame_axes(preset_conversion.animation_from_settings(canim))
    assert len(numbers) > 10 and numbers[-1] == 108  # along every cycle of the offset loop, to its last frame
    for axis, obj in drawn.items():
        np.testing.assert_allclose(_segments(obj), want[axis], atol=POINT_TOL)
        assert export.is_guide(obj) and obj.show_in_front
        assert obj.active_material.name == f"{guides.GUIDES_PREFIX}.frame_{axis}"
    colours = [tuple(obj.color)[:3] for obj in drawn.values()]
    assert len(set(colours)) == 3 and not set(colours) & {tuple(np.float32(c)) for c in COLOURS.values()}
    # The drawn axes are the baked avatar's: the forward axis -X as follow_path turns it, from the core's samples.
    samples = core_motion.compile(animation).sample_frames()["interpolating"]
    at = np.searchsorted(samples.frame, numbers)
    length = np.linalg.norm(want["forward"][0, 1] - want["forward"][0, 0])
    forward = rotations.rotate_vectors(samples.rotation[at], np.array([-1.0, 0.0, 0.0])) * length
    np.testing.assert_allclose(want["forward"][:, 1] - want["forward"][:, 0], forward, atol=1e-9)
    np.testing.assert_allclose(want["forward"][:, 0], samples.location[at], atol=1e-12)
    canim.show_frames = False  # and go again
    assert {o.name for o in guides.guides_collection(scene).all_objects} == before
    canim.show_frames = True
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    assert bpy.ops.canim.bake() == {"FINISHED"}  # a re-bake redraws them with the guides
    assert all(obj is not None for obj in frame_objects(scene, animation.name).values())


def test_without_follow_path_the_frame_is_the_avatars_y_and_z(canim):
    animation = load(canim, PING_PONG)
    numbers, axes = guides.frame_axes(animation, every=1, length=1.0)
    samples = core_motion.compile(animation).sample_frames()["interpolating"]
    np.testing.assert_array_equal(numbers, samples.frame)
    for axis, local in (("forward", (0, 1, 0)), ("up", (0, 0, 1)), ("side", (1, 0, 0))):
        np.testing.assert_allclose(
            axes[axis][:, 1] - axes[axis][:, 0],
            rotations.rotate_vectors(samples.rotation, np.array(local, float)),
            atol=1e-12,
        )


def test_with_follow_path_the_forward_axis_runs_along_the_path(canim):
    """No offsets, no bank: the drawn forward axis is the path's tangent; forward Z takes local +Y as its up."""
    animation = load(canim, LOOP_THE_LOOP)
    motion = core_motion.compile(animation)
    numbers, axes = guides.frame_axes(motion, length=1.0)
    curve = motion.curves["interpolating"]
    times = numbers / animation.fps
    tangent = curve.velocity(times % animation.duration)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    np.testing.assert_allclose(axes["forward"][:, 1] - axes["forward"][:, 0], tangent, atol=1e-6)
    up = axes["up"][:, 1] - axes["up"][:, 0]
    np.testing.assert_allclose(np.sum(up * tangent, axis=1), 0.0, atol=1e-6)  # a frame: up across the path
    samples = motion.sample_frames()["interpolating"]
    at = np.searchsorted(samples.frame, numbers)
    np.testing.assert_allclose(
        up, rotations.rotate_vectors(samples.rotation[at], np.array([0.0, 1.0, 0.0])), atol=1e-12
    )


def test_the_path_frame_is_excluded_from_exports(canim, tmp_path):
    load(canim, FOLLOW_OFFSET)
    canim.show_frames = True
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    assert bpy.ops.canim.bake() == {"FINISHED"}
    canim.show_guides = True
    axes = [obj for obj in frame_objects(canim.id_data, canim.name).values() if obj is not None]
    assert len(axes) == 3
    for obj in axes:
        assert obj.name in guides.guides_collection(canim.id_data).all_objects
        obj.hide_select = False
        obj.select_set(True)  # tempt the exporter
    path = export.export_glb(tmp_path / "follow.glb", [canim.avatar, *axes])
    from fixtures import readers

    doc, _ = readers.load_glb(path)
    names = [n.get("name", "") for n in doc["nodes"]]
    assert canim.avatar.name in names
    assert not [n for n in names if n.startswith(guides.GUIDES_PREFIX)], names
    assert guides.guides_collection(canim.id_data).hide_render
