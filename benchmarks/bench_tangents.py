"""The monotone family against scipy's ``PchipInterpolator`` (the same curve), measured in the same run; ratios.

    .venv/bin/python benchmarks/bench_tangents.py [--samples N] [--keys K] [--repeats R]

Goal (issue 11): on par with or better than PchipInterpolator at 10^6 times, for the evaluation and for building
plus evaluating once. No asserts: this reports, tests judge (tests/core/test_tangents.py checks they agree to 1e-12).
"""

from __future__ import annotations

import argparse

import numpy as np
from bench_curves import best_of_pair
from scipy.interpolate import PchipInterpolator

from canned_animations.core import tangents


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--keys", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.1, 1.0, args.keys))
    points = rng.normal(size=(args.keys, 3))
    t = np.linspace(times[0], times[-1], args.samples)
    ours = tangents.shaped_chain("monotone", times, points)
    theirs = PchipInterpolator(times, points)
    err = float(np.abs(ours.position(t) - theirs(t)).max())
    rows = [
        ("evaluate", *best_of_pair(lambda: ours.position(t), lambda: theirs(t), args.repeats)),
        (
            "build + evaluate",
            *best_of_pair(
                lambda: tangents.shaped_chain("monotone", times, points).position(t),
                lambda: PchipInterpolator(times, points)(t),
                args.repeats,
            ),
        ),
        (
            f"build ({args.keys} keys)",
            *best_of_pair(
                lambda: tangents.shaped_chain("monotone", times, points),
                lambda: PchipInterpolator(times, points),
                args.repeats,
            ),
        ),
    ]
    print(f"monotone vs scipy PchipInterpolator, {args.keys} keys, {args.samples:,} times (max difference {err:.1e})")
    print(f"{'what':<22}{'ours ms':>10}{'scipy ms':>10}{'ratio':>8}")
    for name, a, b in rows:
        print(f"{name:<22}{a * 1e3:>10.2f}{b * 1e3:>10.2f}{b / a:>7.1f}x")


if __name__ == "__main__":
    main()
