"""Curve evaluation speed against scipy, measured in the same run (best of a few repeats); prints ratios.

    .venv/bin/python benchmarks/bench_curves.py [--samples N] [--repeats R]

Goal: >= 2x scipy for a degree-7 Bezier (vs ``BSpline`` with clamped knots [0]*8 + [1]*8, the same curve), >= 1x for
a 100-key Catmull-Rom (vs ``CubicHermiteSpline`` with the same tangents). B-spline construction must be linear in the
number of keys: its time at 10^4 and 10^5 keys and their ratio (~10), next to scipy's ``make_interp_spline`` (a
banded O(n) solve for a cubic spline of the same size) as the peer. No asserts: this reports, tests judge.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.interpolate import BSpline, CubicHermiteSpline, make_interp_spline

from canned_animations.core.bezier import bezier
from canned_animations.core.splines import bspline, catmull_rom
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


def bspline_construction(rng, repeats: int) -> None:
    """One line: ``bspline`` construction at 10^4 and 10^5 keys and the ratio (~10 when linear), scipy alongside."""
    cost = {}
    for n in (10_000, 100_000):
        times = np.cumsum(rng.uniform(0.01, 0.1, n))
        points = rng.normal(size=(n, 3))
        cost[n] = best_of_pair(
            lambda t=times, p=points: bspline(t, p), lambda t=times, p=points: make_interp_spline(t, p, k=3), repeats
        )
    (ours4, theirs4), (ours5, theirs5) = cost[10_000], cost[100_000]
    print(
        f"bspline construction: 1e4 keys {ours4 * 1e3:.1f} ms, 1e5 keys {ours5 * 1e3:.1f} ms, ratio {ours5 / ours4:.1f}"
        f" (scipy make_interp_spline: {theirs4 * 1e3:.1f} ms, {theirs5 * 1e3:.1f} ms, ratio {theirs5 / theirs4:.1f})"
    )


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

    bspline_construction(rng, r)

    # no scipy peer: constant-speed re-timing cost relative to plain evaluation of the same samples
    retime, plain = best_of_pair(lambda: constant_speed_times(curve, t), lambda: curve.position(t), max(1, r // 2))
    print(f"constant_speed_times 100 keys, {m} samples: {retime * 1e3:.1f} ms = {retime / plain:.1f}x one evaluation")


if __name__ == "__main__":
    main()
