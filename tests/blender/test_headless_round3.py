"""Reliability, round three (issue 20), each class of the hostile inputs that got through, end to end through
``bake_preset.py`` as a separate process: every path the run writes is planned (``--write-preset`` included), a
scene read from a file is input, the limits hold over the whole motion, and every refusal is one stderr line with
the user's own numbers, nothing written."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from pathlib import Path

import pytest

bpy = pytest.importorskip("bpy", reason="needs the bpy module (real Blender)")

from fixtures import script_output  # noqa: E402
from fixtures.scene_files import save_scene_file  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
PRESET = REPO / "presets" / "pendulum.json"
run = script_output.run_bake_preset
EXIT_BAD_INPUT = 2


def refusal(proc: subprocess.CompletedProcess) -> str:
    assert proc.returncode == EXIT_BAD_INPUT, proc.stdout[-2000:] + proc.stderr[-2000:]
    line = script_output.message(proc)  # asserts it is the only stderr line
    assert "Traceback" not in proc.stdout + proc.stderr
    return line


def listing(folder: Path) -> dict[str, str]:
    if not folder.exists():
        return {}
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else p.stat().st_mode
        for p in folder.iterdir()
    }


# --------------------------------------------------------------------------------------------------------------------
# Every path the run writes is planned


@pytest.mark.parametrize("force", [False, True])
def test_write_preset_on_an_output_is_refused_before_anything_is_written(tmp_path, force):
    out = tmp_path / "out"
    target = out / "bounce.glb"
    extra = ["--force"] if force else []
    proc = run("--generate", "bounce", "--out-dir", out, "--write-preset", target, *extra)
    line = refusal(proc)
    assert line == f"bake_preset.py: error: {target}: --write-preset: is also an output of the bake; give another path"
    assert listing(out) == {}


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_special_file_is_never_replaced_even_with_force(tmp_path, kind):
    out = tmp_path / "out"
    out.mkdir()
    special = out / "pendulum.glb"
    if kind == "fifo":
        os.mkfifo(special)
    else:
        try:
            os.mknod(special, 0o600 | 0o020000, os.makedev(1, 3))  # a character device like /dev/null
        except PermissionError:
            pytest.skip("mknod needs root")
    proc = run(PRESET, "--out-dir", out, "--force")
    what = "FIFO" if kind == "fifo" else "character device"
    assert f"{special}: output: is a {what}, not a regular file: never replaced, --force or not" in refusal(proc)
    assert sorted(p.name for p in out.iterdir()) == ["pendulum.glb"] and not special.is_file()
    preset_target = tmp_path / "shake.json"
    os.mkfifo(preset_target)
    proc = run("--generate", "shake_position", "--write-preset", preset_target, "--force")
    assert "--write-preset: is a FIFO" in refusal(proc)


def test_write_preset_on_an_input_is_refused(tmp_path):
    scene = save_scene_file(tmp_path / "scene.blend")
    before = listing(tmp_path)
    proc = run("--generate", "hover", "--apply-to", scene, "--objects", "Cube", "--out-dir", tmp_path / "out",
               "--write-preset", scene, "--force")  # fmt: skip
    assert f"{scene}: --write-preset: is the input file of --apply-to, only ever read" in refusal(proc)
    assert listing(tmp_path) == before


# --------------------------------------------------------------------------------------------------------------------
# A scene read from a file is input


@pytest.mark.parametrize(
    ("settings", "field"),
    [
        ({"fps": 32767, "fps_base": 1e-4}, "render.fps / render.fps_base: 32767 / 0.0001"),
        ({"fps": 1, "fps_base": 1000.0}, "render.fps / render.fps_base: 1 / 1000"),
    ],
)
def test_an_absurd_frame_rate_is_refused_naming_file_scene_and_field(tmp_path, settings, field):
    scene = save_scene_file(tmp_path / "scene.blend", **settings)
    out = tmp_path / "out"
    proc = run(PRESET, "--apply-to", scene, "--objects", "Cube", "--out-dir", out)
    line = refusal(proc)
    assert line.startswith(f"bake_preset.py: error: {scene}: scene Scene: {field}"), line
    assert listing(out) == {}


@pytest.mark.parametrize(
    ("cube", "field"),
    [
        ({"location": (float("nan"), 0, 0)}, "Cube: location[0]: nan is not finite"),
        ({"location": (0, 3e6, 0)}, "Cube: location[1]: 3e+06 is past ±1e+06"),
        ({"scale": (1, float("inf"), 1)}, "Cube: scale[1]: 3.40282e+38 is past ±1e+06"),  # Blender stores FLT_MAX
        ({"scale": (1, 0, 1)}, "Cube: scale[1]: 0; a relative apply scales by it: at least 1e-06"),
    ],
)
def test_a_bad_object_transform_is_refused_naming_file_object_and_field(tmp_path, cube, field):
    scene = save_scene_file(tmp_path / "scene.blend", cube=cube)
    out = tmp_path / "out"
    proc = run(PRESET, "--apply-to", scene, "--objects", "Cube", "--out-dir", out, "--relative")
    assert f"{scene}: {field}" in refusal(proc)
    assert listing(out) == {}


def test_only_the_named_objects_are_touched(tmp_path):
    """Another animated object of the file with a NaN key neither fails the run nor becomes an asset."""
    scene = save_scene_file(tmp_path / "scene.blend", nan_other=True)
    out = tmp_path / "out"
    proc = run(PRESET, "--apply-to", scene, "--objects", "Cube", "--out-dir", out, "--formats", "blend")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stderr.strip() == ""
    bpy.ops.wm.open_mainfile(filepath=str(out / "pendulum.blend"))
    assert bpy.data.objects["Cube"].asset_data is not None
    assert bpy.data.objects["Broken"].asset_data is None
    assert bpy.data.actions["broken_own"].asset_data is None


def test_a_stagger_past_the_last_frame_names_the_option_in_the_users_number(tmp_path):
    scene = save_scene_file(tmp_path / "scene.blend")
    bpy.context.scene.collection.objects.link(bpy.data.objects["Cube"].copy())  # "Cube.001"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene))
    proc = run(PRESET, "--apply-to", scene, "--objects", "Cube", "Cube.001", "--out-dir", tmp_path / "out",
               "--stagger", "1e300")  # fmt: skip
    line = refusal(proc)
    assert "--stagger 1e300: 2 objects would start up to 1e+300 s late" in line, line
    assert "-9223372036854775808" not in line and "--apply-to" not in line
    assert listing(tmp_path / "out") == {}


def test_a_long_list_of_unknown_objects_is_capped(tmp_path):
    scene = save_scene_file(tmp_path / "scene.blend")
    names = [f"Missing.{i:05d}" for i in range(10_000)]
    proc = run(PRESET, "--apply-to", scene, "--objects", *names, "--out-dir", tmp_path / "out")
    line = refusal(proc)
    assert "and 9980 more" in line and len(line) < 2000, len(line)


# --------------------------------------------------------------------------------------------------------------------
# Limits over the whole motion


def _preset(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / f"{data['name']}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_an_offset_loop_past_the_coordinate_limit_is_refused_at_repeat(tmp_path):
    walk = {
        "format": "canned-animation",
        "version": 2,
        "name": "walk",
        "fps": 24,
        "loop": "offset",
        "repeat": 100,
        "keys": [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [0, 5e5, 0]}],
    }
    out = tmp_path / "out"
    line = refusal(run(_preset(tmp_path, walk), "--out-dir", out))
    assert f"{tmp_path / 'walk.json'}: repeat: the interpolating motion's location[1] reaches" in line, line
    assert "the limit is ±1e+06 m" in line
    assert listing(out) == {}


def test_a_huge_velocity_is_refused_at_its_field(tmp_path):
    fast = {
        "format": "canned-animation",
        "version": 2,
        "name": "fast",
        "fps": 24,
        "keys": [
            {"time": 0, "location": [0, 0, 0]},
            {"time": 5, "location": [1, 0, 0], "in_velocity": [0, 0, 9e6]},
            {"time": 6, "location": [2, 0, 0]},
        ],
    }
    line = refusal(run(_preset(tmp_path, fast), "--out-dir", tmp_path / "out"))
    assert f"{tmp_path / 'fast.json'}: keys[1].in_velocity: the interpolating motion's location[2] reaches" in line


@pytest.mark.parametrize(
    ("index", "field", "reason"),
    [(0, "in_velocity", "nothing arrives at the first key"), (1, "out_velocity", "nothing leaves the last key")],
)
def test_a_velocity_with_no_effect_is_refused_at_its_field(tmp_path, index, field, reason):
    keys = [{"time": 0, "location": [0, 0, 0]}, {"time": 1, "location": [1, 0, 0]}]
    keys[index][field] = [1, 0, 0]
    data = {"format": "canned-animation", "version": 2, "name": "ends", "fps": 24, "keys": keys}
    line = refusal(run(_preset(tmp_path, data), "--out-dir", tmp_path / "out"))
    assert f"keys[{index}].{field}: {reason}" in line
