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
        names = [m.name for m in pkgutil.iter_modules(core.__path__)]
        for name in names:
            importlib.import_module(f"canned_animations.core.{name}")
        print(",".join(sorted(names)))
        """
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    imported = set(result.stdout.strip().split(","))
    on_disk = {p.stem for p in CORE_DIR.glob("*.py") if p.stem != "__init__"}
    assert imported == on_disk


def test_core_sources_do_not_import_blender_modules():
    for path in CORE_DIR.glob("*.py"):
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
