"""The queue between a key change and Live's re-bake: the properties' update callbacks ask (:func:`request`), a
one-shot timer runs what was asked (:func:`_tick`) through the runner :mod:`live` plugs in when the add-on
registers. Apart from :mod:`live` so that the properties can ask without importing it (it imports them).

The timer runs on the event loop's next pass, after the event that changed the key is handled: all the writes of one
step of a drag (a marker's handler, the Euler / quaternion sync) make one re-bake, not one each. It is no operator
and pushes no undo step.
"""

from __future__ import annotations

from collections.abc import Callable

import bpy

#: Seconds from a key change to its re-bake: 0 runs the timer on the event loop's next pass.
LIVE_DELAY = 0.0

_pending: dict[str, bool] = {}  # scene name -> a re-bake asked for (False: only the guides to redraw)
_runner: list[Callable[[dict], None]] = []  # live.run while the add-on is registered


def set_runner(run: Callable[[dict], None] | None) -> None:
    """What runs the asked-for scenes (``run({scene name: bake})``); None when the add-on unregisters, which also
    forgets what was asked and stops the timer."""
    _runner[:] = [run] if run is not None else []
    if run is None:
        _pending.clear()
        if bpy.app.timers.is_registered(_tick):
            bpy.app.timers.unregister(_tick)


def request(scene: bpy.types.Scene, *, structure: bool = False) -> None:
    """A key changed: with Live on, re-bake once the current event is handled (many changes, one re-bake); without,
    when the change renumbers the keys (``structure``: a time that re-sorts them) and the guides are shown, redraw
    them then, so each marker keeps its key."""
    settings = scene.canim
    if not (settings.live or (structure and settings.show_guides)):
        return
    _pending[scene.name] = _pending.get(scene.name, False) or settings.live
    if not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=LIVE_DELAY)


def run_now(scene: bpy.types.Scene) -> None:
    """Re-bake ``scene`` at once (the Live toggle switched on: in the toggle's own undo step)."""
    _pending.pop(scene.name, None)
    if _runner:
        _runner[0]({scene.name: True})


def forget(scene: bpy.types.Scene) -> None:
    """Drop what ``scene`` asked for (Live switched off)."""
    _pending.pop(scene.name, None)


def forget_all() -> None:
    """Drop what every scene asked for (a file is loading: its scenes are not the ones that asked)."""
    _pending.clear()


def _tick() -> None:
    """The timer: every scene asked for since it was registered, once."""
    pending = dict(_pending)
    _pending.clear()
    if _runner and pending:
        _runner[0](pending)
    return None
