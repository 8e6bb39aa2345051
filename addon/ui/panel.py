"""The sidebar UI: 3D Viewport > Sidebar > Canned. Drawing only; the operators do the work."""

from __future__ import annotations

import textwrap

import bpy

from ..blender import bake
from ..core import animation as core_animation
from ..core import splines
from .properties import (
    LOOP_NOTES,
    MINIMAL_UP_NOTE,
    OPTION_NAMES,
    TCB_NAMES,
    animation_fps,
    curve_field_reasons,
    curve_problems,
    easing_parameters,
    frame_label,
    key_field_reasons,
    key_problems,
    scene_fps,
    unused_key_fields,
)

_ROTATION_ICONS = {"EULER": "ORIENTATION_GIMBAL", "QUATERNION": "CON_ROTLIKE", "HOLD": "DOT"}
_SEGMENT_ICONS = {"linear": "IPO_LINEAR", "step": "IPO_CONSTANT"}
_TANGENT_ICONS = {"clamped": "HANDLE_AUTOCLAMPED", "corner": "HANDLE_VECTOR"}
#: What the curve near the keys (approximating) makes of the per-key fields, said once under them.
APPROXIMATING_NOTE = "The path near the keys takes only Step from these; the rest shapes the path through the keys"
#: Two frame rates closer than this (frames per second) are the same rate.
FPS_TOL = 1e-6


def _wrapped_labels(layout, context, text: str, icon: str) -> None:
    """``text`` as labels wrapped to the sidebar's width (labels do not wrap), ``icon`` on the first line.

    About 7 pixels a character, less the icon column, the panel's margins and the tab strip (a line that does not fit
    is cut with an ellipsis)."""
    scale = context.preferences.view.ui_scale
    chars = max(16, int((context.region.width - 48 * scale) / (7 * scale)))
    col = layout.column(align=True)
    for i, line in enumerate(textwrap.wrap(text, chars)):
        col.label(text=line, icon=icon if i == 0 else "BLANK1")


def _duplicate_times(keys) -> list[int]:
    """1-based numbers of keys whose time repeats the previous key's (the list is kept sorted)."""
    return [i + 1 for i in range(1, len(keys)) if abs(keys[i].time - keys[i - 1].time) < 1e-6]


class CANIM_UL_keys(bpy.types.UIList):
    """The key list: number, time (seconds, editable), frame at the animation's fps, how the orientation is given."""

    def draw_item(self, context, layout, data, item, _icon, _active_data, _active_propname, index):
        if self.layout_type in {"DEFAULT", "COMPACT"}:
            row = layout.row(align=True)
            row.label(text=f"{index + 1}")
            row.label(text=f"{item.time:.3f} s")
            row.label(text=frame_label(item.time, animation_fps(data), prefix="f"))
            row.label(text="", icon=_ROTATION_ICONS.get(item.rotation_input, "DOT"))
            if item.use_scale:
                row.label(text="", icon="FULLSCREEN_ENTER")
            icon = _key_curve_icon(item, index, len(data.keys))
            if icon:
                row.label(text="", icon=icon)
        else:
            layout.alignment = "CENTER"
            layout.label(text=f"{index + 1}")


def _key_curve_icon(item, index: int, count: int) -> str:
    """One icon for how the key shapes the curve: its segment (step / linear), else its tangent or velocity."""
    if index < count - 1 and item.interpolation in _SEGMENT_ICONS:
        return _SEGMENT_ICONS[item.interpolation]
    if item.use_velocity:
        return "HANDLE_FREE" if item.velocity_broken else "HANDLE_ALIGNED"
    return _TANGENT_ICONS.get(item.tangent, "")


def _capitalised(text: str) -> str:
    return text[:1].upper() + text[1:]


def _state(layout, reason) -> None:
    """Grey out a field that does not apply: disabled where the loader refuses it (it is not written), inactive where
    it has no effect there (still editable, written as given)."""
    if reason is None:
        return
    if reason.refused:
        layout.enabled = False
    else:
        layout.active = False


def _reasons(layout, context, reasons) -> None:
    """The reasons of a group of fields, each once, under the group (Blender has no per-draw tooltips)."""
    for text in dict.fromkeys(r.text for r in reasons if r is not None):
        _wrapped_labels(layout, context, _capitalised(text), "INFO")


def draw_easing_parameters(layout, holder, kind: str) -> None:
    """The parameters of ``kind`` (back: overshoot; elastic: amplitude, period), drawn only for the kinds that have
    them."""
    for name in easing_parameters(kind):
        layout.prop(holder, f"easing_{name}")


def _draw_key_curve(layout, context, settings, index: int, key) -> None:
    """The active key's version-2 fields: its segment and easing, tangent, velocities, scale velocity and TCB; each
    group's fields that do not apply greyed out with the reason under them; then what the bake will refuse."""
    reasons = key_field_reasons(settings, index)
    col = _split_column(layout)
    col.separator()
    # The segment that starts at the key.
    row = col.row()
    _state(row, reasons.get("interpolation"))
    row.prop(key, "interpolation", text="Segment to Next")
    sub = col.column()
    _state(sub, reasons.get("easing"))
    sub.prop(key, "easing", text="Easing to Next")
    if key.easing != "DEFAULT":
        draw_easing_parameters(sub, key, key.easing)
    _reasons(col, context, (reasons.get("interpolation"), reasons.get("easing")))
    col.separator()
    # The tangent, or the velocities that replace it.
    row = col.row()
    _state(row, reasons.get("tangent"))
    row.prop(key, "tangent")
    sub = col.column()
    _state(sub, reasons.get("velocity"))
    sub.prop(key, "use_velocity")
    shown = [reasons.get("tangent"), reasons.get("velocity")]
    if key.use_velocity:
        sub.prop(key, "velocity_broken")
        if not key.velocity_broken:
            sub.prop(key, "velocity")
        else:
            for side in ("in", "out"):
                part = sub.column()
                _state(part, reasons.get(f"{side}_velocity"))
                part.prop(key, f"use_{side}_velocity")
                if getattr(key, f"use_{side}_velocity"):
                    part.prop(key, f"{side}_velocity", text="")
                shown.append(reasons.get(f"{side}_velocity"))
            if not (key.use_in_velocity or key.use_out_velocity):
                sub.label(text="Broken: tick In, Out or both", icon="INFO")
    _reasons(col, context, shown)
    sub = col.column()
    _state(sub, reasons.get("scale_velocity"))
    sub.prop(key, "use_scale_velocity")
    if key.use_scale_velocity:
        sub.prop(key, "scale_velocity", text="")
    _reasons(col, context, (reasons.get("scale_velocity"),))
    col.separator()
    # Per-key TCB: each with its own "given" tick (untouched, the animation's option applies).
    tcb = col.column()
    _state(tcb, reasons.get("tcb"))
    for name in TCB_NAMES:
        row = tcb.row(heading=name.capitalize())
        row.prop(key, f"{name}_given", text="")
        value = row.row()
        value.active = getattr(key, f"{name}_given")
        value.prop(key, name, text="")
    _reasons(col, context, (reasons.get("tcb"),))
    for problem in key_problems(settings, index):
        _wrapped_labels(col, context, f"Cannot bake: {problem}", "ERROR")
    _wrapped_labels(col, context, APPROXIMATING_NOTE, "INFO")


def _split_column(layout):
    col = layout.column()
    col.use_property_split = True
    col.use_property_decorate = False
    return col


class _CannedPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Canned"


class VIEW3D_PT_canim_main(_CannedPanel, bpy.types.Panel):
    bl_label = "Canned Animations"

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        row = layout.row(align=True)
        row.menu("CANIM_MT_presets", text=settings.last_preset or "Presets", icon="PRESET")
        row.operator("canim.preset_save", text="", icon="ADD")
        row.operator("canim.preset_import", text="", icon="IMPORT")
        row.operator("canim.preset_export", text="", icon="EXPORT")
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop(settings, "name")
        if not core_animation.NAME_PATTERN.fullmatch(settings.name):
            col.label(text="Name: use a-z, 0-9 and _ only", icon="ERROR")


class _SubPanel(_CannedPanel):
    bl_parent_id = "VIEW3D_PT_canim_main"


class VIEW3D_PT_canim_about(_SubPanel, bpy.types.Panel):
    """The animation's description: read in full (wrapped over label lines, as a text field cuts it), edited below.
    Closed by default: a preset's description runs to a dozen lines, which would push the working panels down."""

    bl_label = "About"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        if settings.description:
            _wrapped_labels(layout, context, settings.description, "INFO")
        layout.prop(settings, "description", text="", icon="GREASEPENCIL")


class VIEW3D_PT_canim_avatar(_SubPanel, bpy.types.Panel):
    bl_label = "Avatar"

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        layout.prop(settings, "avatar", text="")
        row = layout.row(align=True)
        row.prop(settings, "avatar_shape", expand=True)
        row.prop(settings, "avatar_size")
        row = layout.row(align=True)
        icon = "MESH_CUBE" if settings.avatar_shape == "cube" else "MESH_UVSPHERE"
        row.operator("canim.avatar_create", text="Create", icon=icon)
        row.operator("canim.avatar_use_active", text="Use Active", icon="RESTRICT_SELECT_OFF")


class VIEW3D_PT_canim_keys(_SubPanel, bpy.types.Panel):
    bl_label = "Key Frames"

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        row = layout.row()
        row.template_list("CANIM_UL_keys", "", settings, "keys", settings, "key_index", rows=4)
        col = row.column(align=True)
        col.operator("canim.key_add", icon="ADD", text="")
        col.operator("canim.key_remove", icon="REMOVE", text="")
        col.separator()
        col.operator("canim.key_move", icon="TRIA_UP", text="").direction = "UP"
        col.operator("canim.key_move", icon="TRIA_DOWN", text="").direction = "DOWN"
        layout.operator("canim.keys_from_action", icon="ACTION")

        fps = animation_fps(settings)
        if len(settings.keys) < 2:
            layout.label(text="Add at least 2 keys (Add uses the avatar at this frame)", icon="INFO")
        if abs(scene_fps(context.scene) - fps) > FPS_TOL:
            # Key times and frames count at the animation's rate; the scene only follows it at the bake.
            layout.label(
                text=f"Frames at the animation's {fps:g} fps (scene: {scene_fps(context.scene):g})", icon="INFO"
            )
        for number in _duplicate_times(settings.keys):
            layout.label(text=f"Keys {number - 1} and {number} share a time", icon="ERROR")
        if not 0 <= settings.key_index < len(settings.keys):
            return
        key = settings.keys[settings.key_index]
        box = layout.box()
        col = _split_column(box)
        col.prop(key, "time")
        sub = col.row()
        sub.alignment = "RIGHT"
        sub.label(text=f"{frame_label(key.time, fps)} at {fps:g} fps (animation)")
        col.prop(key, "location")
        # Full width: the three choices do not fit beside a label in the sidebar.
        box.row().prop(key, "rotation_input", expand=True)
        col = _split_column(box)
        if key.rotation_input == "EULER":
            col.prop(key, "euler_order")
            col.prop(key, "euler")
            shown = col.column()
            shown.enabled = False  # derived from the angles, shown for reference
            shown.prop(key, "quaternion")
        elif key.rotation_input == "QUATERNION":
            col.prop(key, "quaternion")
            col.prop(key, "euler_order", text="Show as")
            shown = col.column()
            shown.enabled = False
            shown.prop(key, "euler")
        else:
            col.label(text="Holds the previous key's orientation", icon="INFO")
        col.prop(key, "use_scale")
        if key.use_scale:
            col.prop(key, "scale")
        _draw_key_curve(box, context, settings, settings.key_index, key)


class VIEW3D_PT_canim_curves(_SubPanel, bpy.types.Panel):
    bl_label = "Curves"

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        shown = set()
        for family_prop in ("interpolating", "approximating"):
            family = getattr(settings, family_prop)
            col.prop(settings, family_prop)
            # Only the options the chosen family reads (an option is shown once, under the first family using it).
            for option in OPTION_NAMES:
                if option in splines.FAMILY_OPTIONS.get(family, ()) and option not in shown:
                    col.prop(settings, option)
                    shown.add(option)
        # Per-key fields this family refuses: kept in the keys, left out of the bake and of a saved preset.
        for reason, numbers in unused_key_fields(settings):
            which = f"key {numbers[0]}" if len(numbers) == 1 else "keys " + ", ".join(map(str, numbers))
            _wrapped_labels(col, context, f"Not used on {which}: {reason}", "INFO")
        col.separator()
        col.prop(settings, "easing")
        draw_easing_parameters(col, settings, settings.easing)
        col.prop(settings, "constant_speed")
        if settings.constant_speed and settings.easing != "linear":
            col.label(text="Constant speed needs linear easing", icon="ERROR")
        reasons = curve_field_reasons(settings)
        _draw_loop(col, context, settings, reasons)
        col.separator()
        col.prop(settings, "rotation_mode")
        col.prop(settings, "euler_order")
        _draw_path_frame(col, context, settings, reasons)
        for problem in curve_problems(settings):
            _wrapped_labels(col, context, f"Cannot bake: {problem}", "ERROR")
        col.separator()
        col.prop(settings, "fps")


def _draw_loop(col, context, settings, reasons) -> None:
    """The loop mode and its repeat (disabled, with the reason, when the loop is off), and what the mode asks of the
    keys."""
    col.prop(settings, "loop")
    row = col.row()
    _state(row, reasons.get("repeat"))
    row.prop(settings, "repeat")
    _reasons(col, context, (reasons.get("repeat"),))
    if settings.loop in LOOP_NOTES:
        _wrapped_labels(col, context, LOOP_NOTES[settings.loop], "INFO")


def _draw_path_frame(col, context, settings, reasons) -> None:
    """Follow Path's options, each field in its own row greyed out where it does not apply, the reasons under them
    (each once): all disabled under another rotation mode; under the Minimal frame a note that the up vector sets
    only the start."""
    for name in ("forward_axis", "frame", "up", "bank", "max_bank", "offset_interpolation"):
        row = col.row()
        _state(row, reasons.get(name))
        if name == "bank":
            row.prop(settings, name, slider=True)
        else:
            row.prop(settings, name)
        if name == "up" and settings.rotation_mode == "follow_path" and settings.frame == "minimal":
            _wrapped_labels(col, context, MINIMAL_UP_NOTE, "INFO")
    _reasons(col, context, [reasons.get(name) for name in core_animation.PATH_FRAME_FIELDS])


class VIEW3D_PT_canim_bake(_SubPanel, bpy.types.Panel):
    bl_label = "Bake"

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        col = _split_column(layout)
        col.row().prop(settings, "key_mode", expand=True)  # a bake choice: how the actions' keys are written
        row = layout.row()
        row.scale_y = 1.4
        row.operator("canim.bake", icon="RENDER_ANIMATION")
        obj = settings.avatar
        playing = bake.playing_variant(obj) if obj is not None else None
        split = layout.split(factor=0.12, align=True)
        split.label(text="", icon="PLAY")  # "plays": an icon, so both buttons fit the sidebar's width
        row = split.row(align=True)
        for variant in core_animation.VARIANTS:
            op = row.operator("canim.set_playing", text=variant.capitalize(), depress=playing == variant)
            op.variant = variant
        if settings.last_report:
            _wrapped_labels(layout, context, settings.last_report, "CHECKMARK")


class VIEW3D_PT_canim_guides(_SubPanel, bpy.types.Panel):
    """Open, and above Bake (the panels stack in :data:`CLASSES` order): a view aid while the keys are edited."""

    bl_label = "Guides"

    def draw(self, context):
        settings = context.scene.canim
        layout = self.layout
        row = layout.row(align=True)
        row.prop(settings, "show_guides", toggle=True, icon="CURVE_PATH")
        row.operator("canim.remove_guides", text="", icon="TRASH")
        col = layout.column()
        col.active = settings.show_guides
        col.prop(settings, "show_handles")
        col.prop(settings, "show_frames")
        if settings.guides_error:  # why Show Guides drew nothing (set by its update callback)
            _wrapped_labels(layout, context, f"No guides: {settings.guides_error}", "ERROR")


CLASSES = (
    CANIM_UL_keys,
    VIEW3D_PT_canim_main,
    VIEW3D_PT_canim_about,
    VIEW3D_PT_canim_avatar,
    VIEW3D_PT_canim_keys,
    VIEW3D_PT_canim_curves,
    VIEW3D_PT_canim_guides,
    VIEW3D_PT_canim_bake,
)
