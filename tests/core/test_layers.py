"""The package's layers import one way only: core <- formats <- viz <- blender <- ui, with no circle anywhere.

Read from the sources (every import, at module level or inside a function), so a wrong-way import fails here even
where it would only run inside Blender.
"""

from __future__ import annotations

import ast
from pathlib import Path

ADDON = Path(__file__).resolve().parents[2] / "addon"
PACKAGE = "canned_animations"
#: Each layer may import the layers before it (and itself), never one after it.
LAYERS = ("core", "formats", "viz", "blender", "ui")
#: Third-party modules a layer may use beyond numpy and the standard library.
BLENDER_MODULES = {"bpy", "mathutils", "bmesh", "bpy_extras"}
ALLOWED_EXTERNAL = {
    "core": set(),
    "formats": {"zstandard"},  # optional: decodes a .blend where it is installed (the bpy wheel has it)
    "viz": {"matplotlib", "PIL"},
    "blender": BLENDER_MODULES | {"PIL", "pxr"},  # pxr: the USD library bundled in Blender (or usd-core)
    "ui": BLENDER_MODULES,
}


def module_name(path: Path) -> str:
    parts = path.relative_to(ADDON).with_suffix("").parts
    parts = parts[:-1] if parts[-1] == "__init__" else parts
    return ".".join((PACKAGE, *parts))


def imports(path: Path) -> list[tuple[str, int]]:
    """Every module ``path`` imports (absolute names), with the line."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            found.append((target, node.lineno))
            # `from . import x` / `from ..core import motion` name submodules
            found += [
                (f"{target}.{alias.name}", node.lineno) for alias in node.names if _is_module(f"{target}.{alias.name}")
            ]
    return found


def _is_module(name: str) -> bool:
    if not name.startswith(PACKAGE + "."):
        return False
    relative = Path(*name.split(".")[1:])
    return (ADDON / relative).with_suffix(".py").exists() or (ADDON / relative / "__init__.py").exists()


def layer_of(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == PACKAGE and parts[1] in LAYERS else None


def sources():
    return sorted(p for p in ADDON.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_module_belongs_to_a_layer():
    stray = [p.relative_to(ADDON) for p in sources() if p.parent != ADDON and layer_of(module_name(p)) is None]
    assert stray == [], "each folder under addon/ is a layer: " + ", ".join(LAYERS)


def wrong_way_imports() -> list[str]:
    wrong = []
    for path in sources():
        mine = layer_of(module_name(path))
        if mine is None:  # the package root: register() reaches the ui layer
            continue
        for target, line in imports(path):
            theirs = layer_of(target)
            top = target.split(".")[0]
            if theirs is not None and LAYERS.index(theirs) > LAYERS.index(mine):
                wrong.append(f"{path.relative_to(ADDON)}:{line}: {mine} imports {target}")
            if top in BLENDER_MODULES | {"matplotlib", "PIL", "zstandard", "pxr"} and top not in ALLOWED_EXTERNAL[mine]:
                wrong.append(f"{path.relative_to(ADDON)}:{line}: {mine} imports {top}")
    return wrong


def test_layers_import_one_way():
    assert wrong_way_imports() == []


def import_cycles() -> list[str]:
    graph = {module_name(p): {t for t, _ in imports(p) if _is_module(t)} for p in sources()}
    for module in graph:
        graph[module].discard(module)
    cycles = []

    def visit(node, stack, done):
        if node in stack:
            cycles.append(" -> ".join(stack[stack.index(node) :] + [node]))
            return
        if node in done:
            return
        done.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt.rpartition(".")[0] != node and node.rpartition(".")[0] != nxt:  # a package and its own modules
                visit(nxt, [*stack, node], done)

    done: set[str] = set()
    for module in sorted(graph):
        visit(module, [], done)
    return cycles


def test_no_module_imports_itself_back():
    assert import_cycles() == []


def test_the_check_sees_a_wrong_way_import(tmp_path, monkeypatch):
    """The check is not vacuous: a core module importing the ui layer, and bpy, is caught."""
    fake = tmp_path / "addon"
    (fake / "core").mkdir(parents=True)
    (fake / "ui").mkdir()
    (fake / "core" / "bad.py").write_text("def f():\n    from ..ui import panel\n    import bpy\n")
    (fake / "ui" / "panel.py").write_text("from ..core import bad\n")
    monkeypatch.setattr(f"{__name__}.ADDON", fake)
    assert wrong_way_imports() == [
        "core/bad.py:2: core imports canned_animations.ui",
        "core/bad.py:2: core imports canned_animations.ui.panel",
        "core/bad.py:3: core imports bpy",
    ]
    assert import_cycles() == ["canned_animations.core.bad -> canned_animations.ui.panel -> canned_animations.core.bad"]
