"""Atomic, verified file output: a file is either whole at its final name or absent, never half-written.

Every temporary file is named ``.canim-<pid>-<stem>.<random>.tmp<suffix>`` in the target's folder, and while a
process has temporaries there it holds an advisory lock on ``.canim-<pid>.lock`` beside them (removed with the
last). A run killed mid-write (SIGKILL, power loss) leaves its temporaries behind; the next run that writes into the
folder removes those whose lock no live process holds, so two concurrent runs never delete each other's files.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: no advisory locks, so killed runs' temporaries are left for the user to remove
    fcntl = None

TEMP_PREFIX = ".canim-"
_OURS = re.compile(rf"{re.escape(TEMP_PREFIX)}(\d+)[-.]")
#: folder -> [the open, locked file descriptor of this process's lock file there, outputs in progress there]
_LOCKS: dict[str, list[int]] = {}
#: folders whose killed runs' temporaries this process has removed already (once per process and folder)
_CLEANED: set[str] = set()


class IncompleteFile(OSError):
    """A writer's output failed its whole-file check; the temporary was removed and no final name was touched."""


@contextlib.contextmanager
def atomic_output(
    path: str | os.PathLike, *, overwrite: bool = False, verify: Callable[[Path], None] | None = None
) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success check it and rename it onto ``path``; on failure remove it.

    ``verify(tmp)`` raises ``ValueError`` when the written file is not whole (a writer that reports success on a short
    write, as Blender's save and exporters can on a full disk): then :class:`IncompleteFile` is raised and an earlier
    file at ``path`` stays as it was. The temporary file keeps the target's suffix (exporters look at it).
    ``FileExistsError`` is raised before any work when something exists at ``path`` (a dangling symlink too) and
    ``overwrite`` is False.
    """
    target = Path(path)
    if os.path.lexists(target) and not overwrite:
        raise FileExistsError(f"{target}: exists; pass overwrite (--force) to replace it")
    target.parent.mkdir(parents=True, exist_ok=True)
    with _claimed(target.parent):
        yield from _write_through_temporary(target, overwrite, verify)


def _write_through_temporary(target: Path, overwrite: bool, verify) -> Iterator[Path]:
    fd, tmp_name = tempfile.mkstemp(
        prefix=f"{TEMP_PREFIX}{os.getpid()}-{target.stem[:40]}.", suffix=f".tmp{target.suffix}", dir=target.parent
    )
    os.close(fd)
    tmp = Path(tmp_name)
    # mkstemp makes the file owner-only; give it the permissions a plain open() would (shared assets stay readable).
    os.chmod(tmp, 0o666 & ~_UMASK)
    try:
        try:
            yield tmp
        except OSError as exc:  # a full disk or a vanished folder while writing: name the file
            if isinstance(exc, FileExistsError):
                raise
            tmp.unlink(missing_ok=True)
            raise IncompleteFile(f"{target}: not written ({exc.strerror or exc}){_disk_hint(target.parent)}") from exc
        except Exception as exc:
            hint = _disk_hint(target.parent, tmp)
            if not hint:
                raise
            # A writer (Blender's exporters) that fails on a full disk says so in its own words: keep its last line.
            raise IncompleteFile(f"{target}: not written ({_last_line(exc)}){hint}") from exc
        _check_whole(tmp, target, verify)
        _flush_to_disk(tmp)
        if overwrite:
            os.replace(tmp, target)
        else:
            _publish_without_overwrite(tmp, target)
        _flush_to_disk(target.parent)
    finally:
        for leftover in (tmp, Path(f"{tmp}@"), Path(f"{tmp}1")):  # and Blender's own temporary and backup
            with contextlib.suppress(FileNotFoundError):
                leftover.unlink()


def _check_whole(tmp: Path, target: Path, verify: Callable[[Path], None] | None) -> None:
    if not tmp.exists() or tmp.stat().st_size == 0:
        raise IncompleteFile(f"{target}: nothing was written{_disk_hint(target.parent, tmp)}")
    if verify is None:
        return
    try:
        verify(tmp)
    except ValueError as exc:
        hint = _disk_hint(target.parent, tmp)
        raise IncompleteFile(f"{target}: the written file is incomplete ({exc}){hint}") from None


def _disk_hint(folder: Path, tmp: Path | None = None) -> str:
    """``"; no space left on device (N KiB free)"`` when the folder's file system is full, the usual cause of a short
    write: asked with the failed temporary (and Blender's beside it) removed, which is what is free afterwards."""
    for leftover in (tmp, Path(f"{tmp}@")) if tmp is not None else ():
        leftover.unlink(missing_ok=True)
    try:
        info = os.statvfs(folder)
    except (OSError, AttributeError):
        return ""
    free = info.f_bavail * info.f_frsize
    full = info.f_bavail * info.f_frsize < 1024 * 1024 or (info.f_blocks and info.f_bavail / info.f_blocks < 0.001)
    return f"; no space left on device ({free // 1024} KiB free)" if full else ""


def _last_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return lines[-1] if lines else type(exc).__name__


def _publish_without_overwrite(tmp: Path, target: Path) -> None:
    """Give ``tmp`` the name ``target`` unless that name exists, in one step (a hard link fails if it exists, so a
    file that appeared while we worked is never replaced); where links are not supported, check then rename."""
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise FileExistsError(f"{target}: exists; pass overwrite (--force) to replace it") from None
    except OSError:  # no hard links on this file system (FAT, some network shares)
        if os.path.lexists(target):
            raise FileExistsError(f"{target}: exists; pass overwrite (--force) to replace it") from None
        os.replace(tmp, target)


# --------------------------------------------------------------------------------------------------------------------
# Temporaries of killed runs


@contextlib.contextmanager
def _claimed(folder: Path) -> Iterator[None]:
    """Hold this process's lock in ``folder`` while the block runs (nested and repeated uses share it); the first
    claim also removes the temporaries that killed runs left there."""
    key = os.path.realpath(folder)
    if fcntl is None:
        yield
        return
    if key not in _LOCKS:
        _LOCKS[key] = [_take_lock(folder), 0]
        if key not in _CLEANED:
            _CLEANED.add(key)
            remove_stale_temporaries(folder)
    _LOCKS[key][1] += 1
    try:
        yield
    finally:
        _LOCKS[key][1] -= 1
        if _LOCKS[key][1] == 0:
            _release(folder, _LOCKS.pop(key)[0])


def _release(folder: Path, fd: int) -> None:
    with contextlib.suppress(OSError):
        os.unlink(_lock_path(folder, os.getpid()))
    os.close(fd)


def _lock_path(folder: Path, pid: int) -> Path:
    return folder / f"{TEMP_PREFIX}{pid}.lock"


def _take_lock(folder: Path) -> int:
    """Create this process's lock file under a temporary name, lock it, then rename it into place: a lock file at its
    final name is always held by a live writer or by nobody (never caught between creation and locking)."""
    fd, name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-lock.", dir=folder)
    fcntl.flock(fd, fcntl.LOCK_EX)
    os.replace(name, _lock_path(folder, os.getpid()))
    return fd


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove our temporaries (``.canim-<pid>-…``) in ``folder`` whose run is gone: no process holds its lock, or it
    has no lock file and no process has its pid. Other files, and the temporaries of live runs (also one between
    creating its lock file and taking the lock, or probing the folder), are never touched."""
    folder = Path(folder)
    by_pid: dict[int, list[Path]] = {}
    with contextlib.suppress(OSError):
        for entry in folder.iterdir():
            match = _OURS.match(entry.name)
            if match:
                by_pid.setdefault(int(match[1]), []).append(entry)
    removed: list[Path] = []
    for pid, entries in by_pid.items():
        if pid != os.getpid():
            removed += _remove_if_dead(folder, pid, entries)
    return removed


def _remove_if_dead(folder: Path, pid: int, entries: list[Path]) -> list[Path]:
    lock = _lock_path(folder, pid)
    try:
        fd = os.open(lock, os.O_RDONLY)
    except FileNotFoundError:
        if _alive(pid):
            return []  # about to take its lock, or probing: a live run's
        fd = None  # killed before it took its lock, or between releasing it and removing its files
    try:
        if fd is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return []  # a live run holds it
            if os.fstat(fd).st_ino != _inode(lock):
                return []  # the name now belongs to a new run (its pid reused)
        removed = [e for e in entries if e != lock and _unlink(e)]
        if fd is not None and _unlink(lock):
            removed.append(lock)
        return removed
    finally:
        if fd is not None:
            os.close(fd)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it exists but is not ours to signal
        return True
    return True


def _inode(path: Path) -> int | None:
    try:
        return os.stat(path).st_ino
    except OSError:
        return None


def _unlink(path: Path) -> bool:
    try:
        path.unlink()
    except FileNotFoundError:
        return False
    except IsADirectoryError:
        return False
    return True


# --------------------------------------------------------------------------------------------------------------------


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
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path; a short write raises (the file's size is
    checked against the encoded text before it gets its name)."""
    data = text.encode("utf-8")

    def same_size(tmp: Path) -> None:
        written = tmp.stat().st_size
        if written != len(data):
            raise ValueError(f"{written} of {len(data)} bytes written")

    with atomic_output(path, overwrite=overwrite, verify=same_size) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())  # a full disk can fail only here, on some file systems
    return Path(path)
