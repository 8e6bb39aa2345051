"""Live editing benchmark (issue 16): from one key change to the re-baked actions and redrawn guides, for 10, 100 and
1,000 keys, median of N, by stage; against today's from-scratch rebuild (the Bake button's bake_animation, then
the guides removed and drawn anew) in the same run.

A generated path (a Lissajous figure, 3 frames between keys, an Euler turn and a scale on every key) is loaded into
the panel (``scene.canim``), an avatar baked by the Bake button, the guides shown and Live on. Each repeat changes
one key, alternately two places, so every repeat re-bakes:

- ``list``: the key's location written as the panel's field does, then the timer's work (:func:`live_queue._tick`), then
  the depsgraph evaluation that follows (the redrawn curves re-tessellated, the avatar re-evaluated, the markers'
  handler): what happens between the change and the viewport's redraw;
- ``marker``: the key's marker moved as the viewport's G does, the depsgraph evaluated (the handler writes the key),
  then the same timer and evaluation;
- ``rebuild``: the same change, then today's path: compile + sample, ``bake_animation`` (actions re-assigned, NLA
  track remade, the scene set to the first frame), ``remove_guides`` + ``show_guides`` from scratch, the depsgraph.

Stages: ``compile`` (validate the panel, compile, sample per frame), ``bake`` (the keys written), ``guides`` (sampled
at 4x the frame rate, curves and markers updated), ``depsgraph`` (the evaluation after; for ``marker`` also the one
that runs the handler). The viewport's own drawing is not measured (no window in the bpy module).

    .venv/bin/python benchmarks/bench_live.py [--keys 10 100 1000] [--repeats N] [--handles]

Goal: ``list`` and ``marker`` under 50 ms at 100 keys. Measured (Blender 5.0.1, 2 shared cores, median of 15):
10 keys 6 ms, 100 keys 19 ms (rebuild 37 ms), 1,000 keys 205 ms (rebuild 526 ms). What dominates is ``compile``,
and in it the preset validator (``core.animation.from_dict``: 8 of the 11 ms at 100 keys, about 0.15 ms a key in
its one-key-at-a-time Euler to quaternion conversion); then, at 1,000 keys, the depsgraph (the scene's copy of the
key list's 45,000 properties after a key is written, and the paths' 12,000 bevelled points re-tessellated).
"""

from __future__ import annotations

import argparse
import statistics
import time

import bpy
import numpy as np

import canned_animations
from canned_animations.blender import bake, guides
from canned_animations.core import animation as core_animation
from canned_animations.core import motion as core_motion
from canned_animations.ui import live, live_queue, preset_conversion, values

GOAL_MS = 50.0
FRAMES_APART = 3
STAGES = ("compile", "bake", "guides", "depsgraph")


def generated(n: int) -> core_animation.Animation:
    """``n`` keys ``FRAMES_APART`` frames apart on a Lissajous figure, each with an Euler turn and a scale."""
    angle = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    keys = [
        {
            "time": i * FRAMES_APART / 24,
            "location": [4.0 * np.cos(a), 3.0 * np.sin(2.0 * a), 0.5 * np.sin(3.0 * a)],
            "rotation": {"euler": [0.0, 10.0 * np.sin(a), float(np.degrees(a))], "order": "XYZ"},
            "scale": [1.0, 1.0, 1.0 + 0.2 * np.sin(a)],
        }
        for i, a in enumerate(angle)
    ]
    data = {"format": core_animation.FORMAT, "version": core_animation.VERSION, "name": "bench", "fps": 24}
    return core_animation.from_dict({**data, "keys": _plain(keys)}, source="bench_live")


def _plain(value):
    """numpy scalars as JSON floats (the loader takes JSON values)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return float(value) if isinstance(value, (float, np.floating)) else value


def prepare(n: int, *, handles: bool):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    canned_animations.register()
    settings = bpy.context.scene.canim
    preset_conversion.apply_animation(settings, generated(n))
    bpy.ops.canim.avatar_create()
    bpy.ops.canim.bake()
    settings.show_handles = handles
    settings.show_guides = True
    settings.live = True
    bpy.context.view_layer.update()
    return settings


def _evaluate() -> float:
    start = time.perf_counter()
    bpy.context.view_layer.update()
    return time.perf_counter() - start


def _moved(settings, repeat: int) -> tuple[int, tuple[float, float, float]]:
    index = len(settings.keys) // 2
    x, y, z = settings.keys[index].location
    return index, (x + (0.25 if repeat % 2 == 0 else -0.25), y, z)


def run_list(settings, repeat: int) -> dict:
    index, where = _moved(settings, repeat)
    timings = {}
    real = live.refresh
    live.refresh = lambda scene, **kw: _keep(timings, real(scene, **kw))
    try:
        settings.keys[index].location = where
        live_queue._tick()
    finally:
        live.refresh = real
    timings["depsgraph"] = _evaluate()
    return timings


def run_marker(settings, repeat: int) -> dict:
    index, where = _moved(settings, repeat)
    marker = next(m for m in guides.guides_collection(bpy.context.scene).objects if m.get("canim_key") == index)
    timings = {}
    marker.location = where
    handler = _evaluate()  # the handler writes the key, which asks for the re-bake
    real = live.refresh
    live.refresh = lambda scene, **kw: _keep(timings, real(scene, **kw))
    try:
        live_queue._tick()
    finally:
        live.refresh = real
    timings["depsgraph"] = handler + _evaluate()
    assert abs(settings.keys[index].location[0] - where[0]) < 1e-5, "the handler wrote the key"
    return timings


def _keep(timings: dict, result: live.Refresh) -> live.Refresh:
    if not result.in_place:
        raise RuntimeError(f"the live re-bake was not in place ({result})")
    timings.update(result.seconds)
    return result


def run_rebuild(settings, repeat: int) -> dict:
    """Today's path: what the Bake button did (validate, compile, sample, bake_animation) and the guides anew."""
    index, where = _moved(settings, repeat)
    scene = bpy.context.scene
    timings = {}
    settings.live = False  # only the rebuild below
    try:
        settings.keys[index].location = where
        start = time.perf_counter()
        motion = core_motion.compile(preset_conversion.animation_from_settings(settings))
        samples = motion.sample_frames()
        timings["compile"] = time.perf_counter() - start
        start = time.perf_counter()
        bake.bake_animation(motion, scene=scene, obj=settings.avatar, samples=samples)
        timings["bake"] = time.perf_counter() - start
        start = time.perf_counter()
        guides.remove_guides(scene)
        guides.show_guides(scene, motion, settings.avatar, handles=settings.show_handles)
        timings["guides"] = time.perf_counter() - start
        timings["depsgraph"] = _evaluate()
    finally:
        with values.quiet():
            settings.live = True
    return timings


def medians(runs: list[dict]) -> dict:
    found = {stage: statistics.median(r.get(stage, 0.0) for r in runs) for stage in STAGES}
    found["total"] = statistics.median(sum(r.get(s, 0.0) for s in STAGES) for r in runs)
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keys", type=int, nargs="+", default=[10, 100, 1000])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--handles", action="store_true", help="with the tangent handles drawn too")
    args = parser.parse_args()
    print(f"Blender {bpy.app.version_string}; median of {args.repeats} changes; ms per stage")
    header = f"{'keys':>5} {'path':<8}" + "".join(f"{s:>10}" for s in STAGES) + f"{'total':>10}{'vs rebuild':>12}"
    print(header)
    worst = {}
    for n in args.keys:
        settings = prepare(n, handles=args.handles)
        results = {}
        for name, run in (("list", run_list), ("marker", run_marker), ("rebuild", run_rebuild)):
            run(settings, 0)  # warm up (first allocations)
            results[name] = medians([run(settings, r + 1) for r in range(args.repeats)])
        for name, found in results.items():
            ratio = "" if name == "rebuild" else f"{results['rebuild']['total'] / found['total']:>11.1f}x"
            cells = "".join(f"{1e3 * found[s]:>10.2f}" for s in STAGES)
            print(f"{n:>5} {name:<8}{cells}{1e3 * found['total']:>10.2f}{ratio}")
        worst[n] = max(results["list"]["total"], results["marker"]["total"])
        canned_animations.unregister()
    if 100 in worst:
        verdict = "met" if 1e3 * worst[100] < GOAL_MS else "MISSED"
        print(f"goal: under {GOAL_MS:g} ms at 100 keys: {1e3 * worst[100]:.1f} ms ({verdict})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
