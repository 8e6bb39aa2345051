"""Bake benchmark: 10^5 frames of location + rotation_quaternion into an action, three ways, one run each.

- ours: ``canned_animations.blender.keys.write_samples`` (bulk ``keyframe_points.add`` + ``foreach_set``; it also
  writes the 3 scale channels, which the peers do not: 10 F-curves against their 7), and, like for like with the
  peers, ``write_sampled`` of just location + rotation_quaternion (7 F-curves);
- ``keyframe_insert`` loop: set the properties, ``obj.keyframe_insert`` per channel and frame (how scripts usually
  bake); its per-frame cost grows with the number of keys already there, so it is timed on 10^4 frames and scaled
  linearly (said in the output): the scaled figure is a lower bound;
- ``bpy_extras.anim_utils.bake_action``: Blender's own baker (what Object > Animation > Bake Action runs), visual
  keying an object that copies the transforms of a keyed leader through a constraint, over all the frames. It
  steps the scene frame by frame, so its cost grows with the scene; this scene is as small as it gets.

Run: ``.venv/bin/python benchmarks/bench_bake.py [--frames 100000] [--insert-frames 10000] [--bake-frames N]``.
Goal: ours >= 30x faster than both, and under 1 s for the whole 10^5-frame bake.
"""

from __future__ import annotations

import argparse
import sys
import time
from types import SimpleNamespace

import bpy
import numpy as np
from bpy_extras import anim_utils

from canned_animations.blender import compat, keys

FPS = 24
GOAL_RATIO = 30.0
GOAL_SECONDS = 1.0
# Spot check of the bulk bake (float32 keys; see tests/blender/test_keys.py).
CHECK_TOL = 1e-5


def make_samples(n: int):
    """Smooth location / unit quaternion series over frames 1..n (values only; not what is measured)."""
    t = np.arange(n) / FPS
    location = np.stack([np.sin(0.3 * t), np.cos(0.2 * t), 0.1 * np.sin(1.1 * t)], axis=1) * 3.0
    half = 0.5 * (0.4 * t)
    axis = np.stack([np.sin(0.05 * t), np.cos(0.05 * t), np.full_like(t, 0.5)], axis=1)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rotation = np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * axis], axis=1)
    return SimpleNamespace(frame=np.arange(1, n + 1), location=location, rotation=rotation, scale=np.ones((n, 3)))


def fresh_object(name: str):
    obj = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    return obj


def time_bulk(samples) -> tuple[float, bpy.types.Object, int]:
    obj = fresh_object("Bulk")
    start = time.perf_counter()
    action = compat.new_action("bulk")
    written = keys.write_samples(action, obj, samples, fps=FPS)
    compat.assign_action(obj, action)
    return time.perf_counter() - start, obj, written


def time_bulk_7(samples) -> float:
    obj = fresh_object("Bulk7")
    start = time.perf_counter()
    action = compat.new_action("bulk7")
    keys.write_sampled(action, obj, "location", samples.frame, samples.location, group=keys.GROUP)
    keys.write_sampled(action, obj, "rotation_quaternion", samples.frame, samples.rotation, group=keys.GROUP)
    compat.assign_action(obj, action)
    elapsed = time.perf_counter() - start
    bpy.data.objects.remove(obj)  # keep the scene that bake_action steps through to the leader and follower
    return elapsed


def time_keyframe_insert(samples, n: int) -> float:
    obj = fresh_object(f"Insert{n}")
    frames = samples.frame[:n].tolist()
    location = samples.location[:n].tolist()
    rotation = samples.rotation[:n].tolist()
    group = keys.GROUP
    start = time.perf_counter()
    for frame, loc, rot in zip(frames, location, rotation, strict=True):
        obj.location = loc
        obj.rotation_quaternion = rot
        obj.keyframe_insert("location", frame=frame, group=group)
        obj.keyframe_insert("rotation_quaternion", frame=frame, group=group)
    elapsed = time.perf_counter() - start
    bpy.data.objects.remove(obj)
    return elapsed


def time_bake_action(leader, n: int) -> float:
    follower = fresh_object(f"Follower{n}")
    constraint = follower.constraints.new("COPY_TRANSFORMS")
    constraint.target = leader
    options = anim_utils.BakeOptions(
        only_selected=False,
        do_pose=False,
        do_object=True,
        do_visual_keying=True,
        do_constraint_clear=False,
        do_parents_clear=False,
        do_clean=False,
        do_location=True,
        do_rotation=True,
        do_scale=False,
        do_bbone=False,
        do_custom_props=False,
    )
    start = time.perf_counter()
    action = anim_utils.bake_action(follower, action=None, frames=range(1, n + 1), bake_options=options)
    elapsed = time.perf_counter() - start
    baked = sum(len(fc.keyframe_points) for fc in compat.action_fcurves(action, follower))
    if baked != 7 * n:
        raise RuntimeError(f"bake_action wrote {baked} keys, expected {7 * n}")
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--insert-frames", type=int, default=10_000, help="frames the keyframe_insert loop runs")
    parser.add_argument("--bake-frames", type=int, default=None, help="frames bake_action runs (default: all)")
    args = parser.parse_args(argv)
    n = args.frames
    m_insert = min(args.insert_frames, n)
    m_bake = min(args.bake_frames or n, n)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    samples = make_samples(n)
    print(f"Blender {bpy.app.version_string}, numpy {np.__version__}, {n} frames, one run each")

    ours, leader, written = time_bulk(samples)
    scene = bpy.context.scene
    probe = n // 2
    scene.frame_set(int(samples.frame[probe]))
    error = max(
        np.abs(np.array(leader.location) - samples.location[probe]).max(),
        np.abs(np.array(leader.rotation_quaternion) - samples.rotation[probe]).max(),
    )
    if error > CHECK_TOL:
        raise RuntimeError(f"bulk bake is wrong at frame {probe + 1}: error {error:g}")

    ours_7 = time_bulk_7(samples)
    few = max(m_insert // 10, 1)
    insert_few = time_keyframe_insert(samples, few)
    insert = time_keyframe_insert(samples, m_insert)
    bake = time_bake_action(leader, m_bake)
    insert_n, bake_n = insert * n / m_insert, bake * n / m_bake

    def scaled(seconds, m):
        return f" = {seconds:.3f} s on {m} frames x {n / m:g} (scaled linearly)" if m != n else ""

    print(f"write_samples         : {ours:8.3f} s  ({written} keys, 10 F-curves incl. scale)")
    print(f"write_sampled loc+rot : {ours_7:8.3f} s  ({7 * n} keys, the peers' 7 F-curves)")
    print(f"keyframe_insert loop  : {insert_n:8.3f} s{scaled(insert, m_insert)}")
    print(
        f"    per frame: {insert_few / few * 1e6:.0f} us over the first {few} frames, "
        f"{insert / m_insert * 1e6:.0f} us over {m_insert}"
    )
    print(f"anim_utils.bake_action: {bake_n:8.3f} s{scaled(bake, m_bake)}  ({bake / m_bake * 1e6:.0f} us per frame)")
    # Like for like: the peers bake location + rotation (7 F-curves), so the headline ratio is against our write of
    # the same 7 curves; in brackets against the full write_samples (scale too, 10 curves).
    print("ratios (peer time / ours; ours = the same 7 loc+rot F-curves, in brackets the 10-curve write_samples):")
    r_insert, r_bake = insert_n / ours_7, bake_n / ours_7
    print(f"    keyframe_insert loop  : {r_insert:8.1f}x  [{insert_n / ours:.1f}x]")
    print(f"    anim_utils.bake_action: {r_bake:8.1f}x  [{bake_n / ours:.1f}x]")
    ok = r_insert >= GOAL_RATIO and r_bake >= GOAL_RATIO and ours < GOAL_SECONDS
    print(
        f"goal (>= {GOAL_RATIO:g}x both, like for like; the whole 10-curve bake < {GOAL_SECONDS:g} s): "
        f"{'met' if ok else 'NOT met'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
