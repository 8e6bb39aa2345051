"""Generating each library generator's preset at its defaults (``Generator.preset``: parameters checked, keys built),
median of many runs, against ``core.animation.from_dict`` on the result (the loader's validation of the same keys)
and against compiling and sampling it once per frame (``motion.compile(...).sample_frames()``) in the same run.
Goal (issue 13): every generator under 5 ms.

    .venv/bin/python benchmarks/bench_library.py [--runs N]
"""

from __future__ import annotations

import argparse
import statistics
import time

from canned_animations.core import animation, library, motion

GOAL_MS = 5.0


def median_ms(work, runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200, help="runs per measurement (the median is printed)")
    args = parser.parse_args()
    print(f"median of {args.runs} runs; ratio = generate / from_dict of its preset (the loader's validation)")
    print(f"{'generator':<16}{'keys':>6}{'generate':>12}{'from_dict':>12}{'ratio':>8}{'compile+sample':>17}")
    slowest = 0.0
    for name, generator in library.GENERATORS.items():
        preset = generator.preset()
        loaded = animation.from_dict(preset)
        ours = median_ms(generator.preset, args.runs)
        load = median_ms(lambda p=preset: animation.from_dict(p), args.runs)
        sample = median_ms(lambda a=loaded: motion.compile(a).sample_frames(), max(args.runs // 4, 1))
        slowest = max(slowest, ours)
        print(f"{name:<16}{len(preset['keys']):>6}{ours:>9.3f} ms{load:>9.3f} ms{ours / load:>7.2f}x{sample:>14.3f} ms")
    verdict = "under" if slowest < GOAL_MS else "OVER"
    print(f"slowest generator {slowest:.3f} ms: {verdict} the {GOAL_MS:g} ms goal")


if __name__ == "__main__":
    main()
