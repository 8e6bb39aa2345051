"""Sampling a 100-key animation that follows its path (with banking) against the same animation sampled with slerp,
both variants, 10^6 times, in the same run; prints the ratio. Goal (issue 12): within 3x of slerp.

    .venv/bin/python benchmarks/bench_path.py [--samples N] [--repeats R]
"""

from __future__ import annotations

import argparse

import numpy as np
from bench_curves import best_of_pair

from canned_animations.core import animation, motion


def compiled(keys: list[dict], rotation: dict) -> motion.Motion:
    data = {"format": "canned-animation", "version": 2, "name": "bench", "fps": 24, "keys": keys}
    return motion.compile(animation.from_dict({**data, "rotation": rotation, "position": {"interpolating": "natural"}}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.0, 99))])
    keys = [{"time": float(t), "location": [float(c) for c in rng.normal(size=3) * 3]} for t in times]
    t = np.linspace(times[0], times[-1], args.samples)
    slerp = compiled(keys, {"interpolation": "slerp"})
    print(f"100 keys, {args.samples:,} times, both variants; ratio = follow_path time / slerp time (goal <= 3)")
    for name, rotation in (
        ("follow_path, up, bank", {"interpolation": "follow_path", "bank": 1.0}),
        ("follow_path, minimal, bank", {"interpolation": "follow_path", "frame": "minimal", "bank": 1.0}),
    ):
        path = compiled(keys, rotation)
        ours, peer = best_of_pair(lambda p=path: p.sample(t), lambda: slerp.sample(t), args.repeats)
        print(f"{name:<28}{ours * 1e3:>9.0f} ms   slerp {peer * 1e3:>6.0f} ms   ratio {ours / peer:4.1f}x")


if __name__ == "__main__":
    main()
