"""Makes ``import canned_animations`` find this repository's ``addon/`` folder, for the blender binary.

Every script's first import is ``import bootstrap``. Under the venv's Python the script's folder is on ``sys.path``
and the editable install (``make``) would do; the blender binary never saw that venv and puts no script folder on
``sys.path``, and the folder's name (``addon``) is not the package's, so a path entry alone is not enough. There,
run this file first, then the script, in one Blender::

    blender --background --python blender_scripts/bootstrap.py --python blender_scripts/bake_preset.py -- ARGS

It puts a finder first on ``sys.meta_path`` that answers for ``canned_animations`` with ``addon/`` (so this
repository's package wins over any other installed copy), puts ``blender_scripts/`` on ``sys.path`` (``bake_all``
imports ``bake_preset``), and, for the pip ``bpy`` 4.2 module, empties typing's caches at exit (see below).
"""

from __future__ import annotations

import atexit
import importlib.abc
import importlib.util
import sys
import typing
from pathlib import Path

HERE = Path(__file__).resolve().parent
ADDON = HERE.parent / "addon"


class AddonFinder(importlib.abc.MetaPathFinder):
    """``canned_animations`` is ``addon/``; its submodules are found there as usual."""

    def find_spec(self, name, path=None, target=None):
        if name != "canned_animations":
            return None
        return importlib.util.spec_from_file_location(
            name, ADDON / "__init__.py", submodule_search_locations=[str(ADDON)]
        )


def install() -> None:
    """Idempotent: this file runs once as ``--python`` and again as the scripts' ``import bootstrap``."""
    if any(type(f).__name__ == AddonFinder.__name__ for f in sys.meta_path):
        return
    sys.meta_path.insert(0, AddonFinder())
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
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
