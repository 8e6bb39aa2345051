"""Library Live benchmark (issue 13 item 4): what one change of a generator's parameter costs with Live on.

For every generator of ``core.library``: the add-on registered, an avatar baked, the guides shown; then a drag of
one parameter (its first number, nudged ``--steps`` times within its range), each step what the Library's Live does
in the parameter's update callback: generate (validate, build the preset, fill the key list: ``ui.library.generate``)
then ``ui.live.refresh`` (compile and sample, re-bake onto the avatar in place, redraw the guides). The median step
of each stage is printed per generator in milliseconds; a step under ``GOAL_MS`` keeps a slider drag smooth.

Run: ``.venv/bin/python benchmarks/bench_library_live.py [--steps 10]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import bpy
import numpy as np

import canned_animations
from canned_animations.core import library as core_library
from canned_animations.ui import library, live

#: A drag step under this many milliseconds (30 a second) keeps up with the slider.
GOAL_MS = 33.0
STAGES = ("generate", "compile", "bake", "guides")


def nudged(param: core_library.Param, steps: int) -> list:
    """``steps`` values of ``param`` round its default, inside its range (a drag)."""
    span = param.maximum - param.minimum
    values = param.default + np.linspace(-0.05, 0.05, steps) * span
    low = param.minimum + (library.OPEN_END * span if param.open_min else 0)
    high = param.maximum - (library.OPEN_END * span if param.open_max else 0)
    values = np.clip(values, low, high)
    return [int(round(v)) for v in values] if param.kind is int else [float(v) for v in values]


def drag(scene, generator: core_library.Generator, steps: int) -> dict[str, float]:
    """Median milliseconds per stage over a drag of the generator's first numeric parameter."""
    holder = scene.canim_library
    holder.generator = generator.name
    param = next(p for p in generator.params if p.kind is not bool)
    name = library.prop_name(generator.name, param.name)
    library.generate(scene)
    live.refresh(scene)  # the first bake of this generator's frames (not a drag step)
    times: dict[str, list[float]] = {stage: [] for stage in STAGES}
    for value in nudged(param, steps):
        setattr(holder, name, value)  # Live off here: the stages are timed one by one below
        start = time.perf_counter()
        library.generate(scene)
        times["generate"].append(time.perf_counter() - start)
        refreshed = live.refresh(scene)
        if refreshed.error:
            raise RuntimeError(f"{generator.name}: {refreshed.error}")
        for stage, seconds in refreshed.seconds.items():
            times[stage].append(seconds)
    return {stage: 1000 * statistics.median(values) for stage, values in times.items() if values}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args(argv)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    canned_animations.register()
    scene = bpy.context.scene
    bpy.ops.canim.library_generate()
    bpy.ops.canim.avatar_create()
    bpy.ops.canim.bake()
    scene.canim.show_guides = True
    print(f"bench_library_live: one Live step per parameter change, median of {args.steps} (ms)")
    print(f"  {'generator':16}" + "".join(f"{s:>10}" for s in STAGES) + f"{'total':>10}{'keys':>7}{'frames':>8}")
    worst, slow = 0.0, []
    for generator in core_library.GENERATORS.values():
        ms = drag(scene, generator, args.steps)
        total = sum(ms.values())
        worst = max(worst, total)
        slow += [generator.name] if total >= GOAL_MS else []
        frames = scene.frame_end - scene.frame_start + 1
        row = "".join(f"{ms.get(s, float('nan')):10.1f}" for s in STAGES)
        print(f"  {generator.name:16}{row}{total:10.1f}{len(scene.canim.keys):7d}{frames:8d}")
    verdict = "every generator keeps up with a drag" if not slow else f"over it: {', '.join(slow)}"
    print(f"  slowest step {worst:.1f} ms; goal {GOAL_MS:g} ms a step (30 a second): {verdict}")
    canned_animations.unregister()
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)  # the pip bpy module's shutdown can hang at interpreter exit (see tests/conftest.py)
