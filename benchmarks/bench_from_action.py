"""Keys from Action benchmark (issue 22 item 7): reading an artist's action of 10,000 keyframes into a preset with
the artist's own curves and validating it (``from_action.animation_from_action``: the F-curves read in bulk with
``foreach_get``, the poses at the keys, the curves built and checked by ``core.fcurves``).

- ours: the whole read, bulk reads + the loader;
- peer, measured in the same run: a Python loop reading each keyframe's ``co``, ``handle_left``, ``handle_right``,
  ``interpolation`` and handle types through RNA (what a script that walks ``keyframe_points`` does), nothing else.

Run: ``.venv/bin/python benchmarks/bench_from_action.py [--keys 10000]``. Goal: ours under 0.2 s.
"""

from __future__ import annotations

import argparse
import sys
import time

import bpy
import numpy as np

from canned_animations.blender import compat, from_action

GOAL_SECONDS = 0.2
CHANNELS = [("location", i) for i in range(3)] + [("rotation_euler", i) for i in range(3)]
CHANNELS += [("scale", i) for i in range(3)]


def artist(keys: int) -> bpy.types.Object:
    """An Empty whose 9 transform channels hold ``keys`` keyframes in all, each channel on its own frames, with
    weighted FREE handles on every third key and mixed interpolations."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = bpy.data.objects.new("Artist", None)
    bpy.context.scene.collection.objects.link(obj)
    action = compat.new_action("ArtistAction")
    compat.assign_action(obj, action)
    rng = np.random.default_rng(3)
    per_channel = keys // len(CHANNELS)
    for path, index in CHANNELS:
        fcurve = compat.ensure_fcurve(action, obj, path, index)
        frames = np.cumsum(rng.uniform(0.5, 3.0, per_channel)) + rng.uniform(0, 1)
        values = 1.0 + 0.3 * rng.random(per_channel) if path == "scale" else rng.normal(size=per_channel)
        points = fcurve.keyframe_points
        points.add(per_channel)
        points.foreach_set("co", np.column_stack([frames, values]).astype(np.float32).ravel())
        kinds = rng.choice([0, 1, 2, 2, 2], per_channel).astype(np.uint8)  # CONSTANT, LINEAR, BEZIER
        points.foreach_set("interpolation", kinds)
        fcurve.update()
        for point in list(points)[::3]:
            point.handle_right_type = point.handle_left_type = "FREE"
            point.handle_right = (point.co[0] + 0.4, point.co[1] + 0.5)
    return obj


def peer(obj) -> float:
    start = time.perf_counter()
    for fcurve in compat.action_fcurves(obj.animation_data.action, obj):
        rows = [
            (p.co[:], p.handle_left[:], p.handle_right[:], p.interpolation, p.handle_left_type, p.handle_right_type)
            for p in fcurve.keyframe_points
        ]
        assert rows
    return time.perf_counter() - start


def ours(obj) -> float:
    start = time.perf_counter()
    from_action.animation_from_action(obj, scene=bpy.context.scene)
    return time.perf_counter() - start


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keys", type=int, default=10_000)
    args = parser.parse_args(argv)
    obj = artist(args.keys)
    ours(obj)  # warm: imports and first calls
    mine = min(ours(obj) for _ in range(3))
    loop = min(peer(obj) for _ in range(3))
    print(f"Keys from Action, {args.keys:,} keyframes on 9 channels (best of 3):")
    print(f"  ours (bulk read, curves built and validated): {mine * 1e3:8.1f} ms (goal < {GOAL_SECONDS * 1e3:.0f} ms)")
    print(f"  peer (a Python loop over keyframe_points, reading only): {loop * 1e3:8.1f} ms")
    print(f"  ratio peer / ours: {loop / mine:.2f}x")
    print(f"  goal {'met' if mine < GOAL_SECONDS else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
