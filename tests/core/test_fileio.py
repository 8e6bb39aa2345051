"""Atomic output: a file is complete at its final name or absent; an existing file is kept unless overwrite."""

import os
import signal
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from canned_animations.core.fileio import IncompleteFile, atomic_output, remove_stale_temporaries, write_text_atomic


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_writes_and_refuses_to_replace(tmp_path):
    path = write_text_atomic(tmp_path / "a.json", "one")
    assert path.read_text() == "one"
    with pytest.raises(FileExistsError, match="a.json: exists"):
        write_text_atomic(path, "two")
    assert path.read_text() == "one"
    write_text_atomic(path, "two", overwrite=True)
    assert path.read_text() == "two" and not leftovers(tmp_path)


def test_a_failure_leaves_nothing_behind(tmp_path):
    with pytest.raises(RuntimeError), atomic_output(tmp_path / "b.fbx") as tmp:
        assert tmp.suffix == ".fbx" and tmp.parent == tmp_path  # exporters look at the suffix
        tmp.write_bytes(b"half")
        raise RuntimeError("exporter crashed")
    assert not list(tmp_path.iterdir())


def test_nothing_written_is_an_error(tmp_path):
    with pytest.raises(OSError, match="nothing was written"), atomic_output(tmp_path / "c.glb"):
        pass
    assert not list(tmp_path.iterdir())


def test_a_file_that_appears_meanwhile_is_not_replaced(tmp_path):
    target = tmp_path / "d.csv"
    with pytest.raises(FileExistsError), atomic_output(target) as tmp:
        tmp.write_text("ours")
        target.write_text("theirs")  # another process got there first
    assert target.read_text() == "theirs" and not leftovers(tmp_path)


def test_permissions_follow_the_umask(tmp_path):
    mask = os.umask(0o022)
    os.umask(mask)
    path = write_text_atomic(tmp_path / "e.txt", "x")
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask


def test_a_file_that_fails_its_check_never_replaces_the_earlier_one(tmp_path):
    target = tmp_path / "f.glb"
    target.write_bytes(b"the good one")

    def refuse(_tmp):
        raise ValueError("header says 100 bytes; the file has 4")

    with pytest.raises(IncompleteFile, match=r"f.glb: the written file is incomplete \(header says 100"):
        with atomic_output(target, overwrite=True, verify=refuse) as tmp:
            tmp.write_bytes(b"half")
    assert target.read_bytes() == b"the good one" and not leftovers(tmp_path)


def test_a_dangling_symlink_is_an_existing_name(tmp_path):
    (tmp_path / "g.csv").symlink_to(tmp_path / "nowhere")
    with pytest.raises(FileExistsError):
        write_text_atomic(tmp_path / "g.csv", "x")
    assert (tmp_path / "g.csv").is_symlink() and not (tmp_path / "nowhere").exists()


# A child that starts writing into a folder and waits; killed with SIGKILL it leaves its temporaries behind.
WRITER = """
import sys, time
from canned_animations.core.fileio import atomic_output
with atomic_output(sys.argv[1]) as tmp:
    tmp.write_text("partial")
    print(tmp, flush=True)
    time.sleep(60)
"""


def start_writer(target):
    child = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True)
    return child, Path(child.stdout.readline().strip())


def test_temporaries_of_killed_runs_are_removed_by_the_next_run_but_never_a_live_runs(tmp_path):
    live, live_tmp = start_writer(tmp_path / "b.fbx")
    dead, dead_tmp = start_writer(tmp_path / "a.fbx")  # starts beside the live one and removes none of its files
    dead.send_signal(signal.SIGKILL)
    dead.wait()
    stranger = tmp_path / ".canim-notes.txt"  # not one of ours: never touched
    stranger.write_text("mine")
    try:
        assert dead_tmp.exists() and live_tmp.exists()
        write_text_atomic(tmp_path / "c.csv", "next run")
        assert not dead_tmp.exists() and not (tmp_path / f".canim-{dead.pid}.lock").exists()
        assert live_tmp.exists() and (tmp_path / f".canim-{live.pid}.lock").exists()
        assert stranger.read_text() == "mine"
    finally:
        live.kill()
        live.wait()
    assert remove_stale_temporaries(tmp_path) == sorted(
        [live_tmp, tmp_path / f".canim-{live.pid}.lock"], key=lambda p: p.name.endswith(".lock")
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == [".canim-notes.txt", "c.csv"]
