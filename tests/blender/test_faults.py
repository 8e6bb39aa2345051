"""blender_scripts/bake_preset.py under faults (issue 15, items 1 and 8): a full disk, a run killed with SIGKILL at
many points, two runs writing into one folder at once. After each, every file at an output's name is whole (the
integrity check for its suffix; a CSV byte-identical to a good run's), no temporary is left once a run has ended
normally, and the exit code and the one-line message say what happened.

The full-disk tests mount a small tmpfs and fill it, which needs root (as CI runs); they skip elsewhere.
"""

from __future__ import annotations

import importlib.util
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

if importlib.util.find_spec("bpy") is None:
    pytest.skip("needs the bpy module (real Blender)", allow_module_level=True)

from fixtures import faults  # noqa: E402
from fixtures.faults import KIB  # noqa: E402

pytestmark = pytest.mark.blender

PRESETS_DIR = faults.REPO / "presets"
BALL = PRESETS_DIR / "bouncing_ball.json"
#: Three shipped presets for the multi-preset runs.
THREE = ("bouncing_ball", "pendulum", "figure_eight")
#: Tries of two bakes started at once before the test gives up on their overlapping (timing on a loaded machine).
OVERLAP_ATTEMPTS = 6
#: The tmpfs: room for a whole bouncing_ball bake (about 200 kB) and the filler that takes most of it again.
DISK_SIZE = 1024 * KIB
#: Free space left on the filled disk: below a CSV, between a CSV and a .glb, below the .blend (about 104 KiB).
FREE_LEVELS = (8 * KIB, 40 * KIB, 100 * KIB)
#: The script's own order (the .blend first: the first write fails), and the smallest first (some files are written
#: or rewritten before one no longer fits).
ORDERS = ("blend,fbx,glb,csv", "csv,glb,fbx,blend")
FAILED = re.compile(r"^bake_preset\.py: failed: (?P<path>\S+?): (?P<reason>.+)$")
NO_SPACE = re.compile(r"no space left on device", re.IGNORECASE)


def shipped(*names: str) -> list[Path]:
    return [PRESETS_DIR / f"{name}.json" for name in names]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, bytes]:
    """A good bake of the three presets on a roomy disk: its CSV files' bytes, to compare later CSVs with."""
    out = tmp_path_factory.mktemp("reference") / "out"
    proc = faults.bake(shipped(*THREE), out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert {p.name for p in faults.visible(out)} == faults.output_names(THREE)
    csv = {p.name: p.read_bytes() for p in out.glob("*.csv")}
    assert faults.broken_files(out, csv) == {}, "a good bake is not whole"
    return csv


@pytest.fixture
def disk(tmp_path):
    """A 1 MiB tmpfs, unmounted (lazily) after the test; skips where it cannot be mounted."""
    try:
        with faults.tmpfs(tmp_path / "disk", DISK_SIZE) as mounted:
            yield mounted
    except faults.DiskUnavailable as exc:
        pytest.skip(f"no small file system to fill: {exc}")


def assert_whole(folder: Path, reference: dict[str, bytes], names=("bouncing_ball",)) -> None:
    broken = faults.broken_files(folder, reference)
    assert not broken, f"files that are not whole at their final names: {broken}"
    unexpected = {p.name for p in faults.visible(folder)} - faults.output_names(names)
    assert not unexpected, f"files that are no output: {sorted(unexpected)}"


def assert_one_line_naming_a_file(proc: subprocess.CompletedProcess, out: Path, reason: re.Pattern) -> Path:
    """Exit 1 with one line ``bake_preset.py: failed: PATH: …reason…`` naming an output file, no traceback."""
    stderr = proc.stderr
    assert proc.returncode == 1, f"exit {proc.returncode}:\n{stderr[-3000:]}"
    assert "Traceback (most recent call last)" not in stderr, f"a traceback on stderr without --debug:\n{stderr}"
    failed = [line for line in stderr.splitlines() if line.startswith("bake_preset.py: failed")]
    assert len(failed) == 1 and failed[0] == faults.last_line(stderr), f"not one failure line, last:\n{stderr}"
    match = FAILED.match(failed[0])
    assert match, f"the failure line names no file: {failed[0]}"
    named = Path(match["path"])
    assert named.parent == out and named.name in faults.output_names(THREE), f"names no output file: {failed[0]}"
    assert reason.search(match["reason"]), f"does not say why ({reason.pattern}): {failed[0]}"
    return named


# --------------------------------------------------------------------------------------------------------------------
# A full disk


@pytest.mark.parametrize("formats", ORDERS)
@pytest.mark.parametrize("free", FREE_LEVELS, ids=lambda b: f"{b // KIB}KiB")
def test_a_full_disk_leaves_only_whole_files_and_says_which_failed(disk, reference, free, formats):
    out = disk / "out"
    out.mkdir()
    left = faults.fill(disk, free)
    assert abs(left - free) <= 4 * KIB, f"the filled disk has {left} bytes free, not {free}"
    proc = faults.bake([BALL], out, "--formats", formats)
    assert_whole(out, reference)
    assert faults.temporaries(out) == [], "temporaries left by a run that ended"
    written = {p.name for p in faults.visible(out)}
    assert written < faults.output_names(["bouncing_ball"]), "everything fit: the disk was not full"
    named = assert_one_line_naming_a_file(proc, out, NO_SPACE)
    assert named.name not in written, f"{named.name} is named as failed but was written"


def open_blends(paths: list[Path]) -> subprocess.CompletedProcess:
    """Blender (another process) opens each .blend and lists its canned actions."""
    code = (
        "import sys, bpy\n"
        "for path in sys.argv[1:]:\n"
        "    bpy.ops.wm.open_mainfile(filepath=path)\n"
        "    print(path, sorted(a.name for a in bpy.data.actions if a.asset_data is not None))\n"
    )
    cmd = [sys.executable, "-c", code, *map(str, paths)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=faults.RUN_TIMEOUT, cwd=faults.REPO)


@pytest.mark.slow
@pytest.mark.parametrize("formats", ORDERS)
@pytest.mark.parametrize("free", FREE_LEVELS, ids=lambda b: f"{b // KIB}KiB")
def test_a_forced_rebake_on_a_full_disk_keeps_every_good_file(disk, reference, free, formats):
    out = disk / "out"
    first = faults.bake([BALL], out)
    assert first.returncode == 0, first.stderr[-3000:]
    before = faults.sha256s(out)
    assert before.keys() == faults.output_names(["bouncing_ball"])
    faults.fill(disk, free)
    proc = faults.bake([BALL], out, "--formats", formats, "--force")
    after = faults.sha256s(out)
    assert after.keys() == before.keys(), "a good file was removed"
    rewritten = sorted(name for name in after if after[name] != before[name])
    assert_whole(out, reference)  # a rewritten file is whole (a CSV: the good run's bytes)
    assert faults.temporaries(out) == [], "temporaries left by a run that ended"
    assert len(rewritten) < len(after), "everything was rewritten: the disk was not full"
    opened = open_blends([out / "bouncing_ball.blend"])
    assert opened.returncode == 0, opened.stderr[-3000:]
    assert "['bouncing_ball.approximating', 'bouncing_ball.interpolating']" in opened.stdout, opened.stdout
    named = assert_one_line_naming_a_file(proc, out, NO_SPACE)
    assert named.name not in rewritten, f"{named.name} is named as failed but was rewritten"


# --------------------------------------------------------------------------------------------------------------------
# Killed (SIGKILL) mid-run


def after_progress_lines(count: int):
    return lambda run: len(run.progress) >= count


def while_writing(folder: Path, suffix: str, nth: int):
    """True once the ``nth`` temporary for a ``suffix`` output has appeared in ``folder`` (that file is being
    written)."""
    seen: set[str] = set()

    def condition(_run) -> bool:
        for entry in folder.iterdir():
            match = faults.TEMPORARY.match(entry.name)
            if match and match[2] == suffix:
                seen.add(entry.name.removesuffix("@"))
        return len(seen) >= nth

    return condition


#: id -> when to kill: after the n-th progress line (3 presets x 6 stages = 18, each written after its stage), or
#: while the n-th temporary of an output kind exists.
KILL_POINTS = {
    "during-the-first-bake": ("lines", 1),
    "after-line-2": ("lines", 2),  # during (or right at) the first .blend save
    "after-line-3": ("lines", 3),
    "after-line-4": ("lines", 4),
    "after-line-9": ("lines", 9),
    "after-line-17": ("lines", 17),  # the last preset's CSV
    "writing-1st-blend": ("writing", ".blend", 1),
    "writing-2nd-fbx": ("writing", ".fbx", 2),
    "writing-3rd-glb": ("writing", ".glb", 3),
    "writing-3rd-csv": ("writing", ".csv", 3),  # NAME.interpolating.csv's temporary ends in .tmp.csv
}


@pytest.mark.slow
@pytest.mark.parametrize("point", KILL_POINTS.values(), ids=KILL_POINTS.keys())
def test_a_killed_run_leaves_whole_files_and_the_next_run_cleans_up(tmp_path, reference, point):
    presets = shipped(*THREE)
    for attempt in range(1, 4):  # a kill while writing can miss its file (renamed in between): then kill again
        out = tmp_path / f"out{attempt}"
        out.mkdir()
        condition = after_progress_lines(point[1]) if point[0] == "lines" else while_writing(out, *point[1:])
        run = faults.Watched(faults.bake_command(presets, out))
        status = run.kill_when(condition)
        assert status == -signal.SIGKILL, f"the run ended (exit {status}) before the kill point:\n{run.output[-3000:]}"
        left = faults.temporaries(out)
        if left or point[0] == "lines":
            break
    assert_whole(out, reference, THREE)
    assert left or point[0] == "lines", "three kills while writing left no temporary behind"
    pid = run.proc.pid
    assert all(name.startswith((f".canim-{pid}-", f".canim-{pid}.")) for name in left), f"not the run's: {left}"
    proc = faults.bake(presets, out, "--force")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert {p.name for p in faults.visible(out)} == faults.output_names(THREE)
    assert_whole(out, reference, THREE)
    assert faults.temporaries(out) == [], f"the killed run's files {left} were not all removed"


# --------------------------------------------------------------------------------------------------------------------
# Two runs at once


@pytest.mark.slow
def test_two_forced_bakes_into_one_folder_at_once_both_succeed(tmp_path, reference):
    """With --force both runs replace what is there (the last rename wins); neither removes the other's temporaries
    (which would make that one fail), and afterwards every file is whole and no temporary is left."""
    presets = shipped(*THREE)
    for round_ in ("into an empty folder", "over a finished bake"):
        # Two runs started together need not overlap on a loaded machine (one Blender starts late): such a round
        # tests nothing, so it is run again, up to OVERLAP_ATTEMPTS times; every attempt must still succeed whole.
        for attempt in range(1, OVERLAP_ATTEMPTS + 1):
            out = tmp_path / f"{round_.replace(' ', '_')}_{attempt}"
            if round_ == "over a finished bake":
                assert faults.bake(presets, out).returncode == 0
            runs = [faults.Watched(faults.bake_command(presets, out, "--force")) for _ in range(2)]
            codes = [run.wait() for run in runs]
            assert codes == [0, 0], f"{round_}: exits {codes}:\n" + "\n---\n".join(r.output[-2000:] for r in runs)
            assert {p.name for p in faults.visible(out)} == faults.output_names(THREE), round_
            assert_whole(out, reference, THREE)
            assert faults.temporaries(out) == [], f"{round_}: temporaries left"
            spans = [(run.first_time(r"Blender .* ready"), run.lines[-1][0]) for run in runs]
            if max(s for s, _ in spans) < min(e for _, e in spans):
                break
        else:
            pytest.fail(f"{round_}: the two runs did not overlap in {OVERLAP_ATTEMPTS} attempts (last: {spans})")
