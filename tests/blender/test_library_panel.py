"""The Library and Apply sub-panels: properties built from the generator registry, Generate through the preset path,
Live re-bakes on a parameter change, Apply to Selected through blender.apply."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import panel as panel_fixtures  # noqa: E402

from canned_animations.blender import compat, guides  # noqa: E402
from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library as core_library  # noqa: E402
from canned_animations.core import placement  # noqa: E402
from canned_animations.ui import apply_ui, library  # noqa: E402

pytestmark = pytest.mark.blender

UNITS = {"m": "LENGTH", "s": "TIME_ABSOLUTE", "m/s": "VELOCITY", "m/s²": "ACCELERATION"}
#: Blender stores float properties as float32.
FLOAT32 = 1e-6


@pytest.fixture
def lib(canim):
    return bpy.context.scene.canim_library


def every_param():
    return [(g, p) for g in core_library.GENERATORS.values() for p in g.params]


def test_one_property_per_generator_parameter(lib):
    rna = lib.bl_rna.properties
    assert [item.identifier for item in rna["generator"].enum_items] == list(core_library.GENERATORS)
    for generator, param in every_param():
        prop = rna[library.prop_name(generator.name, param.name)]
        kind = {bool: "BOOLEAN", int: "INT", float: "FLOAT"}[param.kind]
        assert prop.type == kind, (generator.name, param.name)
        assert getattr(lib, prop.identifier) == pytest.approx(param.default, abs=FLOAT32)
        assert param.description.rstrip(".") in prop.description
        if param.kind is bool:
            continue
        assert param.range_text() in prop.description
        span = param.maximum - param.minimum
        inside = (prop.hard_min - param.minimum) / span, (param.maximum - prop.hard_max) / span
        assert inside[0] == pytest.approx(library.OPEN_END if param.open_min else 0, abs=FLOAT32), param.name
        assert inside[1] == pytest.approx(library.OPEN_END if param.open_max else 0, abs=FLOAT32), param.name
        for end in ("hard_min", "hard_max"):  # the ends as the panel reads them back are accepted
            setattr(lib, prop.identifier, getattr(prop, end))
            param.check(library.params_of(lib, generator)[param.name], end)
        if param.kind is float:
            assert prop.unit == UNITS.get(param.unit, "NONE"), (generator.name, param.name)
        if param.unit in library.LABEL_UNITS:
            assert prop.name.endswith(f"({library.LABEL_UNITS[param.unit]})")


@pytest.mark.parametrize("name", list(core_library.GENERATORS))
def test_generate_fills_the_key_list_as_a_preset_load(canim, lib, name):
    lib.generator = name
    assert bpy.ops.canim.library_generate() == {"FINISHED"}
    want = core_animation.to_dict(core_library.get(name).animation())
    panel_fixtures.assert_json_close(panel_fixtures.saved(canim), want)
    assert canim.last_preset == f"{name} (library)" and not lib.report_refused


def test_generate_takes_the_panels_values(canim, lib):
    lib.generator = "bounce"
    lib.bounce__height = 3.5
    lib.bounce__bounces = 2
    bpy.ops.canim.library_generate()
    want = core_library.get("bounce").animation({"height": 3.5, "bounces": 2})
    panel_fixtures.assert_json_close(panel_fixtures.saved(canim), core_animation.to_dict(want))
    lib.generator = "spin"  # each generator keeps its own values
    assert lib.bounce__height == pytest.approx(3.5)
    lib.generator = "bounce"
    bpy.ops.canim.library_reset()
    assert lib.bounce__height == pytest.approx(2.0) and lib.bounce__bounces == 4


def test_a_refused_combination_is_reported(canim, lib, monkeypatch):
    def build(**_params):
        raise ValueError("the hops overlap")

    real = core_library.get("jump")
    broken = core_library.Generator(real.name, real.description, real.params, build)
    monkeypatch.setattr(library.library, "get", lambda name: broken)
    lib.generator = "jump"
    keys = len(canim.keys)
    with pytest.raises(RuntimeError, match="cannot generate: params: jump: the hops overlap"):
        bpy.ops.canim.library_generate()
    assert len(canim.keys) == keys and lib.report_refused


def avatar_max_z(obj) -> float:
    fcurve = next(
        fc
        for fc in compat.action_fcurves(obj.animation_data.action, obj)
        if fc.data_path == "location" and fc.array_index == 2
    )
    return max(k.co[1] for k in fcurve.keyframe_points)


def test_live_regenerates_and_rebakes_on_a_change(canim, lib):
    lib.generator = "bounce"
    bpy.ops.canim.library_generate()
    bpy.ops.canim.avatar_create()
    bpy.ops.canim.bake()
    obj = canim.avatar
    assert avatar_max_z(obj) == pytest.approx(2.0, abs=0.3)
    lib.live = True
    lib.bounce__height = 6.0  # the update callback: generate, re-bake, guides
    assert avatar_max_z(obj) == pytest.approx(6.0, abs=0.5)
    assert lib.report.startswith("Live: bounce re-baked in") and not lib.report_refused
    assert "generate" in lib.report and "bake" in lib.report
    lib.live = False
    lib.bounce__height = 1.0
    assert avatar_max_z(obj) == pytest.approx(6.0, abs=0.5)  # Live off: nothing re-baked


def test_the_library_panel_draws_the_chosen_generators_parameters(canim, lib):
    lib.generator = "pendulum"
    layout = panel_fixtures.draw(library.VIEW3D_PT_canim_library)
    drawn = [name for name, _text in layout.props]
    assert drawn == ["generator"] + [
        library.prop_name("pendulum", p.name) for p in core_library.get("pendulum").params
    ] + ["live"]
    assert core_library.get("pendulum").description.split()[0] in layout.text("INFO")


# --------------------------------------------------------------------------------------------------------------------
# Apply to Selected


class _Layout(panel_fixtures._Layout):
    def __init__(self):
        super().__init__()
        self.operators = []

    def operator(self, name, *_args, text="", **_kwargs):
        self.operators.append((name, text))
        return SimpleNamespace()


def draw_apply_panel() -> _Layout:
    layout = _Layout()
    context = SimpleNamespace(
        scene=bpy.context.scene,
        selected_objects=bpy.context.selected_objects,
        view_layer=bpy.context.view_layer,
        region=SimpleNamespace(width=2000),
        preferences=SimpleNamespace(view=SimpleNamespace(ui_scale=1.0)),
    )
    apply_ui.VIEW3D_PT_canim_apply.draw(SimpleNamespace(layout=layout), context)
    return layout


def test_apply_to_selected(canim, lib):
    lib.generator = "hover"
    bpy.ops.canim.library_generate()
    scene = bpy.context.scene
    objects = []
    for i, kind in enumerate(("EMPTY", "CURVE")):
        data = bpy.data.curves.new(f"c{i}", "CURVE") if kind == "CURVE" else None
        obj = bpy.data.objects.new(f"Thing{i}", data)
        scene.collection.objects.link(obj)
        obj.select_set(True)
        objects.append(obj)
    options = scene.canim_apply
    options.stagger = 0.5
    options.variant = "both"
    assert bpy.ops.canim.apply_selected() == {"FINISHED"}
    for obj in objects:
        assert obj.animation_data.action.name == f"hover.{obj.name.lower()}.interpolating"
        assert [t.name for t in obj.animation_data.nla_tracks] == ["canim.approximating"]
    assert options.report.startswith("applied hover (relative, interpolating and approximating) to 2 objects")
    layout = draw_apply_panel()
    assert ("canim.apply_selected", "Apply to 2 Selected") in layout.operators
    assert "CHECKMARK" in {icon for _text, icon in layout.labels}


def test_apply_skips_the_selected_key_markers_and_offers_every_order(canim, lib):
    lib.generator = "hover"
    bpy.ops.canim.library_generate()
    canim.show_guides = True
    scene = bpy.context.scene
    marker = next(o for o in scene.objects if o.get(guides.MARKER_PROPERTY) == 0)
    obj = bpy.data.objects.new("Thing", None)
    scene.collection.objects.link(obj)
    for selected in (obj, marker):
        selected.select_set(True)
    assert bpy.ops.canim.apply_selected() == {"FINISHED"}
    assert obj.animation_data.action is not None and marker.animation_data is None
    assert scene.canim_apply.report.endswith(f"; skipped 1 guide ({marker.name})")
    orders = scene.canim_apply.bl_rna.properties["order"].enum_items
    assert [item.identifier for item in orders] == list(placement.ORDERS)


def test_apply_refuses_bad_keys_and_needs_a_selection(canim):
    scene = bpy.context.scene
    obj = bpy.data.objects.new("Lonely", None)
    scene.collection.objects.link(obj)
    assert not bpy.ops.canim.apply_selected.poll()
    obj.select_set(True)
    canim.keys.clear()  # no keys: the validator refuses
    with pytest.raises(RuntimeError, match="cannot apply: keys"):
        bpy.ops.canim.apply_selected()
    assert obj.animation_data is None
