"""core.fcurves.FCurve.evaluate against Blender's own ``fcurve.evaluate`` (a Python loop), measured in the same run.

    .venv/bin/python benchmarks/bench_fcurves.py [--samples N] [--keys K] [--loop L] [--repeats R]

Goal: >= 10x Blender's loop for a bezier channel with weighted (FREE, not 1/3) handles, 200 keys, at 10^6 times.
The loop is timed on ``--loop`` times (20,000) and scaled to ``--samples`` (said so in the output). A call of that
size reads the curve's value table (core.fcurves._Table), which the first such call builds: that first call is
timed on its own too (a fresh FCurve each repeat). Building an FCurve of 10,000 keys must take well under 0.1 s.
No asserts: this reports, tests judge.
"""

from __future__ import annotations

import argparse
import time

import bpy
import numpy as np
from bench_curves import best_of_pair

from canned_animations.blender import compat
from canned_animations.core.fcurves import FCurve


def weighted_keys(rng, n: int):
    x = np.cumsum(rng.uniform(0.5, 2.0, n)).astype(np.float32).astype(np.float64)
    y = rng.normal(size=n).astype(np.float32).astype(np.float64)
    gap = np.diff(x)
    before, after = np.r_[gap[:1], gap], np.r_[gap, gap[-1:]]
    left = np.column_stack([x - rng.uniform(0.1, 0.6, n) * before, y + rng.normal(size=n)])
    right = np.column_stack([x + rng.uniform(0.1, 0.6, n) * after, y + rng.normal(size=n)])
    return x, y, left.astype(np.float32).astype(np.float64), right.astype(np.float32).astype(np.float64)


def blender_curve(x, y, left, right):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = bpy.data.objects.new("Bench", None)
    bpy.context.scene.collection.objects.link(obj)
    curve = compat.ensure_fcurve(compat.new_action("bench"), obj, "location", 0)
    curve.auto_smoothing = "NONE"
    points = curve.keyframe_points
    points.add(x.size)
    for key in points:
        key.interpolation, key.handle_left_type, key.handle_right_type = "BEZIER", "FREE", "FREE"
    points.foreach_set("co", np.column_stack([x, y]).astype(np.float32).ravel())
    points.foreach_set("handle_left", left.astype(np.float32).ravel())
    points.foreach_set("handle_right", right.astype(np.float32).ravel())
    curve.update()
    return curve


def build_time(rng, n: int, repeats: int, *, smoothing: str) -> float:
    x = np.cumsum(rng.uniform(0.5, 2.0, n))
    y = rng.normal(size=n)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        FCurve(x, y, interpolation="bezier", auto_smoothing=smoothing)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--keys", type=int, default=200)
    parser.add_argument("--loop", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    x, y, left, right = weighted_keys(rng, args.keys)
    kwargs = dict(
        interpolation="bezier", handle_left_type="free", handle_right_type="free", handle_left=left, handle_right=right
    )
    ours = FCurve(x, y, **kwargs)
    curve = blender_curve(x, y, left, right)
    t = np.linspace(x[0] - 5.0, x[-1] + 5.0, args.samples)
    loop_t = t[:: max(1, args.samples // args.loop)][: args.loop]
    evaluate = curve.evaluate
    a, b = best_of_pair(lambda: ours.evaluate(t), lambda: [evaluate(f) for f in loop_t], args.repeats)
    b_scaled = b * args.samples / loop_t.size
    exact_t = loop_t.astype(np.float32).astype(np.float64)
    table = ours.evaluate(np.r_[exact_t, t])[: exact_t.size]  # in a call large enough to read the table
    err = float(np.abs(table - np.array([evaluate(f) for f in exact_t])).max())
    print(f"bezier channel, {args.keys} keys, weighted FREE handles; Blender {bpy.app.version_string}")
    print(f"max difference from Blender at {exact_t.size:,} frames (float32 frames, the value table): {err:.1e}")
    print(f"{'what':<34}{'ours ms':>10}{'Blender ms':>12}{'ratio':>8}")
    print(f"{f'evaluate {args.samples:,} times':<34}{a * 1e3:>10.1f}{b_scaled * 1e3:>12.1f}{b_scaled / a:>7.1f}x")
    print(f"  (Blender's loop timed on {loop_t.size:,} times, {b * 1e3:.1f} ms, scaled to {args.samples:,})")
    first = float("inf")
    for _ in range(args.repeats):
        fresh = FCurve(x, y, **kwargs)
        start = time.perf_counter()
        fresh.evaluate(t)
        first = min(first, time.perf_counter() - start)
    label = "  first call (builds the table)"
    print(f"{label:<34}{first * 1e3:>10.1f}{b_scaled * 1e3:>12.1f}{b_scaled / first:>7.1f}x")
    for smoothing in ("none", "continuous_acceleration"):
        cost = build_time(rng, 10_000, args.repeats, smoothing=smoothing)
        print(f"{f'build 10,000 keys ({smoothing})':<34}{cost * 1e3:>10.1f}")


if __name__ == "__main__":
    main()
