"""A fuzz test of bake_preset.py's command line (hypothesis): argument vectors drawn from the real options — sources
(shipped presets, ``--generate`` with ``--param`` values at and past their ranges, v2 presets with every field and
hostile numbers, ``--apply-to`` / ``--from-blend`` files with odd scenes), output clashes and ``--write-preset``
targets, apply options — run through ``bake_preset.main`` in this process (the bpy module loaded once; a separate
process per example would cost a second each).

The contract, for every example: exit 0 or 2; on 2 exactly one stderr line, ``bake_preset.py: error: ...``, and the
out dir and the --write-preset target as they were; no traceback anywhere; on 0 every CSV written finite and inside
the documented limits.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

import bake_preset  # noqa: E402
from fixtures import readers  # noqa: E402
from fixtures.scene_files import save_scene_file  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from canned_animations.core import library, limits  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
#: Examples per run: a few hundred within CI's time (most refusals take milliseconds, a bake a tenth of a second).
EXAMPLES = 400
SHIPPED = [REPO / "presets" / f"{n}.json" for n in ("pendulum", "bouncing_ball", "ping_pong_platform", "key_tour")]
HOSTILE_NUMBERS = [0, -1, 0.5, 1e300, -1e300, 1e7, "nan", "inf", "1e999", "x", True, None, [1]]
_counter = itertools.count()


# --------------------------------------------------------------------------------------------------------------------
# Files the examples read: made once


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("fuzz_inputs")
    odd = {
        "good": {},
        "fast_fps": {"fps": 32767, "fps_base": 1e-4},
        "slow_fps": {"fps": 1, "fps_base": 1000.0},
        "nan_object": {"cube": {"location": (math.nan, 0.0, 0.0)}},
        "far_object": {"cube": {"location": (0.0, 9e5, 0.0)}},
        "nan_other": {"nan_other": True},
    }
    made = {name: save_scene_file(folder / f"{name}.blend", keyed=True, **scene) for name, scene in odd.items()}
    (folder / "not_a_blend.blend").write_bytes(b"BLENDER but not really")
    made["broken"] = folder / "not_a_blend.blend"
    return made


# --------------------------------------------------------------------------------------------------------------------
# Strategies


def number_or_hostile(low: float, high: float):
    return st.one_of(
        st.floats(low, high, allow_nan=False),
        st.sampled_from([low, high]),
        st.sampled_from(HOSTILE_NUMBERS),
    )


@st.composite
def v2_preset(draw) -> dict:
    """A version-2 preset with every field, its numbers now and then hostile."""
    count = draw(st.integers(2, 6))
    keys, time = [], 0.0
    for _ in range(count):
        key: dict = {"time": time, "location": [draw(number_or_hostile(-2e6, 2e6)) for _ in range(3)]}
        if draw(st.booleans()):
            key["rotation"] = {"euler": [draw(number_or_hostile(-720, 720)) for _ in range(3)]}
        if draw(st.booleans()):
            key["scale"] = [draw(number_or_hostile(-3, 3)) for _ in range(3)]
        field = draw(st.sampled_from([None, "velocity", "in_velocity", "out_velocity", "tangent", "interpolation"]))
        if field in ("velocity", "in_velocity", "out_velocity"):
            key[field] = [draw(number_or_hostile(-2e7, 2e7)) for _ in range(3)]
        elif field == "tangent":
            key["tangent"] = draw(st.sampled_from(["auto", "flat", "linear", "bogus"]))
        elif field == "interpolation":
            key["interpolation"] = draw(st.sampled_from(["curve", "linear", "step", "bogus"]))
        keys.append(key)
        time += draw(st.sampled_from([0.5, 1.0, 1e-4, 3.0]))
    data = {
        "format": "canned-animation",
        "version": 2,
        "name": f"fuzz_{next(_counter)}",
        "fps": draw(st.sampled_from([24, 30, 0, 1e9, "24"])),
        "keys": keys,
    }
    loop = draw(st.sampled_from([None, False, True, "cycle", "ping_pong", "offset", "spiral"]))
    if loop is not None:
        data["loop"] = loop
    if draw(st.booleans()):
        data["repeat"] = draw(st.sampled_from([1, 2, 50, 10**6, 0, -3, 2.5]))
    if draw(st.booleans()):
        data["position"] = {"interpolating": draw(st.sampled_from(["catmull_rom", "natural", "monotone", "x"]))}
    if draw(st.booleans()):
        data["timing"] = {"easing": draw(st.sampled_from(["linear", "ease_in_out", "cubic", "nope"]))}
    return data


@st.composite
def generate_args(draw) -> list[str]:
    generator = draw(st.sampled_from(sorted(library.GENERATORS)))
    args = ["--generate", generator]
    for param in draw(st.lists(st.sampled_from(library.GENERATORS[generator].params), max_size=3, unique=True)):
        low = param.minimum if param.minimum is not None else -1e6
        high = param.maximum if param.maximum is not None else 1e6
        value = draw(
            st.one_of(st.sampled_from([low, high, low - 1, high * 10 + 1, "nan", "true"]), st.just(param.default))
        )
        args += ["--param", f"{param.name}={json.dumps(value) if not isinstance(value, str) else value}"]
    return args


@st.composite
def argv(draw, tmp: Path, files: dict[str, Path]) -> tuple[list[str], Path, Path | None]:
    """(argument vector, its out dir, its --write-preset target or None)."""
    case = tmp / f"case_{next(_counter)}"
    case.mkdir()
    out = case / "out"
    kind = draw(st.sampled_from(["shipped", "generate", "v2", "apply", "from_blend"]))
    if kind == "shipped":
        args = [str(draw(st.sampled_from(SHIPPED)))]
    elif kind == "generate":
        args = draw(generate_args())
    elif kind == "v2":
        path = case / "preset.json"
        path.write_text(json.dumps(draw(v2_preset())), encoding="utf-8")
        args = [str(path)]
    elif kind == "apply":
        args = [str(draw(st.sampled_from(SHIPPED[:2])))] if draw(st.booleans()) else draw(generate_args())
        args += ["--apply-to", str(files[draw(st.sampled_from(sorted(files)))])]
        args += ["--objects", *draw(st.lists(st.sampled_from(["Cube", "Nope", "Cube"]), min_size=1, max_size=3))]
        if draw(st.booleans()):
            args.append("--relative")
        for option in ("--stagger", "--random-offset"):
            if draw(st.booleans()):
                args += [option, draw(st.sampled_from(["0", "0.25", "1e300", "-1", "nan", "inf", "2e5"]))]
    else:
        args = ["--from-blend", str(files[draw(st.sampled_from(sorted(files)))]), "--objects", "Cube"]
    args += ["--out-dir", str(out)]
    if kind != "apply":
        args += ["--formats", draw(st.sampled_from(["csv", "csv,glb", "csv,bogus", ""]))]
    clash = draw(st.sampled_from([None, "output", "folder", "fifo"]))
    if clash is not None:
        out.mkdir()
        name = f"{_name_of(args)}.interpolating.csv" if kind != "apply" else f"{_name_of(args)}.glb"
        target = out / name
        if clash == "output":
            target.write_text("keep me")
        elif clash == "folder":
            target.mkdir()
        else:
            import os

            os.mkfifo(target)
    if draw(st.booleans()):
        args.append("--force")
    preset_target = None
    if kind in ("generate", "from_blend") or (kind == "apply" and "--generate" in args):
        where = draw(st.sampled_from([None, "new", "in_out", "input"]))
        if where == "new":
            preset_target = case / "written.json"
        elif where == "in_out":
            preset_target = out / f"{_name_of(args)}.glb"
        elif where == "input":
            preset_target = files["good"]
        if preset_target is not None:
            args += ["--write-preset", str(preset_target)]
    return args, out, preset_target


def _name_of(args: list[str]) -> str:
    """The preset name a run's outputs carry (a guess is enough: a wrong one only makes no clash)."""
    if "--generate" in args:
        return args[args.index("--generate") + 1]
    first = Path(args[0])
    if first.suffix == ".json" and first.exists():
        try:
            return json.loads(first.read_text())["name"]
        except (ValueError, KeyError, TypeError):
            return "preset"
    return "cube"


def snapshot(*paths: Path | None) -> dict:
    seen = {}
    for root in (p for p in paths if p is not None):
        for path in [root, *(root.rglob("*") if root.is_dir() else [])]:
            if path.is_file():
                seen[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
            elif path.exists():
                seen[str(path)] = "special"
    return seen


# --------------------------------------------------------------------------------------------------------------------
# The property


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def test_the_command_line_keeps_its_contract(files, workspace, capfd):
    bake_preset.PROG = "bake_preset.py"  # bake_all's tests in this process rename it
    codes: list[int] = []

    @settings(
        max_examples=EXAMPLES,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
    )
    @given(st.data())
    def check(data):
        args, out, preset_target = data.draw(argv(workspace, files))
        before = snapshot(out, preset_target)
        capfd.readouterr()
        code = bake_preset.main(args)
        captured = capfd.readouterr()
        codes.append(code)
        where = f"argv: {args}\nstdout: {captured.out[-1500:]}\nstderr: {captured.err[-1500:]}"
        assert code in (0, 2), where
        assert "Traceback" not in captured.out + captured.err, where
        if code == 2:
            lines = [line for line in captured.err.splitlines() if line.strip()]
            assert len(lines) == 1 and lines[0].startswith("bake_preset.py: error: "), where
            assert snapshot(out, preset_target) == before, f"a refused run changed files\n{where}"
            return
        assert captured.err.strip() == "", where
        for csv in out.glob("*.csv"):
            samples = readers.read_samples_csv(csv)
            for column, limit in (("location", limits.MAX_COORDINATE), ("scale", limits.MAX_SCALE)):
                values = samples[column]
                assert np.isfinite(values).all() and (np.abs(values) <= limit).all(), f"{csv.name} {column}\n{where}"

    check()
    baked, refused = codes.count(0), codes.count(2)
    print(f"cli fuzz: {len(codes)} runs, {baked} baked (exit 0), {refused} refused (exit 2)")
    # both sides of the contract were exercised (a generator that only made refusals would prove little)
    assert baked >= len(codes) // 10 and refused >= len(codes) // 10, (baked, refused)
