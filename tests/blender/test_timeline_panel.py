"""The Timeline sub-panel (ui.timeline_ui) in the bpy module: clips added from the Library and from presets,
reordered and removed; the timeline preset the panel writes, validated by the loader, refusals named by clip and
field; Bake (and As NLA Strips) against the core's composition; Live; the guides of the composed path."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from canned_animations.blender import compat, guides, nla  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library as core_library  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.ui import library as library_ui  # noqa: E402
from canned_animations.ui import timeline_ui  # noqa: E402

pytestmark = pytest.mark.blender

#: The baked float32 keys against the core's samples (metres).
BAKE_TOL = 1e-4


@pytest.fixture
def timeline(canim):
    scene = bpy.context.scene
    canim.name = "layered"
    return scene.canim_timeline


def add_generator(name: str, **values):
    scene = bpy.context.scene
    scene.canim_library.generator = name
    for param, value in values.items():
        setattr(scene.canim_library, library_ui.prop_name(name, param), value)
    assert bpy.ops.canim.timeline_add_generator() == {"FINISHED"}
    return scene.canim_timeline.clips[-1]


def three_clips():
    """hover, spin combined at half influence from hover's start + 0.5 s, the bouncing ball after it, reversed."""
    add_generator("hover", amplitude=0.3)
    spin = add_generator("spin")
    spin.blend, spin.influence, spin.at_mode, spin.at_offset, spin.blend_in = "combine", 0.5, "WITH", 0.5, 0.25
    assert bpy.ops.canim.timeline_add_preset(preset="bouncing_ball") == {"FINISHED"}
    ball = bpy.context.scene.canim_timeline.clips[-1]
    ball.speed, ball.reverse, ball.blend_out = 1.5, True, 0.3
    return bpy.context.scene.canim_timeline


def refusal(operator) -> str:
    with pytest.raises(RuntimeError) as info:
        operator()
    return str(info.value)


def test_add_from_library_copies_the_generator_and_its_values(timeline):
    clip = add_generator("bounce", height=2.5, bounces=3)
    assert clip.source == "GENERATOR" and clip.generator == "bounce"
    values = {p.name: timeline_ui.param_value(p) for p in clip.params}
    generator = core_library.get("bounce")
    assert list(values) == [p.name for p in generator.params]
    assert values["height"] == 2.5 and values["bounces"] == 3
    assert isinstance(values["bounces"], int)
    assert timeline.clip_index == 0
    # The Library changing afterwards leaves the clip as it was added.
    bpy.context.scene.canim_library.bounce__height = 1.0
    assert timeline_ui.param_value(clip.params["height"]) == 2.5
    # Another generator on the clip: its own parameters, at their defaults.
    clip.generator = "spin"
    assert {p.name: timeline_ui.param_value(p) for p in clip.params} == core_library.get("spin").defaults()


def test_add_preset_clips_shipped_and_from_a_file(timeline, tmp_path):
    assert bpy.ops.canim.timeline_add_preset(preset="bouncing_ball") == {"FINISHED"}
    assert timeline.clips[0].source == "PRESET" and timeline.clips[0].preset == "bouncing_ball"
    message = refusal(lambda: bpy.ops.canim.timeline_add_preset(preset="no_such_preset"))
    assert "no shipped preset 'no_such_preset'" in message and "bouncing_ball" in message
    good = tmp_path / "nudge.json"
    good.write_text(
        json.dumps(
            {
                "format": "canned-animation",
                "version": 1,
                "name": "nudge",
                "keys": [{"time": 0, "location": [0, 0, 0]}, {"time": 0.5, "location": [0.2, 0, 0]}],
            }
        )
    )
    assert bpy.ops.canim.timeline_add_preset(filepath=str(good)) == {"FINISHED"}
    assert timeline.clips[1].preset == str(good)
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "canned-animation", "version": 1, "name": "bad", "keys": []}')
    message = refusal(lambda: bpy.ops.canim.timeline_add_preset(filepath=str(bad)))
    assert "cannot add the clip" in message and "bad.json: keys" in message
    assert len(timeline.clips) == 2
    assert timeline_ui.timeline_dict(bpy.context.scene)["timeline"] == [
        {"preset": "bouncing_ball"},
        {"preset": str(good)},
    ]


def test_move_and_remove(timeline):
    for name in ("hover", "spin", "pulse"):
        add_generator(name)
    timeline.clip_index = 0
    assert bpy.ops.canim.timeline_move(direction="DOWN") == {"FINISHED"}
    assert [c.generator for c in timeline.clips] == ["spin", "hover", "pulse"] and timeline.clip_index == 1
    assert "the first clip already" in refusal(
        lambda: (setattr(timeline, "clip_index", 0), bpy.ops.canim.timeline_move(direction="UP"))[1]
    )
    timeline.clip_index = 2
    assert "the last clip already" in refusal(lambda: bpy.ops.canim.timeline_move(direction="DOWN"))
    assert bpy.ops.canim.timeline_move(direction="UP") == {"FINISHED"}
    assert [c.generator for c in timeline.clips] == ["spin", "pulse", "hover"]
    assert bpy.ops.canim.timeline_remove() == {"FINISHED"}
    assert [c.generator for c in timeline.clips] == ["spin", "hover"] and timeline.clip_index == 1
    assert bpy.ops.canim.timeline_remove(index=0) == {"FINISHED"}
    assert bpy.ops.canim.timeline_remove() == {"FINISHED"}
    assert "no clip to remove" in refusal(lambda: bpy.ops.canim.timeline_remove())


def test_the_timeline_preset_the_panel_writes(timeline):
    three_clips()
    clips = timeline.clips
    clips[0].label = "base"
    clips[2].at_mode, clips[2].at_label, clips[2].at_offset = "LABEL", "base", -0.25
    data = timeline_ui.timeline_dict(bpy.context.scene)
    assert data["version"] == 3 and data["name"] == "layered" and data["fps"] == 24.0
    entries = data["timeline"]
    assert entries[0] == {"generator": "hover", "params": {**core_library.get("hover").defaults(), "amplitude": 0.3},
                          "label": "base"}  # fmt: skip
    assert {k: v for k, v in entries[1].items() if k != "params"} == {
        "generator": "spin",
        "at": "<+0.5",
        "blend": "combine",
        "influence": 0.5,
        "blend_in": 0.25,
    }
    assert entries[2] == {"preset": "bouncing_ball", "at": "base-0.25", "blend_out": 0.3, "speed": 1.5, "reverse": True}
    clips[2].at_mode, clips[2].at_time = "TIME", 1.75
    assert timeline_ui.timeline_dict(bpy.context.scene)["timeline"][2]["at"] == 1.75
    # The loader places the clips as the panel says.
    placed = timeline_ui.animation_from_timeline(bpy.context.scene).timeline.clips
    assert [c.start for c in placed] == pytest.approx([0.0, 0.5, 1.75])
    assert [c.blend for c in placed] == ["replace", "combine", "replace"]


def test_bake_is_the_core_composition(timeline):
    three_clips()
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    assert bpy.ops.canim.timeline_bake() == {"FINISHED"}
    scene = bpy.context.scene
    obj = scene.canim.avatar
    assert timeline.report.startswith("baked layered.interpolating and layered.approximating")
    assert not timeline.report_refused
    data = timeline_ui.timeline_dict(scene)
    motion = core_motion.compile(core_animation.from_dict(data, source="test"))
    samples = motion.sample_frames()["interpolating"]
    fcurves = {
        f.array_index: f for f in compat.action_fcurves(obj.animation_data.action, obj) if f.data_path == "location"
    }
    baked = np.array([[fcurves[i].evaluate(frame) for i in range(3)] for frame in samples.frame])
    assert np.abs(baked - samples.location).max() < BAKE_TOL
    assert (scene.frame_start, scene.frame_end) == (int(samples.frame[0]), int(samples.frame[-1]))


def test_bake_as_nla_strips_and_back(timeline):
    three_clips()
    bpy.ops.canim.avatar_create()
    timeline.as_nla = True
    assert bpy.ops.canim.timeline_bake() == {"FINISHED"}
    obj = bpy.context.scene.canim.avatar
    tracks = timeline_ui.timeline_tracks(obj, "layered")
    assert len(tracks) == 3 and all(len(t.strips) == 1 for t in tracks)
    assert [t.strips[0].blend_type for t in tracks] == ["REPLACE", "COMBINE", "REPLACE"]
    assert obj.animation_data.action is None  # the strips play
    assert "layered.interpolating" in bpy.data.actions  # the baked action kept
    assert "3 NLA tracks, one per clip" in timeline.report
    # Once more: the tracks made afresh, never stacked; As NLA off: gone, the baked action plays.
    assert bpy.ops.canim.timeline_bake() == {"FINISHED"}
    assert len(timeline_ui.timeline_tracks(obj, "layered")) == 3
    timeline.as_nla = False
    assert bpy.ops.canim.timeline_bake() == {"FINISHED"}
    assert timeline_ui.timeline_tracks(obj, "layered") == []
    assert obj.animation_data.action.name == "layered.interpolating"


def test_as_nla_refuses_an_euler_avatar(timeline):
    add_generator("hover")
    bpy.ops.canim.avatar_create()
    bpy.context.scene.canim.avatar.rotation_mode = "XYZ"
    timeline.as_nla = True
    message = refusal(lambda: bpy.ops.canim.timeline_bake())
    assert "As NLA Strips" in message and "XYZ" in message
    assert timeline.report_refused


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda c: setattr(c[1], "blend_in", 5.0), "clip 2 (spin): blend_in: blend_in 5 s + blend_out 0 s is longer"),
        (
            lambda c: (setattr(c[1], "at_mode", "LABEL"), setattr(c[1], "at_label", "landing")),
            "clip 2 (spin): at: unknown label 'landing' (labels of the clips before this one: none)",
        ),
        (lambda c: setattr(c[1], "at_mode", "LABEL"), "clip 2 (spin): at: From Label needs the label"),
        (lambda c: setattr(c[0], "label", "Bad Label"), "clip 1 (Bad Label): label: 'Bad Label' must match"),
        (
            lambda c: (setattr(c[0], "label", "twice"), setattr(c[1], "label", "twice")),
            "clip 2 (twice): label: 'twice' labels clip 1 (twice) already",
        ),
        (
            lambda c: (setattr(c[1], "at_mode", "WITH"), setattr(c[1], "at_offset", -1.0)),
            "clip 2 (spin): at: '<-1.0' starts the clip at -1 s",
        ),
        (lambda c: setattr(c[1].params["period"], "number", -2.0), "clip 2 (spin): params.period:"),
        (
            lambda c: (setattr(c[0], "source", "PRESET"), setattr(c[0], "preset", "no_such")),
            "clip 1 (no_such): preset: unknown clip source 'no_such'",
        ),
        (lambda c: setattr(c[0], "source", "PRESET"), "clip 1 ((no preset)): preset: no preset given"),
    ],
)
def test_refusals_name_the_clip_and_field(timeline, change, expected):
    add_generator("hover")
    add_generator("spin")
    bpy.ops.canim.avatar_create()
    change(timeline.clips)
    message = refusal(lambda: bpy.ops.canim.timeline_bake())
    assert f"cannot bake: {expected}" in message, message
    assert timeline.report.startswith(f"cannot bake: {expected}") and timeline.report_refused


def test_no_clips_and_no_avatar(timeline):
    assert "cannot bake: timeline: no clips" in refusal(lambda: bpy.ops.canim.timeline_bake())
    add_generator("hover")
    assert "cannot bake: no avatar" in refusal(lambda: bpy.ops.canim.timeline_bake())


def test_live_re_bakes_after_a_change(timeline, monkeypatch):
    add_generator("hover")
    bpy.ops.canim.avatar_create()
    obj = bpy.context.scene.canim.avatar
    timeline.live = True  # the toggle bakes at once
    assert timeline.report.startswith("Live: 1 clips re-baked") and obj.animation_data.action is not None

    def height():
        fcurve = next(
            f
            for f in compat.action_fcurves(obj.animation_data.action, obj)
            if f.data_path == "location" and f.array_index == 2
        )
        return fcurve.evaluate(1)

    before = height()
    asked = []
    monkeypatch.setattr(bpy.app.timers, "register", lambda fn, first_interval=0.0: asked.append(fn))
    monkeypatch.setattr(bpy.app.timers, "is_registered", lambda fn: fn in asked)
    timeline.clips[0].params["height"].number = 2.0
    timeline.clips[0].influence = 0.9  # two changes of one event: one timer
    assert asked == [timeline_ui._tick]
    assert height() == pytest.approx(before)  # not yet: the timer runs once the event is handled
    asked.pop()()
    expected = timeline_ui.animation_from_timeline(bpy.context.scene)
    z = core_motion.compile(expected).sample_frames()["interpolating"].location[1, 2]
    assert height() == pytest.approx(z, abs=BAKE_TOL) and height() != pytest.approx(before)
    # A refusal leaves the last bake and says why.
    timeline.clips[0].blend_in = 100.0
    asked.pop()()
    assert timeline.report.startswith("Live: cannot bake: clip 1 (hover): blend_in:") and timeline.report_refused
    assert height() == pytest.approx(z, abs=BAKE_TOL)
    # A clip operator re-bakes inside its own step.
    add_generator("spin")
    assert timeline.report.startswith("Live: cannot bake")  # still the refused clip 1
    timeline.clips[0].blend_in = 0.0
    asked.pop()()
    assert timeline.report.startswith("Live: 2 clips re-baked")
    timeline.live = False
    timeline.clips[0].influence = 0.5
    assert asked == []


def test_guides_of_the_composed_path(timeline):
    three_clips()
    bpy.ops.canim.avatar_create()
    timeline.show_guides = True
    collection = guides.guides_collection(bpy.context.scene)
    assert collection is not None
    markers = guides.key_markers_in(bpy.context.scene)
    animation = timeline_ui.animation_from_timeline(bpy.context.scene)
    assert len(markers) == len(animation.keys) and all(m.hide_select for m in markers)
    assert bpy.ops.canim.timeline_bake() == {"FINISHED"}  # a bake redraws them, never stacks them
    assert len(guides.key_markers_in(bpy.context.scene)) == len(animation.keys)
    timeline.show_guides = False
    assert guides.guides_collection(bpy.context.scene) is None or not guides.key_markers_in(bpy.context.scene)


def keyed_object(name: str):
    obj = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    for frame, x in ((1, 0.0), (40, 2.0)):
        obj.location = (x, 0.0, 0.0)
        obj.keyframe_insert("location", frame=frame)
    return obj


def own_keys(obj) -> list:
    action = nla.layered_base(obj)
    return sorted((f.data_path, f.array_index, tuple(tuple(k.co) for k in f.keyframe_points))
                  for f in compat.action_fcurves(action, obj))  # fmt: skip


def test_apply_as_layer_keys_and_timeline(timeline):
    scene = bpy.context.scene
    assert not bpy.ops.canim.apply_as_layer.poll()
    obj = keyed_object("target")
    own = own_keys(obj)
    obj.select_set(True)
    assert bpy.ops.canim.apply_as_layer.poll()
    timeline.layer_source = "TIMELINE"
    assert "cannot apply as layer: timeline: no clips" in refusal(lambda: bpy.ops.canim.apply_as_layer())
    # The key list's animation (the Library's hover), combined over the object's own motion.
    scene.canim_library.generator = "hover"
    assert bpy.ops.canim.library_generate() == {"FINISHED"}
    timeline.layer_source, timeline.layer_blend = "KEYS", "COMBINE"
    assert bpy.ops.canim.apply_as_layer() == {"FINISHED"}
    tracks = {t.name: t for t in obj.animation_data.nla_tracks}
    layer = tracks[f"{nla.LAYER_PREFIX}hover.interpolating"]
    assert layer.strips[0].blend_type == "COMBINE" and own_keys(obj) == own
    assert "hover (keys) as a combine NLA layer on 1 objects: target" in timeline.layer_report
    hover = core_motion.compile(core_animation.from_dict(library_ui.library.get("hover").preset(), source="test"))
    frame = scene.frame_start + 10  # the layer starts at the scene's first frame
    first = hover.animation.keys[0].time
    sampled = hover.sample([first, first + 10 / 24])["interpolating"].location
    scene.frame_set(frame)
    own_x = next(f for f in compat.action_fcurves(nla.layered_base(obj), obj) if f.array_index == 0).evaluate(frame)
    expected = np.array([own_x, 0.0, 0.0]) + sampled[1] - sampled[0]
    assert np.allclose(obj.matrix_world.translation, expected, atol=BAKE_TOL)
    # The timeline's animation, replacing, on two objects; one without an action refuses before any is changed.
    add_generator("spin")
    scene.canim.name = "layered"  # the timeline's name is the panel's (the Library's Generate set it to hover)
    timeline.layer_source, timeline.layer_blend = "TIMELINE", "REPLACE"
    other = keyed_object("target2")
    bare = bpy.data.objects.new("bare", None)
    scene.collection.objects.link(bare)
    for o in (other, bare):
        o.select_set(True)
    message = refusal(lambda: bpy.ops.canim.apply_as_layer())
    assert "cannot apply as layer: bare: has no action of its own" in message
    assert not any(t.name.startswith(f"{nla.LAYER_PREFIX}layered") for t in other.animation_data.nla_tracks)
    bare.select_set(False)
    assert bpy.ops.canim.apply_as_layer() == {"FINISHED"}
    for o in (obj, other):
        strip = o.animation_data.nla_tracks[f"{nla.LAYER_PREFIX}layered.interpolating"].strips[0]
        assert strip.blend_type == "REPLACE"
    assert "layered (timeline) as a replace NLA layer on 2 objects: target, target2" in timeline.layer_report


@pytest.mark.parametrize("name", ["hover_spin", "jump_punch", "crawling_bug_stumble"])
def test_load_a_shipped_timeline_plays_as_the_file(timeline, name):
    assert bpy.ops.canim.timeline_load(preset=name) == {"FINISHED"}
    scene = bpy.context.scene
    shipped = core_animation.load(core_animation.shipped_presets_dir() / f"{name}.json")
    assert scene.canim.name == name and len(timeline.clips) == len(shipped.timeline.clips)
    panel = timeline_ui.animation_from_timeline(scene)
    for ours, theirs in zip(panel.timeline.clips, shipped.timeline.clips, strict=True):
        assert (ours.start, ours.blend, ours.influence, ours.repeat, ours.label) == (
            theirs.start,
            theirs.blend,
            theirs.influence,
            theirs.repeat,
            theirs.label,
        )
    times = np.linspace(shipped.timeline.start, shipped.timeline.end, 97)
    a = core_motion.compile(panel).sample(times)["interpolating"]
    b = core_motion.compile(shipped).sample(times)["interpolating"]
    assert np.abs(a.location - b.location).max() < 1e-9 and np.abs(a.rotation - b.rotation).max() < 1e-9


def test_load_refuses_what_the_panel_cannot_hold(timeline, tmp_path):
    add_generator("hover")
    message = refusal(lambda: bpy.ops.canim.timeline_load(preset="bouncing_ball"))
    assert "bouncing_ball is not a timeline" in message
    inline = tmp_path / "inline.json"
    inline.write_text(
        json.dumps(
            {
                "format": "canned-animation",
                "version": 3,
                "name": "inline",
                "timeline": [
                    {"generator": "hover"},
                    {
                        "animation": {
                            "format": "canned-animation",
                            "version": 1,
                            "name": "nudge",
                            "keys": [{"time": 0, "location": [0, 0, 0]}, {"time": 0.5, "location": [0.2, 0, 0]}],
                        }
                    },
                ],
            }
        )
    )
    assert "clip 2 (nudge) is an inline preset" in refusal(lambda: bpy.ops.canim.timeline_load(filepath=str(inline)))
    assert [c.generator for c in timeline.clips] == ["hover"] and bpy.context.scene.canim.name == "layered"


def test_export_writes_the_timeline_the_panel_bakes(timeline, tmp_path):
    path = tmp_path / "layered.json"
    assert "cannot export: timeline: no clips" in refusal(lambda: bpy.ops.canim.timeline_export(filepath=str(path)))
    three_clips()
    assert bpy.ops.canim.timeline_export(filepath=str(path)) == {"FINISHED"}
    written = core_animation.load(path)
    assert written.timeline.to_dict()["timeline"] == timeline_ui.timeline_dict(bpy.context.scene)["timeline"]
    # and back into an empty panel: the same clips
    timeline.clips.clear()
    assert bpy.ops.canim.timeline_load(filepath=str(path)) == {"FINISHED"}
    assert timeline_ui.timeline_dict(bpy.context.scene)["timeline"] == written.timeline.to_dict()["timeline"]


def _drawn_timeline(width: int, *, opened=None):
    """The Timeline panel drawn into test_sidebar's stand-in layout (its widths and heights at UI scale 1)."""
    import test_sidebar as sidebar

    sidebar.Node.opened = opened
    try:
        root = sidebar.Node("panel")
        context = SimpleNamespace(**vars(sidebar.context_of(width)), selected_objects=[])
        timeline_ui.VIEW3D_PT_canim_timeline.draw(SimpleNamespace(layout=root), context)
    finally:
        sidebar.Node.opened = None
    return sidebar, root


def test_the_panel_fits_the_sidebar(timeline):
    """No label is cut at the sidebar's default widths and the panel fits its height (its Apply as Layer section at
    its default, closed) with any generator's clip active and a bake's report; open, its messages are not cut."""
    sidebar, root = _drawn_timeline(220)
    assert sidebar.cut_labels(root, 220) == []  # empty: the hint
    for name in core_library.GENERATORS:
        add_generator(name)
    assert bpy.ops.canim.timeline_add_preset(preset="bouncing_ball") == {"FINISHED"}
    timeline.clips[-1].at_mode, timeline.clips[-1].at_label = "LABEL", "crawl"
    timeline.report = "baked layered.interpolating and layered.approximating on layered_avatar: 12345 keys, 999 frames"
    timeline.layer_report = "layered (timeline) as a combine NLA layer on 12 objects: Cube, Cube.001, Cube.002 ..."
    for index in range(len(timeline.clips)):
        timeline.clip_index = index
        for width in sidebar.SIDEBAR_WIDTHS:
            sidebar, root = _drawn_timeline(width)
            assert sidebar.cut_labels(root, width) == [], (index, width)
            assert root.height() <= sidebar.SIDEBAR_HEIGHT, (timeline.clips[index].generator, root.height())
            sidebar, root = _drawn_timeline(width, opened={"canim_apply_layer"})
            assert sidebar.cut_labels(root, width) == [], (index, width)
