"""Curve evaluation speed against scipy, measured in the same run (best of a few repeats); prints ratios.

    .venv/bin/python benchmarks/bench_curves.py [--samples N] [--repeats R]

Goal: >= 2x scipy for a degree-7 Bezier (vs ``BSpline`` with clamped knots [0]*8 + [1]*8, the same curve), >= 1x for
a 100-key Catmull-Rom (vs ``CubicHermiteSpline`` with the same tangents). No asserts: this reports, tests judge.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.interpolate import BSpline, CubicHermiteSpline

from canned_animations.core.bezier import bezier
from canned_animations.core.splines import catmull_rom
from canned_animations.core.timing import constant_speed_times


def best_of_pair(ours, theirs, repeats: int) -> tuple[float, float]:
    """Best time of each, the two runs interleaved so that load from other processes hits both alike."""
    ours(), theirs()  # warm up (allocations, caches)
    best = [float("inf"), float("inf")]
    for _ in range(repeats):
        for slot, fn in enumerate((ours, theirs)):
            start = time.perf_counter()
            fn()
            best[slot] = min(best[slot], time.perf_counter() - start)
    return best[0], best[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    m, r = args.samples, args.repeats
    rows = []

    # degree-7 Bezier == clamped degree-7 B-spline without interior knots
    cp = rng.normal(size=(8, 3))
    u = np.linspace(0.0, 1.0, m)
    spl = BSpline(np.r_[[0.0] * 8, [1.0] * 8], cp, 7)
    err = float(np.abs(bezier(cp, u) - spl(u)).max())
    rows.append(("bezier deg 7", m, *best_of_pair(lambda: bezier(cp, u), lambda: spl(u), r), err))

    # 100-key Catmull-Rom in time (non-uniform spacing) vs the Hermite spline with the same tangents
    times = np.cumsum(rng.uniform(0.1, 1.0, 100))
    points = rng.normal(size=(100, 3))
    curve = catmull_rom(times, points)
    tangents = curve.velocity(times)
    herm = CubicHermiteSpline(times, points, tangents)
    t = np.linspace(times[0], times[-1], m)
    err = float(np.abs(curve.position(t) - herm(t)).max())
    rows.append(("catmull_rom 100 keys", m, *best_of_pair(lambda: curve.position(t), lambda: herm(t), r), err))
    t_shuffled = rng.permutation(t)
    rows.append(
        (
            "  same, unsorted t",
            m,
            *best_of_pair(lambda: curve.position(t_shuffled), lambda: herm(t_shuffled), r),
            float(np.abs(curve.position(t_shuffled) - herm(t_shuffled)).max()),
        )
    )
    rows.append(
        (
            "  velocity",
            m,
            *best_of_pair(lambda: curve.velocity(t), lambda: herm(t, 1), r),
            float(np.abs(curve.velocity(t) - herm(t, 1)).max()),
        )
    )

    print(f"{'case':<22} {'samples':>9} {'ours ms':>9} {'scipy ms':>9} {'speed-up':>9} {'max |diff|':>11}")
    for name, n, ours, theirs, diff in rows:
        print(f"{name:<22} {n:>9} {ours * 1e3:>9.2f} {theirs * 1e3:>9.2f} {theirs / ours:>8.2f}x {diff:>11.1e}")

    # no scipy peer: constant-speed re-timing cost relative to plain evaluation of the same samples
    retime, plain = best_of_pair(lambda: constant_speed_times(curve, t), lambda: curve.position(t), max(1, r // 2))
    print(f"constant_speed_times 100 keys, {m} samples: {retime * 1e3:.1f} ms = {retime / plain:.1f}x one evaluation")


if __name__ == "__main__":
    main()
