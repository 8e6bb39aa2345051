"""Live editing: the key markers and the panel's key list kept in step, and with Live on every key change re-baked
(sampled keys) and the guides redrawn.

- Marker -> key: :func:`on_depsgraph_update` (a ``depsgraph_update_post`` handler) reads each key marker whose
  transform changed (:func:`guides.marker_edits`: only what the user changed since the marker was placed) into its
  key (:func:`apply_edit`). The change comes from the user's transform (G / R / S), an operator that pushes its undo
  step once it finishes, by which time every step of the drag has gone through the depsgraph and this handler: the
  key's new value is in the move's undo step, and undo takes marker and key back together.
- Key -> bake and guides: every field of a key (and the Curves panel's) asks :func:`live_queue.request` when it
  changes. With Live on that registers a one-shot timer; the timer runs once the event that changed the key is
  handled, so all the writes of one step of a drag (the marker's handler, the Euler / quaternion sync) make one
  re-bake (:func:`run`, :func:`refresh`), not one each. The timer is no operator and pushes no undo step; what it
  writes goes into the next step pushed, and after an undo or redo (:func:`on_undo`) it re-bakes from the keys that
  came back, so the actions and guides always follow the keys.
- Key list operators (add, remove, move, load) call :func:`keys_changed` inside their own undo step: with Live on a
  re-bake there and then, else (guides shown) the guides redrawn, so the markers are renumbered.
"""

from __future__ import annotations

import contextlib
import math
import time
import traceback
from collections.abc import Iterator
from dataclasses import dataclass, field

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ..blender import guides, rebake
from ..core import motion as core_motion
from ..core.animation import PresetError
from . import live_queue, preset_conversion, properties
from .values import euler_degrees

_syncing = [False]  # inside the handler's own writes


@dataclass
class Refresh:
    """What :func:`refresh` did: seconds per stage (``compile``: validate, compile and sample; ``bake``; ``guides``),
    whether the bake was in place (None: no avatar to bake onto), and the refusal when the keys do not validate."""

    seconds: dict = field(default_factory=dict)
    in_place: bool | None = None
    error: str = ""

    @property
    def total(self) -> float:
        return sum(self.seconds.values())


def avatar(scene: bpy.types.Scene) -> bpy.types.Object | None:
    """The panel's avatar when it is in ``scene``, else None."""
    obj = scene.canim.avatar
    return obj if obj is not None and scene.objects.get(obj.name) == obj else None


def refresh(scene: bpy.types.Scene, *, bake: bool = True) -> Refresh:
    """Re-bake the panel's keys onto its avatar (sampled keys, in place where the avatar holds a sampled bake of the
    same frames: :func:`rebake.rebake`) and redraw the guides when they are shown. Keys the validator refuses leave
    the last bake and guides as they are (a marker may be under the user's transform: never removed mid-drag) and
    their reason in ``live_report``. ``bake=False``: only the guides (Live off, the keys renumbered), no report."""
    settings = scene.canim
    result = Refresh()
    start = time.perf_counter()
    if settings.show_guides:
        sync_markers(scene, guides.key_markers_in(scene))
    try:
        motion, samples = core_motion.compile_checked(preset_conversion.animation_from_settings(settings))
    except PresetError as exc:
        result.error = preset_conversion.panel_error(exc)
        if bake:
            _set(settings, "live_report", f"Live: cannot bake: {result.error}")
        return result
    result.seconds["compile"] = time.perf_counter() - start
    obj = avatar(scene)
    if bake and obj is not None:
        start = time.perf_counter()
        baked, result.in_place = rebake.rebake(motion, scene=scene, obj=obj, samples=samples)
        result.seconds["bake"] = time.perf_counter() - start
        _set(settings, "last_report", baked.summary())
    if settings.show_guides:
        start = time.perf_counter()
        weighted = preset_conversion.handle_points(settings)
        guides.show_guides(
            scene, motion, obj, handles=settings.show_handles, frames=settings.show_frames, weighted=weighted
        )
        _set(settings, "guides_error", "")
        result.seconds["guides"] = time.perf_counter() - start
    if bake:  # the report of Live (a redraw of the guides alone is no re-bake)
        ms = 1000.0 * result.total
        what = "re-baked" if result.in_place is not None else "no avatar to bake onto;"
        _set(settings, "live_report", f"Live: {what} {len(motion.animation.keys)} keys in {ms:.0f} ms")
    return result


def _set(holder, name: str, value) -> None:
    """Write a property only when it changes (every write redraws the panel and marks the file changed)."""
    if getattr(holder, name) != value:
        setattr(holder, name, value)


def run(pending: dict) -> None:
    """What :mod:`live_queue`'s timer asked for: each scene once, re-baked (``True``, with Live still on) or its
    guides redrawn (a bug is printed and reported, never left to stop the timers)."""
    for name, bake in pending.items():
        scene = bpy.data.scenes.get(name)
        if scene is None:
            continue
        with _reported(scene):
            if bake and scene.canim.live:
                refresh(scene)
            elif scene.canim.show_guides:
                refresh(scene, bake=False)


@contextlib.contextmanager
def _reported(scene: bpy.types.Scene) -> Iterator[None]:
    """Catch a bug (not an input error: those are reported by :func:`refresh`) of Live's work: its traceback to the
    console, a line to ``live_report``. Neither a timer nor the key operator it runs inside may fail for it: the
    keys have changed either way."""
    try:
        yield
    except Exception as exc:
        traceback.print_exc()
        _set(scene.canim, "live_report", f"Live failed ({type(exc).__name__}: {exc}); see the console")


def keys_changed(scene: bpy.types.Scene) -> None:
    """Keys were added, removed, moved or loaded (inside an operator, so in its undo step): with Live on re-bake
    now, else redraw the guides when they are shown (their markers renumbered). A bug there is reported, never
    fails the operator."""
    settings = scene.canim
    with _reported(scene):
        if settings.live:
            refresh(scene)
        elif settings.show_guides:
            properties.on_show_guides_changed(settings, bpy.context)


# --------------------------------------------------------------------------------------------------------------------
# Marker -> key


@persistent
def on_depsgraph_update(scene: bpy.types.Scene, depsgraph: bpy.types.Depsgraph) -> None:
    """Read the key markers the user moved, rotated or scaled into their keys (see the module's notes)."""
    if _syncing[0] or getattr(scene, "canim", None) is None:
        return
    edited = []
    for update in depsgraph.updates:
        if not update.is_updated_transform or not isinstance(update.id, bpy.types.Object):
            continue
        marker = update.id.original
        edit = guides.marker_edits(marker) or guides.handle_edit(marker)
        if edit is not None:
            edited.append((marker, edit))
    if edited:
        _write_edits(scene, edited)


def sync_markers(scene: bpy.types.Scene, markers) -> None:
    """Read every one of ``markers`` that the user moved since it was placed into its key. :func:`refresh` does this
    first: a transform's latest step may not have reached the depsgraph (and :func:`on_depsgraph_update`) when a
    re-bake runs, and redrawing the guides would put that marker back where its key was."""
    edited = [(m, e) for m in markers if (e := guides.marker_edits(m)) is not None]
    collection = guides.guides_collection(scene)
    handles = [] if collection is None else [o for o in collection.objects if guides.HANDLE_PROPERTY in o]
    edited += [(m, e) for m in handles if (e := guides.handle_edit(m)) is not None]
    if edited:
        _write_edits(scene, edited)


def _write_edits(scene: bpy.types.Scene, edited: list) -> None:
    collection = guides.guides_collection(scene)
    _syncing[0] = True
    try:
        for marker, edit in edited:
            if collection is None or collection.objects.get(marker.name) != marker:
                continue
            if isinstance(edit, tuple):  # a weighted handle's end: (key index, side, location)
                apply_handle_edit(scene.canim, *edit)
                guides.remember_handle(marker)
            else:
                apply_edit(scene.canim, edit)
                guides.remember_pose(marker)
    finally:
        _syncing[0] = False


def apply_edit(settings, edit: guides.MarkerEdit) -> bool:
    """Write a marker's :class:`guides.MarkerEdit` into its key: the location; the rotation in the key's own
    representation (a quaternion key's quaternion; else Euler degrees in the key's order, a held orientation
    becoming an Euler one); the scale (the key then gives one). Their update callbacks follow (the Euler /
    quaternion sync, Live). False when the marker's key is not in the list."""
    if not 0 <= edit.index < len(settings.keys):
        return False
    key = settings.keys[edit.index]
    if edit.location is not None:
        key.location = edit.location
    if edit.rotation is not None:
        _set_rotation(key, edit.rotation)
    if edit.scale is not None:
        key.use_scale = True
        key.scale = edit.scale
    return True


def apply_handle_edit(settings, index: int, side: str, location) -> bool:
    """A dragged weighted-handle marker into its key: the handle's end relative to the key's location (its length
    in time stays the panel's). False when the key is not in the list or gives no weighted handles."""
    if not 0 <= index < len(settings.keys) or not settings.keys[index].use_handles:
        return False
    key = settings.keys[index]
    setattr(key, f"handle_{side}", [float(a) - float(b) for a, b in zip(location, key.location, strict=True)])
    return True


def _set_rotation(key, rotation: tuple[str, tuple[float, ...]]) -> None:
    mode, values = rotation
    if key.rotation_input == "QUATERNION":
        key.quaternion = guides.edit_quaternion(rotation).tolist()
        return
    if key.rotation_input == "HOLD":
        key.rotation_input = "EULER"
    if mode == key.euler_order:  # the angles as the marker holds them (a turn past 180 degrees stays one)
        key.euler = [math.degrees(a) for a in values]
    else:
        key.euler = euler_degrees(np.asarray(guides.edit_quaternion(rotation)), key.euler_order)


@persistent
def on_undo(scene: bpy.types.Scene, *_args) -> None:
    """After an undo or redo: with Live on, re-bake from the keys that came back (the step may hold a bake one
    change behind them)."""
    if getattr(scene, "canim", None) is not None and scene.canim.live:
        live_queue.request(scene)


@persistent
def on_load(*_args) -> None:
    """Before a file loads: forget what the scenes of the file being left asked for (the queue holds scene names,
    which the next file may reuse for other scenes)."""
    live_queue.forget_all()


_HANDLERS = (
    (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
    (bpy.app.handlers.undo_post, on_undo),
    (bpy.app.handlers.redo_post, on_undo),
    (bpy.app.handlers.load_pre, on_load),
)


def register() -> None:
    for handlers, handler in _HANDLERS:
        if handler not in handlers:
            handlers.append(handler)
    live_queue.set_runner(run)


def unregister() -> None:
    for handlers, handler in _HANDLERS:
        while handler in handlers:
            handlers.remove(handler)
    live_queue.set_runner(None)
