"""Checks in the real Blender window, which the bpy module cannot do: undo of every data-changing operator, the
sidebar drawing without errors on the "Canned" tab; and the README screenshot (``--shot``).

Run inside the real Blender with a virtual screen (the project is bound at /project), from the project root:

    /work/shared/tools/real-blender shot out/ui_check.png 40 \
        --python /project/blender_scripts/ui_check.py
    CLICKS="1371,731 1369,156 1371,668" /work/shared/tools/real-blender shot docs/panel.png 15 \
        --python /project/blender_scripts/ui_check.py -- --shot --guides

(the clicks fold the Curves, Avatar and Guides sub-panels so that Bake, its Key Mode and its report fit the 1600x900
screen; ``--guides`` shows the viewport guides of the baked ball instead of Blender's motion path).

The checks write ``out/ui_check.json`` (``{"passed": bool, "checks": [...]}``) and quit Blender; ``--shot`` leaves
the window open on a baked bouncing ball with the sidebar showing the Canned tab. ``--zip PATH`` installs a built
extension zip (as a user does) instead of loading the add-on from ``addon/``. ``--preset NAME`` bakes another shipped
preset for the shot (``--shot --preset crawling_bug --guides``: the dense case), ``--guides`` draws its viewport
guides (``--handles``: with the tangent handles) and frames the whole path. ``--drag-marker`` (guides on) turns Live
on and drags the marker of key 7 (:data:`DRAG_KEY`) up with the interactive move (``transform.translate`` invoked
with Z, the pointer warped up :data:`DRAG_PIXELS` pixels), left running for the screenshot; it prints the key's
location before and during the drag.

The README's sidebar sheet and marker drag (docs/figures/sidebar.png, docs/figures/marker_drag.png) are remade by
``.venv/bin/python tools/sidebar_figures.py`` (as root, about 5 minutes), which takes these shots one after another
and puts the sidebar columns side by side. The sheet's shots each fold the six sub-panels open at start (Avatar, Key
Frames, Curves, Guides, Bake, Library: a click on each header, top to bottom) and open one (its folded header), e.g.
the Library:

    CLICKS="1400,156 1400,182 1400,208 1400,234 1400,260 1400,286 1400,286" /work/shared/tools/real-blender shot \
        out/library.png 15 \
        --python /project/blender_scripts/ui_check.py -- --shot --guides

(the last click opens: About 130, Avatar 156, Key Frames 182, Curves 208, Guides 234, Bake 260, Library 286, Apply to
Selected 312; then ``1400,369 1400,395`` fold Key 2 and open Segment, Tangent, TCB under Key Frames, ``1400,486``
opens Follow Path under Curves), and the drag:

    /work/shared/tools/real-blender shot out/marker_drag.png 15 \
        --python /project/blender_scripts/ui_check.py -- --shot --drag-marker

The Timeline sub-panel (a three-clip timeline built, baked and its guides drawn; the panel re-registered open and
first under the main panel for the shot, so no clicks are needed):

    /work/shared/tools/real-blender shot out/timeline_panel.png 20 \
        --python /project/blender_scripts/ui_check.py -- --shot --timeline
"""

from __future__ import annotations

import functools
import importlib
import itertools
import json
import math
import sys
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: F401, I001  (first: `import canned_animations` finds addon/, also under the blender binary)

import bpy
from mathutils import Euler

ROOT = Path(__file__).resolve().parents[1]
RESULT = ROOT / "out" / "ui_check.json"
TAB = "Canned"

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
SHOT = "--shot" in argv
ZIP = argv[argv.index("--zip") + 1] if "--zip" in argv else None
PRESET = ROOT / "presets" / f"{argv[argv.index('--preset') + 1] if '--preset' in argv else 'bouncing_ball'}.json"
DRAG_MARKER = "--drag-marker" in argv
GUIDES = "--guides" in argv or "--handles" in argv or DRAG_MARKER
HANDLES = "--handles" in argv
#: ``--timeline`` (with ``--shot``): the three-clip timeline of :func:`check_timeline` built, baked and its guides
#: drawn, clip 2 active in the Timeline panel.
TIMELINE = "--timeline" in argv
#: ``--drag-marker``: the key whose marker is dragged (the bouncing ball's second apex, key 7 in the panel's list) and
#: how far the pointer goes up the screen, in pixels, over how many motion events.
DRAG_KEY = 6
DRAG_PIXELS = 90
DRAG_STEPS = 6

draw_errors: list[str] = []
draws: dict[str, int] = {}
checks: list[dict] = []


def load_addon():
    """The add-on, from the checkout (as the package canned_animations) or installed from a zip (as bl_ext...)."""
    if ZIP:
        bpy.ops.extensions.package_install_files(filepath=ZIP, repo="user_default", enable_on_install=True)
        return sys.modules["bl_ext.user_default.canned_animations"]
    import canned_animations

    canned_animations.register()
    return canned_animations


def watch_draws(module):
    """Count our panels' draws and record their exceptions (Blender only prints those to the console).

    The wrappers keep the original argument counts: Blender checks them when it calls a registered ``draw``.
    """
    ui = importlib.import_module(module.__name__ + ".ui")

    def guarded(where, call):
        try:
            call()
            draws[where] = draws.get(where, 0) + 1
        except Exception:
            draw_errors.append(f"{where}: {traceback.format_exc(limit=3)}")
            raise

    def wrap_draw(original, where):
        def draw(self, context):
            guarded(where, lambda: original(self, context))

        return draw

    def wrap_draw_item(original, where):
        def draw_item(self, context, layout, data, item, icon, active_data, active_property, index):
            guarded(
                where, lambda: original(self, context, layout, data, item, icon, active_data, active_property, index)
            )

        return draw_item

    for cls in ui.classes:
        if "draw" in cls.__dict__:
            cls.draw = wrap_draw(cls.__dict__["draw"], cls.__name__)
        if "draw_item" in cls.__dict__:
            cls.draw_item = wrap_draw_item(cls.__dict__["draw_item"], cls.__name__)


def view3d():
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    region = next(r for r in area.regions if r.type == "WINDOW")
    return window, area, region


def open_sidebar(area):
    area.spaces.active.show_region_ui = True
    area.tag_redraw()


def select_tab(area) -> str:
    sidebar = next(r for r in area.regions if r.type == "UI")
    try:
        sidebar.active_panel_category = TAB
    except AttributeError:  # read-only in some versions: then only a click on the tab changes it
        pass
    except (TypeError, ValueError):  # categories exist only after the region drew once
        pass
    area.tag_redraw()
    return sidebar.active_panel_category


def check(name, ok, **details):
    checks.append({"name": name, "ok": bool(ok), **details})


def state():
    """What undo must bring back: keys, objects, actions, the playing action."""
    scene = bpy.context.scene
    avatar = scene.canim.avatar
    adt = avatar.animation_data if avatar else None
    return {
        "keys": [(round(k.time, 6), tuple(round(c, 6) for c in k.location)) for k in scene.canim.keys],
        "objects": sorted(o.name for o in scene.objects),
        "actions": sorted(a.name for a in bpy.data.actions),
        "avatar": avatar.name if avatar else None,
        "playing": adt.action.name if adt and adt.action else None,
        "tracks": sorted(t.name for t in adt.nla_tracks) if adt else [],
    }


def undo_check(label, call):
    """Push an undo step, run the operator as the UI does (undo on), then undo: the state before must come back."""
    bpy.ops.ed.undo_push(message=f"before {label}")
    before = state()
    result = call()
    after = state()
    bpy.ops.ed.undo()
    restored = state()
    check(
        f"undo {label}",
        result == {"FINISHED"} and after != before and restored == before,
        result=sorted(result),
        changed=after != before,
        restored=restored == before,
        before=before if restored != before else None,
        after_undo=restored if restored != before else None,
    )
    # Redo the step for the next check (undo then a fresh run keeps each check independent of the last).
    call()


def run_checks():
    try:
        _run_checks()
    except Exception:
        check("checks ran to the end", False, error=traceback.format_exc(limit=5))
    # Then the checks that need Blender's event loop between their steps (the depsgraph and the timers run there).
    steps = itertools.chain(check_markers_and_live(), check_timeline_live())
    bpy.app.timers.register(functools.partial(run_steps, steps), first_interval=0.5)
    return None


def run_steps(steps):
    """One step of ``steps`` (a generator that yields the seconds to hand back to Blender's event loop); the checks'
    end once it is done."""
    try:
        return next(steps)
    except StopIteration:
        pass
    except Exception:
        check("event-loop checks ran to the end", False, error=traceback.format_exc(limit=5))
    bpy.app.timers.register(finish_checks, first_interval=2.0)
    return None


def _run_checks():
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        open_sidebar(area)
        # Undo replaces the data-blocks: every reference is fetched again after each step (bpy.context.scene).
        undo_check(
            "preset load",
            lambda: bpy.ops.canim.preset_load("EXEC_DEFAULT", True, filepath=str(PRESET)),
        )
        canim = bpy.context.scene.canim
        check("preset loaded", len(canim.keys) > 2, keys=len(canim.keys), animation=canim.name)
        undo_check("create avatar", lambda: bpy.ops.canim.avatar_create("EXEC_DEFAULT", True))
        undo_check("bake", lambda: bpy.ops.canim.bake("EXEC_DEFAULT", True))
        baked = state()
        check("bake made both actions", len(baked["actions"]) == 2, actions=baked["actions"], tracks=baked["tracks"])
        undo_check("set playing", lambda: bpy.ops.canim.set_playing("EXEC_DEFAULT", True))
        undo_check("re-bake", lambda: bpy.ops.canim.bake("EXEC_DEFAULT", True))
        bpy.context.scene.frame_set(int(bpy.context.scene.frame_end) + 5)
        undo_check("add key", lambda: bpy.ops.canim.key_add("EXEC_DEFAULT", True))
        bpy.context.scene.canim.key_index = 1
        undo_check("move key", lambda: bpy.ops.canim.key_move("EXEC_DEFAULT", True, direction="DOWN"))
        undo_check("remove key", lambda: bpy.ops.canim.key_remove("EXEC_DEFAULT", True))
        bpy.context.scene.canim.show_guides = True
        check("guides drawn", "CANIM_guides" in bpy.data.collections, objects=len(bpy.context.scene.objects))
        drawn = state()
        bpy.ops.canim.bake("EXEC_DEFAULT", True)
        check("a re-bake redraws the guides, never stacks them", state() == drawn, objects=len(drawn["objects"]))
        undo_check("remove guides", lambda: bpy.ops.canim.remove_guides("EXEC_DEFAULT", True))
        check_library_and_apply()
        check_keys_from_action()
        check_weighted_keys_from_action()
        check_timeline()
        select_tab(area)


#: The objects Apply to Selected is checked on: an empty keyed by hand, a curve, an Euler (ZXY) mesh keyed by hand
#: and an armature, each with its rotation mode (the applied keys must be in it).
APPLY_TARGETS = {
    "ui_check_empty": ("QUATERNION", True),
    "ui_check_curve": ("AXIS_ANGLE", False),
    "ui_check_euler": ("ZXY", True),
    "ui_check_armature": ("XYZ", False),
}


def _apply_target(scene, name: str, mode: str, keyed: bool):
    if name.endswith("armature"):
        data = bpy.data.armatures.new(name)
    elif name.endswith("curve"):
        data = bpy.data.curves.new(name, "CURVE")
    elif name.endswith("euler"):
        data = bpy.data.meshes.new(name)
    else:
        data = None
    obj = bpy.data.objects.new(name, data)
    scene.collection.objects.link(obj)
    obj.rotation_mode = mode
    obj.location = (1.0, 2.0, 0.5)
    obj.rotation_euler = (0.3, -0.2, 1.1)  # relative mode puts the motion in this frame
    if keyed:
        obj.keyframe_insert("location", frame=1)
    return obj


def check_library_and_apply():
    """The Library's Generate and Apply to Selected (blender.apply, relative, staggered) in the real window: each
    undone by one undo, which takes back the keys, the applied actions, and the objects' own actions (APPLY_TARGETS,
    made here: an Euler mesh and an armature among them, each keyed in its own rotation mode). Then the Library's
    Live: a parameter change re-bakes the avatar's action."""
    scene = bpy.context.scene
    scene.canim_library.generator = "hover"
    undo_check("library generate", lambda: bpy.ops.canim.library_generate("EXEC_DEFAULT", True))
    keys = len(bpy.context.scene.canim.keys)
    check("library generate filled the keys", keys > 2, keys=keys, animation=bpy.context.scene.canim.name)
    scene = bpy.context.scene
    targets = [_apply_target(scene, name, *spec) for name, spec in APPLY_TARGETS.items()]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in targets)
    own = {o.name: o.animation_data.action.name if o.animation_data else None for o in targets}
    scene.canim_apply.stagger = 0.25
    scene.canim_apply.relative = True
    bpy.ops.ed.undo_push(message="ui_check: objects to apply to")

    def playing():
        objects = bpy.data.objects
        return {n: getattr(getattr(objects[n].animation_data, "action", None), "name", None) for n in APPLY_TARGETS}

    undo_check("apply to selected", lambda: bpy.ops.canim.apply_selected("EXEC_DEFAULT", True))
    applied = playing()
    prefix = f"{bpy.context.scene.canim.name}."
    check(
        "apply made one action per object, the own actions kept",
        all(name and name.startswith(prefix) for name in applied.values())
        and all(name in bpy.data.actions for name in own.values() if name),
        applied=applied,
        own=own,
    )
    check("applied keys are in each object's rotation mode", _rotation_paths_match(), modes=_rotation_paths())
    bpy.ops.ed.undo()
    back = playing()
    check("undo gives the objects their own action back", back == own, back=back, own=own)
    bpy.ops.ed.redo()
    library = bpy.context.scene.canim_library
    avatar = bpy.context.scene.canim.avatar
    if avatar is not None:
        bpy.ops.canim.bake("EXEC_DEFAULT", True)
        library.live = True
        library.hover__amplitude = 0.6
        check("library live re-baked", library.report.startswith("Live: hover re-baked"), report=library.report)
        library.live = False


def check_keys_from_action():
    """Keys from Action in the real window: an Euler (ZXY) mesh keyed by hand on different frames per channel (location
    at 1 and 13, rotation at 7) fills the key list with one key per keyed frame (3), one undo takes the list back, and
    the artist's action is left as it was."""
    scene = bpy.context.scene
    obj = bpy.data.objects.new("ui_check_keyed", bpy.data.meshes.new("ui_check_keyed"))
    scene.collection.objects.link(obj)
    obj.rotation_mode = "ZXY"
    for frame, z in ((1, 0.0), (13, 2.0)):
        obj.location = (1.0, 0.0, z)
        obj.keyframe_insert("location", frame=frame)
    obj.rotation_euler = (0.0, 0.0, 1.2)
    obj.keyframe_insert("rotation_euler", frame=7)
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    bpy.context.view_layer.objects.active = obj
    action = obj.animation_data.action
    keyed = _keyframes(action, obj)
    undo_check("keys from action", lambda: bpy.ops.canim.keys_from_action("EXEC_DEFAULT", True))
    canim = bpy.context.scene.canim
    frames = [round(k.time * canim.fps, 6) for k in canim.keys]
    obj = bpy.data.objects["ui_check_keyed"]
    check(
        "keys from action: a key at every keyed frame, the action untouched",
        frames == [1.0, 7.0, 13.0] and _keyframes(obj.animation_data.action, obj) == keyed,
        frames=frames,
    )


def _curves_state() -> dict:
    """The panel's artist's curves and keys, for the weighted-handle checks' undo."""
    canim = bpy.context.scene.canim
    return {
        "curves": canim.artist_curves,
        "source": canim.artist_source,
        "keys": [(round(k.time, 6), tuple(round(c, 6) for c in k.location)) for k in canim.keys],
        "name": canim.name,
    }


def _weighted_artist(scene):
    """An empty keyed by hand with weighted handles: location x FREE with uneven lengths, y VECTOR, z LINEAR into a
    CONSTANT key; rotation z with ALIGNED long handles."""
    obj = bpy.data.objects.new("ui_check_weighted", None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = "XYZ"
    for frame, location, turn in ((1, (0, 0, 0), 0.0), (10, (2, 1, 0.5), 1.2), (24, (1, -1.5, 2), 2.9)):
        obj.location, obj.rotation_euler = location, (0.0, 0.0, turn)
        obj.keyframe_insert("location", frame=frame)
        obj.keyframe_insert("rotation_euler", frame=frame)
    action = obj.animation_data.action
    curves = {(fc.data_path, fc.array_index): fc for fc in submodule("blender.compat").action_fcurves(action, obj)}
    x = curves["location", 0]
    lefts, rights = (None, (4.0, 3.0), (20.0, 2.0)), ((7.0, 2.5), (20.0, 0.2), None)
    for point, left, right in zip(x.keyframe_points, lefts, rights, strict=True):
        point.handle_left_type = point.handle_right_type = "FREE"
        if left:
            point.handle_left = left
        if right:
            point.handle_right = right
    for point in curves["location", 1].keyframe_points:
        point.handle_left_type = point.handle_right_type = "VECTOR"
    curves["location", 2].keyframe_points[0].interpolation = "LINEAR"
    curves["location", 2].keyframe_points[1].interpolation = "CONSTANT"
    point = curves["rotation_euler", 2].keyframe_points[1]
    point.handle_left_type = point.handle_right_type = "ALIGNED"
    point.handle_left, point.handle_right = (3.0, 0.5), (19.0, 2.2)
    for fcurve in curves.values():
        fcurve.update()
    return obj


def _artist_values(obj, action, frames) -> list:
    found = {(fc.data_path, fc.array_index): fc for fc in submodule("blender.compat").action_fcurves(action, obj)}
    paths = sorted(p for p in found if p[0] in ("location", "rotation_euler"))
    return [[found[p].evaluate(f) for p in paths] for f in frames]


def check_weighted_keys_from_action():
    """Keys from Action on an object with weighted (FREE, uneven), vector, aligned, linear and constant keys: the panel
    holds the artist's curves (the Key Frames panel says so: drawn without errors), an exact Bake from the panel
    plays the artist's motion at every quarter frame, Drop Curves and each step undo back to the panel before."""
    scene = bpy.context.scene
    obj = _weighted_artist(scene)
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    bpy.context.view_layer.objects.active = obj
    action = obj.animation_data.action
    quarter = [1 + 0.25 * i for i in range(93)]
    want = _artist_values(obj, action, quarter)
    bpy.ops.ed.undo_push(message="ui_check: weighted artist")
    before = _curves_state()
    # The bake goes onto the artist's object (the action it plays kept, with a fake user); undone with the next step.
    bpy.context.scene.canim.avatar = obj
    result = bpy.ops.canim.keys_from_action("EXEC_DEFAULT", True)
    taken = _curves_state()
    canim = bpy.context.scene.canim
    summary = submodule("ui.preset_conversion").curves_summary(canim)
    check(
        "keys from action (weighted handles): the panel holds the artist's curves",
        result == {"FINISHED"} and bool(taken["curves"]) and taken["source"].startswith("ui_check_weighted (action"),
        source=taken["source"],
        summary=summary,
    )
    canim.key_mode = "exact"
    bpy.context.view_layer.update()
    for area in bpy.context.screen.areas:
        area.tag_redraw()
    result = bpy.ops.canim.bake("EXEC_DEFAULT", True)
    obj = bpy.data.objects["ui_check_weighted"]
    baked = obj.animation_data.action
    got = _artist_values(obj, baked, quarter)
    off = max(abs(a - b) for row_a, row_b in zip(got, want, strict=True) for a, b in zip(row_a, row_b, strict=True))
    check(
        "bake (exact) from the panel plays the artist's weighted curves at every quarter frame",
        result == {"FINISHED"} and baked.name == "ui_check_weighted.interpolating" and off < 1e-4,
        max_difference=off,
        action=baked.name,
    )
    bpy.ops.ed.undo()  # the bake
    result = bpy.ops.canim.curves_drop("EXEC_DEFAULT", True)
    dropped = _curves_state()
    bpy.ops.ed.undo()
    back = _curves_state()
    check(
        "undo drop curves: the artist's curves come back",
        result == {"FINISHED"} and dropped["curves"] == "" and back == taken,
        dropped=dropped["curves"] == "",
        restored=back == taken,
    )
    bpy.ops.ed.undo()  # keys from action
    restored = _curves_state()
    check(
        "undo keys from action (weighted handles): the panel as before it",
        restored == before and taken != before,
        restored=restored == before,
        before=before if restored != before else None,
        after_undo=restored if restored != before else None,
    )


def timeline_state() -> dict:
    """What undo must bring back of the timeline: its clips, the avatar's actions and NLA tracks, the objects."""
    scene = bpy.context.scene
    avatar = scene.canim.avatar
    adt = avatar.animation_data if avatar else None
    clips = [
        (c.source, c.generator, c.preset, c.at_mode, round(c.at_offset, 6), c.blend, round(c.influence, 6))
        for c in scene.canim_timeline.clips
    ]
    layered = bpy.data.objects.get("ui_check_layered")
    return {
        "clips": clips,
        "as_nla": scene.canim_timeline.as_nla,
        "actions": sorted(a.name for a in bpy.data.actions),
        "playing": adt.action.name if adt and adt.action else None,
        "tracks": sorted(t.name for t in adt.nla_tracks) if adt else [],
        "layered_tracks": sorted(t.name for t in layered.animation_data.nla_tracks) if layered else [],
        "layered_action": getattr(layered.animation_data.action, "name", None) if layered else None,
    }


def timeline_undo(label, call):
    """One step of the timeline (an operator run as the UI runs it, or a field set then its undo step pushed, as a
    field edit in the sidebar does): it changes the state, one undo takes it back, redo brings it again."""
    bpy.ops.ed.undo_push(message=f"before {label}")
    before = timeline_state()
    result = call()
    if result is None:  # a field edit
        bpy.ops.ed.undo_push(message=label)
        result = {"FINISHED"}
    after = timeline_state()
    bpy.ops.ed.undo()
    restored = timeline_state()
    bpy.ops.ed.redo()
    again = timeline_state()
    check(
        f"timeline: undo {label}",
        result == {"FINISHED"} and after != before and restored == before and again == after,
        result=sorted(result),
        changed=after != before,
        restored=restored == before,
        redone=again == after,
        before=before if restored != before else None,
        after_undo=restored if restored != before else None,
    )


def _clip(index: int):
    return bpy.context.scene.canim_timeline.clips[index]


def check_timeline():
    """Issue 23 in the real window: a three-clip timeline built in the Timeline panel (hover and spin added from the
    Library, the bouncing ball from the shipped presets; spin started with hover + 0.5 s, combined at half influence),
    baked, baked as NLA strips, and the keys layered over an object's own action (Apply as Layer), each step undone
    by one undo and redone; the bake against the core's composition of the same timeline."""
    scene = bpy.context.scene
    scene.canim.name = "ui_timeline"
    scene.canim_library.generator = "hover"
    timeline_undo("add hover from the library", lambda: bpy.ops.canim.timeline_add_generator("EXEC_DEFAULT", True))
    bpy.context.scene.canim_library.generator = "spin"
    timeline_undo("add spin from the library", lambda: bpy.ops.canim.timeline_add_generator("EXEC_DEFAULT", True))
    timeline_undo(
        "add the bouncing ball preset",
        lambda: bpy.ops.canim.timeline_add_preset("EXEC_DEFAULT", True, preset="bouncing_ball"),
    )
    timeline_undo("set clip 2 at: with the previous", lambda: setattr(_clip(1), "at_mode", "WITH"))
    timeline_undo("set clip 2 at offset", lambda: setattr(_clip(1), "at_offset", 0.5))
    timeline_undo("set clip 2 blend", lambda: setattr(_clip(1), "blend", "combine"))
    timeline_undo("set clip 2 influence", lambda: setattr(_clip(1), "influence", 0.5))
    timeline_undo("set clip 3 at offset", lambda: setattr(_clip(2), "at_offset", -0.3))
    bpy.context.scene.canim_timeline.clip_index = 2
    timeline_undo("move clip 3 up", lambda: bpy.ops.canim.timeline_move("EXEC_DEFAULT", True, direction="UP"))
    bpy.ops.ed.undo()  # back to hover, spin, ball
    timeline_undo("remove clip 3", lambda: bpy.ops.canim.timeline_remove("EXEC_DEFAULT", True, index=2))
    bpy.ops.ed.undo()  # the ball back
    clips = [(c.generator if c.source == "GENERATOR" else c.preset) for c in bpy.context.scene.canim_timeline.clips]
    check("timeline: three clips in order", clips == ["hover", "spin", "bouncing_ball"], clips=clips)
    timeline_undo("bake the timeline", lambda: bpy.ops.canim.timeline_bake("EXEC_DEFAULT", True))
    check_timeline_bake()
    timeline_undo("as NLA strips", lambda: setattr(bpy.context.scene.canim_timeline, "as_nla", True))
    timeline_undo("bake as NLA strips", lambda: bpy.ops.canim.timeline_bake("EXEC_DEFAULT", True))
    tracks = [t for t in timeline_state()["tracks"] if t.startswith("canim.nla.ui_timeline.")]
    playing = timeline_state()["playing"]
    check("timeline: one NLA track per clip, no action over them", len(tracks) == 3 and playing is None,
          tracks=tracks, playing=playing)  # fmt: skip
    report = bpy.context.scene.canim_timeline.report
    bpy.context.scene.canim_timeline.clips[1].blend_in = 50.0
    bpy.ops.ed.undo_push(message="ui_check: a blend in longer than the clip")
    try:
        result = bpy.ops.canim.timeline_bake("EXEC_DEFAULT", True)
    except RuntimeError:  # the operator's ERROR report, raised to a script
        result = {"CANCELLED"}
    refused = bpy.context.scene.canim_timeline.report
    check(
        "timeline: a refusal names the clip and field",
        result == {"CANCELLED"} and refused.startswith("cannot bake: clip 2 (spin): blend_in:"),
        report=refused,
        before=report,
    )
    bpy.ops.ed.undo()
    check_apply_as_layer()
    timeline_undo(
        "load the shipped hover_spin timeline",
        lambda: bpy.ops.canim.timeline_load("EXEC_DEFAULT", True, preset="hover_spin"),
    )
    loaded = [c.generator for c in bpy.context.scene.canim_timeline.clips]
    check("timeline: the shipped hover_spin loads as its two clips", loaded == ["hover", "spin"], clips=loaded)
    bpy.ops.ed.undo()  # back to the three clips


def check_timeline_bake():
    """The avatar's baked action against the core's composition of the panel's timeline, at every frame."""
    scene = bpy.context.scene
    timeline_ui = submodule("ui.timeline_ui")
    animation = timeline_ui.animation_from_timeline(scene)
    samples = submodule("core.motion").compile(animation).sample_frames()["interpolating"]
    avatar = scene.canim.avatar
    compat = submodule("blender.compat")
    fcurves = {f.array_index: f for f in compat.action_fcurves(avatar.animation_data.action, avatar)
               if f.data_path == "location"}  # fmt: skip
    worst = max(
        abs(fcurves[i].evaluate(float(frame)) - float(samples.location[row, i]))
        for row, frame in enumerate(samples.frame)
        for i in range(3)
    )
    check("timeline: the bake is the core's composition", worst <= BAKE_TOL, worst_m=worst,
          frames=len(samples.frame), report=scene.canim_timeline.report)  # fmt: skip


def check_apply_as_layer():
    """Apply as Layer: the key list's animation combined over an object's own action (its keys untouched), one undo
    removes the layer and gives the object its action back."""
    scene = bpy.context.scene
    obj = bpy.data.objects.new("ui_check_layered", None)
    scene.collection.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    for frame, x in ((1, 0.0), (30, 2.0)):
        obj.location = (x, 0.0, 0.0)
        obj.keyframe_insert("location", frame=frame)
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    bpy.context.view_layer.objects.active = obj
    own = _keyframes(obj.animation_data.action, obj)
    own_name = obj.animation_data.action.name
    bpy.context.scene.canim_timeline.layer_source = "KEYS"
    timeline_undo("apply as layer", lambda: bpy.ops.canim.apply_as_layer("EXEC_DEFAULT", True))
    obj = bpy.data.objects["ui_check_layered"]
    nla = submodule("blender.nla")
    base = nla.layered_base(obj)
    layers = [t.name for t in obj.animation_data.nla_tracks if t.name.startswith(nla.LAYER_PREFIX)]
    check(
        "apply as layer: a combine layer over the object's own action, its keys untouched",
        len(layers) == 1 and base is not None and base.name == own_name and _keyframes(base, obj) == own,
        layers=layers,
    )


def check_timeline_live():
    """The timeline's Live in the event loop: a change of a clip's influence re-bakes once the event is handled
    (the action follows the composition), and one undo takes the change and the re-bake back."""
    scene = bpy.context.scene
    holder = scene.canim_timeline
    holder.as_nla = False
    holder.live = True
    bpy.ops.ed.undo_push(message="ui_check: timeline Live on")
    yield 0.3
    before = _timeline_height()
    asked_before = bpy.context.scene.canim_timeline.report
    bpy.context.scene.canim_timeline.clips[0].influence = 0.4
    timeline_ui = submodule("ui.timeline_ui")
    asked = bpy.app.timers.is_registered(timeline_ui._tick)
    started = time.perf_counter()
    # The re-bake runs in a one-shot timer on the event loop; on the shared virtual screen a pass of the loop can
    # take a second: wait for it (at most LIVE_WAIT seconds).
    while bpy.app.timers.is_registered(timeline_ui._tick) and time.perf_counter() - started < LIVE_WAIT:
        yield 0.2
    waited = round(time.perf_counter() - started, 2)
    bpy.ops.ed.undo_push(message="ui_check: timeline influence")
    after = _timeline_height()
    report = bpy.context.scene.canim_timeline.report
    check(
        "timeline live: an influence change re-bakes (the action is the new composition)",
        abs(after[0] - after[1]) <= BAKE_TOL and abs(after[0] - before[0]) > BAKE_TOL,
        before=before,
        after=after,
        report=report,
        report_before=asked_before,
        timer_asked=asked,
        waited_s=waited,
    )
    bpy.ops.ed.undo()
    yield 0.5
    restored = _timeline_height()
    check(
        "timeline live: one undo takes the change and its re-bake back",
        abs(restored[0] - before[0]) <= BAKE_TOL and bpy.context.scene.canim_timeline.clips[0].influence == 1.0,
        restored=restored,
        before=before,
    )
    bpy.context.scene.canim_timeline.live = False
    yield 0.1


#: Seconds the timeline's Live check waits for its re-bake's timer.
LIVE_WAIT = 10.0
#: The frame the timeline's Live check reads the avatar's height at (hover alone plays there).
LIVE_FRAME = 5


def _timeline_height() -> tuple[float, float]:
    """The avatar's baked z at :data:`LIVE_FRAME` and the core's composition of the panel's timeline there."""
    scene = bpy.context.scene
    animation = submodule("ui.timeline_ui").animation_from_timeline(scene)
    z = submodule("core.motion").compile(animation).sample([LIVE_FRAME / animation.fps])["interpolating"].location
    avatar = scene.canim.avatar
    curves = submodule("blender.compat").action_fcurves(avatar.animation_data.action, avatar)
    fcurve = next(f for f in curves if f.data_path == "location" and f.array_index == 2)
    return fcurve.evaluate(LIVE_FRAME), float(z[0, 2])


def _keyframes(action, obj) -> list:
    curves = submodule("blender.compat").action_fcurves(action, obj)
    return sorted((f.data_path, f.array_index, tuple(tuple(k.co) for k in f.keyframe_points)) for f in curves)


def _rotation_paths() -> dict:
    """Each apply target's mode and the rotation data paths its playing action keys."""
    found = {}
    for name in APPLY_TARGETS:
        obj = bpy.data.objects[name]
        action = obj.animation_data.action if obj.animation_data else None
        curves = submodule("blender.compat").action_fcurves(action, obj) if action else []
        found[name] = (obj.rotation_mode, sorted({f.data_path for f in curves if f.data_path.startswith("rotation")}))
    return found


def _rotation_paths_match() -> bool:
    rotation_path = submodule("blender.keys").rotation_path
    return all(paths == [rotation_path(mode)] for mode, paths in _rotation_paths().values())


def submodule(name: str):
    """A module of the loaded add-on (``canned_animations`` from the checkout, ``bl_ext...`` from a zip)."""
    return importlib.import_module(f"{addon.__name__}.{name}")


def marker_of(index: int):
    guides = submodule("blender.guides")
    collection = guides.guides_collection(bpy.context.scene)
    return next(o for o in collection.objects if o.get(guides.MARKER_PROPERTY) == index)


def key_pose(index: int) -> tuple:
    key = bpy.context.scene.canim.keys[index]
    return tuple(round(v, 5) for v in (*key.location, *key.quaternion, *key.scale))


def marker_pose(index: int) -> tuple:
    marker = marker_of(index)
    return tuple(round(v, 5) for v in (*marker.location, *marker.matrix_basis.to_quaternion(), *marker.scale))


def baked_at_key(index: int) -> dict:
    """The avatar's action at the key's (nearest whole) frame against the core's sample of the panel's keys there:
    ``{"action": (x, y, z), "core": (x, y, z)}``."""
    canim = bpy.context.scene.canim
    animation = submodule("ui.preset_conversion").animation_from_settings(canim)
    frame = round(canim.keys[index].time * animation.fps)
    core = submodule("core.motion").compile(animation).sample([frame / animation.fps])["interpolating"].location[0]
    compat = submodule("blender.compat")
    fcurves = {
        f.array_index: f
        for f in compat.action_fcurves(canim.avatar.animation_data.action, canim.avatar)
        if f.data_path == "location"
    }
    return {"action": tuple(fcurves[i].evaluate(frame) for i in range(3)), "core": tuple(float(c) for c in core)}


#: The baked action (float32 keys) against the core's sample, and two bakes of the same keys: metres.
BAKE_TOL = 1e-4


def close(a, b) -> bool:
    return all(abs(x - y) <= BAKE_TOL for x, y in zip(a, b, strict=True))


def check_markers_and_live():
    """Issue 16 in the real window: a key marker moved, rotated and scaled with the transform operators (as G, R, S
    do) writes its key once the depsgraph has run, and one undo takes marker and key back (redo brings both again);
    with Live on, a drag of a key field (five changes, one undo step pushed when it ends, as the UI does) re-bakes
    after each change, and one undo takes the whole drag back: the re-bakes pushed no undo step of their own."""
    window, area, region = view3d()

    def override():
        return bpy.context.temp_override(window=window, area=area, region=region)

    with override():
        bpy.ops.canim.preset_load("EXEC_DEFAULT", True, filepath=str(PRESET))
        if bpy.context.scene.canim.avatar is None:
            bpy.ops.canim.avatar_create("EXEC_DEFAULT", True)
        bpy.ops.canim.bake("EXEC_DEFAULT", True)
        bpy.context.scene.canim.show_guides = True
        bpy.ops.ed.undo_push(message="ui_check: guides shown")
    yield 0.3
    index = len(bpy.context.scene.canim.keys) // 2
    for label, call in (
        ("move", lambda: bpy.ops.transform.translate("EXEC_DEFAULT", True, value=(0.5, 0.0, 0.25))),
        ("rotate", lambda: bpy.ops.transform.rotate("EXEC_DEFAULT", True, value=0.6, orient_axis="Z")),
        ("scale", lambda: bpy.ops.transform.resize("EXEC_DEFAULT", True, value=(1.5, 1.5, 0.75))),
    ):
        marker = marker_of(index)
        for obj in bpy.context.view_layer.objects:
            obj.select_set(obj == marker)
        bpy.context.view_layer.objects.active = marker
        bpy.ops.ed.undo_push(message=f"ui_check: marker selected for {label}")
        before, marker_before = key_pose(index), marker_pose(index)
        with override():
            result = call()
        yield 0.3  # the depsgraph evaluates, the handler writes the key
        moved = key_pose(index)
        check(
            f"a marker {label} writes its key",
            result == {"FINISHED"} and moved != before and marker_pose(index) != marker_before,
            result=sorted(result),
            before=before,
            after=moved,
        )
        bpy.ops.ed.undo()
        yield 0.3
        check(
            f"undo of a marker {label} takes marker and key back",
            key_pose(index) == before and marker_pose(index) == marker_before,
            key=key_pose(index),
            marker=marker_pose(index),
            before=before,
        )
        bpy.ops.ed.redo()
        yield 0.3
        check(f"redo of a marker {label} moves both again", key_pose(index) == moved, key=key_pose(index), moved=moved)
    canim = bpy.context.scene.canim
    canim.live = True
    bpy.ops.ed.undo_push(message="ui_check: Live on")
    yield 0.3
    before = (key_pose(index), baked_at_key(index))
    for _step in range(5):  # a drag of the key's Z: one property write per step, no undo push until it ends
        bpy.context.scene.canim.keys[index].location[2] += 0.1
        yield 0.1
    bpy.ops.ed.undo_push(message="ui_check: live drag released")
    yield 0.3
    baked = baked_at_key(index)
    check(
        "live re-bakes during a drag: the action follows the key",
        close(baked["action"], baked["core"]) and not close(baked["action"], before[1]["action"]),
        baked=baked,
        before=before[1],
        report=bpy.context.scene.canim.live_report,
    )
    check("live redraws the guides: the marker follows", marker_pose(index)[:3] == key_pose(index)[:3])
    bpy.ops.ed.undo()
    yield 0.5  # the undo handler re-bakes from the keys that came back
    restored = (key_pose(index), baked_at_key(index))
    check(
        "one undo takes a whole live drag back (the re-bakes pushed no undo step)",
        restored[0] == before[0] and close(restored[1]["action"], before[1]["action"]),
        restored=restored,
        before=before,
    )
    marker = marker_of(index)
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == marker)
    bpy.context.view_layer.objects.active = marker
    with override():
        bpy.ops.transform.translate("EXEC_DEFAULT", True, value=(0.0, 0.0, 0.5))
    yield 0.5
    baked = baked_at_key(index)
    followed = close(baked["action"], baked["core"]) and not close(baked["action"], before[1]["action"])
    check("live follows a marker move", followed, baked=baked)
    bpy.context.scene.canim.live = False
    yield 0.1


_waited = [0]


def finish_checks():
    _window, area, _region = view3d()
    open_sidebar(area)
    tab = select_tab(area)
    if not draws and _waited[0] < 10:  # give the window a few redraws
        _waited[0] += 1
        return 1.0
    check("sidebar open", area.spaces.active.show_region_ui, waited_s=2 + _waited[0])
    check("sidebar shows the Canned tab", tab == TAB, tab=tab)
    check("panels drew without errors", draws and not draw_errors, draws=draws, errors=draw_errors[:5])
    passed = all(c["ok"] for c in checks)
    RESULT.parent.mkdir(exist_ok=True)
    RESULT.write_text(
        json.dumps({"passed": passed, "blender": bpy.app.version_string, "checks": checks}, indent=2),
        encoding="utf-8",
    )
    print(f"ui_check: {'PASSED' if passed else 'FAILED'} ({len(checks)} checks) -> {RESULT}")
    bpy.ops.wm.quit_blender()
    return None


def prepare_shot():
    """A baked bouncing ball with the sidebar on the Canned tab, a key selected, the baked path drawn."""
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        for obj in list(bpy.context.scene.objects):
            bpy.data.objects.remove(obj)
        bpy.ops.canim.preset_load(filepath=str(PRESET))
        bpy.context.scene.cursor.location = (0, 0, 0)
        bpy.ops.canim.avatar_create()
        bpy.ops.canim.bake()
        scene = bpy.context.scene
        scene.canim.key_index = min(DRAG_KEY, len(scene.canim.keys) - 1) if DRAG_MARKER else 1
        if TIMELINE:
            build_shot_timeline()
        elif GUIDES:
            scene.canim.show_handles = HANDLES
            scene.canim.show_guides = True
        else:  # the baked path as a motion path (the interpolating animation, through every key)
            bpy.ops.object.paths_calculate(display_type="RANGE", range="SCENE")
        scene.frame_set(round(scene.canim.keys[min(4, len(scene.canim.keys) - 1)].time * scene.render.fps))
        # The 3D view alone in the window: the whole sidebar height for the panel.
        bpy.ops.screen.screen_full_area()
    bpy.app.timers.register(frame_view, first_interval=1.0)
    return None


def build_shot_timeline():
    """``--timeline``: hover, spin (with hover + 0.5 s, combined at half influence) and the bouncing ball (0.3 s
    before spin ends), baked onto the avatar with the composed path's guides; clip 2 active."""
    scene = bpy.context.scene
    scene.canim.name = "hover_spin_ball"
    for name in ("hover", "spin"):
        scene.canim_library.generator = name
        bpy.ops.canim.timeline_add_generator()
    bpy.ops.canim.timeline_add_preset(preset="bouncing_ball")
    clips = scene.canim_timeline.clips
    clips[1].at_mode, clips[1].at_offset, clips[1].blend, clips[1].influence = "WITH", 0.5, "combine", 0.5
    clips[1].blend_in = 0.25
    clips[2].at_offset = -0.3
    scene.canim_timeline.clip_index = 1
    bpy.ops.canim.timeline_bake()
    scene.canim_timeline.show_guides = True
    scene.frame_set(30)
    # For the shot only: the Timeline sub-panel (closed at first, the last) re-registered open and first under the
    # main panel, the other sub-panels after it and closed, so that it shows whole without clicks (clicks on a loaded
    # virtual screen land before the redraw). Sub-panels stack in the order they register.
    panel = submodule("ui.timeline_ui").VIEW3D_PT_canim_timeline
    ui = importlib.import_module(addon.__name__ + ".ui")
    others = [
        c
        for c in ui.classes
        if issubclass(c, bpy.types.Panel)
        and getattr(c, "bl_parent_id", "") == "VIEW3D_PT_canim_main"
        and c is not panel
    ]
    for cls in (panel, *reversed(others)):
        bpy.utils.unregister_class(cls)
    panel.bl_options = set()
    bpy.utils.register_class(panel)
    for cls in others:
        cls.bl_options = {"DEFAULT_CLOSED"}
        bpy.utils.register_class(cls)


def frame_view():
    _window, area, _region = view3d()
    open_sidebar(area)
    # The whole height for the sidebar: no view header, tool settings or status bar above and below it.
    area.spaces.active.show_region_header = DRAG_MARKER  # (the move's distance shows there)
    area.spaces.active.show_region_tool_header = False
    bpy.context.window_manager.windows[0].screen.show_statusbar = False
    view = area.spaces.active.region_3d
    view.view_perspective = "PERSP"
    if GUIDES or TIMELINE:  # from above at an angle, the whole path left of the sidebar
        canim = bpy.context.scene.canim
        keys = canim.keys
        if TIMELINE:
            keys = submodule("ui.timeline_ui").animation_from_timeline(bpy.context.scene).keys
        points = [tuple(k.location) for k in keys]
        lo = [min(p[i] for p in points) for i in range(3)]
        hi = [max(p[i] for p in points) for i in range(3)]
        size = max(h - low for h, low in zip(hi, lo, strict=True))
        view.view_rotation = Euler((math.radians(50), 0, 0)).to_quaternion()
        view.view_location = ((lo[0] + hi[0]) / 2 + 0.35 * size, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
        view.view_distance = 1.6 * size + 1.0
    else:  # from the front, a little from above; the path sits left of the sidebar
        view.view_rotation = Euler((math.radians(82), 0, 0)).to_quaternion()
        view.view_location = (2.3, 0, 1.0)
        view.view_distance = 5.0
    area.spaces.active.overlay.show_floor = True
    bpy.app.timers.register(finish_shot, first_interval=1.0)
    return None


def finish_shot():
    _window, area, _region = view3d()
    tab = select_tab(area)
    print(f"ui_check --shot: sidebar tab {tab}")
    if tab != TAB:
        return 1.0
    if DRAG_MARKER:
        bpy.app.timers.register(functools.partial(next_step, drag_marker()), first_interval=0.5)
    return None


def next_step(steps):
    """Run ``steps`` (a generator yielding the seconds until its next step) from Blender's timers."""
    return next(steps, None)


def drag_marker():
    """``--drag-marker``: Live on, the marker of key :data:`DRAG_KEY` selected and dragged up by the interactive move
    (G then Z: ``transform.translate`` invoked, as the G key does), the pointer warped up :data:`DRAG_PIXELS` over
    :data:`DRAG_STEPS` motion events. The move is left running for the screenshot: each motion event moves the marker,
    its handler writes the key (the panel's Key fields show the new location) and Live re-bakes and redraws the path
    through it. Prints the key's location before and during the drag and the modal operators running."""
    window, area, region = view3d()
    scene = bpy.context.scene
    index = min(DRAG_KEY, len(scene.canim.keys) - 1)
    scene.canim.live = True
    marker = marker_of(index)
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == marker)
    bpy.context.view_layer.objects.active = marker
    before = tuple(round(c, 4) for c in scene.canim.keys[index].location)
    x, y = marker_on_window(region, marker)
    window.cursor_warp(x, y)
    yield 0.5  # the warp arrives as a motion event: the move starts from the marker
    with bpy.context.temp_override(window=window, area=area, region=region):
        started = bpy.ops.transform.translate("INVOKE_DEFAULT", constraint_axis=(False, False, True))
    for step in range(1, DRAG_STEPS + 1):
        yield 0.3
        window.cursor_warp(x, y + round(step * DRAG_PIXELS / DRAG_STEPS))
    # One more motion event once all is quiet: in Blender 5.2 the marker (and its key) could end one step behind
    # the move's own distance (D 0.47 m shown, 0.40 m moved), likely a Live re-bake run between a step's move and
    # the depsgraph putting the marker back at its key's last pose; a step after a quiet second is not raced.
    yield 1.0
    window.cursor_warp(x, y + DRAG_PIXELS + 1)
    yield 1.0
    during = tuple(round(c, 4) for c in bpy.context.scene.canim.keys[index].location)
    marker_at = tuple(round(c, 4) for c in marker_of(index).location)
    running = [op.bl_idname for op in window.modal_operators]
    print(f"ui_check --drag-marker: key {index + 1} at {before} -> {during}, its marker at {marker_at}", flush=True)
    print(f"ui_check --drag-marker: translate {sorted(started)}, modal operators {running}", flush=True)
    print(f"ui_check --drag-marker: {bpy.context.scene.canim.live_report}", flush=True)


def marker_on_window(region, marker) -> tuple[int, int]:
    """Where ``marker`` is drawn, in window pixels (what ``cursor_warp`` takes: from the bottom left)."""
    from bpy_extras import view3d_utils

    spot = view3d_utils.location_3d_to_region_2d(region, region.data, marker.matrix_world.translation)
    return region.x + round(spot.x), region.y + round(spot.y)


addon = load_addon()
watch_draws(addon)
bpy.app.timers.register(prepare_shot if SHOT else run_checks, first_interval=7.0)
