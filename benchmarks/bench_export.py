"""Where the time of a headless bake goes: whole-process wall time of baking the shipped presets to every format.

Runs ``blender_scripts/bake_all.py`` (all presets, all formats, plus the --library file) as a fresh process REPEAT
times, after one untimed run that writes Python's bytecode cache (see CHILD_ENV), and splits each run by its progress
lines: start (the interpreter, preset loading and checks, the bpy import), reset (empty file per preset), bake,
blend, fbx, glb, csv, usd, library, and "other" (what no line accounts for: the imports before the script's clock
starts, numpy and the core, about 0.1-0.25 s; the summary; the exit). The bare interpreter's start-up, timed
separately, is counted in start. The usd stage includes the one import of USD's Python bindings (pxr), in its first
preset. Prints the median of each over the runs. Issue 14's budget: the whole process under 2 s.

    .venv/bin/python benchmarks/bench_export.py [--repeat 3] [--python CMD] [--key-mode sampled|exact]
        [--formats blend,fbx,glb,csv,usd]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "blender_scripts" / "bake_all.py"
STAGE = re.compile(r"^\[(?:\d+/\d+|library)\] (\S+) (\S+) ([0-9.]+) s")
READY = re.compile(r"ready after ([0-9.]+) s")
ORDER = ("start", "reset", "bake", "blend", "fbx", "glb", "csv", "usd", "library", "other")
#: The runs' environment: Python's bytecode cache allowed (some machines, this one among them, set
#: PYTHONDONTWRITEBYTECODE, and then every run compiles bpy's scripts and ours afresh, 0.2-0.4 s a run: not what a
#: user's second run pays). One untimed run first writes the cache.
CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
#: Every format bake_preset.py writes per preset (the default formats and usd).
FORMATS = "blend,fbx,glb,csv,usd"


def interpreter_start(python: list[str]) -> float:
    """Seconds for the bare interpreter to start and exit: the part of start-up no progress line can see."""
    t = time.perf_counter()
    subprocess.run([*python, "-c", "pass"], check=False, capture_output=True)
    return time.perf_counter() - t


def one_run(python: list[str], key_mode: str, bare: float, formats: str) -> tuple[float, dict[str, float], int, int]:
    with tempfile.TemporaryDirectory(prefix="bench_export.") as out:
        cmd = [*python, str(SCRIPT), "--out-dir", out, "--library", "--key-mode", key_mode, "--formats", formats]
        t = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, env=CHILD_ENV)
        wall = time.perf_counter() - t
        if proc.returncode != 0:
            sys.exit(f"bench_export: {' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
        files = sum(1 for p in Path(out).iterdir())
    stages: dict[str, float] = defaultdict(float)
    presets = set()
    for line in proc.stdout.splitlines():  # the progress lines
        if m := READY.search(line):
            # the script's clock starts at its first line; add the interpreter's own start-up before it
            stages["start"] += float(m[1]) + bare
        elif m := STAGE.match(line):
            stages[m[2]] += float(m[3])
            presets.add(m[1])
    stages["other"] = wall - sum(stages.values())
    return wall, dict(stages), len(presets - {"canned_animations.blend"}), files


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--python", default=sys.executable, help="interpreter to run the script with")
    parser.add_argument("--key-mode", choices=("sampled", "exact"), default="sampled")
    parser.add_argument("--formats", default=FORMATS, help=f"bake_all.py's --formats (default {FORMATS})")
    args = parser.parse_args()
    python = args.python.split()
    bare = statistics.median(interpreter_start(python) for _ in range(3))
    one_run(python, args.key_mode, bare, args.formats)  # warm-up: the bytecode cache
    runs = [one_run(python, args.key_mode, bare, args.formats) for _ in range(args.repeat)]
    walls = [r[0] for r in runs]
    n_presets, n_files = runs[0][2], runs[0][3]
    print(
        f"bake_all.py --library --formats {args.formats}, {n_presets} shipped presets, {n_files} files, "
        f"key mode {args.key_mode}, "
        f"median of {args.repeat} runs; whole process {statistics.median(walls):.3f} s "
        f"(min {min(walls):.3f}, max {max(walls):.3f})"
    )
    print(f"{'stage':<8} {'seconds':>8} {'per preset ms':>14} {'share':>6}")
    median_wall = statistics.median(walls)
    for stage in ORDER:
        values = [r[1].get(stage, 0.0) for r in runs]
        sec = statistics.median(values)
        per = f"{1000 * sec / n_presets:14.1f}" if stage not in ("start", "other", "library") else f"{'':>14}"
        print(f"{stage:<8} {sec:8.3f} {per} {100 * sec / median_wall:5.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
