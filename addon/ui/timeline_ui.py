"""The Timeline sub-panel: a timeline preset (format 3, ``core.timeline``) built in the sidebar, baked and kept live.

``scene.canim_timeline`` (:class:`CANIM_PG_timeline`) holds the clips (:class:`CANIM_PG_clip`): each a generator of
the Library with its parameters (copied from the Library panel when the clip is added, edited per clip) or a preset
(a shipped preset's name or a file), and where and how it plays (``at``, ``label``, ``blend``, ``influence``,
``blend_in`` / ``blend_out``, ``repeat``, ``speed``, ``reverse``). The panel never checks a clip itself:
:func:`timeline_dict` writes the timeline preset the clips describe (with the header of the main panel: name,
description, avatar, fps) and :func:`animation_from_timeline` hands it to the loader (``core.animation.from_dict``),
whose refusal the panel shows in its words, the clip by number and name (:func:`panel_words`:
``clip 2 (spin): influence: ...``).

Bake writes both composed animations onto the panel's avatar through the panel's own bake (``blender.bake``), and
with *As NLA Strips* the clips as NLA tracks too (``blender.nla.build_tracks``, one track per clip; the baked actions
kept, unassigned, so the strips play), as ``bake_preset.py --nla`` does. Live re-bakes (``blender.rebake``) after every
change of a clip, in a one-shot timer (one re-bake per event, no undo step of its own) or inside the clip list
operator's own step, and after an undo or redo. The guides (``blender.guides``) draw the composed path
(a :class:`core.timeline.TimelineMotion` samples as any motion); their key markers are the composed poses, not keys
of the panel's list, so they are not selectable (a move would edit the key list's key of that number).

*Apply as Layer* puts the current canned animation (the key list or the timeline) onto each selected object as an NLA
strip over its own animation (``blender.nla.apply_as_layer``).
"""

from __future__ import annotations

import json
import os
import re
import time
import traceback
from pathlib import Path

import bpy
from bpy.app.handlers import persistent
from bpy.props import BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

from ..blender import bake, compat, guides, nla, rebake
from ..core import animation as core_animation
from ..core import library
from ..core import motion as core_motion
from ..core import timeline as core_timeline
from ..core.animation import PresetError
from . import library as library_ui
from .preset_conversion import animation_from_settings, apply_header, panel_error
from .values import animation_fps, float_value, quiet

SOURCE = "panel"
#: The defaults of a clip's fields (``core.timeline.Clip``): a field at its default is not written.
DEFAULTS = {"blend": "replace", "influence": 1.0, "blend_in": 0.0, "blend_out": 0.0, "repeat": 1.0, "speed": 1.0}
AT_ITEMS = [
    ("AFTER", "After Previous", 'When the previous clip ends (">"), plus the offset'),
    ("WITH", "With Previous", 'When the previous clip starts ("<"), plus the offset'),
    ("LABEL", "From Label", "When the clip of this label starts, plus the offset"),
    ("TIME", "At Time", "At this many seconds from the timeline's start"),
]
AT_ANCHORS = {"AFTER": ">", "WITH": "<"}
BLEND_ITEMS = [
    ("replace", "Replace", "Mix the clip's pose over what is below by the influence (NLA Replace)"),
    ("combine", "Combine", "Layer the clip's change from its own first pose over what is below (NLA Combine)"),
]
#: The list's icon of how a clip mixes: Combine adds, Replace sets.
BLEND_ICONS = {"replace": "SELECT_SET", "combine": "SELECT_EXTEND"}
SOURCE_ITEMS = [
    ("GENERATOR", "Generator", "A parametric animation of the Library, with its parameters"),
    ("PRESET", "Preset", "A shipped preset (by name) or a preset file"),
]
LAYER_SOURCE_ITEMS = [
    ("KEYS", "Keys", "The key list's animation"),
    ("TIMELINE", "Timeline", "The timeline's composed animation"),
]
LAYER_BLEND_ITEMS = [
    ("COMBINE", "Combine", "Add the animation's change from its first pose to the object's own animation"),
    ("REPLACE", "Replace", "The animation's pose over the object's own animation, by the influence"),
]


# --------------------------------------------------------------------------------------------------------------------
# Live


_pending: set[str] = set()  # scene names whose timeline asked for a re-bake
_updating = [0]  # inside the panel's own bulk writes (adding a clip): no re-bake per property


def _on_clip_changed(self, _context) -> None:
    if not _updating[0]:
        request(self.id_data)


def request(scene: bpy.types.Scene) -> None:
    """A clip changed: with the timeline's Live on, re-bake once the current event is handled (a drag of a field
    makes one re-bake per step, pushed into the step's own undo record by nothing: the timer is no operator)."""
    if getattr(scene, "canim_timeline", None) is None or not scene.canim_timeline.live:
        return
    _pending.add(scene.name)
    if not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=0.0)


def _tick() -> None:
    names = sorted(_pending)
    _pending.clear()
    for name in names:
        scene = bpy.data.scenes.get(name)
        if scene is not None and scene.canim_timeline.live:
            live_step(scene)
    return None


def live_step(scene: bpy.types.Scene) -> None:
    """Re-bake the timeline (in place where it can) and report it; a refusal or a bug is reported, never raised."""
    holder = scene.canim_timeline
    start = time.perf_counter()
    try:
        summary = bake_timeline(scene, live=True)
    except (PresetError, ValueError) as exc:
        _report(holder, f"Live: cannot bake: {_words(scene, exc)}", refused=True)
        return
    except Exception as exc:  # a bug: inside a timer or an update there is no operator to report it
        traceback.print_exc()
        _report(holder, f"Live failed ({type(exc).__name__}: {exc}); see the console", refused=True)
        return
    ms = 1000 * (time.perf_counter() - start)
    _report(holder, f"Live: {len(holder.clips)} clips re-baked in {ms:.0f} ms: {summary}", refused=False)


def _on_live_changed(self, _context) -> None:
    if self.live:
        live_step(self.id_data)  # in the toggle's own undo step
    else:
        _pending.discard(self.id_data.name)


def _on_guides_changed(self, _context) -> None:
    scene = self.id_data
    if not self.show_guides:
        guides.remove_guides(scene)
        return
    try:
        motion, _ = core_motion.compile_checked(animation_from_timeline(scene))
    except PresetError as exc:
        guides.remove_guides(scene)
        _report(self, f"no guides: {_words(scene, exc)}", refused=True)
        return
    draw_guides(scene, motion, live_avatar(scene))


@persistent
def on_undo(scene: bpy.types.Scene, *_args) -> None:
    """After an undo or redo: with Live on, re-bake from the clips that came back."""
    if getattr(scene, "canim_timeline", None) is not None and scene.canim_timeline.live:
        request(scene)


_HANDLERS = ((bpy.app.handlers.undo_post, on_undo), (bpy.app.handlers.redo_post, on_undo))


def register() -> None:
    for handlers, handler in _HANDLERS:
        if handler not in handlers:
            handlers.append(handler)


def unregister() -> None:
    for handlers, handler in _HANDLERS:
        while handler in handlers:
            handlers.remove(handler)
    _pending.clear()
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)


# --------------------------------------------------------------------------------------------------------------------
# Properties


_GENERATOR_ITEMS = [
    (g.name, g.name.replace("_", " ").capitalize(), g.description, i) for i, g in enumerate(library.GENERATORS.values())
]


def _on_generator_changed(self, context) -> None:
    """Another generator: its parameters at their defaults."""
    if _updating[0]:
        return
    set_params(self, library.get(self.generator), None)
    _on_clip_changed(self, context)


class CANIM_PG_clip_param(bpy.types.PropertyGroup):
    """One parameter of a generator clip: its name, kind (``float``, ``int``, ``bool``) and value (in the field of
    its kind)."""

    kind: StringProperty(name="Kind", default="float")
    number: FloatProperty(name="Value", precision=4, update=_on_clip_changed)
    integer: IntProperty(name="Value", update=_on_clip_changed)
    switch: BoolProperty(name="Value", update=_on_clip_changed)


class CANIM_PG_clip(bpy.types.PropertyGroup):
    """One clip of the timeline (the fields of a timeline preset's clip)."""

    source: EnumProperty(name="Source", items=SOURCE_ITEMS, default="GENERATOR", update=_on_clip_changed)
    generator: EnumProperty(name="Generator", items=_GENERATOR_ITEMS, update=_on_generator_changed)
    params: CollectionProperty(type=CANIM_PG_clip_param)
    preset: StringProperty(
        name="Preset",
        description="A shipped preset's name (bouncing_ball) or a preset file",
        subtype="FILE_PATH",
        update=_on_clip_changed,
    )
    label: StringProperty(
        name="Label",
        description="A name later clips can start from (a-z, 0-9 and _; empty: none)",
        update=_on_clip_changed,
    )
    at_mode: EnumProperty(name="Start", items=AT_ITEMS, default="AFTER", update=_on_clip_changed)
    at_time: FloatProperty(
        name="At (s)", description="Seconds from the timeline's start", min=0.0, precision=3, update=_on_clip_changed
    )
    at_label: StringProperty(name="Label", description="The label of an earlier clip", update=_on_clip_changed)
    at_offset: FloatProperty(
        name="Offset (s)",
        description="Seconds after (or, negative, before) the anchor",
        precision=3,
        update=_on_clip_changed,
    )
    blend: EnumProperty(name="Blend", items=BLEND_ITEMS, default="replace", update=_on_clip_changed)
    influence: FloatProperty(
        name="Influence",
        description="How much of the clip is mixed in (0 to 1)",
        default=1.0,
        min=0.0,
        max=1.0,
        update=_on_clip_changed,
    )
    blend_in: FloatProperty(
        name="Blend In (s)",
        description="Seconds the influence ramps up at the clip's start",
        min=0.0,
        precision=3,
        update=_on_clip_changed,
    )
    blend_out: FloatProperty(
        name="Blend Out (s)",
        description="Seconds the influence ramps down at the clip's end",
        min=0.0,
        precision=3,
        update=_on_clip_changed,
    )
    repeat: FloatProperty(
        name="Repeat",
        description="Plays the clip this many times (fractions too)",
        default=1.0,
        min=core_timeline.REPEAT_RANGE[0],
        max=core_timeline.REPEAT_RANGE[1],
        update=_on_clip_changed,
    )
    speed: FloatProperty(
        name="Speed",
        description="How fast the clip plays (the NLA strip's scale is 1 / speed)",
        default=1.0,
        min=core_timeline.SPEED_RANGE[0],
        max=core_timeline.SPEED_RANGE[1],
        update=_on_clip_changed,
    )
    reverse: BoolProperty(name="Reverse", description="Play the clip backwards", update=_on_clip_changed)


class CANIM_PG_timeline(bpy.types.PropertyGroup):
    """The Timeline panel's clips and options (``scene.canim_timeline``)."""

    clips: CollectionProperty(type=CANIM_PG_clip)
    clip_index: IntProperty(name="Clip", default=0)
    as_nla: BoolProperty(
        name="As NLA Strips",
        description="Also write the clips as NLA tracks on the avatar (one per clip, editable in the NLA editor); "
        "the baked actions stay, unassigned, so the strips play",
        default=False,
        update=_on_clip_changed,
    )
    show_guides: BoolProperty(
        name="Guides", description="Draw the composed path's guides in the viewport", update=_on_guides_changed
    )
    live: BoolProperty(
        name="Live",
        description="Re-bake the timeline onto the avatar at every change of a clip",
        update=_on_live_changed,
    )
    report: StringProperty(name="Timeline Report", description="What the last bake or Live step did")
    report_refused: BoolProperty(name="Refused", description="The report is a refusal")
    layer_source: EnumProperty(name="Animation", items=LAYER_SOURCE_ITEMS, default="KEYS")
    layer_blend: EnumProperty(name="Blend", items=LAYER_BLEND_ITEMS, default="COMBINE")
    layer_report: StringProperty(name="Layer Report", description="What the last Apply as Layer did")


def _report(holder, text: str, *, refused: bool) -> None:
    if holder.report != text:
        holder.report = text
    if holder.report_refused != refused:
        holder.report_refused = refused


def set_params(clip, generator: library.Generator, values: dict | None) -> None:
    """The clip's parameters: every one of ``generator``'s, at ``values`` (default: the generator's defaults)."""
    values = generator.defaults() if values is None else values
    _updating[0] += 1
    try:
        clip.params.clear()
        for param in generator.params:
            item = clip.params.add()
            item.name = param.name
            item.kind = param.kind.__name__
            value = values.get(param.name, param.default)
            if param.kind is bool:
                item.switch = bool(value)
            elif param.kind is int:
                item.integer = int(value)
            else:
                item.number = float(value)
    finally:
        _updating[0] -= 1


def param_value(item):
    """A parameter's value as the generator reads it (a float as typed: float32 shortened)."""
    if item.kind == "bool":
        return bool(item.switch)
    if item.kind == "int":
        return int(item.integer)
    return float_value(item.number)


# --------------------------------------------------------------------------------------------------------------------
# The timeline preset


def at_value(clip) -> str | float:
    """The clip's ``at``: seconds, or ``>`` / ``<`` / a label with the offset (``">+0.5"``)."""
    if clip.at_mode == "TIME":
        return float_value(clip.at_time)
    anchor = AT_ANCHORS.get(clip.at_mode, clip.at_label.strip())
    offset = float_value(clip.at_offset)
    if offset == 0:
        return anchor
    return f"{anchor}{'+' if offset > 0 else '-'}{abs(offset)!r}"


def clip_dict(clip) -> dict:
    """The clip's JSON object as a timeline preset writes it (fields at their defaults left out)."""
    if clip.source == "GENERATOR":
        entry = {"generator": clip.generator, "params": {p.name: param_value(p) for p in clip.params}}
    else:
        preset = clip.preset.strip()
        entry = {"preset": bpy.path.abspath(preset) if preset.startswith("//") else preset}
    if clip.label:
        entry["label"] = clip.label
    at = at_value(clip)
    if at != ">":
        entry["at"] = at
    if clip.blend != DEFAULTS["blend"]:
        entry["blend"] = clip.blend
    for name in ("influence", "blend_in", "blend_out", "repeat", "speed"):
        value = float_value(getattr(clip, name))
        if value != DEFAULTS[name]:
            entry[name] = value
    if clip.reverse:
        entry["reverse"] = True
    return entry


def timeline_dict(scene: bpy.types.Scene) -> dict:
    """The timeline preset of the panel: the main panel's header (name, description, avatar, fps) and the clips.
    Raises PresetError for what the loader cannot be asked (no clip; a label start without a label)."""
    settings, holder = scene.canim, scene.canim_timeline
    if not holder.clips:
        raise PresetError(SOURCE, "timeline", "no clips: add one from the Library or a preset")
    for index, clip in enumerate(holder.clips):
        if clip.at_mode == "LABEL" and not clip.at_label.strip():
            raise PresetError(SOURCE, f"timeline[{index}].at", "From Label needs the label of an earlier clip")
        if clip.source == "PRESET" and not clip.preset.strip():
            raise PresetError(SOURCE, f"timeline[{index}].preset", "no preset given: a shipped preset's name or a file")
    return {
        "format": core_animation.FORMAT,
        "version": 3,
        "name": settings.name,
        "description": settings.description,
        "avatar": {"shape": settings.avatar_shape, "size": float_value(settings.avatar_size)},
        "fps": animation_fps(settings),
        "timeline": [clip_dict(clip) for clip in holder.clips],
    }


def animation_from_timeline(scene: bpy.types.Scene) -> core_animation.Animation:
    """The panel's timeline validated by the loader; raises PresetError naming the clip's field."""
    return core_animation.from_dict(timeline_dict(scene), source=SOURCE)


def clip_name(clip) -> str:
    """How the list names a clip: its label, else its generator or preset."""
    if clip.label:
        return clip.label
    if clip.source == "GENERATOR":
        return clip.generator
    return Path(clip.preset.strip()).stem or "(no preset)"


def panel_words(message: str, clips) -> str:
    """A loader message in the panel's words: ``timeline[1].influence: ...`` -> ``clip 2 (spin): influence: ...``."""

    def clip(match: re.Match) -> str:
        index = int(match.group(1))
        name = f" ({clip_name(clips[index])})" if index < len(clips) else ""
        return f"clip {index + 1}{name}" + (": " if match.group(2) else "")

    return re.sub(r"timeline\[(\d+)\](\.)?", clip, message)


def _words(scene, exc: Exception) -> str:
    text = panel_error(exc) if isinstance(exc, PresetError) else str(exc)
    return panel_words(text, scene.canim_timeline.clips)


def is_timeline_file(path: Path) -> bool:
    """True for a preset file that gives a ``timeline`` (a quick look for menus; the loader checks it all)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and "timeline" in data


def apply_timeline(scene: bpy.types.Scene, animation: core_animation.Animation, *, folder: Path | None = None) -> None:
    """Put a timeline preset (loaded and checked) into the panel: its header into the main panel (name,
    description, avatar, fps), its clips into the list, each as written (``at`` as its mode, anchor and offset; a
    generator's parameters its defaults with the preset's values over them; a preset clip's file found next to the
    timeline's ``folder`` kept as its full path). ValueError for what the panel cannot hold (no timeline, an inline
    preset clip), before anything changes."""
    timeline = animation.timeline
    if timeline is None:
        raise ValueError(f"{animation.name} is not a timeline (it gives keys): load it with the Presets menu")
    for index, clip in enumerate(timeline.clips):
        if "animation" in clip.entry:
            raise ValueError(
                f"clip {index + 1} ({clip.animation.name}) is an inline preset, which the panel cannot edit: "
                "save it as a preset file and name the file in the clip"
            )
    settings, holder = scene.canim, scene.canim_timeline
    with quiet():
        apply_header(settings, animation)
    _updating[0] += 1
    try:
        holder.clips.clear()
        for clip in timeline.clips:
            _clip_from(holder.clips.add(), clip, folder)
        holder.clip_index = 0
    finally:
        _updating[0] -= 1


def _clip_from(item, clip: core_timeline.Clip, folder: Path | None) -> None:
    entry = clip.entry
    if "generator" in entry:
        item.source = "GENERATOR"
        generator = library.get(entry["generator"])
        item.generator = generator.name
        set_params(item, generator, {**generator.defaults(), **entry.get("params", {})})
    else:
        item.source = "PRESET"
        name = entry["preset"]
        beside = folder / name if folder is not None else None
        item.preset = str(beside.resolve()) if beside is not None and beside.is_file() else name
    item.label = clip.label or ""
    at = entry.get("at", ">")
    if isinstance(at, str):
        match = core_timeline.AT_PATTERN.fullmatch(at)
        anchor = match["anchor"]
        item.at_mode = {">": "AFTER", "<": "WITH"}.get(anchor, "LABEL")
        item.at_label = anchor if item.at_mode == "LABEL" else ""
        item.at_offset = float(match["offset"] or 0.0)
    else:
        item.at_mode = "TIME"
        item.at_time = float(at)
    item.blend = clip.blend
    for name in ("influence", "blend_in", "blend_out", "repeat", "speed"):
        setattr(item, name, getattr(clip, name))
    item.reverse = clip.reverse


# --------------------------------------------------------------------------------------------------------------------
# Bake


def live_avatar(scene: bpy.types.Scene) -> bpy.types.Object | None:
    obj = scene.canim.avatar
    return obj if obj is not None and scene.objects.get(obj.name) == obj else None


def timeline_tracks(obj: bpy.types.Object, name: str) -> list:
    adt = obj.animation_data
    prefix = f"{nla.TRACK_PREFIX}{name}."
    return [t for t in adt.nla_tracks if t.name.startswith(prefix)] if adt else []


def bake_timeline(scene: bpy.types.Scene, *, live: bool = False) -> str:
    """Bake the panel's timeline onto its avatar (``live``: in place where it can, as Live re-bakes keys), with As NLA
    Strips its clips as NLA tracks too, and redraw the guides when shown; the summary. PresetError for a timeline
    the loader refuses, ValueError for what the avatar cannot take."""
    holder = scene.canim_timeline
    motion, samples = core_motion.compile_checked(animation_from_timeline(scene))
    obj = live_avatar(scene)
    if obj is None:
        raise ValueError("no avatar: create one or use the active object (Avatar panel)")
    if holder.as_nla and obj.rotation_mode != "QUATERNION":
        raise ValueError(
            f"As NLA Strips: the strips key rotation_quaternion; the avatar {obj.name} rotates in "
            f"{obj.rotation_mode} (create an avatar, or set its rotation mode to Quaternion)"
        )
    name = motion.animation.name
    if live:
        result, _ = rebake.rebake(motion, scene=scene, obj=obj, samples=samples)
    else:
        result = bake.bake_animation(motion, scene=scene, obj=obj, key_mode="sampled", samples=samples)
    summary = result.summary()
    adt = result.object.animation_data
    for track in timeline_tracks(result.object, name):  # an earlier NLA bake's, or this one's, made afresh
        adt.nla_tracks.remove(track)
    if holder.as_nla:
        made = nla.build_tracks(motion, result.object, variant="interpolating")
        compat.assign_action(result.object, None)
        summary += f"; {len(made.tracks)} NLA tracks, one per clip (the baked actions kept, unassigned)"
    scene.canim.avatar = result.object
    if holder.show_guides:
        draw_guides(scene, motion, result.object)
    return summary


def draw_guides(scene, motion, obj) -> None:
    """The composed path's guides; its key markers (the composed poses) not selectable (see the module's notes)."""
    drawn = guides.show_guides(scene, motion, obj, handles=scene.canim.show_handles, frames=scene.canim.show_frames)
    for marker in drawn.markers:
        if not marker.hide_select:
            marker.hide_select = True


# --------------------------------------------------------------------------------------------------------------------
# Operators


def _fail(operator, message: str) -> set[str]:
    operator.report({"ERROR"}, message)
    return {"CANCELLED"}


def _added(context, clip) -> None:
    """A clip was added, removed or moved (in the operator's own undo step): with Live on, re-bake now."""
    holder = context.scene.canim_timeline
    if holder.live:
        live_step(context.scene)


def _new_clip(holder):
    clip = holder.clips.add()
    holder.clip_index = len(holder.clips) - 1
    return clip


class CANIM_OT_timeline_add_generator(bpy.types.Operator):
    """Add a clip of the Library's chosen generator with the Library's parameter values, after the last clip"""

    bl_idname = "canim.timeline_add_generator"
    bl_label = "Add from Library"
    bl_options = {"REGISTER", "UNDO"}

    generator: StringProperty(name="Generator", description="Default: the Library's", options={"SKIP_SAVE"})

    def execute(self, context):
        scene = context.scene
        name = self.generator or scene.canim_library.generator
        try:
            generator = library.get(name)
        except ValueError as exc:
            return _fail(self, f"cannot add the clip: {exc}")
        values = library_ui.params_of(scene.canim_library, generator)
        holder = scene.canim_timeline
        _updating[0] += 1
        try:
            clip = _new_clip(holder)
            clip.source = "GENERATOR"
            clip.generator = generator.name
            set_params(clip, generator, values)
        finally:
            _updating[0] -= 1
        _added(context, clip)
        self.report({"INFO"}, f"added clip {len(holder.clips)}: {generator.name} ({_params_text(clip)})")
        return {"FINISHED"}


def _params_text(clip) -> str:
    return ", ".join(f"{p.name} {param_value(p):g}" for p in clip.params) or "no parameters"


class _ChoosesPreset:
    """An operator on a preset named by ``preset`` (a shipped preset's name, declared by each operator with its own
    description) or chosen as ``filepath`` in the file browser, which opens when neither is given."""

    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", subtype="FILE_PATH", options={"SKIP_SAVE"})
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def invoke(self, context, _event):
        if self.preset or self.filepath:
            return self.execute(context)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def chosen_path(self) -> Path | None:
        """The file ``preset`` (``.json`` optional) or ``filepath`` names."""
        if self.preset:
            return core_animation.shipped_presets_dir() / f"{self.preset.removesuffix('.json')}.json"
        return Path(bpy.path.abspath(self.filepath)) if self.filepath else None


class CANIM_OT_timeline_add_preset(_ChoosesPreset, bpy.types.Operator):
    """Add a clip of a preset (a shipped preset by name, or a preset file chosen in the file browser)"""

    bl_idname = "canim.timeline_add_preset"
    bl_label = "Add Preset Clip"

    preset: StringProperty(name="Preset", description="A shipped preset's name", options={"SKIP_SAVE"})

    def execute(self, context):
        path = self.chosen_path()
        if path is None:
            return _fail(self, "cannot add the clip: no preset given")
        if self.preset and not path.is_file():
            names = ", ".join(p.stem for p in core_animation.preset_files(core_animation.shipped_presets_dir()))
            return _fail(self, f"cannot add the clip: no shipped preset {self.preset!r} (shipped: {names})")
        try:
            animation = core_animation.load(path)
        except PresetError as exc:
            return _fail(self, f"cannot add the clip: {exc}")
        holder = context.scene.canim_timeline
        _updating[0] += 1
        try:
            clip = _new_clip(holder)
            clip.source = "PRESET"
            clip.preset = self.preset or str(path)
        finally:
            _updating[0] -= 1
        _added(context, clip)
        self.report({"INFO"}, f"added clip {len(holder.clips)}: preset {animation.name} ({len(animation.keys)} keys)")
        return {"FINISHED"}


class CANIM_OT_timeline_remove(bpy.types.Operator):
    """Remove the active clip"""

    bl_idname = "canim.timeline_remove"
    bl_label = "Remove Clip"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(
        name="Index", description="Clip to remove (-1: the active clip)", default=-1, options={"SKIP_SAVE"}
    )

    def execute(self, context):
        holder = context.scene.canim_timeline
        index = holder.clip_index if self.index < 0 else self.index
        if not 0 <= index < len(holder.clips):
            return _fail(self, "no clip to remove" if not holder.clips else f"there is no clip {index + 1}")
        name = clip_name(holder.clips[index])
        holder.clips.remove(index)
        holder.clip_index = min(index, max(len(holder.clips) - 1, 0))
        _added(context, None)
        self.report({"INFO"}, f"removed clip {index + 1} ({name}); {len(holder.clips)} clips left")
        return {"FINISHED"}


class CANIM_OT_timeline_move(bpy.types.Operator):
    """Move the active clip up (earlier, lower layer) or down (later, higher layer) the list"""

    bl_idname = "canim.timeline_move"
    bl_label = "Move Clip"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(name="Direction", items=[("UP", "Up", "Earlier"), ("DOWN", "Down", "Later")], default="UP")

    def execute(self, context):
        holder = context.scene.canim_timeline
        index = holder.clip_index
        if not 0 <= index < len(holder.clips):
            return _fail(self, "no clip selected")
        other = index - 1 if self.direction == "UP" else index + 1
        if not 0 <= other < len(holder.clips):
            return _fail(self, f"clip {index + 1} is the {'first' if self.direction == 'UP' else 'last'} clip already")
        holder.clips.move(index, other)
        holder.clip_index = other
        _added(context, None)
        self.report({"INFO"}, f"moved clip {index + 1} ({clip_name(holder.clips[other])}) to {other + 1}")
        return {"FINISHED"}


class CANIM_OT_timeline_bake(bpy.types.Operator):
    """Bake the timeline's composed animations onto the avatar (with As NLA Strips, its clips as NLA tracks too);
    baking again replaces them"""

    bl_idname = "canim.timeline_bake"
    bl_label = "Bake Timeline"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        holder = scene.canim_timeline
        try:
            summary = bake_timeline(scene)
        except (PresetError, ValueError) as exc:
            _report(holder, f"cannot bake: {_words(scene, exc)}", refused=True)
            return _fail(self, holder.report)
        except Exception as exc:  # a bug, not an input error
            traceback.print_exc()
            return _fail(self, f"bake failed ({type(exc).__name__}: {exc}); see the console")
        _report(holder, summary, refused=False)
        scene.canim.last_report = summary
        self.report({"INFO"}, summary)
        return {"FINISHED"}


class CANIM_OT_timeline_load(_ChoosesPreset, bpy.types.Operator):
    """Load a timeline preset into the Timeline panel (its clips, and its name, avatar and fps into the main panel)"""

    bl_idname = "canim.timeline_load"
    bl_label = "Load Timeline"

    preset: StringProperty(name="Preset", description="A shipped timeline preset's name", options={"SKIP_SAVE"})

    def execute(self, context):
        path = self.chosen_path()
        if path is None:
            return _fail(self, "cannot load a timeline: no preset given")
        try:
            animation = core_animation.load(path)
            apply_timeline(context.scene, animation, folder=path.parent)
        except (PresetError, ValueError) as exc:
            return _fail(self, f"cannot load the timeline: {exc}")
        _added(context, None)
        clips = len(context.scene.canim_timeline.clips)
        self.report({"INFO"}, f"loaded timeline {animation.name}: {clips} clips from {path}")
        return {"FINISHED"}


class CANIM_OT_timeline_export(bpy.types.Operator, ExportHelper):
    """Write the timeline as a timeline preset file (format 3), checked by the loader first"""

    bl_idname = "canim.timeline_export"
    bl_label = "Export Timeline"
    bl_options = {"REGISTER"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def invoke(self, context, _event):
        folder = os.path.dirname(self.filepath) if self.filepath else ""
        self.filepath = os.path.join(folder, context.scene.canim.name + self.filename_ext)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        scene = context.scene
        if not self.filepath:
            return _fail(self, "no file given")
        try:
            animation = animation_from_timeline(scene)
        except PresetError as exc:
            return _fail(self, f"cannot export: {_words(scene, exc)}")
        path = bpy.path.abspath(self.filepath)
        try:
            # The file browser already warned about an existing file (check_existing), as Blender's exporters do.
            core_animation.dump(animation, path, overwrite=True)
        except OSError as exc:
            return _fail(self, f"cannot write {path}: {exc.strerror or exc}")
        self.report({"INFO"}, f"exported timeline {animation.name} ({len(animation.timeline.clips)} clips) to {path}")
        return {"FINISHED"}


def layer_motion(scene) -> core_motion.Motion:
    """The animation Apply as Layer applies: the key list's or the timeline's, compiled and checked."""
    holder = scene.canim_timeline
    if holder.layer_source == "TIMELINE":
        animation = animation_from_timeline(scene)
    else:
        animation = animation_from_settings(scene.canim)
    motion, _ = core_motion.compile_checked(animation)
    return motion


class CANIM_OT_apply_as_layer(bpy.types.Operator):
    """Put the canned animation (the key list's or the timeline's) on each selected object as an NLA strip over its
    own animation (Combine: added to it; Replace: mixed over it), the object's own action untouched"""

    bl_idname = "canim.apply_as_layer"
    bl_label = "Apply as Layer"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if not context.selected_objects:
            cls.poll_message_set("select the objects to layer the animation on")
            return False
        return True

    def execute(self, context):
        scene = context.scene
        holder = scene.canim_timeline
        if not hasattr(nla, "plan_layer"):
            return _fail(self, "Apply as Layer is not available in this version (blender.nla.plan_layer)")
        try:
            motion = layer_motion(scene)
        except PresetError as exc:
            return _fail(self, f"cannot apply as layer: {_words(scene, exc)}")
        objects = sorted(context.selected_objects, key=lambda o: o.name)
        blend = holder.layer_blend.lower()
        # Every object checked before any is changed: a refusal leaves them all as they were.
        try:
            plans = [nla.plan_layer(obj, motion, blend=blend, scene=scene) for obj in objects]
        except ValueError as exc:
            return _fail(self, f"cannot apply as layer: {exc}")
        try:
            for plan in plans:
                nla.write_layer(plan, scene=scene)
        except Exception as exc:  # a bug: the checks passed
            traceback.print_exc()
            return _fail(self, f"apply as layer failed ({type(exc).__name__}: {exc}); see the console")
        done = [obj.name for obj in objects]
        what = "timeline" if holder.layer_source == "TIMELINE" else "keys"
        holder.layer_report = (
            f"{motion.animation.name} ({what}) as a {holder.layer_blend.lower()} NLA layer on {len(done)} objects: "
            f"{', '.join(done[:3])}{' ...' if len(done) > 3 else ''}; their own actions untouched"
        )
        self.report({"INFO"}, holder.layer_report)
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------------------------------
# Drawing


class CANIM_UL_clips(bpy.types.UIList):
    """The clip list: number, name, where it starts (its ``at``), how it mixes (blend icon and influence)."""

    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_propname, index):
        if self.layout_type not in {"DEFAULT", "COMPACT"}:
            layout.alignment = "CENTER"
            layout.label(text=f"{index + 1}")
            return
        split = layout.split(factor=0.1, align=True)
        split.label(text=f"{index + 1}")
        # The name gets half the row (it was cut to "ho..." sharing it with three labels), its start and mix the rest.
        split = split.split(factor=0.45, align=True)
        split.label(text=clip_name(item))
        row = split.row(align=True)
        at = at_value(item)
        row.label(text=f"{at:g} s" if isinstance(at, float) else at)
        row.label(text="", icon=BLEND_ICONS[item.blend])
        row.label(text=f"{float_value(item.influence):g}")


class CANIM_MT_timeline_presets(bpy.types.Menu):
    bl_label = "Add Preset Clip"
    bl_description = "Add a clip of a shipped preset or a preset file; load or export a whole timeline"

    def draw(self, _context):
        layout = self.layout
        for path in core_animation.preset_files(core_animation.shipped_presets_dir()):
            layout.operator(
                "canim.timeline_add_preset", text=path.stem.replace("_", " ").capitalize()
            ).preset = path.stem
        layout.operator("canim.timeline_add_preset", text="Preset File...", icon="FILEBROWSER")
        layout.separator()
        layout.label(text="Load a Timeline")
        for path in core_animation.preset_files(core_animation.shipped_presets_dir()):
            if is_timeline_file(path):
                text = path.stem.replace("_", " ").capitalize()
                layout.operator("canim.timeline_load", text=text, icon="NLA").preset = path.stem
        layout.operator("canim.timeline_load", text="Timeline File...", icon="FILEBROWSER")
        layout.operator("canim.timeline_export", text="Export Timeline...", icon="EXPORT")


class VIEW3D_PT_canim_timeline(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Canned"
    bl_parent_id = "VIEW3D_PT_canim_main"
    bl_label = "Timeline"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        from .panel import wrapped_labels  # the panel's own wrapping

        scene = context.scene
        holder = scene.canim_timeline
        layout = self.layout
        row = layout.row(align=True)
        generator = scene.canim_library.generator.replace("_", " ").capitalize()
        row.operator("canim.timeline_add_generator", text=f"Add {generator}", icon="ADD")
        row.menu("CANIM_MT_timeline_presets", text="Preset", icon="PRESET")
        row = layout.row()
        row.template_list("CANIM_UL_clips", "", holder, "clips", holder, "clip_index", rows=3)
        col = row.column(align=True)
        col.operator("canim.timeline_remove", icon="REMOVE", text="")
        col.separator()
        col.operator("canim.timeline_move", icon="TRIA_UP", text="").direction = "UP"
        col.operator("canim.timeline_move", icon="TRIA_DOWN", text="").direction = "DOWN"
        if not holder.clips:
            wrapped_labels(layout, context, "Add clips from the Library (its generator and values) or a preset", "INFO")
        elif 0 <= holder.clip_index < len(holder.clips):
            _draw_clip(layout, context, holder.clips[holder.clip_index], holder.clip_index)
        layout.separator()
        row = layout.row(align=True)
        row.prop(holder, "as_nla", toggle=True, icon="NLA")
        row.prop(holder, "show_guides", toggle=True, icon="CURVE_PATH")
        row = layout.row(align=True)
        row.scale_y = 1.3
        row.operator("canim.timeline_bake", icon="RENDER_ANIMATION")
        row.prop(holder, "live", toggle=True, icon="REC", text="Live")
        if holder.report:
            wrapped_labels(layout, context, holder.report, "ERROR" if holder.report_refused else "CHECKMARK")
        _draw_layer(layout, context, holder)


def _draw_clip(layout, context, clip, index: int) -> None:
    body = layout.column()
    col = body.column()
    col.use_property_split = True
    col.use_property_decorate = False
    col.prop(clip, "source")
    if clip.source == "GENERATOR":
        col.prop(clip, "generator")
        for item in clip.params:
            field = {"bool": "switch", "int": "integer"}.get(item.kind, "number")
            col.prop(item, field, text=item.name.replace("_", " ").capitalize())
    else:
        col.prop(clip, "preset")
    col.prop(clip, "label")
    col.prop(clip, "at_mode")
    if clip.at_mode == "TIME":
        col.prop(clip, "at_time")
    else:
        if clip.at_mode == "LABEL":
            col.prop(clip, "at_label")
        col.prop(clip, "at_offset")
    body.row().prop(clip, "blend", expand=True)
    col = body.column()
    col.use_property_split = True
    col.use_property_decorate = False
    col.prop(clip, "influence", slider=True)
    # Two to a row (the fields named inside them), so that a clip of eight parameters and a bake's report still fit
    # the sidebar's height.
    row = body.row(align=True)
    row.prop(clip, "blend_in", text="Blend In")
    row.prop(clip, "blend_out", text="Out")
    row = body.row(align=True)
    row.prop(clip, "repeat")
    row.prop(clip, "speed")
    body.prop(clip, "reverse")


def _draw_layer(layout, context, holder) -> None:
    from .panel import wrapped_labels

    header, body = layout.panel("canim_apply_layer", default_closed=True)
    header.label(text="Apply as Layer")
    if body is None:
        return
    body.row().prop(holder, "layer_source", expand=True)
    body.row().prop(holder, "layer_blend", expand=True)
    count = len(context.selected_objects)
    body.operator("canim.apply_as_layer", text=f"Apply as Layer to {count} Selected", icon="NLA_PUSHDOWN")
    if holder.layer_report:
        wrapped_labels(body, context, holder.layer_report, "CHECKMARK")


CLASSES = (
    CANIM_PG_clip_param,
    CANIM_PG_clip,
    CANIM_PG_timeline,
    CANIM_OT_timeline_add_generator,
    CANIM_OT_timeline_add_preset,
    CANIM_OT_timeline_remove,
    CANIM_OT_timeline_move,
    CANIM_OT_timeline_bake,
    CANIM_OT_timeline_load,
    CANIM_OT_timeline_export,
    CANIM_OT_apply_as_layer,
    CANIM_UL_clips,
    CANIM_MT_timeline_presets,
    VIEW3D_PT_canim_timeline,
)
