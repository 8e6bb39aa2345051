"""The panel's key editor for preset format version 2 (issue 11): each key's segment (curve / linear / step), tangent,
velocities (both sides or broken), scale velocity, TCB and easing with its parameters. Fields that do not apply are
greyed out with the reason under them (disabled and left out where the loader refuses them, inactive where they have
no effect); the bake from the panel plays what the core samples; the guides mark corners and steps."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from fixtures.panel import assert_json_close, assert_saves_as_loaded, draw, list_row, load, saved  # noqa: E402
from test_addon import V2  # noqa: E402

from canned_animations.blender import guides  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import easing as core_easing  # noqa: E402
from canned_animations.core import library  # noqa: E402
from canned_animations.core import motion as core_motion  # noqa: E402
from canned_animations.ui import items, panel, preset_conversion, properties  # noqa: E402

pytestmark = pytest.mark.blender

#: Where the baked avatar is vs the core's sample (float32 keys and values), metres / scale factors / quaternion units.
BAKE_TOL = 2e-5

# A loop through the keys with the monotone family: velocities (allowed with it), an explicit "auto" tangent,
# a linear segment, an eased default.
MONOTONE_LOOP = {
    "format": "canned-animation",
    "version": 2,
    "name": "monotone_loop",
    "fps": 24,
    "loop": True,
    "position": {"interpolating": "monotone", "approximating": "bezier"},
    "timing": {"easing": "sine_in_out"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0], "velocity": [1, 0, 0], "easing": "linear"},
        {"time": 1.0, "location": [1, 1, 0], "tangent": "auto", "easing": "linear"},
        {"time": 2.0, "location": [2, 0, 1], "interpolation": "linear", "scale": [2, 2, 2]},
        {"time": 3.0, "location": [1, -1, 0], "easing": {"kind": "elastic_in_out", "period": 0.5}},
        {"time": 4.0, "location": [0, 0, 0], "scale": [1, 1, 1], "easing": "linear"},
    ],
}
# Natural takes no per-key tangent but "auto"; steps are fine with it.
NATURAL = {
    "format": "canned-animation",
    "version": 2,
    "name": "natural_steps",
    "position": {"interpolating": "natural"},
    "keys": [
        {"time": 0.0, "location": [0, 0, 0], "tangent": "auto"},
        {"time": 0.5, "location": [1, 1, 0], "interpolation": "step"},
        {"time": 1.25, "location": [2, 0, 1], "scale_velocity": [1, 0, 0]},
        {"time": 2.0, "location": [3, 1, 0]},
    ],
}
PRESETS = {"v2": V2, "monotone_loop": MONOTONE_LOOP, "natural": NATURAL}


# --------------------------------------------------------------------------------------------------------------------
# A layout that remembers, per drawn property and label, whether its containers are enabled and active


class _Tree:
    def __init__(self, parent=None):
        self.parent = parent
        self.enabled = True
        self.active = True
        self.root = parent.root if parent is not None else self
        if parent is None:
            self.props, self.labels = [], []

    def _child(self, *_args, **_kwargs):
        return _Tree(self)

    row = column = box = split = _child

    def panel(self, *_args, **_kwargs):
        """A layout panel (collapsible section), drawn open: its header and body."""
        return self._child(), self._child()

    def _state(self):
        enabled = active = True
        node = self
        while node is not None:
            enabled, active = enabled and node.enabled, active and node.active
            node = node.parent
        return enabled, active

    def prop(self, data, name, *_args, text=None, **_kwargs):
        enabled, active = self._state()
        self.root.props.append(SimpleNamespace(data=data, name=name, text=text, enabled=enabled, active=active))

    def label(self, *, text="", icon="NONE"):
        self.root.labels.append((text, icon))

    def template_list(self, *_args, **_kwargs):
        pass

    def separator(self, *_args, **_kwargs):
        pass

    def operator(self, *_args, **_kwargs):
        return SimpleNamespace()

    def menu(self, *_args, **_kwargs):
        pass

    def drawn(self, name, data=None):
        """The drawn property ``name`` (of ``data``, when given); None if it was not drawn."""
        found = [p for p in self.props if p.name == name and (data is None or p.data == data)]
        assert len(found) <= 1, f"{name} drawn {len(found)} times"
        return found[0] if found else None

    def texts(self, icon="INFO") -> list[str]:
        return [text for text, line_icon in self.labels if line_icon == icon]


def tree(panel_class, scene=None) -> _Tree:
    layout = _Tree()
    context = SimpleNamespace(
        scene=scene or bpy.context.scene,
        region=SimpleNamespace(width=4000),  # wide: every reason on one line
        preferences=SimpleNamespace(view=SimpleNamespace(ui_scale=1.0)),
    )
    panel_class.draw(SimpleNamespace(layout=layout), context)
    return layout


def key_tree(canim, index) -> _Tree:
    canim.key_index = index
    return tree(panel.VIEW3D_PT_canim_keys)


def capitalised(text: str) -> str:
    return text[:1].upper() + text[1:]


# --------------------------------------------------------------------------------------------------------------------
# Properties and the round trip


def test_the_key_properties_cover_the_format(canim):
    rna = properties.CANIM_PG_key.bl_rna.properties
    assert [i.identifier for i in rna["interpolation"].enum_items] == list(core_animation.SEGMENT_KINDS)
    assert [i.name for i in rna["interpolation"].enum_items] == ["Curve", "Linear", "Step"]
    assert [i.identifier for i in rna["tangent"].enum_items] == list(core_animation.TANGENTS)
    assert [i.name for i in rna["tangent"].enum_items] == [
        "Auto",
        "Clamped",
        "Corner",
        "Blender Auto Clamped",
        "Blender Vector",
    ]
    assert [i.value for i in rna["tangent"].enum_items] == list(range(5))  # the first three keep their numbers
    assert [i.identifier for i in rna["easing"].enum_items] == ["DEFAULT", *core_easing.KINDS]
    settings_rna = properties.CANIM_PG_settings.bl_rna.properties
    assert [i.identifier for i in settings_rna["easing"].enum_items] == list(core_easing.KINDS)
    assert [i.identifier for i in settings_rna["interpolating"].enum_items] == list(
        core_animation.INTERPOLATING_FAMILIES
    )
    # The v1 kinds keep their numbers (a saved .blend stores an enum's number).
    assert [i.value for i in rna["easing"].enum_items][:6] == list(range(6))
    assert rna["velocity"].unit == "VELOCITY" and rna["in_velocity"].unit == "VELOCITY"
    assert rna["velocity"].subtype == "VELOCITY" and rna["velocity"].array_length == 3
    for holder in (rna, settings_rna):
        for name, (default, lo, hi) in items.EASING_PARAMETERS.items():
            prop = holder[f"easing_{name}"]
            assert (prop.default, prop.soft_min, prop.soft_max) == pytest.approx((default, lo, hi))
    assert preset_conversion.easing_parameters("back_in") == ("overshoot",)
    assert preset_conversion.easing_parameters("elastic_in_out") == ("amplitude", "period")
    assert preset_conversion.easing_parameters("quad_in") == preset_conversion.easing_parameters("DEFAULT") == ()


@pytest.mark.parametrize("name", list(PRESETS))
def test_a_v2_preset_round_trips_through_the_panel(canim, name):
    data = PRESETS[name]
    animation = load(canim, data)
    want = core_animation.to_dict(animation)
    assert want["version"] == 2
    got = saved(canim)
    assert got == want  # short decimals survive float32 exactly
    # settings_to_dict itself says what the preset said (normalised as the loader normalises it)
    direct = preset_conversion.settings_to_dict(canim)
    assert_json_close(core_animation.to_dict(core_animation.from_dict(direct)), want)


@pytest.mark.parametrize("name", list(PRESETS))
def test_a_v2_preset_loads_and_saves_through_the_operators(canim, user_presets, tmp_path, name):
    assert_saves_as_loaded(user_presets, tmp_path, PRESETS[name])


def test_the_key_tour_round_trips(canim):
    data = library.shipped_preset("key_tour")
    want = core_animation.to_dict(core_animation.from_dict(copy.deepcopy(data)))
    load(canim, data)
    assert_json_close(saved(canim), want)


def test_loaded_fields_land_in_the_properties(canim):
    load(canim, V2)
    keys = canim.keys
    assert (canim.easing, canim.easing_overshoot) == ("back_out", pytest.approx(1.25))
    assert (keys[0].interpolation, keys[0].interpolation_given) == ("curve", True)
    assert (keys[1].interpolation, keys[1].interpolation_given) == ("curve", False)
    assert (keys[1].tangent, keys[1].tangent_given, keys[1].easing) == ("clamped", True, "back_in_out")
    assert keys[1].easing_overshoot == pytest.approx(2.5)
    assert (keys[2].tangent, keys[2].tangent_given, keys[2].tension_given, keys[2].bias_given) == (
        "auto",
        True,
        True,
        False,
    )
    assert keys[3].use_velocity and not keys[3].velocity_broken
    assert tuple(keys[3].velocity) == pytest.approx((1.5, -0.5, 0.25))
    assert keys[4].velocity_broken and keys[4].use_in_velocity and not keys[4].use_out_velocity
    assert keys[4].use_scale_velocity and tuple(keys[4].scale_velocity) == pytest.approx((0.5, 0.5, -0.25))
    assert keys[5].velocity_broken and keys[5].use_out_velocity and not keys[5].use_in_velocity
    assert (keys[6].easing, keys[6].easing_amplitude, keys[6].easing_period) == (
        "elastic_out",
        pytest.approx(0.75),
        pytest.approx(0.375),
    )
    assert keys[6].easing_overshoot == pytest.approx(core_easing.PARAMETERS["back"]["overshoot"][0])
    assert (keys[7].interpolation, keys[8].interpolation, keys[9].tangent) == ("step", "linear", "corner")
    assert keys[11].easing == "DEFAULT" and keys[11].rotation_input == "HOLD"


def test_editing_marks_fields_given_and_a_default_choice_unmarks_them(canim):
    load(canim, V2)
    key = canim.keys[12]  # the last key: nothing v2 given
    other = canim.keys[10]
    other.tangent = "corner"
    assert other.tangent_given
    other.tangent = "auto"  # the user's default choice is "not given"
    assert not other.tangent_given
    other.continuity = 0.5  # editing a TCB value gives it (its tick shows it)
    assert other.continuity_given
    other.interpolation = "step"
    assert other.interpolation_given
    entry = preset_conversion.settings_to_dict(canim)["keys"][10]
    assert entry["interpolation"] == "step" and entry["continuity"] == 0.5 and "tangent" not in entry
    # An easing with default parameters is its name; changed parameters make the object form.
    other.easing = "back_in"
    assert preset_conversion.settings_to_dict(canim)["keys"][10]["easing"] == "back_in"
    other.easing_overshoot = 3.0
    assert preset_conversion.settings_to_dict(canim)["keys"][10]["easing"] == {"kind": "back_in", "overshoot": 3.0}
    assert "interpolation" not in preset_conversion.settings_to_dict(canim)["keys"][12]
    key.interpolation = "linear"  # the last key starts no segment: refused, left out
    assert "interpolation" not in preset_conversion.settings_to_dict(canim)["keys"][12]


def test_a_broken_velocity_side_by_side(canim):
    load(canim, V2)
    key = canim.keys[9]  # a corner key: give it a broken velocity instead
    key.use_velocity, key.velocity_broken = True, True
    assert "velocity" not in preset_conversion.settings_to_dict(canim)["keys"][9]
    assert "in_velocity" not in preset_conversion.settings_to_dict(canim)["keys"][9]
    assert "Broken: tick In, Out or both" in key_tree(canim, 9).texts()
    key.use_out_velocity, key.out_velocity = True, (0.5, 0.0, 0.0)
    entry = preset_conversion.settings_to_dict(canim)["keys"][9]
    assert entry["out_velocity"] == [0.5, 0.0, 0.0] and "in_velocity" not in entry
    assert "tangent" not in entry  # a velocity replaces the tangent (the loader refuses both)
    key.velocity_broken = False
    key.velocity = (0.25, 0.5, 0.0)
    entry = preset_conversion.settings_to_dict(canim)["keys"][9]
    assert entry["velocity"] == [0.25, 0.5, 0.0] and "out_velocity" not in entry


def test_moving_a_key_moves_its_curve_fields(canim):
    load(canim, V2)
    before = preset_conversion.settings_to_dict(canim)["keys"]
    canim.key_index = 3
    assert bpy.ops.canim.key_move(direction="DOWN") == {"FINISHED"}
    after = preset_conversion.settings_to_dict(canim)["keys"]
    for field_name in ("velocity", "easing"):
        assert after[4].get(field_name) == before[3].get(field_name)
    assert after[3].get("in_velocity") == before[4].get("in_velocity")
    assert after[3]["scale_velocity"] == before[4]["scale_velocity"]
    assert [k["time"] for k in after] == [k["time"] for k in before]


# --------------------------------------------------------------------------------------------------------------------
# Fields that do not apply: greyed out with the reason


def _keys(canim, family, *, loop=False):
    """The V2 keys in the panel under ``family`` (the panel holds what the loader would refuse for it)."""
    load(canim, V2)
    canim.interpolating = family
    canim.loop = "cycle" if loop else "none"


@pytest.mark.parametrize("family", core_animation.INTERPOLATING_FAMILIES)
def test_tcb_needs_kochanek_bartels(canim, family):
    _keys(canim, family)
    layout = key_tree(canim, 6)
    tension = layout.drawn("tension", canim.keys[6])
    if family == "kochanek_bartels":
        assert tension.enabled and tension.active
        assert "tcb" not in preset_conversion.key_field_reasons(canim, 6)
        assert preset_conversion.settings_to_dict(canim)["keys"][6]["bias"] == -0.5
        assert not preset_conversion.unused_key_fields(canim)
        return
    assert not tension.enabled and not layout.drawn("bias_given", canim.keys[6]).enabled
    refusal = f"per-key TCB needs kochanek_bartels (position.interpolating is {family})"  # the loader's words
    assert preset_conversion.key_field_reasons(canim, 6)["tcb"] == preset_conversion.Reason(refusal, True)
    assert "Per-key TCB needs kochanek_bartels" in layout.texts()  # said briefly (panel.brief)
    assert not set(core_animation.TCB) & set(
        preset_conversion.settings_to_dict(canim)["keys"][6]
    )  # left out, not refused
    # The Curves panel says which keys keep TCB it will not use.
    curves = draw(panel.VIEW3D_PT_canim_curves).text("INFO")
    assert f"Not used on keys 3, 7: {refusal}" in curves


@pytest.mark.parametrize("family", core_animation.INTERPOLATING_FAMILIES)
def test_tangent_and_velocity_per_family(canim, family):
    _keys(canim, family)
    clamped, velocity = key_tree(canim, 1), key_tree(canim, 3)
    tangent = clamped.drawn("tangent", canim.keys[1])
    use_velocity = velocity.drawn("use_velocity", canim.keys[3])
    vector = velocity.drawn("velocity", canim.keys[3])
    entries = preset_conversion.settings_to_dict(canim)["keys"]
    if family == "natural":
        assert not tangent.enabled and not use_velocity.enabled and not vector.enabled
        natural = "Natural takes its tangents from the whole curve"  # the loader's claim (panel.brief)
        assert natural in clamped.texts() and natural in velocity.texts()
        assert "tangent" not in entries[1] and "velocity" not in entries[3]
        assert entries[2]["tangent"] == "auto"  # an explicit auto is natural's own: the loader takes it
    elif family == "monotone":
        assert not tangent.enabled and use_velocity.enabled and vector.enabled
        assert "Monotone clamps every key's tangent already" in clamped.texts()
        assert "tangent" not in entries[1] and entries[3]["velocity"] == [1.5, -0.5, 0.25]
    else:
        assert tangent.enabled and tangent.active and use_velocity.enabled
        assert entries[1]["tangent"] == "clamped" and entries[3]["velocity"] == [1.5, -0.5, 0.25]
    # A velocity replaces the tangent, whatever the family.
    assert not velocity.drawn("tangent", canim.keys[3]).enabled
    if family not in ("natural", "monotone"):
        assert "A velocity replaces the tangent: give one or the other" in velocity.texts()


@pytest.mark.parametrize("family", core_animation.INTERPOLATING_FAMILIES)
def test_what_the_panel_sends_the_loader_takes(canim, family):
    """Whatever the family, the panel leaves out what the loader would refuse for it: the V2 keys validate."""
    _keys(canim, family)
    animation = preset_conversion.animation_from_settings(canim)
    assert animation.interpolating == family
    core_motion.compile(animation).sample_frames()


def test_the_last_key_starts_no_segment(canim):
    load(canim, V2)
    layout = key_tree(canim, 12)
    assert not layout.drawn("interpolation", canim.keys[12]).enabled
    easing = layout.drawn("easing", canim.keys[12])
    assert easing.enabled and not easing.active  # accepted by the loader, but no segment uses it
    reasons = preset_conversion.key_field_reasons(canim, 12)
    assert reasons["interpolation"] == preset_conversion.Reason(
        "the last key starts no segment (interpolation shapes the segment after a key)", True
    )  # the loader's words; the sidebar says them without the parenthesis (panel.brief), once for both fields
    assert "The last key starts no segment" in layout.texts()
    inner = key_tree(canim, 11)
    assert inner.drawn("interpolation", canim.keys[11]).enabled and inner.drawn("easing", canim.keys[11]).active
    assert not any(text.startswith("The last key starts no segment") for text in inner.texts())


def test_a_step_has_no_easing_and_straight_segments_take_their_chords(canim):
    load(canim, V2)
    step = key_tree(canim, 7)
    easing = step.drawn("easing", canim.keys[7])
    assert easing.enabled and not easing.active
    assert "A step holds the pose until the next key: no easing" in step.texts()
    # Key 9 sits between a linear segment and a curve: its in side is the chord, the tangent still shapes the curve.
    reasons = preset_conversion.key_field_reasons(canim, 9)
    assert not reasons["in_velocity"].refused  # inactive: given, the loader would refuse what the chord would lose
    assert "(key 9 to key 10)" in reasons["in_velocity"].text  # the loader's refusal of an in velocity here
    assert "tangent" not in reasons
    # Key 8 sits between a step and a linear segment: no curve side at all.
    reasons = preset_conversion.key_field_reasons(canim, 8)
    assert (
        reasons["tangent"].text.startswith("the segments at this key are straight") and not reasons["tangent"].refused
    )
    # Open ends: nothing arrives at the first key, nothing leaves the last.
    first = preset_conversion.key_field_reasons(canim, 0)["in_velocity"]
    assert first == preset_conversion.Reason(
        "nothing arrives at the first key of an open path (loop it, or give out_velocity)", True
    )
    last = preset_conversion.key_field_reasons(canim, 12)["out_velocity"]
    assert last.refused and last.text.startswith("nothing leaves the last key of an open path")


def test_in_a_loop_the_seam_takes_the_first_keys_controls(canim):
    load(canim, MONOTONE_LOOP)
    last = len(canim.keys) - 1
    canim.keys[last].use_scale_velocity = True
    layout = key_tree(canim, last)
    assert not layout.drawn("tangent", canim.keys[last]).enabled  # monotone's refusal comes first
    for name in ("use_velocity", "use_scale_velocity", "tension"):
        drawn = layout.drawn(name, canim.keys[last])
        assert not (drawn.enabled and drawn.active), name
    assert layout.drawn("use_velocity", canim.keys[last]).enabled  # no effect, but editable
    assert any(text.startswith("In a loop the last key is the seam") for text in layout.texts())
    assert "scale_velocity" in preset_conversion.settings_to_dict(canim)["keys"][last]  # no effect, still as given
    # The loop's first key arrives by the seam: its in side is a curve, not an open end.
    assert "in_velocity" not in preset_conversion.key_field_reasons(canim, 0)


def test_a_velocity_beside_an_easing_shows_the_loaders_refusal(canim):
    load(canim, V2)
    canim.avatar = bpy.data.objects.new("avatar", None)
    canim.id_data.collection.objects.link(canim.avatar)
    assert not key_tree(canim, 3).texts("ERROR")
    canim.keys[2].easing = "quad_out"  # the segment arriving at the velocity key
    shown = key_tree(canim, 3).texts("ERROR")
    with pytest.raises(RuntimeError) as info:
        bpy.ops.canim.bake()
    bake_error = str(info.value).strip().removeprefix("Error: ")
    assert bake_error.startswith("cannot bake: key 4.velocity: an explicit velocity is the final motion's")
    assert shown == [capitalised(bake_error)]  # the key's box says what the bake reports, in the same words
    # Constant speed: no velocities or steps with it.
    canim.keys[2].easing = "linear"
    canim.constant_speed = True
    assert key_tree(canim, 7).texts("ERROR") == [
        "Cannot bake: key 8.interpolation: position.constant_speed re-times the whole path: no velocities or steps "
        "with it"
    ]


# --------------------------------------------------------------------------------------------------------------------
# Every panel draws for every family and every kind of key


@pytest.mark.parametrize("loop", [False, True], ids=["open", "loop"])
@pytest.mark.parametrize("family", core_animation.INTERPOLATING_FAMILIES)
def test_every_panel_draws_for_every_family_and_key(canim, family, loop):
    load(canim, MONOTONE_LOOP if loop else V2)
    canim.interpolating = family
    panels = [cls for cls in panel.CLASSES if issubclass(cls, bpy.types.Panel)]
    for index in range(len(canim.keys)):
        canim.key_index = index
        key = canim.keys[index]
        for broken in (False, True):
            key.use_velocity = key.velocity_broken = broken
            for cls in panels:
                draw(cls)
                tree(cls)
            assert list_row(canim, index)[0] == str(index + 1)
    for kind in core_easing.KINDS:  # every easing kind, with its parameters where it has them
        canim.easing = canim.keys[0].easing = kind
        curves, keys = tree(panel.VIEW3D_PT_canim_curves), key_tree(canim, 0)
        for name in items.EASING_PARAMETERS:
            shown = name in preset_conversion.easing_parameters(kind)
            assert (curves.drawn(f"easing_{name}", canim) is not None) == shown
            assert (keys.drawn(f"easing_{name}", canim.keys[0]) is not None) == shown


def test_the_key_list_shows_how_a_key_shapes_the_curve(canim):
    load(canim, V2)
    icons = []
    for index in range(len(canim.keys)):
        layout = draw_item(canim, index)
        icons.append(layout[-1][1] if layout[-1][0] == "" else None)
    assert icons[1] == "HANDLE_AUTOCLAMPED" and icons[3] == "HANDLE_ALIGNED" and icons[4] == "HANDLE_FREE"
    assert icons[7] == "IPO_CONSTANT" and icons[8] == "IPO_LINEAR" and icons[9] == "HANDLE_VECTOR"


def draw_item(canim, index):
    from fixtures.panel import _Layout

    layout = _Layout()
    ui_list = SimpleNamespace(layout_type="DEFAULT")
    panel.CANIM_UL_keys.draw_item(ui_list, bpy.context, layout, canim, canim.keys[index], 0, canim, "key_index", index)
    return layout.labels


# --------------------------------------------------------------------------------------------------------------------
# Bake and guides from the panel


@pytest.mark.parametrize("key_mode", ["sampled", "exact"])
@pytest.mark.parametrize("name", ["v2", "monotone_loop", "key_tour"])
def test_the_panels_bake_plays_the_cores_samples(canim, key_mode, name):
    data = library.shipped_preset("key_tour") if name == "key_tour" else PRESETS[name]
    direct = core_motion.compile(core_animation.from_dict(copy.deepcopy(data)))
    load(canim, data)
    canim.key_mode = key_mode
    assert bpy.ops.canim.avatar_create() == {"FINISHED"}
    assert bpy.ops.canim.bake() == {"FINISHED"}
    obj, scene = canim.avatar, canim.id_data
    fps = direct.animation.fps
    # The last frame is left out: the core holds a final step's start there, Blender's CONSTANT key the last key.
    frames = direct.sample_frames()["interpolating"].frame[:-1]
    for variant in core_animation.VARIANTS:
        assert bpy.ops.canim.set_playing(variant=variant) == {"FINISHED"}
        want = direct.sample(frames / fps)[variant]
        got = {"location": [], "rotation": [], "scale": []}
        for frame in frames:
            scene.frame_set(int(frame))
            got["location"].append(tuple(obj.location))
            got["rotation"].append(tuple(obj.rotation_quaternion))
            got["scale"].append(tuple(obj.scale))
        np.testing.assert_allclose(got["location"], want.location, atol=BAKE_TOL, err_msg=variant)
        np.testing.assert_allclose(got["scale"], want.scale, atol=BAKE_TOL, err_msg=variant)
        dots = np.abs(np.sum(np.array(got["rotation"]) * want.rotation, axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=BAKE_TOL, err_msg=variant)


def test_the_guides_toggle_marks_corners_and_steps(canim):
    load(canim, V2)
    canim.show_guides = True
    assert canim.guides_error == ""
    collection = guides.guides_collection(canim.id_data)
    names = {o.name for o in collection.all_objects}
    assert {f"CANIM_guides.corners.{V2['name']}", f"CANIM_guides.steps.{V2['name']}"} <= names
    assert {f"CANIM_guides.jumps.{V2['name']}.{variant}" for variant in core_animation.VARIANTS} <= names
    kinds = guides.key_kinds(preset_conversion.animation_from_settings(canim))
    assert [i for i, kind in enumerate(kinds) if kind == "step"] == [7]
    assert kinds[9] == "corner"  # the corner tangent
    assert kinds[8] == "smooth"  # it ends a step: a jump lands there, no kink
