"""The core must run where numpy runs: importing it and every module under it with bpy made unimportable."""

import importlib
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

CORE_DIR = Path(__file__).resolve().parents[2] / "addon" / "core"


def test_every_core_module_imports_without_bpy():
    # A fresh interpreter, so that no other test has imported bpy already; None in sys.modules makes import fail.
    code = textwrap.dedent(
        """
        import importlib, pkgutil, sys
        for blocked in ("bpy", "mathutils", "bmesh", "bpy_extras"):
            sys.modules[blocked] = None
        import canned_animations.core as core
        prefix = "canned_animations.core."
        names = [m.name.removeprefix(prefix) for m in pkgutil.walk_packages(core.__path__, prefix)]
        for name in names:
            importlib.import_module(prefix + name)
        print(",".join(sorted(names)))
        """
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    imported = set(result.stdout.strip().split(","))
    on_disk = {module_name(p) for p in CORE_DIR.rglob("*.py") if "__pycache__" not in p.parts}
    assert imported == on_disk - {""}


def module_name(path: Path) -> str:
    """``animation``, ``library``, ``library.base``: as ``pkgutil.walk_packages`` names what is under core."""
    parts = path.relative_to(CORE_DIR).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_core_sources_do_not_import_blender_modules():
    for path in CORE_DIR.rglob("*.py"):
        for line_number, line in enumerate(path.read_text().splitlines(), 1):
            stripped = line.strip()
            for module in ("bpy", "mathutils", "bmesh"):
                assert not stripped.startswith((f"import {module}", f"from {module}")), f"{path.name}:{line_number}"


def test_package_root_imports_without_bpy_and_defers_blender():
    code = "import sys; sys.modules['bpy'] = None; import canned_animations as c; assert 'name' in c.bl_info"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_public_names_exported():
    core = importlib.import_module("canned_animations.core")
    for name in ("bezier", "de_casteljau", "slerp"):
        assert callable(getattr(core, name))
    assert {m.name for m in pkgutil.iter_modules(core.__path__)} >= {"bezier", "splines", "rotations", "animation"}
