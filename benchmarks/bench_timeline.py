"""Benchmark: a timeline of 8 clips composed at 10^6 times against the sum of sampling each clip alone at 10^6 times;
and baking a 4-clip timeline into Blender against baking its bottom clip alone.

Plain script, one run each (best of a few repeats), the ratios measured in the same run (goals: at most 1.5; the
bake within 2x):

    .venv/bin/python benchmarks/bench_timeline.py [--samples 1000000] [--repeats 3] [--bake-repeats 21]

The 8 clips follow and overlap each other, replace and combine, with influences, blends, speeds, a reverse and
repeats; each holds on after it ends (Hold Forward), so most clips weigh at most times. The peer is each clip's own
compiled motion (``core.motion.Motion.sample``, both variants) at 10^6 times over its own span; the composition
samples each clip where it plays and its held pose once, then mixes both variants.

The bake (needs bpy): :data:`BAKE_CLIPS`, a crawl (12 s, 289 frames) with a shake, a spin and a pulse layered over
it, from its dict to both baked actions on the avatar (``core.animation.from_dict``, ``core.motion.compile``,
``blender.bake.bake_animation``: the keys composed, the motion compiled, sampled once per frame and keyed), against
the same for the crawl alone (the same 289 frames), the two interleaved; a fresh file before each, outside the
timing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from canned_animations.core import animation, motion

CLIPS = [
    {"generator": "hover"},
    {"generator": "spin", "blend": "combine", "at": "<+0.5", "influence": 0.5, "blend_in": 0.25},
    {"preset": "bouncing_ball", "at": ">-0.3", "speed": 1.5, "blend_in": 0.2},
    {"generator": "shake_position", "blend": "combine", "at": "<", "repeat": 2.5},
    {"preset": "figure_eight", "at": ">", "influence": 0.7, "blend_out": 0.5},
    {"generator": "pulse", "blend": "combine", "at": "<+1", "reverse": True},
    {"generator": "crawl", "at": ">", "speed": 2},
    {"generator": "tumble", "at": "<+0.5", "blend": "combine", "influence": 0.8},
]


#: The bake's timeline: every clip over the crawl's frames (its bottom clip), so both bakes key the same frames.
BAKE_CLIPS = [
    {"generator": "crawl", "label": "crawl"},
    {"generator": "shake_position", "params": {"strength": 0.05, "duration": 2}, "at": "crawl+3", "blend": "combine"},
    {"generator": "spin", "params": {"period": 6}, "at": "crawl", "repeat": 2, "blend": "combine", "influence": 0.5},
    {"generator": "pulse", "at": "crawl+1", "repeat": 8, "blend": "combine", "blend_in": 0.5},
]


def bench_bake(repeats: int) -> None:
    """Print the bake of the 4-clip timeline, of its bottom clip alone, and their ratio."""
    try:
        import bpy

        from canned_animations.blender import bake
    except ImportError as exc:
        print(f"bake: skipped ({exc})")
        return
    # the crawl's own avatar (a default sphere's mesh alone takes longer to make than the crawl's keys)
    avatar = animation.from_dict({"format": "canned-animation", "version": 2, "generator": "crawl"})
    header = {"format": "canned-animation", "version": 3, "name": "bench_bake", "fps": 24}
    header["avatar"] = {"shape": avatar.avatar_shape, "size": avatar.avatar_size}
    timeline = {**header, "timeline": BAKE_CLIPS}
    alone = {"format": "canned-animation", "version": 2, "name": "bench_alone", "generator": "crawl"}

    def bake_dict(data):
        def run():
            result = bake.bake_animation(motion.compile(animation.from_dict(data)))
            return result.keys_written

        return run

    def once(data) -> tuple[float, int]:
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        start = time.perf_counter()
        keys = bake_dict(data)()
        return time.perf_counter() - start, keys

    once(timeline), once(alone)  # warm up: imports, the first bake's caches
    # interleaved, so that both see the same load of a shared machine; the best of each
    rounds = [(once(timeline), once(alone)) for _ in range(repeats)]
    (ours, ours_keys), (peer, peer_keys) = (min(r[i] for r in rounds) for i in (0, 1))
    paired = float(np.median([t[0] / a[0] for t, a in rounds]))  # each round's own ratio: robust to a slow spell
    print(f"bake, best of {repeats}: the 4-clip timeline {ours * 1e3:7.1f} ms ({ours_keys:,} keys)")
    print(f"bake, best of {repeats}: its bottom clip alone {peer * 1e3:7.1f} ms ({peer_keys:,} keys)")
    print(
        f"ratio timeline / clip: {ours / peer:.2f} (median of the {repeats} rounds' own: {paired:.2f}; goal: at most 2)"
    )


def best_of(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--bake-repeats", type=int, default=21)
    args = parser.parse_args()

    preset = {"format": "canned-animation", "version": 3, "name": "bench", "fps": 24, "timeline": CLIPS}
    layered = animation.from_dict(preset)
    composed = motion.compile(layered)
    tl = layered.timeline
    t = np.linspace(tl.start - 0.5, tl.end + 0.5, args.samples)
    ours = best_of(lambda: composed.sample(t), args.repeats)

    alone = []
    for clip in tl.clips:
        own = motion.compile(clip.animation)
        times = np.linspace(clip.first_time, clip.animation.clip_end, args.samples)
        alone.append((clip.animation.name, best_of(lambda own=own, times=times: own.sample(times), args.repeats)))
    peer = sum(seconds for _, seconds in alone)

    print(f"{len(tl.clips)} clips over {tl.end - tl.start:.3g} s, {args.samples:,} samples, best of {args.repeats}")
    for name, seconds in alone:
        print(f"  {name:<28} alone {seconds:8.4f} s")
    print(f"{'sum of the clips alone':<30} {peer:8.4f} s")
    print(f"{'the timeline composed':<30} {ours:8.4f} s")
    print(f"ratio composed / sum: {ours / peer:.2f} (goal: at most 1.5)")
    bench_bake(args.bake_repeats)


if __name__ == "__main__":
    main()
