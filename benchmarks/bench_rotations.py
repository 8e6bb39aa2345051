"""Benchmark: core.rotations.slerp at 10^6 samples against scipy's Slerp and a mathutils.Quaternion.slerp loop; a
RotationCurve through 100 keys (built once, then evaluated) against scipy's Slerp / RotationSpline through the same.

Plain script, one run each (best of a few repeats), ratios against the peers measured in the same run:

    .venv/bin/python benchmarks/bench_rotations.py [--samples 1000000] [--loop-samples 100000]

The mathutils loop is timed on ``--loop-samples`` values and scaled linearly to ``--samples`` (a Python loop is
linear in its length); the table says so. scipy's Slerp works on its own xyzw layout; conversion is not timed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

from canned_animations.core import rotations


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
    parser.add_argument("--loop-samples", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    gen = np.random.default_rng(7)
    q0, q1 = gen.normal(size=(2, 4))
    q0, q1 = q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1)
    t = np.linspace(0.0, 1.0, args.samples)

    ours = best_of(lambda: rotations.slerp(q0, q1, t), args.repeats)
    rows = [("core.rotations.slerp", args.samples, ours, "measured")]

    scipy_slerp = Slerp([0.0, 1.0], Rotation.from_quat(np.roll(np.stack((q0, q1)), -1, axis=1)))
    peer = best_of(lambda: scipy_slerp(t), max(1, args.repeats // 2))
    rows.append(("scipy Slerp", args.samples, peer, "measured"))
    check = np.roll(scipy_slerp(t[:: max(1, args.samples // 1000)]).as_quat(), 1, axis=1)
    ours_sub = rotations.slerp(q0, q1, t[:: max(1, args.samples // 1000)])
    agree = np.max(np.minimum(np.abs(check - ours_sub).max(1), np.abs(check + ours_sub).max(1)))

    try:
        import bpy  # noqa: F401  (provides mathutils)
        import mathutils
    except ImportError:
        mathutils = None
    if mathutils is not None:
        m0, m1 = mathutils.Quaternion(q0.tolist()), mathutils.Quaternion(q1.tolist())
        n_loop = min(args.loop_samples, args.samples)
        tl = t[:: max(1, args.samples // n_loop)][:n_loop].tolist()
        loop = best_of(lambda: [m0.slerp(m1, x) for x in tl], max(1, args.repeats // 2))
        scaled = loop * args.samples / len(tl)
        rows.append(
            ("mathutils slerp loop", args.samples, scaled, f"timed on {len(tl)}, scaled x{args.samples / len(tl):g}")
        )

    print(f"{'method':<24} {'samples':>9} {'seconds':>10} {'ratio to ours':>14}  note")
    for name, n, sec, note in rows:
        print(f"{name:<24} {n:>9} {sec:>10.4f} {sec / ours:>13.1f}x  {note}")
    print(f"max |ours - scipy| (up to sign) on 1000 samples: {agree:.2e}")
    if mathutils is None:
        print("mathutils unavailable (no bpy): loop peer skipped")
    key_series(gen, t, args.repeats)


def key_series(gen, t: np.ndarray, repeats: int) -> None:
    """100 keys at uneven times, ``len(t)`` samples over their span: evaluation of a curve built once, each mode
    against its scipy peer (piecewise slerp: ``Slerp``; the C1 squad: the C2 ``RotationSpline``)."""
    times = np.cumsum(gen.uniform(0.1, 1.0, 100))
    keys = rotations.normalize(gen.normal(size=(100, 4)))
    t = times[0] + t * (times[-1] - times[0])
    scipy_keys = Rotation.from_quat(np.roll(keys, -1, axis=1))
    peers = {"slerp": Slerp(times, scipy_keys), "squad": RotationSpline(times, scipy_keys)}
    print(f"{'100 keys, evaluate':<24} {'samples':>9} {'seconds':>10} {'scipy s':>10} {'speed-up':>9}")
    for mode, peer in peers.items():
        curve = rotations.RotationCurve(times, keys, mode=mode)
        ours = best_of(lambda c=curve: c.evaluate(t), repeats)
        theirs = best_of(lambda p=peer: p(t), max(1, repeats // 2))
        print(f"{'RotationCurve ' + mode:<24} {len(t):>9} {ours:>10.4f} {theirs:>10.4f} {theirs / ours:>8.2f}x")


if __name__ == "__main__":
    main()
