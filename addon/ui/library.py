"""The Library sub-panel: choose a generator of ``core.library``, set its parameters, Generate fills the key list.

The parameters are drawn from the registry: :class:`CANIM_PG_library` gets from ``library.GENERATORS``, when the
add-on registers, one property per (generator, parameter) named ``<generator>__<parameter>`` (:func:`prop_name`), of the
parameter's kind, with its default, its range as the hard and soft limits (an open end just inside it), its unit
(metres, seconds, metres per second (squared) as Blender's units; degrees and hertz as plain numbers with the unit
in the label, as the panel's other angles: what is typed is what the generator gets) and its description with the
range as the tooltip. Each generator keeps its own values while another is chosen.

Generate (undoable) validates the values (``Generator.check``), builds the animation and puts it into the panel
exactly as loading a preset does (``preset_conversion.apply_animation``). With Live on, every change of a parameter
generates again inside that change's own update (so its undo step holds the new keys too) and re-bakes and redraws
the guides through ``live.refresh``; ``benchmarks/bench_library_live.py`` measures what a change costs.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Iterator

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..core import library
from ..core.animation import PresetError
from . import live
from .preset_conversion import apply_animation, panel_error

SEPARATOR = "__"
#: How far inside an open end of its range a parameter's hard limit sits, relative to the range's span.
OPEN_END = 1e-4
#: Blender's units for the registry's units; the others are plain numbers with the unit in the label.
BLENDER_UNITS = {
    "m": {"subtype": "DISTANCE", "unit": "LENGTH"},
    "s": {"subtype": "TIME_ABSOLUTE", "unit": "TIME_ABSOLUTE"},
    "m/s": {"unit": "VELOCITY"},
    "m/s²": {"unit": "ACCELERATION"},
}
LABEL_UNITS = {"deg": "°", "Hz": "Hz"}
#: Blender's IntProperty holds a C int.
INT_MAX = 2**31 - 1


def prop_name(generator: str, param: str) -> str:
    """The property of ``param`` of ``generator`` in :class:`CANIM_PG_library`."""
    return f"{generator}{SEPARATOR}{param}"


def _label(param: library.Param) -> str:
    words = param.name.replace("_", " ").capitalize()
    unit = LABEL_UNITS.get(param.unit)
    return f"{words} ({unit})" if unit else words


def _tooltip(param: library.Param) -> str:
    unit = "" if param.unit in ("", "1") else f" {param.unit}"
    text = param.description.rstrip(".")
    return text if param.kind is bool else f"{text} ({param.range_text()}{unit}; default {param.default:g})"


def _limits(param: library.Param) -> dict:
    """Hard limits inside the range (an open end just inside), soft limits the range itself."""
    span = param.maximum - param.minimum
    low = param.minimum + (OPEN_END * span if param.open_min else 0)
    high = param.maximum - (OPEN_END * span if param.open_max else 0)
    if param.kind is int:
        low, high = int(max(low, -INT_MAX)), int(min(high, INT_MAX))
    return {"min": low, "max": high, "soft_min": low, "soft_max": high}


def _property(param: library.Param):
    """The Blender property of one registry parameter."""
    common = {"name": _label(param), "description": _tooltip(param), "update": _on_param_changed}
    if param.kind is bool:
        return BoolProperty(default=param.default, **common)
    if param.kind is int:
        return IntProperty(default=param.default, **_limits(param), **common)
    span = param.maximum - param.minimum
    precision = 4 if span <= 2 else 3
    return FloatProperty(
        default=param.default, precision=precision, **_limits(param), **BLENDER_UNITS.get(param.unit, {}), **common
    )


def _generator_items() -> list[tuple[str, str, str, int]]:
    return [
        (g.name, g.name.replace("_", " ").capitalize(), g.description, i)
        for i, g in enumerate(library.GENERATORS.values())
    ]


def params_of(holder, generator: library.Generator) -> dict:
    """The panel's values of ``generator``'s parameters, as typed: Blender keeps floats as float32, whose value
    (0.4000000059604645 for 0.4) is read back as the shortest decimal that float32 holds (0.4), so the defaults and
    typed values reach the generator exactly and a closed end of a range is never overshot by rounding."""
    values = {}
    for param in generator.params:
        value = getattr(holder, prop_name(generator.name, param.name))
        if param.kind is float:
            value = min(max(float(str(np.float32(value))), param.minimum), param.maximum)
        values[param.name] = value
    return values


# --------------------------------------------------------------------------------------------------------------------
# generating


def generate(scene: bpy.types.Scene) -> library.Generator:
    """Fill the panel's keys and settings with the chosen generator's animation; raises PresetError (``params.NAME``)
    for a value the generator refuses."""
    holder = scene.canim_library
    generator = library.get(holder.generator)
    animation = generator.animation(params_of(holder, generator), source="library")
    settings = scene.canim
    apply_animation(settings, animation)
    settings.last_preset = f"{generator.name} (library)"
    return generator


def generate_live(scene: bpy.types.Scene) -> tuple[str, bool]:
    """Generate, then re-bake onto the avatar and redraw the guides (``live.refresh``); returns the report and
    whether it is a refusal."""
    start = time.perf_counter()
    try:
        generator = generate(scene)
    except PresetError as exc:
        return f"Live: cannot generate: {panel_error(exc)}", True
    generated = time.perf_counter() - start
    refreshed = live.refresh(scene)
    if refreshed.error:
        return f"Live: cannot bake: {refreshed.error}", True
    stages = {"generate": generated, **refreshed.seconds}
    what = "re-baked" if refreshed.in_place is not None else "generated (no avatar to bake onto)"
    times = ", ".join(f"{stage} {1000 * seconds:.0f}" for stage, seconds in stages.items())
    return f"Live: {generator.name} {what} in {1000 * sum(stages.values()):.0f} ms ({times} ms)", False


def _on_param_changed(holder, _context) -> None:
    if holder.live:
        _live_step(holder)


def _on_live_changed(holder, _context) -> None:
    if holder.live:
        _live_step(holder)


def _live_step(holder) -> None:
    try:
        report, refused = generate_live(holder.id_data)
    except Exception as exc:  # a bug: inside a property update there is no operator to report it
        traceback.print_exc()
        report, refused = f"Live failed ({type(exc).__name__}: {exc}); see the console", True
    _report(holder, report, refused=refused)


def _report(holder, text: str, *, refused: bool) -> None:
    holder.report = text
    holder.report_refused = refused


def _annotations() -> dict:
    """:class:`CANIM_PG_library`'s properties: the generator, one per (generator, parameter), Live and its report."""
    annotations = {
        "generator": EnumProperty(
            name="Generator", description="The parametric animation to generate", items=_generator_items()
        ),
        "live": BoolProperty(
            name="Live",
            description="Generate again at every change of a parameter, re-bake onto the avatar and redraw the guides",
            default=False,
            update=_on_live_changed,
        ),
        "report": StringProperty(name="Library Report", description="What the last Generate or Live step did"),
        "report_refused": BoolProperty(name="Refused", description="The report is a refusal", default=False),
    }
    for generator in library.GENERATORS.values():
        for param in generator.params:
            annotations[prop_name(generator.name, param.name)] = _property(param)
    return annotations


@contextlib.contextmanager
def properties_attached() -> Iterator[None]:
    """Give :class:`CANIM_PG_library` its properties while it registers, and take them away again: Blender copies
    them then. Kept on the class, they and their update functions (whose module holds the class) would form a cycle
    that the 4.2 bpy module's shutdown frees too late (it crashes at exit, after an uninstall too)."""
    CANIM_PG_library.__annotations__ = _annotations()
    try:
        yield
    finally:
        CANIM_PG_library.__annotations__ = {}


class CANIM_PG_library(bpy.types.PropertyGroup):
    """The Library panel's generator, its parameters (per generator) and Live (properties: :func:`_annotations`)."""


# --------------------------------------------------------------------------------------------------------------------
# operators and panel


class CANIM_OT_library_generate(bpy.types.Operator):
    """Fill the key list with the chosen generator's animation (as loading a preset does); bake it next"""

    bl_idname = "canim.library_generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        holder = context.scene.canim_library
        try:
            generator = generate(context.scene)
        except PresetError as exc:
            _report(holder, f"cannot generate: {panel_error(exc)}", refused=True)
            self.report({"ERROR"}, holder.report)
            return {"CANCELLED"}
        live.keys_changed(context.scene)  # as a preset load: the key-list Live re-bakes, the guides follow
        keys = len(context.scene.canim.keys)
        _report(holder, f"generated {generator.name}: {keys} keys", refused=False)
        self.report({"INFO"}, f"generated {generator.name}: {keys} keys in the key list (bake to see it)")
        return {"FINISHED"}


class CANIM_OT_library_reset(bpy.types.Operator):
    """Set the chosen generator's parameters back to their defaults"""

    bl_idname = "canim.library_reset"
    bl_label = "Reset Parameters"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        holder = context.scene.canim_library
        generator = library.get(holder.generator)
        for param in generator.params:
            holder.property_unset(prop_name(generator.name, param.name))
        if holder.live:
            _live_step(holder)
        self.report({"INFO"}, f"{generator.name}: parameters at their defaults")
        return {"FINISHED"}


class VIEW3D_PT_canim_library(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Canned"
    bl_parent_id = "VIEW3D_PT_canim_main"
    bl_label = "Library"

    def draw(self, context):
        from .panel import wrapped_labels  # the panel's own wrapping

        holder = context.scene.canim_library
        layout = self.layout
        layout.prop(holder, "generator", text="")
        generator = library.get(holder.generator)
        wrapped_labels(layout, context, generator.description, "INFO")
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        for param in generator.params:
            col.prop(holder, prop_name(generator.name, param.name))
        row = layout.row(align=True)
        row.scale_y = 1.3
        row.operator("canim.library_generate", icon="FILE_REFRESH")
        row.operator("canim.library_reset", text="", icon="LOOP_BACK")
        layout.prop(holder, "live", toggle=True, icon="REC")
        if holder.report:
            wrapped_labels(layout, context, holder.report, "ERROR" if holder.report_refused else "CHECKMARK")


CLASSES = (CANIM_PG_library, CANIM_OT_library_generate, CANIM_OT_library_reset, VIEW3D_PT_canim_library)
