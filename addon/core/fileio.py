"""Atomic file output: a file is either complete at its final name or absent, never half-written."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, *, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``, on failure remove it.

    The temporary file keeps the target's suffix (exporters look at it). ``FileExistsError`` is raised before any work
    when the target exists and ``overwrite`` is False.
    """
    target = Path(path)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target}: exists; pass overwrite (--force) to replace it")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    # mkstemp makes the file owner-only; give it the permissions a plain open() would (shared assets stay readable).
    os.chmod(tmp, 0o666 & ~_UMASK)
    try:
        yield tmp
        if not tmp.exists() or tmp.stat().st_size == 0:
            raise OSError(f"{target}: nothing was written")
        _flush_to_disk(tmp)
        if overwrite:
            os.replace(tmp, target)
        else:
            _publish_without_overwrite(tmp, target)
        _flush_to_disk(target.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _publish_without_overwrite(tmp: Path, target: Path) -> None:
    """Give ``tmp`` the name ``target`` unless that name exists, in one step (a hard link fails if it exists, so a
    file that appeared while we worked is never replaced); where links are not supported, check then rename."""
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise FileExistsError(f"{target}: exists; pass overwrite (--force) to replace it") from None
    except OSError:  # no hard links on this file system (FAT, some network shares)
        if target.exists():
            raise FileExistsError(f"{target}: exists; pass overwrite (--force) to replace it") from None
        os.replace(tmp, target)


def _flush_to_disk(path: Path) -> None:
    """fsync a file or a folder, so that a crash right after cannot leave an empty or missing file behind."""
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) if path.is_dir() else os.O_RDONLY
    try:
        fd = os.open(path, flags)
    except OSError:
        return  # folders cannot be opened on some platforms (Windows): nothing more to do there
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()  # read once: os.umask can only be read by setting it


def write_text_atomic(path: str | os.PathLike, text: str, *, overwrite: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path."""
    with atomic_output(path, overwrite=overwrite) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
