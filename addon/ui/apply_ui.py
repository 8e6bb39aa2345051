"""The Apply sub-panel: the panel's animation onto the selected objects (any kind), through ``blender.apply``.

The options live in ``scene.canim_apply`` (:class:`CANIM_PG_apply`); the operator validates the panel's keys with the
preset loader, as Bake does, and applies them to every selected object: relative or absolute, staggered in name
order or by distance from the active object (Blender does not record the order of a selection), with a seeded
random offset, in each object's own rotation mode, its previous action kept (see ``blender.apply``). Undoable.
"""

from __future__ import annotations

import traceback

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..blender import apply
from ..core import motion as core_motion
from ..core import placement
from ..core.animation import PresetError
from .preset_conversion import animation_from_settings, panel_error

ORDER_DESCRIPTIONS = {
    "name": "Objects start in the order of their names",
    "distance": "Objects start in the order of their distance from the active object (it first)",
}
#: One item per order ``blender.apply`` takes (``core.placement.ORDERS``), so the two never part.
ORDER_ITEMS = [(order, order.capitalize(), ORDER_DESCRIPTIONS[order]) for order in placement.ORDERS]
VARIANT_ITEMS = [
    ("interpolating", "Through", "The animation through the keys"),
    ("approximating", "Near", "The animation near the keys"),
    ("both", "Both", "Both: through the keys plays, near the keys waits on a muted NLA track"),
]


class CANIM_PG_apply(bpy.types.PropertyGroup):
    """The Apply panel's options (``scene.canim_apply``)."""

    relative: BoolProperty(
        name="Relative",
        description="The animation's motion on top of each object's own transform, in its own frame (location and "
        "rotation together, scale multiplied); off: the animation's own location, rotation and scale",
        default=True,
    )
    variant: EnumProperty(name="Animation", items=VARIANT_ITEMS, default="interpolating")
    stagger: FloatProperty(
        name="Stagger",
        description="Seconds each object starts after the one before it",
        default=0.0,
        min=0.0,
        soft_max=2.0,
        subtype="TIME_ABSOLUTE",
        unit="TIME_ABSOLUTE",
    )
    order: EnumProperty(name="Order", description="Which object starts first", items=ORDER_ITEMS, default="name")
    random_offset: FloatProperty(
        name="Random Offset",
        description="Up to this many seconds more for each object, drawn from the seed (the same seed, the same "
        "offsets)",
        default=0.0,
        min=0.0,
        soft_max=2.0,
        subtype="TIME_ABSOLUTE",
        unit="TIME_ABSOLUTE",
    )
    seed: IntProperty(name="Seed", description="The random offsets' seed", default=0, min=0)
    report: StringProperty(name="Apply Report", description="What the last apply did")


def _fail(operator, message: str) -> set[str]:
    operator.report({"ERROR"}, message)
    return {"CANCELLED"}


class CANIM_OT_apply_selected(bpy.types.Operator):
    """Bake the panel's animation onto the selected objects (any kind), with the Apply panel's options; applying
    again replaces, the objects' own actions are kept"""

    bl_idname = "canim.apply_selected"
    bl_label = "Apply to Selected"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not context.selected_objects:
            cls.poll_message_set("select the objects to animate")
            return False
        return True

    def execute(self, context):
        options = context.scene.canim_apply
        objects = list(context.selected_objects)
        try:
            motion, _ = core_motion.compile_checked(animation_from_settings(context.scene.canim))
        except PresetError as exc:
            return _fail(self, f"cannot apply: {panel_error(exc)}")
        try:
            result = apply.apply_motion(
                motion,
                objects,
                relative=options.relative,
                stagger=options.stagger,
                order=options.order,
                active=context.view_layer.objects.active,
                random_offset=options.random_offset,
                seed=options.seed,
                variant=options.variant,
                scene=context.scene,
            )
        except ValueError as exc:  # the options (a stagger past Blender's frames, Distance without an active object)
            return _fail(self, f"cannot apply: {exc}")
        except Exception as exc:  # a bug: keep the traceback for the console, report in the UI
            traceback.print_exc()
            return _fail(self, f"apply failed ({type(exc).__name__}: {exc}); see the console")
        options.report = result.summary()
        self.report({"INFO"}, result.summary())
        return {"FINISHED"}


class VIEW3D_PT_canim_apply(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Canned"
    bl_parent_id = "VIEW3D_PT_canim_main"
    bl_label = "Apply to Selected"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        from .panel import wrapped_labels

        options = context.scene.canim_apply
        layout = self.layout
        layout.row().prop(options, "variant", expand=True)
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop(options, "relative")
        col.prop(options, "stagger")
        row = col.row()
        row.active = options.stagger > 0 or options.random_offset > 0
        row.prop(options, "order", expand=True)
        col.prop(options, "random_offset")
        row = col.row()
        row.active = options.random_offset > 0
        row.prop(options, "seed")
        count = len(context.selected_objects)
        row = layout.row()
        row.scale_y = 1.3
        row.operator("canim.apply_selected", text=f"Apply to {count} Selected", icon="OBJECT_DATA")
        if options.order == "distance" and context.view_layer.objects.active is None:
            wrapped_labels(layout, context, "Distance needs an active object", "ERROR")
        if options.report:
            wrapped_labels(layout, context, options.report, "CHECKMARK")


CLASSES = (CANIM_PG_apply, CANIM_OT_apply_selected, VIEW3D_PT_canim_apply)
