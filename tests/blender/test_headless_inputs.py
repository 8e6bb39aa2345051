"""The headless script refuses, before writing anything, what cannot work: a preset given twice, an out-dir that
cannot be written, a preset that loads but cannot be sampled."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("bpy")

from fixtures import script_hooks, script_output  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
BAKE_PRESET = REPO / "blender_scripts" / "bake_preset.py"
RUN_TIMEOUT = 300  # seconds one script run may take
EXIT_BAD_INPUT = 2


def run(*args) -> subprocess.CompletedProcess:
    command = [sys.executable, str(BAKE_PRESET), *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def last_line(proc: subprocess.CompletedProcess) -> str:
    return script_output.message(proc)


def test_a_preset_given_twice(tmp_path):
    preset = REPO / "presets" / "pendulum.json"
    out = tmp_path / "out"
    proc = run(preset, preset, "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT
    assert last_line(proc).endswith(f"{preset}: given twice")
    assert not out.exists() or not list(out.iterdir())


def test_an_out_dir_that_cannot_be_written(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    proc = run(REPO / "presets" / "pendulum.json", "--out-dir", blocker / "sub")
    assert proc.returncode == EXIT_BAD_INPUT
    assert f"{blocker / 'sub'}: --out-dir: cannot write there" in last_line(proc)
    assert "Traceback" not in proc.stderr


def test_every_preset_is_sampled_before_anything_is_written(tmp_path, monkeypatch):
    """A second preset that the sampler refuses stops the run before the first one's files are written."""
    good = REPO / "presets" / "pendulum.json"
    bad = tmp_path / "broken_sampler.json"
    # A valid preset the loader accepts, made unsampleable by a module the script imports first (sitecustomize).
    bad.write_text(good.read_text().replace('"name": "pendulum"', '"name": "broken_sampler"'))
    script_hooks.patch_child_python(
        tmp_path,
        monkeypatch,
        "import canned_animations.core.motion as m\n"
        "_sample_frames = m.Motion.sample_frames\n"
        "def sample_frames(self, fps=None):\n"
        "    if self.animation.name == 'broken_sampler':\n"
        "        raise ValueError('a closed curve needs at least 3 keys')\n"
        "    return _sample_frames(self, fps)\n"
        "m.Motion.sample_frames = sample_frames\n",
    )
    out = tmp_path / "out"
    proc = run(good, bad, "--out-dir", out, "--formats", "csv")
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr[-2000:]
    assert last_line(proc).endswith(f"{bad}: keys: cannot be sampled: a closed curve needs at least 3 keys")
    assert not out.exists() or not list(out.iterdir())


def test_the_longest_name_exports_with_its_takes_named_in_full(tmp_path):
    """49 characters is the longest name (NAME.approximating fills Blender's 63 bytes); the FBX takes keep it."""
    name = "n" * 49
    preset = tmp_path / f"{name}.json"
    preset.write_text(
        (REPO / "presets" / "pendulum.json").read_text().replace('"name": "pendulum"', f'"name": "{name}"')
    )
    out = tmp_path / "out"
    proc = run(preset, "--out-dir", out, "--formats", "fbx,glb")
    assert proc.returncode == 0, proc.stderr[-3000:]
    fbx = (out / f"{name}.fbx").read_bytes()
    assert f"{name}.approximating".encode() in fbx and f"{name}.interpolating".encode() in fbx


PENDULUM = REPO / "presets" / "pendulum.json"


@pytest.mark.parametrize("kind", ["dangling symlink", "symlink", "folder", "file"])
def test_any_existing_path_at_an_output_name_is_refused_before_anything_is_written(tmp_path, kind):
    out = tmp_path / "out"
    out.mkdir()
    existing = out / "pendulum.glb"  # the third output: .blend and .fbx come first and must not be written
    {
        "dangling symlink": lambda: existing.symlink_to(tmp_path / "nowhere"),
        "symlink": lambda: existing.symlink_to(PENDULUM),
        "folder": existing.mkdir,
        "file": lambda: existing.write_text("keep me"),
    }[kind]()
    proc = run(PENDULUM, "--out-dir", out)
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr[-2000:]
    assert last_line(proc).endswith(f"{existing}: output: exists; pass --force to replace it") or kind == "folder"
    assert sorted(p.name for p in out.iterdir()) == ["pendulum.glb"]


def test_a_folder_at_an_output_name_is_refused_even_with_force(tmp_path):
    out = tmp_path / "out"
    (out / "pendulum.fbx").mkdir(parents=True)
    proc = run(PENDULUM, "--out-dir", out, "--force")
    assert proc.returncode == EXIT_BAD_INPUT
    assert last_line(proc).endswith(f"{out / 'pendulum.fbx'}: output: a folder has this name; remove or rename it")
    assert sorted(p.name for p in out.iterdir()) == ["pendulum.fbx"]


@pytest.mark.parametrize(("out_dir", "reason"), [("", "is empty"), (" ", "is empty"), ("d" * 300, "longer than 255")])
def test_an_empty_or_too_long_out_dir_is_refused(tmp_path, out_dir, reason):
    proc = subprocess.run(
        [sys.executable, str(BAKE_PRESET), str(PENDULUM), "--out-dir", out_dir],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT,
        cwd=tmp_path,
    )
    assert proc.returncode == EXIT_BAD_INPUT and reason in last_line(proc), proc.stderr[-2000:]
    assert not list(tmp_path.iterdir())


def test_an_out_dir_whose_files_blender_could_not_name_is_refused(tmp_path):
    deep = tmp_path.joinpath(*["f" * 200] * 5)  # each part fits, the whole path does not (Blender holds 1023 bytes)
    proc = run(PENDULUM, "--out-dir", deep)
    assert proc.returncode == EXIT_BAD_INPUT and "too long" in last_line(proc) and "1023" in last_line(proc)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_preset_that_is_a_fifo_or_a_device_is_refused_without_reading_it(tmp_path, kind):
    path = tmp_path / "pipe.json"
    if kind == "fifo":
        os.mkfifo(path)  # reading would wait forever for a writer
    else:
        path = Path("/dev/zero")  # reading would never end
    proc = run(path, "--out-dir", tmp_path / "out")
    assert proc.returncode == EXIT_BAD_INPUT and "not a regular file" in last_line(proc), proc.stderr[-2000:]
    assert not (tmp_path / "out").exists()
