"""The core and the file formats must run where numpy runs: importing them and every module under them with bpy made
unimportable."""

import importlib
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ADDON_DIR = Path(__file__).resolve().parents[2] / "addon"
#: The packages that must not need Blender: the core, and the file formats above it.
BLENDER_FREE = ("core", "formats")


@pytest.mark.parametrize("package", BLENDER_FREE)
def test_every_module_imports_without_bpy(package):
    # A fresh interpreter, so that no other test has imported bpy already; None in sys.modules makes import fail.
    code = textwrap.dedent(
        f"""
        import importlib, pkgutil, sys
        for blocked in ("bpy", "mathutils", "bmesh", "bpy_extras"):
            sys.modules[blocked] = None
        package = importlib.import_module("canned_animations.{package}")
        prefix = "canned_animations.{package}."
        names = [m.name.removeprefix(prefix) for m in pkgutil.walk_packages(package.__path__, prefix)]
        for name in names:
            importlib.import_module(prefix + name)
        print(",".join(sorted(names)))
        """
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    imported = set(result.stdout.strip().split(","))
    on_disk = {module_name(p, ADDON_DIR / package) for p in sources(package)}
    assert imported == on_disk - {""}


def sources(package: str) -> list[Path]:
    return [p for p in (ADDON_DIR / package).rglob("*.py") if "__pycache__" not in p.parts]


def module_name(path: Path, root: Path) -> str:
    """``animation``, ``library``, ``library.base``: as ``pkgutil.walk_packages`` names what is under ``root``."""
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@pytest.mark.parametrize("package", BLENDER_FREE)
def test_sources_do_not_import_blender_modules(package):
    for path in sources(package):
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
