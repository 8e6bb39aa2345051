"""bake_preset.py --generate / --list-generators / --write-preset run as a separate process: a generated preset bakes
exactly as its preset file does (the same CSV bytes, the same samples as the core's motion), the listing names every
generator and parameter, --write-preset writes the expanded preset atomically, and bad input exits 2 naming the
parameter and its range with nothing written."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import readers, script_output  # noqa: E402

from canned_animations.core import animation as core_animation  # noqa: E402
from canned_animations.core import library, motion  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
RUN_TIMEOUT = 300
EXIT_BAD_INPUT = 2
CSV_TOL = 1e-6  # the CSV's values vs the core's samples (written with enough digits for float64 round trips)
TALL = {"height": 3, "restitution": 0.6}
VARIANTS = core_animation.VARIANTS


def run(*args) -> subprocess.CompletedProcess:
    cmd = [sys.executable, str(BAKE_PRESET), *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def last_line(proc: subprocess.CompletedProcess) -> str:
    return script_output.message(proc)


def params_args(params: dict) -> list[str]:
    return [a for name, value in params.items() for a in ("--param", f"{name}={json.dumps(value)}")]


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """--generate bounce with two parameters and --name, and the same preset named in a preset file, baked."""
    root = tmp_path_factory.mktemp("library")
    by_flag, by_file = root / "flag", root / "file"
    proc = run("--generate", "bounce", *params_args(TALL), "--name", "tall_bounce", "--out-dir", by_flag)
    assert proc.returncode == 0, proc.stderr[-3000:]
    preset = root / "tall_bounce.json"
    preset.write_text(
        json.dumps(
            {"format": "canned-animation", "version": 2, "name": "tall_bounce", "generator": "bounce", "params": TALL}
        ),
        encoding="utf-8",
    )
    from_file = run(preset, "--out-dir", by_file)
    assert from_file.returncode == 0, from_file.stderr[-3000:]
    return {"flag": by_flag, "file": by_file, "proc": proc}


def test_a_generated_preset_bakes_as_its_preset_file(generated):
    names = sorted(p.name for p in generated["flag"].iterdir())
    assert names == sorted(
        f"tall_bounce{s}" for s in (".blend", ".fbx", ".glb", ".interpolating.csv", ".approximating.csv")
    )
    for variant in VARIANTS:
        name = f"tall_bounce.{variant}.csv"
        assert (generated["flag"] / name).read_bytes() == (generated["file"] / name).read_bytes()
    assert "done: 1 preset(s), 5 file(s)" in last_line(generated["proc"])


def test_the_baked_samples_are_the_generators_motion(generated):
    want = motion.compile(library.get("bounce").animation(TALL, name="tall_bounce")).sample_frames()
    for variant in VARIANTS:
        got = readers.read_samples_csv(generated["flag"] / f"tall_bounce.{variant}.csv")
        assert np.array_equal(got["frame"], want[variant].frame)
        assert np.abs(got["location"] - want[variant].location).max() <= CSV_TOL
        assert np.abs(got["scale"] - want[variant].scale).max() <= CSV_TOL


def test_the_default_name_is_the_generators(tmp_path):
    proc = run("--generate", "spin", "--param", "period=1", "--out-dir", tmp_path, "--formats", "csv")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spin.approximating.csv", "spin.interpolating.csv"]
    samples = readers.read_samples_csv(tmp_path / "spin.interpolating.csv")
    assert samples["time"][-1] == pytest.approx(1.0)  # period 1 s: one turn, 24 frames


def test_list_generators_prints_every_generator_and_parameter_to_stdout(tmp_path):
    proc = run("--list-generators")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and "done:" not in proc.stdout  # stdout is the listing alone, ready to pipe
    blocks = proc.stdout.strip().split("\n\n")
    assert [b.split(":", 1)[0] for b in blocks] == list(library.GENERATORS)
    for block, generator in zip(blocks, library.GENERATORS.values(), strict=True):
        lines = block.splitlines()[1:]
        assert len(lines) == len(generator.params)
        for line, p in zip(lines, generator.params, strict=True):
            words = line.split()
            assert words[0] == p.name and p.range_text() in line and p.description in line
            assert words[2] == (p.unit or "-") and words[3] == json.dumps(p.default)
    assert not list(tmp_path.iterdir())


def test_write_preset_alone_writes_the_expanded_preset_and_bakes_nothing(tmp_path):
    target = tmp_path / "tall.json"
    proc = run("--generate", "bounce", *params_args(TALL), "--write-preset", target)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tall.json"]  # no temporary left, nothing baked
    written = json.loads(target.read_text(encoding="utf-8"))
    assert "keys" in written and "generator" not in written and written["name"] == "bounce"
    assert core_animation.load(target).keys == library.get("bounce").animation(TALL).keys
    before = target.read_bytes()
    again = run("--generate", "bounce", "--write-preset", target)
    assert again.returncode == EXIT_BAD_INPUT and "exists; pass --force" in last_line(again)
    assert target.read_bytes() == before
    forced = run("--generate", "bounce", "--write-preset", target, "--force")
    assert forced.returncode == 0 and target.read_bytes() != before


def test_write_preset_with_out_dir_does_both(tmp_path):
    out, target = tmp_path / "out", tmp_path / "jump.json"
    proc = run("--generate", "jump", "--write-preset", target, "--out-dir", out, "--formats", "csv")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert core_animation.load(target).name == "jump"
    assert sorted(p.name for p in out.iterdir()) == ["jump.approximating.csv", "jump.interpolating.csv"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--generate", "bounce", "--param", "restitution=1.5"],
            "--generate bounce: params.restitution: must be in (0, 1), got 1.5",
        ),
        (
            ["--generate", "bounce", "--param", "height=30"],
            "--generate bounce: params.height: must be in [0.05, 20] m, got 30",
        ),
        (["--generate", "bounce", "--param", "bounces=2.5"], "params.bounces: must be a whole number, got 2.5"),
        (["--generate", "bounce", "--param", "squash=flat"], "params.squash: must be a number, got a string"),
        (["--generate", "bounce", "--param", "hieght=3"], "params.hieght: unknown parameter of bounce (valid: height,"),
        (["--generate", "bounce", "--param", "height"], "--param: 'height' must be NAME=VALUE"),
        (["--generate", "bounce", "--param", "height=1", "--param", "height=2"], "params.height: given twice"),
        (["--generate", "bonce"], "--generate: unknown generator 'bonce' (valid: bounce, jump,"),
        (["--generate", "bounce", "--name", "Tall Bounce"], "--generate bounce: name: 'Tall Bounce' must match"),
        (["--param", "height=3"], "--param: only with --generate GENERATOR"),
        (["--name", "x"], "--name: only with --generate GENERATOR"),
        (["presets/pendulum.json", "--generate", "bounce"], "--generate takes the place of PRESET.json files"),
        ([], "give PRESET.json files, --generate GENERATOR, or --from-blend"),
    ],
)
def test_bad_input_exits_2_naming_the_parameter_with_nothing_written(tmp_path, args, message):
    out = tmp_path / "out"
    proc = run(*args, "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    assert message in last_line(proc), last_line(proc)
    assert not out.exists()
    assert "ready after" not in proc.stdout  # refused before Blender started


def test_a_generated_preset_applies_to_a_files_objects(tmp_path):
    """--generate is one more source of the one preset --apply-to puts onto a file's objects."""
    bpy.ops.wm.read_factory_settings(use_empty=False)  # the default scene: a Cube
    scene = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    out = tmp_path / "out"
    proc = run(
        "--generate",
        "spin",
        "--param",
        "period=1",
        "--apply-to",
        scene,
        "--objects",
        "Cube",
        "--out-dir",
        out,
        "--formats",
        "blend",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    bpy.ops.wm.open_mainfile(filepath=str(out / "spin.blend"))
    cube = bpy.data.objects["Cube"]
    turns = []
    for frame in (0, 6, 12):  # a quarter and a half turn about z in 1 s (24 frames)
        bpy.context.scene.frame_set(frame)
        turns.append(cube.matrix_world.to_euler("XYZ").z)
    assert np.degrees(np.unwrap(turns) - turns[0]) == pytest.approx([0.0, 90.0, 180.0], abs=1e-3)
