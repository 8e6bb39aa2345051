"""Apply benchmark (issue 13 item 7b): one animation onto 1,000 objects with a stagger, in the bpy module.

- ours: ``canned_animations.blender.apply.apply_motion`` (relative, the objects' rotation modes mixed: XYZ, ZXY,
  QUATERNION, AXIS_ANGLE), with a stagger alone and with a seeded random offset too: one sampling of the distinct
  instants of every object and frame, the placement and the rotation modes vectorised, keys written in bulk
  (``keyframe_points.add`` + ``foreach_set``), one action per object; timed on the first apply and on a re-apply
  (which rewrites the same actions in place);
- ``keyframe_insert`` loop: the same keys (read back from our actions, so it does none of the math) written the way
  scripts usually do it: set ``location`` / the rotation / ``scale`` at each frame and ``keyframe_insert`` each.
  Timed (on the last configuration's keys) on fewer objects (``--loop-objects``, default 50) and scaled linearly to
  the full count (said in the output; each object's loop is independent of the others, so linear scaling is fair).

Run: ``.venv/bin/python benchmarks/bench_apply.py [--objects 1000] [--loop-objects 50] [--preset bouncing_ball]``.
Goal: ours under 2 s for 1,000 objects (the bouncing ball: 73 frames each). The time grows with the keys and with
the distinct sample instants: a 12 s path-following preset (``--preset crawling_bug``, 290 frames each, 2.75 million
keys) takes about 0.8 s with a stagger alone and 2 s with random offsets (its follow-path sampling of 290,000
instants is half of it).
"""

from __future__ import annotations

import argparse
import sys
import time

import bpy
import numpy as np

from canned_animations.blender import apply, compat
from canned_animations.core import animation as core_animation
from canned_animations.core import motion as core_motion

GOAL_SECONDS = 2.0
MODES = ("XYZ", "ZXY", "QUATERNION", "AXIS_ANGLE")
#: Stagger alone (0.1 s: 2.4 frames at 24 fps, five phases of a frame: the objects share most sample instants) and
#: with a seeded random offset (every object on its own instants).
CONFIGS = {
    "stagger 0.1 s": dict(stagger=0.1),
    "stagger 0.01 s + random offset 0.05 s": dict(stagger=0.01, random_offset=0.05, seed=1),
}
#: The loop's keys vs ours (both float32 keys of the same values).
CHECK_TOL = 1e-6


def make_objects(count: int, prefix: str) -> list:
    mesh = bpy.data.meshes.get("bench") or bpy.data.meshes.new("bench")
    objects = []
    for i in range(count):
        obj = bpy.data.objects.new(f"{prefix}{i:05d}", mesh)
        bpy.context.scene.collection.objects.link(obj)
        obj.rotation_mode = MODES[i % len(MODES)]
        obj.location = (i % 40, i // 40, 0.0)
        objects.append(obj)
    return objects


def key_values(obj) -> dict[tuple[str, int], np.ndarray]:
    """``{(data path, index): (n, 2) float32 co}`` of ``obj``'s active action."""
    values = {}
    for fcurve in compat.action_fcurves(obj.animation_data.action, obj):
        co = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
        fcurve.keyframe_points.foreach_get("co", co)
        values[(fcurve.data_path, fcurve.array_index)] = co.reshape(-1, 2)
    return values


def time_loop(sources: list) -> tuple[float, float]:
    """Key copies of ``sources`` with ``keyframe_insert``; returns (seconds, largest difference from ours)."""
    copies = make_objects(len(sources), "Loop")
    plans = []
    for source, copy in zip(sources, copies, strict=True):
        copy.rotation_mode = source.rotation_mode
        values = key_values(source)
        paths = sorted({path for path, _ in values})
        frames = values[(paths[0], 0)][:, 0]
        columns = {p: np.stack([values[(p, i)][:, 1] for i in range(4 if (p, 3) in values else 3)], 1) for p in paths}
        plans.append((copy, frames.tolist(), {p: c.tolist() for p, c in columns.items()}))
    start = time.perf_counter()
    for copy, frames, columns in plans:
        for k, frame in enumerate(frames):
            for path, rows in columns.items():
                setattr(copy, path, rows[k])
                copy.keyframe_insert(path, frame=frame)
    elapsed = time.perf_counter() - start
    worst = 0.0
    for source, (copy, _frames, _columns) in zip(sources, plans, strict=True):
        ours, theirs = key_values(source), key_values(copy)
        worst = max(worst, max(float(np.abs(ours[k] - theirs[k]).max()) for k in ours))
    return elapsed, worst


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--objects", type=int, default=1000)
    parser.add_argument("--loop-objects", type=int, default=50)
    parser.add_argument("--preset", default="bouncing_ball")
    args = parser.parse_args(argv)

    animation = core_animation.load(core_animation.shipped_presets_dir() / f"{args.preset}.json")
    motion = core_motion.compile(animation)
    print(f"bench_apply: {args.preset} on {args.objects} objects ({', '.join(MODES)} mixed), relative")
    ok = True
    for label, options in CONFIGS.items():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        objects = make_objects(args.objects, "Ob")
        start = time.perf_counter()
        result = apply.apply_motion(motion, objects, relative=True, **options)
        first = time.perf_counter() - start
        start = time.perf_counter()
        again = apply.apply_motion(motion, objects, relative=True, **options)
        reapply = time.perf_counter() - start
        assert again.replaced == len(objects) and len(bpy.data.actions) == len(objects)
        frames = result.frame_range[1] - result.frame_range[0] + 1
        per_object = result.keys_written / len(objects)
        print(f"  {label}: {result.keys_written} keys ({per_object:.0f} per object), {frames} frames")
        print(f"    apply_motion          {first:8.3f} s  (re-apply in place {reapply:.3f} s)")
        ok &= first < GOAL_SECONDS
    loop_n = min(args.loop_objects, len(objects))
    loop, worst = time_loop(objects[:loop_n])
    loop_scaled = loop * len(objects) / loop_n
    print(
        f"    keyframe_insert loop  {loop_scaled:8.3f} s  (the same keys; timed on {loop_n} objects: {loop:.3f} s, "
        f"scaled x{len(objects) / loop_n:g}; equal within {worst:.1e})"
    )
    print(f"    ratio                 {loop_scaled / first:8.1f}x faster")
    ok &= worst <= CHECK_TOL
    print(f"  goal: under {GOAL_SECONDS:g} s for {len(objects)} objects: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    import os

    os._exit(code)  # the pip bpy module's shutdown can hang at interpreter exit (see tests/conftest.py)
