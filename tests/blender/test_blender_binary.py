"""The scripts the way a pipeline runs them: ``blender --background --python blender_scripts/X.py -- ARGS``, under a
real blender *binary* (not the bpy module), and under a python that has no editable install.

The binary is ``$CANIM_BLENDER``, else ``tools/blender_chroot.sh`` where it is set up (CI sets it up: Debian's
Blender 5.x), else ``blender`` on PATH when it is 4.2 or newer. CI sets ``CANIM_REQUIRE_BLENDER_BINARY=1``, so there
these tests fail rather than skip when no binary can be had.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from canned_animations.core.animation import VARIANTS

pytestmark = [pytest.mark.blender, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SCRIPTS = REPO / "blender_scripts"
CHROOT = REPO / "tools" / "blender_chroot.sh"
#: Every script with a command line (ui_check.py runs in a window and has none).
COMMAND_LINE_SCRIPTS = [
    "bake_preset",
    "bake_all",
    "demo",
    "make_presets",
    "make_library_docs",
    "make_figures",
    "godot_check",
]
#: The binary's CSV against the venv's: another numpy may round a last digit differently.
CSV_TOL = 1e-9
#: Seconds one run of the binary may take (about 1.5 s here; CI machines are slower).
RUN_TIMEOUT = 300
HOP = {
    "format": "canned-animation",
    "version": 1,
    "name": "hop",
    "fps": 24,
    "keys": [
        {"time": 0, "location": [0, 0, 0]},
        {"time": 0.5, "location": [1, 0, 1], "rotation": {"euler": [0, 0, 90]}},
        {"time": 1.0, "location": [2, 1, 0], "scale": [1, 1, 2]},
    ],
}


def _binary() -> str | None:
    if os.environ.get("CANIM_BLENDER"):
        return os.environ["CANIM_BLENDER"]
    if subprocess.run([str(CHROOT), "--available"], capture_output=True).returncode == 0:
        return str(CHROOT)
    found = shutil.which("blender")
    if found is None:
        return None
    version = subprocess.run([found, "--version"], capture_output=True, text=True, timeout=60).stdout
    numbers = re.search(r"Blender (\d+)\.(\d+)", version)
    return found if numbers and (int(numbers[1]), int(numbers[2])) >= (4, 2) else None  # Debian 12's is 3.4


@pytest.fixture(scope="module")
def blender() -> str:
    binary = _binary()
    if binary is None:
        if os.environ.get("CANIM_REQUIRE_BLENDER_BINARY") == "1":
            pytest.fail("no blender binary, and CANIM_REQUIRE_BLENDER_BINARY=1 (tools/blender_chroot.sh setup)")
        pytest.skip("no blender binary (tools/blender_chroot.sh setup, or set CANIM_BLENDER)")
    return binary


def under_blender(blender: str, script: Path, *args) -> subprocess.CompletedProcess:
    """``blender --background --factory-startup --python SCRIPT -- ARGS``: the one form the README gives."""
    cmd = [blender, "--background", "--factory-startup", "--python", str(script), "--", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT, cwd=REPO)


def our_lines(text: str) -> list[str]:
    """The lines our scripts print, without Blender's own (its banner, add-on register errors of Debian's build)."""
    return [line for line in text.splitlines() if line.startswith(("bake_preset.py", "[", "usage:"))]


def write(folder: Path, data: dict) -> Path:
    path = folder / f"{data['name']}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


@pytest.mark.parametrize("name", COMMAND_LINE_SCRIPTS)
def test_every_script_starts_under_the_binary(blender, name):
    proc = under_blender(blender, SCRIPTS / f"{name}.py", "--help")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "usage:" in proc.stdout  # (Debian's own bl_pkg add-on prints a ModuleNotFoundError of its own first)
    assert "No module named 'bootstrap'" not in proc.stderr and "No module named 'canned" not in proc.stderr


def test_a_bake_under_the_binary_equals_the_python_one(blender, tmp_path):
    preset = write(tmp_path, HOP)
    by_binary, by_python = tmp_path / "binary", tmp_path / "python"
    proc = under_blender(blender, SCRIPTS / "bake_preset.py", preset, "--out-dir", by_binary, "--formats", "csv,glb")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert any(line.startswith("[1/1] hop csv") for line in our_lines(proc.stdout)), "progress goes to stdout"
    command = [sys.executable, str(SCRIPTS / "bake_preset.py"), str(preset), "--out-dir", str(by_python)]
    subprocess.run(command + ["--formats", "csv"], check=True, capture_output=True, timeout=RUN_TIMEOUT)
    for variant in VARIANTS:  # the binary's Python and numpy are Debian's, not the venv's
        name = f"hop.{variant}.csv"
        binary_rows, python_rows = (np.loadtxt(d / name, delimiter=",", skiprows=1) for d in (by_binary, by_python))
        np.testing.assert_allclose(binary_rows, python_rows, rtol=0, atol=CSV_TOL)
    assert (by_binary / "hop.glb").read_bytes()[:4] == b"glTF"


def test_bad_input_under_the_binary_exits_2_with_one_line(blender, tmp_path):
    preset = write(tmp_path, HOP)
    out = tmp_path / "out"
    out.mkdir()
    (out / "hop.glb").write_bytes(b"keep me")
    proc = under_blender(blender, SCRIPTS / "bake_preset.py", preset, "--out-dir", out)
    assert proc.returncode == 2
    assert our_lines(proc.stderr) == [
        f"bake_preset.py: error: {out / 'hop.glb'}: output: exists; pass --force to replace it"
    ]
    assert sorted(p.name for p in out.iterdir()) == ["hop.glb"] and (out / "hop.glb").read_bytes() == b"keep me"


def test_an_uncaught_error_under_the_binary_exits_1(blender, tmp_path):
    """Blender alone prints the traceback and exits 0; bootstrap sees to a non-zero status."""
    script = tmp_path / "broken.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(SCRIPTS)!r})\n"
        "import bootstrap\n"
        "import canned_animations.core\n"
        "raise RuntimeError('a fault that is not the user\\'s')\n",
        encoding="utf-8",
    )
    proc = under_blender(blender, script)
    assert proc.returncode == 1, proc.stdout[-2000:]
    assert "RuntimeError: a fault that is not the user's" in proc.stderr


def test_the_checks_of_the_shipped_files_pass_under_the_binary(blender):
    for name in ("make_presets", "make_library_docs"):
        proc = under_blender(blender, SCRIPTS / f"{name}.py", "--check")
        assert proc.returncode == 0, (name, proc.stderr[-2000:])


def test_bake_all_under_the_binary(blender, tmp_path):
    presets = tmp_path / "presets"
    presets.mkdir()
    write(presets, HOP)
    out = tmp_path / "out"
    proc = under_blender(blender, SCRIPTS / "bake_all.py", "--presets-dir", presets, "--out-dir", out, "--library")
    assert proc.returncode == 0, proc.stderr[-3000:]
    expected = {"canned_animations.blend", "hop.blend", "hop.fbx", "hop.glb"}
    expected |= {f"hop.{v}.csv" for v in VARIANTS}
    assert {p.name for p in out.iterdir()} == expected


_WITHOUT_INSTALL = """
import os, runpy, sys
# hide the editable install, as under a blender binary that never saw this venv
sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in getattr(f, "__module__", "")]
sys.path_hooks[:] = [h for h in sys.path_hooks if "__editable__" not in getattr(h, "__module__", "")]
sys.path_importer_cache.clear()
sys.path[:] = [p for p in sys.path if p and os.path.abspath(p) != os.path.abspath(os.path.dirname(sys.argv[1]))]
sys.argv = sys.argv[1:]  # [script, args...]
_exit = os._exit


def report_then_exit(code):  # the script ends with os._exit: say where the package came from first
    print("PACKAGE", sys.modules["canned_animations"].__file__, flush=True)
    _exit(code)


os._exit = report_then_exit
# as `blender --python script.py`: the script's folder is not on sys.path, the file runs as __main__
runpy.run_path(sys.argv[0], run_name="__main__")
"""


def test_the_script_loads_the_repository_package_when_it_is_not_installed(tmp_path):
    preset = write(tmp_path, HOP)
    script = SCRIPTS / "bake_preset.py"
    command = [sys.executable, "-c", _WITHOUT_INSTALL, str(script), str(preset), "--out-dir", str(tmp_path / "out")]
    proc = subprocess.run(command + ["--formats", "csv"], capture_output=True, text=True, timeout=RUN_TIMEOUT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (where,) = re.findall(r"^PACKAGE (.*)$", proc.stdout, re.M)
    assert Path(where).resolve() == (REPO / "addon" / "__init__.py").resolve()
