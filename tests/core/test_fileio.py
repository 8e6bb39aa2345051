"""Atomic output: a file is complete at its final name or absent; an existing file is kept unless overwrite."""

import os
import stat

import pytest

from canned_animations.core.fileio import atomic_output, write_text_atomic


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
