"""Makes ``import canned_animations`` find this repository's ``addon/`` folder, and makes every script of this folder
run the same two ways::

    python blender_scripts/X.py ARGS
    blender --background --python blender_scripts/X.py -- ARGS

Each script starts with the same two lines: its own folder onto ``sys.path`` (the blender binary puts none there),
then ``import bootstrap``. This module then

- puts a finder first on ``sys.meta_path`` that answers for ``canned_animations`` with ``addon/`` (the folder's name
  is not the package's, so a path entry alone is not enough; this repository's package wins over any installed copy);
- under the blender binary in the background, ends the process with exit status 1 on an uncaught error (Blender
  prints it and carries on to exit 0, so a failed batch run would look like a good one);
- gives a script its own arguments, under the blender binary the ones after ``--`` (:func:`script_argv`);
- for the pip ``bpy`` 4.2 module, empties typing's caches at exit (see below).
"""

from __future__ import annotations

import atexit
import importlib.abc
import importlib.util
import os
import sys
import traceback
import typing
from collections.abc import Sequence
from pathlib import Path

HERE = Path(__file__).resolve().parent
ADDON = HERE.parent / "addon"
#: The exit status of an uncaught error under the blender binary (as Python's own).
EXIT_UNCAUGHT = 1


class AddonFinder(importlib.abc.MetaPathFinder):
    """``canned_animations`` is ``addon/``; its submodules are found there as usual."""

    def find_spec(self, name, path=None, target=None):
        if name != "canned_animations":
            return None
        return importlib.util.spec_from_file_location(
            name, ADDON / "__init__.py", submodule_search_locations=[str(ADDON)]
        )


def inside_blender_binary() -> bool:
    """True in the blender program (which imports bpy before it runs a script), False under python with or without
    the bpy module."""
    bpy = sys.modules.get("bpy")
    return bpy is not None and bool(getattr(bpy.app, "binary_path", "")) and not getattr(bpy.app, "is_module", False)


def script_argv(argv: Sequence[str] | None = None) -> list[str]:
    """The script's own arguments: ``argv`` if given; after ``--`` under the blender binary (which owns the others,
    and none without ``--``); else ``sys.argv[1:]``."""
    if argv is not None:
        return list(argv)
    if "--" in sys.argv:
        return sys.argv[sys.argv.index("--") + 1 :]
    return [] if inside_blender_binary() else sys.argv[1:]


def script_command(script: str | os.PathLike, *args) -> list[str]:
    """The command that runs another script of this folder the way this one runs: ``python SCRIPT ARGS``, or
    ``blender --background --factory-startup --python SCRIPT -- ARGS`` under the blender binary."""
    if inside_blender_binary():
        blender = sys.modules["bpy"].app.binary_path
        return [blender, "--background", "--factory-startup", "--python", str(script), "--", *map(str, args)]
    return [sys.executable, str(script), *map(str, args)]


def exit_with(code: int) -> None:
    """Exit with ``code`` at once, under the blender binary too (where ``sys.exit`` is one more error Blender prints
    and survives): the scripts call this once every file is written, closed and renamed, so Blender's own shutdown
    (a quarter of a second with bpy loaded, and a crash on the 4.2 module, see :func:`clear_typing_caches_for_bpy_42`)
    has nothing left to do."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def exit_on_uncaught_error(kind, value, tb) -> None:
    """``sys.excepthook`` under the blender binary: print the error as Python would, then exit non-zero at once."""
    traceback.print_exception(kind, value, tb)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(EXIT_UNCAUGHT)


def install() -> None:
    """Idempotent: a script may be imported by another (``bake_all`` imports ``bake_preset``)."""
    if any(type(f).__name__ == AddonFinder.__name__ for f in sys.meta_path):
        return
    sys.meta_path.insert(0, AddonFinder())
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    if inside_blender_binary() and sys.modules["bpy"].app.background:  # a window keeps running past an error
        sys.excepthook = exit_on_uncaught_error
    atexit.register(clear_typing_caches_for_bpy_42)


def clear_typing_caches_for_bpy_42() -> None:
    """The bpy *module* (pip wheel) shuts Blender down only when the ``bpy`` module object is freed while Python
    finalizes. On 4.2 LTS typing's parameterisation caches still hold it then (``typing.List[Keyframe]`` in the glTF
    exporter), Blender frees the UI's Python classes after Python is gone and the process dies with SIGSEGV (exit
    139) after all its work succeeded. Emptying the caches lets bpy be freed. 4.5 and the blender binary are fine."""
    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.version < (4, 5, 0) and not bpy.app.binary_path:
        for clear in getattr(typing, "_cleanups", ()):
            clear()


install()
