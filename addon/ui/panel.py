"""The sidebar UI: 3D Viewport > Sidebar > Canned. Drawing only; the operators do the work."""

from __future__ import annotations

import re

import blf
import bpy

from ..blender import bake
from ..core import animation as core_animation
from ..core import splines
from .items import OPTION_NAMES, TCB_NAMES
from .preset_conversion import (
    LOOP_NOTES,
    MINIMAL_UP_NOTE,
    curve_field_reasons,
    curve_problems,
    curves_mismatch,
    curves_summary,
    easing_parameters,
    key_field_reasons,
    key_problems,
    unused_key_fields,
)
from .properties import frame_label, scene_fps
from .values import animation_fps

_ROTATION_ICONS = {"EULER": "ORIENTATION_GIMBAL", "QUATERNION": "CON_ROTLIKE", "HOLD": "DOT"}
_SEGMENT_ICONS = {"linear": "IPO_LINEAR", "step": "IPO_CONSTANT"}
_TANGENT_ICONS = {"clamped": "HANDLE_AUTOCLAMPED", "corner": "HANDLE_VECTOR"}
#: What the curve near the keys (approximating) makes of the per-key fields, said once under them.
APPROXIMATING_NOTE = "The path near the keys reads only Step"
#: Under the guides: the key markers are the keys' handles in the viewport.
GRAB_NOTE = "Move, rotate or scale a key's marker (G, R, S) to edit the key; Live re-bakes as you do"
#: Two frame rates closer than this (frames per second) are the same rate.
FPS_TOL = 1e-6


#: Blender's label text size in points at UI scale 1 (UI_DEFAULT_TEXT_POINTS): the size the sidebar's labels are drawn
#: at, and measured at to wrap them.
TEXT_POINTS = 11
#: What a label line in the sidebar loses of the region's width, in pixels at UI scale 1: the tab strip (20), the
#: panel's margins (2 x 8), a box's (2 x 5), the icon column (20) and the text's padding (2 x 8), with 2 to spare.
LABEL_MARGIN = 84


def _ui_scale(context) -> float:
    """Pixels per UI unit pixel: the display scale with the screen's DPI (``preferences.system.ui_scale``), or the
    user's scale alone where that is all there is."""
    system = getattr(context.preferences, "system", None)
    return float(getattr(system, "ui_scale", 0.0) or context.preferences.view.ui_scale)


def label_width(context) -> float:
    """The pixels a label line has in the sidebar's region (:data:`LABEL_MARGIN` taken off its width)."""
    scale = _ui_scale(context)
    return max(context.region.width - LABEL_MARGIN * scale, 60.0 * scale)


def text_width(text: str, scale: float = 1.0) -> float:
    """``text``'s width in pixels as the sidebar draws labels (Blender's UI font at :data:`TEXT_POINTS`)."""
    blf.size(0, TEXT_POINTS * scale)
    return blf.dimensions(0, text)[0]


def wrap_text(text: str, width: float, scale: float = 1.0) -> list[str]:
    """``text`` in lines of at most ``width`` pixels (measured with the UI font), broken between words; a word wider
    than a line is broken inside."""
    lines: list[str] = []
    for word in text.split():
        line = f"{lines[-1]} {word}" if lines else word
        if lines and text_width(line, scale) <= width:
            lines[-1] = line
            continue
        while text_width(word, scale) > width and len(word) > 1:
            cut = next(i for i in range(len(word), 0, -1) if text_width(word[:i], scale) <= width or i == 1)
            lines.append(word[:cut])
            word = word[cut:]
        lines.append(word)
    return lines


def wrapped_labels(layout, context, text: str, icon: str = "NONE") -> None:
    """``text`` as labels wrapped to the sidebar's width (a label does not wrap: Blender cuts it with an ellipsis),
    ``icon`` on the first line, the others indented under it. Every message of the sidebar goes through here."""
    scale = _ui_scale(context)
    col = layout.column(align=True)
    lines = wrap_text(text, label_width(context), scale) or [""]
    for i, line in enumerate(lines):
        col.label(text=line, icon=icon if i == 0 else ("BLANK1" if icon != "NONE" else "NONE"))


def _duplicate_times(keys) -> list[int]:
    """1-based numbers of keys whose time repeats the previous key's (the list is kept sorted)."""
    return [i + 1 for i in range(1, len(keys)) if abs(keys[i].time - keys[i - 1].time) < 1e-6]


#: The share of a key list row its number takes (room for three digits at the default sidebar width).
KEY_NUMBER_FACTOR = 0.14


class CANIM_UL_keys(bpy.types.UIList):
    """The key list: number, time (seconds, editable), frame at the animation's fps, how the orientation is given."""

    def draw_item(self, context, layout, data, item, _icon, _active_data, _active_propname, index):
        if self.layout_type in {"DEFAULT", "COMPACT"}:
            # The number in a narrow column of its own: in one row with the rest it took a text's share, and at
            # the sidebar's default width the time and frame were cut short ("0.48... f 11....").
            split = layout.split(factor=KEY_NUMBER_FACTOR, align=True)
            split.label(text=f"{index + 1}")
            row = split.row(align=True)
            row.label(text=f"{item.time:.3f}")  # seconds (the key's Time (s)): "0.480 s" did not fit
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


def _reasons(layout, context, reasons, *, said: set | None = None) -> None:
    """The reasons of a group of fields, each once, under the group (Blender has no per-draw tooltips); ``said``:
    the reasons said above in the same panel, left out here (and added to)."""
    said = set() if said is None else said
    for text in dict.fromkeys(brief(r.text) for r in reasons if r is not None and brief(r.text) not in said):
        said.add(text)
        wrapped_labels(layout, context, _capitalised(text), "INFO")


#: A reason longer than this is said by its claim alone (the part before its first ": ", if that says enough).
BRIEF_REASON, BRIEF_CLAIM = 60, 25


def brief(reason: str) -> str:
    """The loader's reason as the sidebar says it: its claim without the advice after ``": "`` when it is long, and
    without parenthesised detail (the bake's message says it whole)."""
    claim = reason.split(": ", 1)[0]
    if len(reason) > BRIEF_REASON and len(claim) >= BRIEF_CLAIM:
        reason = claim
    return re.sub(r" \([^)]*\)", "", reason)


def draw_easing_parameters(layout, holder, kind: str) -> None:
    """The parameters of ``kind`` (back: overshoot; elastic: amplitude, period), drawn only for the kinds that have
    them."""
    for name in easing_parameters(kind):
        layout.prop(holder, f"easing_{name}")


def _draw_key_curve(layout, context, settings, index: int, key) -> None:
    """The active key's version-2 fields: its segment and easing, tangent, velocities, scale velocity and TCB; each
    group's fields that do not apply greyed out with the reason under them; then what the bake will refuse."""
    reasons = key_field_reasons(settings, index)
    said: set[str] = set()  # a reason shared by two groups (the seam's) is said under the first
    col = _split_column(layout)
    col.separator()
    # The segment that starts at the key.
    row = col.row()
    _state(row, reasons.get("interpolation"))
    row.prop(key, "interpolation", text="Segment")
    sub = col.column()
    _state(sub, reasons.get("easing"))
    sub.prop(key, "easing", text="Easing")
    if key.easing != "DEFAULT":
        draw_easing_parameters(sub, key, key.easing)
    _reasons(col, context, (reasons.get("interpolation"), reasons.get("easing")), said=said)
    col.separator()
    # The tangent, or the velocities that replace it.
    row = col.row()
    _state(row, reasons.get("tangent"))
    row.prop(key, "tangent")
    sub = col.column()
    _state(sub, reasons.get("velocity"))
    row = sub.row(heading="Velocity")  # the toggle and its Broken on one line (the panel fits the screen)
    row.prop(key, "use_velocity", text="Set")
    shown = [reasons.get("tangent"), reasons.get("velocity")]
    if key.use_velocity:
        row.prop(key, "velocity_broken")
        if not key.velocity_broken:
            sub.prop(key, "velocity")
        else:
            sides = sub.row(heading="Sides")  # In and Out on one line, each side's vector under them
            for side in ("in", "out"):
                part = sides.row()
                _state(part, reasons.get(f"{side}_velocity"))
                part.prop(key, f"use_{side}_velocity")
                shown.append(reasons.get(f"{side}_velocity"))
            for side in ("in", "out"):
                if getattr(key, f"use_{side}_velocity"):
                    part = sub.column()
                    _state(part, reasons.get(f"{side}_velocity"))
                    part.prop(key, f"{side}_velocity", text=side.capitalize())
            if not (key.use_in_velocity or key.use_out_velocity):
                wrapped_labels(sub, context, "Broken: tick In, Out or both", "INFO")
    _reasons(col, context, shown, said=said)
    sub = col.column()
    _state(sub, reasons.get("scale_velocity"))
    sub.prop(key, "use_scale_velocity")
    if key.use_scale_velocity:
        sub.prop(key, "scale_velocity", text="")
    _reasons(col, context, (reasons.get("scale_velocity"),), said=said)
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
    _reasons(col, context, (reasons.get("tcb"),), said=said)
    wrapped_labels(col, context, APPROXIMATING_NOTE, "INFO")


def _draw_handles(layout, context, key) -> None:
    """The key's weighted (free-length) handles of the location: the toggle, each side's length and end."""
    col = _split_column(layout)
    col.prop(key, "use_handles")
    if not key.use_handles:
        return
    for side in ("left", "right"):
        col.prop(key, f"handle_{side}_time")
        col.prop(key, f"handle_{side}")
    text = "Free handles: the location becomes Blender F-curves (format 3); this key's tangent, velocity and TCB no "
    wrapped_labels(col, context, text + "longer apply", "INFO")


def _section(layout, idname: str, title: str, *, default_closed: bool):
    """A collapsible section of a panel (Blender's layout panel, so a panel fits the screen with it closed): its
    body to draw into, or None while it is closed. ``layout`` is the panel's own (a layout panel needs the panel's
    full width: not in a box, a column or a split)."""
    header, body = layout.panel(idname, default_closed=default_closed)
    header.label(text=title)
    return body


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
            wrapped_labels(col, context, "Name: use a-z, 0-9 and _ only", "ERROR")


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
            wrapped_labels(layout, context, settings.description, "INFO")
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
        if settings.artist_curves:
            draw_artist_curves(layout, context, settings)

        fps = animation_fps(settings)
        if len(settings.keys) < 2:
            wrapped_labels(layout, context, "Add at least 2 keys (Add uses the avatar at this frame)", "INFO")
        if abs(scene_fps(context.scene) - fps) > FPS_TOL:
            # Key times and frames count at the animation's rate; the scene only follows it at the bake.
            text = f"Frames at the animation's {fps:g} fps (scene: {scene_fps(context.scene):g})"
            wrapped_labels(layout, context, text, "INFO")
        for number in _duplicate_times(settings.keys):
            wrapped_labels(layout, context, f"Keys {number - 1} and {number} share a time", "ERROR")
        if not 0 <= settings.key_index < len(settings.keys):
            return
        key = settings.keys[settings.key_index]
        # Two sections, so that the panel fits the screen with either open: the pose (open at first) and the curve.
        # (Layout panels need the panel's full width: never inside a box or a column.)
        body = _section(layout, "canim_key_pose", f"Key {settings.key_index + 1}", default_closed=False)
        if body is not None:
            _draw_key_pose(body, context, key, fps)
            _draw_handles(body, context, key)
        body = _section(layout, "canim_key_curve", "Segment, Tangent, TCB", default_closed=True)
        if body is not None:
            _draw_key_curve(body, context, settings, settings.key_index, key)
        for problem in key_problems(settings, settings.key_index):  # said with the section closed too
            wrapped_labels(layout, context, f"Cannot bake: {problem}", "ERROR")


def draw_artist_curves(layout, context, settings) -> None:
    """The artist's curves the panel holds: that they are the interpolating motion, from where, how many channels,
    whether the keys still go with them, and the button that drops them."""
    box = layout.box()
    wrapped_labels(box, context, "Interpolating motion: the artist's curves", "FCURVE")
    wrapped_labels(box, context, f"From {settings.artist_source}, {curves_summary(settings)}")
    mismatch = curves_mismatch(settings)
    if mismatch is not None:
        wrapped_labels(box, context, f"Cannot bake: {mismatch}", "ERROR")
    else:
        text = "Editing a key's time or pose (or adding, removing, moving keys) stops the bake until undone or dropped"
        wrapped_labels(box, context, text, "INFO")
    box.operator("canim.curves_drop", icon="X")


def _draw_key_pose(layout, context, key, fps: float) -> None:
    """The active key's time (and the frame it falls on), location, orientation as given and scale."""
    col = _split_column(layout)
    col.prop(key, "time")
    sub = col.row()
    sub.alignment = "RIGHT"
    wrapped_labels(sub, context, f"{frame_label(key.time, fps)} at {fps:g} fps (animation)")
    col.prop(key, "location")
    # Full width: the three choices do not fit beside a label in the sidebar.
    layout.row().prop(key, "rotation_input", expand=True)
    col = _split_column(layout)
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
        wrapped_labels(col, context, "Holds the previous key's orientation", "INFO")
    col.prop(key, "use_scale")
    if key.use_scale:
        col.prop(key, "scale")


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
            wrapped_labels(col, context, f"Not used on {which}: {reason}", "INFO")
        col.separator()
        col.prop(settings, "easing")
        draw_easing_parameters(col, settings, settings.easing)
        col.prop(settings, "constant_speed")  # with easing: the loader's refusal is said below (curve_problems)
        reasons = curve_field_reasons(settings)
        _draw_loop(col, context, settings, reasons)
        col.separator()
        col.prop(settings, "rotation_mode")
        col.prop(settings, "euler_order")
        # A layout panel needs the panel's full width: drawn on the panel's layout, between two columns.
        closed = settings.rotation_mode != "follow_path"  # open at first where it applies
        body = _section(layout, "canim_follow_path", "Follow Path", default_closed=closed)
        if body is not None:
            _draw_path_frame(body.column(), context, settings, reasons)
        col = layout.column()
        for problem in curve_problems(settings):
            wrapped_labels(col, context, f"Cannot bake: {problem}", "ERROR")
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
        wrapped_labels(col, context, LOOP_NOTES[settings.loop], "INFO")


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
            wrapped_labels(col, context, MINIMAL_UP_NOTE, "INFO")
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
            wrapped_labels(layout, context, settings.last_report, "CHECKMARK")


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
            wrapped_labels(layout, context, f"No guides: {settings.guides_error}", "ERROR")
        # Live: every key change (in the list or by its marker, G / R / S in the viewport) re-bakes and redraws.
        layout.prop(settings, "live", toggle=True, icon="REC")
        if settings.live and settings.live_report:
            refused = settings.live_report.startswith("Live: cannot") or "failed" in settings.live_report
            wrapped_labels(layout, context, settings.live_report, "ERROR" if refused else "INFO")
        elif settings.show_guides:
            wrapped_labels(layout, context, GRAB_NOTE, "INFO")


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
