"""Benchmark: a timeline of 8 clips composed at 10^6 times against the sum of sampling each clip alone at 10^6 times.

Plain script, one run each (best of a few repeats), the ratio measured in the same run (goal: at most 1.5):

    .venv/bin/python benchmarks/bench_timeline.py [--samples 1000000] [--repeats 3]

The 8 clips follow and overlap each other, replace and combine, with influences, blends, speeds, a reverse and
repeats; each holds on after it ends (Hold Forward), so most clips weigh at most times. The peer is each clip's own
compiled motion (``core.motion.Motion.sample``, both variants) at 10^6 times over its own span; the composition
samples each clip where it plays and its held pose once, then mixes both variants.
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


if __name__ == "__main__":
    main()
