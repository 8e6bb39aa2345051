"""docs/architecture.md names the API: every module, function, class, method and constant it shows in backticks
exists, and every parameter a call shows is one of the function's; so a rename that leaves the page behind fails
here. The names are imported and looked up (``getattr``), not read from the sources.

Under a ``## canned_animations.X`` heading a name is looked up in ``X`` and the packages above it, in the submodules
a list item names (```compat.py` — ...``, ```container`: ...``, nested items under their parent's) and in the
classes it names or its functions return (methods, dataclass fields, what ``__init__`` sets); a bare word may also
be a parameter of a function the section names. Elsewhere only dotted names (``core.motion.compile``) are checked,
from the package root, as are the layers' dotted names in code blocks and the paths the page gives.
"""

from __future__ import annotations

import builtins
import dataclasses
import importlib
import inspect
import re
import sys
import typing
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "architecture.md"
PACKAGE = "canned_animations"
LAYERS = ("core", "formats", "viz", "blender", "ui")
NEEDS_BLENDER = (f"{PACKAGE}.blender", f"{PACKAGE}.ui")
#: First parts of dotted names that are not ours.
FOREIGN = {
    *("scene", "canim", "keyframe_points", "animation_data", "FCurve"),  # Blender's data paths and types
    *("sys", "Rotation", "Slerp", "params", "NAME"),  # Python's, scipy's, a JSON path, file names (NAME.glb)
}
#: Bare words shown in backticks that name no Python object: preset JSON fields and values, units, ID properties,
#: Blender's own names, a placeholder.
NOT_API = {
    *("version", "generator", "follow_path", "euler", "linear", "_2", "_3", "m", "s", "deg", "Hz", "f"),
    *("canim_previous_action", "canim_base", "show_handles", "show_frames", "generator__param"),
    *("foreach_set", "foreach_get", "keyframe_insert", "evaluate", "frame_set", "frame_end", "Scene", "pxr"),
    *("register_classes_factory", "depsgraph_update_post", "CANIM_guides"),
    *("rotation_quaternion", "rotation_euler", "rotation_axis_angle"),
}
MISSING = object()
FIELD = object()  # a dataclass or NamedTuple field without a default (no class attribute to return)
SPAN = re.compile(r"``([^`\n]+)``|`([^`\n]+)`")  # a double-backtick literal too (``motions``)
NAME = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*")
CODE = re.compile(r"```.*?```", flags=re.S)
LAYER_NAME = re.compile(rf"\b(?:{'|'.join(LAYERS)})(?:\.[A-Za-z_]\w*)+")


@dataclasses.dataclass(frozen=True)
class Item:
    """One list item (or paragraph, ``depth`` -1) of a section, continuation lines joined, and what it is about: the
    modules and classes its names are looked up in (nearest first) and the module nested items are under."""

    depth: int
    text: str
    home: object = None
    owners: tuple = ()

    @property
    def spans(self) -> list[str]:
        return spans_in(self.text)


# ----------------------------------------------------------------------------------------------------------------------
# looking names up


def module(name: str):
    """The module ``name``, or None when there is none (an error inside an existing module propagates)."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name is not None and name.startswith(error.name):
            return None
        raise


def attribute(owner, name: str):
    """``owner.name``: an attribute, a submodule, a field or what ``__init__`` sets; else MISSING."""
    found = getattr(owner, name, MISSING)
    if found is not MISSING:
        return found
    if inspect.ismodule(owner):
        return module(f"{owner.__name__}.{name}") or MISSING
    if not inspect.isclass(owner):
        return MISSING
    fields = {f.name for f in dataclasses.fields(owner)} if dataclasses.is_dataclass(owner) else set()
    return FIELD if name in fields | set(getattr(owner, "_fields", ())) | instance_attributes(owner) else MISSING


def instance_attributes(cls: type) -> set[str]:
    """What a class's ``__init__`` assigns to ``self`` (``Motion.curves``)."""
    try:
        return set(re.findall(r"self\.(\w+)\s*=", inspect.getsource(cls.__init__)))
    except (OSError, TypeError):  # a builtin's __init__
        return set()


def lookup(dotted: str, owners) -> object:
    """The object ``dotted`` names from the first of ``owners`` that has it, else MISSING."""
    for owner in owners:
        found = owner
        for part in dotted.split("."):
            found = attribute(found, part)
            if found is MISSING or found is FIELD:
                break
        if found is not MISSING:
            return found
    return MISSING


def package_class(name: str) -> object:
    """A class of the package called ``name`` (``PresetError`` under another module's heading), else MISSING."""
    loaded = [m for n, m in sorted(sys.modules.items()) if n.startswith(PACKAGE) and m is not None]
    for found in (getattr(m, name, None) for m in loaded):
        if inspect.isclass(found) and found.__module__.startswith(PACKAGE):
            return found
    return MISSING


def returned(obj) -> object:
    """The class a function is annotated to return (``compile(animation) -> Motion``), else None."""
    try:
        return typing.get_type_hints(obj).get("return") if inspect.isfunction(obj) else None
    except Exception:  # an annotation that does not evaluate outside its module (a bpy type, say)
        return None


def parameters(obj) -> dict[str, inspect.Parameter] | None:
    """The parameters of a callable, or None where they cannot be known (a builtin, ``**options``, an exception:
    the page writes ``PresetError(ValueError)`` for its base)."""
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return None
    try:
        found = dict(inspect.signature(obj).parameters)
    except (TypeError, ValueError):
        return None
    return None if any(p.kind is p.VAR_KEYWORD for p in found.values()) else found


# ----------------------------------------------------------------------------------------------------------------------
# reading the page


def spans_in(text: str) -> list[str]:
    """The backtick spans of ``text``, in order."""
    return [double or single for double, single in SPAN.findall(text)]


def sections(text: str) -> dict[str, str]:
    """Heading -> body of each ``## `` section, code blocks left out."""
    parts = re.split(r"^## ", CODE.sub("", text), flags=re.M)[1:]
    return {part.partition("\n")[0]: part.partition("\n")[2] for part in parts}


def raw_items(body: str) -> list[Item]:
    found: list[Item] = []
    for line in body.splitlines():
        bullet = re.match(r"^(\s*)- (.*)", line)
        if bullet:
            found.append(Item(len(bullet.group(1)), bullet.group(2)))
        elif line.strip() and found and line.startswith(" "):
            found[-1] = Item(found[-1].depth, f"{found[-1].text} {line.strip()}")
        elif line.strip():
            found.append(Item(-1, line.strip()))
    return found


def leading_name(span: str) -> tuple[str, str] | None:
    """``(name, kind)`` of what a backtick span starts with, kind ``call``, ``dotted``, ``file`` (``X.py``) or
    ``bare``; None for a path, a pattern (``CANIM_OT_*``) or a span that starts with no name."""
    match = NAME.match(span)
    if match is None or span[match.end() : match.end() + 1] in ("/", "*"):
        return None
    name, rest = match.group(0), span[match.end() :]
    if name.endswith(".py"):
        return name.removesuffix(".py"), "file"
    if rest.startswith("("):
        return name, "call"
    return name, "dotted" if "." in name else "bare"


def call_arguments(span: str) -> list[str]:
    """The parameter names a call span shows: ``f(a, b=1, *, c=None)`` -> ``[a, b, c]`` (``...``, ``*args`` and
    ``**options`` left out; what is inside brackets belongs to the argument before it)."""
    depth, current, found = 0, "", []
    for char in span[span.index("(") + 1 :]:
        depth += char in "([{"
        depth -= char in ")]}"
        if depth < 0:
            break
        if char == "," and depth == 0:
            found.append(current)
            current = ""
        else:
            current += char
    found.append(current)
    names = [re.match(r"\s*(\w*)", a).group(1) for a in found if not a.strip().startswith(("*", "..."))]
    return [n for n in names if n]


def paths(text: str) -> list[str]:
    """Spans that are repository paths: a folder (``addon/core/``) or a file (``tests/core/test_layers.py``)."""
    return [s for s in spans_in(CODE.sub("", text)) if re.fullmatch(r"[\w.]+/(?:[\w./]*(?:/|\.\w+))?", s)]


# ----------------------------------------------------------------------------------------------------------------------
# what a section's names are looked up in


def section_module(heading: str):
    match = re.match(rf"{PACKAGE}(?:\.\w+)*", heading)
    return module(match.group(0)) if match else None


def packages_of(home) -> list:
    """``home`` and the packages above it, nearest first."""
    parts = home.__name__.split(".")
    return [module(".".join(parts[:i])) for i in range(len(parts), 0, -1)]


def items(heading: str, body: str) -> list[Item]:
    """The section's items, each with what it is about (see :class:`Item`)."""
    section = section_module(heading)
    found, stack = [], []  # stack: (depth, home) of the enclosing items
    for item in raw_items(body):
        while stack and stack[-1][0] >= item.depth:
            stack.pop()
        parent = stack[-1][1] if stack else section
        item = about(item, parent, packages_of(section))
        stack.append((item.depth, item.home))
        found.append(item)
    return found


def about(item: Item, parent, packages: list) -> Item:
    """``item`` with its home (the submodule its first span names, else ``parent``) and owners: the home, the parent,
    the section's packages, the other modules it names, then the classes its names meet or its functions return."""
    spans = item.spans
    first = re.sub(r"(\.py|/)$", "", spans[0]) if spans and item.depth >= 0 else ""
    home = (module(f"{parent.__name__}.{first}") if re.fullmatch(r"\w+", first) else None) or parent
    modules = [home, parent, *packages]
    named = [lookup(lead[0], modules) for s in spans if (lead := leading_name(s))]
    modules += [m for m in named if inspect.ismodule(m) and m not in modules]  # `live_queue.py` — `request(...)`
    classes = [c for s in spans if (lead := leading_name(s)) for c in classes_along(lead[0], modules)]
    classes += [returned(obj) for obj in named if inspect.isclass(returned(obj))]
    return dataclasses.replace(item, home=home, owners=(*modules, *classes))


def classes_along(dotted: str, owners) -> list[type]:
    """The classes met while looking ``dotted`` up (``Motion`` of ``Motion.sample``)."""
    parts = dotted.split(".")
    found = [lookup(".".join(parts[: i + 1]), owners) for i in range(len(parts))]
    return [c for c in found if inspect.isclass(c)]


def section_parameters(found: list[Item]) -> set[str]:
    """The parameter names of every function and class the section names (a bare ``t`` or ``tol`` is one)."""
    named = [lookup(lead[0], item.owners) for item in found for s in item.spans if (lead := leading_name(s))]
    named += [owner for item in found for owner in item.owners if inspect.isclass(owner)]
    return {name for obj in named if callable(obj) for name in (parameters(obj) or {})}


# ----------------------------------------------------------------------------------------------------------------------
# the checks


def unknown_names(heading: str, body: str) -> list[str]:
    """The names a section shows that do not exist, as ``name (span)``."""
    if section_module(heading) is None:
        return [f"{n} ({s})" for s in spans_in(body) if (n := dotted_name(s)) and not exists_from_root(n)]
    found = items(heading, body)
    allowed = NOT_API | section_parameters(found)
    missing = []
    for item in found:
        for span in item.spans:
            lead = leading_name(span)
            if lead is None or lead[0].split(".")[0] in FOREIGN or lead[0] in allowed:
                continue
            if lookup(lead[0], (*item.owners, builtins)) is MISSING and not is_package_class(*lead):
                missing.append(f"{lead[0]} ({span})")
    return missing


def is_package_class(name: str, kind: str) -> bool:
    return kind != "dotted" and package_class(name) is not MISSING


def wrong_arguments(heading: str, body: str) -> list[str]:
    """Calls whose shown parameters the function does not have, as ``span: [names]``."""
    if section_module(heading) is None:
        return []
    wrong = []
    for item in items(heading, body):
        for span in item.spans:
            lead = leading_name(span)
            if lead is None or lead[1] != "call" or lead[0].split(".")[0] in FOREIGN:
                continue
            known = parameters(lookup(lead[0], item.owners))
            extra = [] if known is None else [a for a in call_arguments(span) if a not in known]
            if extra:
                wrong.append(f"{span}: {extra}")
    return wrong


def dotted_name(span: str) -> str | None:
    lead = leading_name(span)
    if lead is None or lead[1] not in ("dotted", "call") or "." not in lead[0] or lead[0].split(".")[0] in FOREIGN:
        return None
    return lead[0]


def exists_from_root(dotted: str) -> bool:
    return lookup(dotted, [module(PACKAGE)]) is not MISSING


def unknown_in_code(text: str) -> list[str]:
    """The layers' dotted names (``core.motion.compile``) in the page's code blocks that do not exist."""
    blocks = "\n".join(CODE.findall(text))
    return [name for name in LAYER_NAME.findall(blocks) if not exists_from_root(name)]


def missing_paths(text: str) -> list[str]:
    """Path spans that are no file or folder of the repository, from its root, ``addon/`` (``canned_animations/``) or
    a layer's folder (``library/shipped.py``)."""
    bases = [ROOT, ROOT / "addon", *(ROOT / "addon" / layer for layer in LAYERS)]
    missing = []
    for path in paths(text):
        local = re.sub(rf"^{PACKAGE}/", "addon/", path)
        if not any((base / local).exists() for base in bases):
            missing.append(path)
    return missing


# ----------------------------------------------------------------------------------------------------------------------
# the tests


TEXT = DOC.read_text(encoding="utf-8")


@pytest.mark.parametrize("heading", list(sections(TEXT)))
def test_every_name_and_parameter_in_a_section_exists(heading):
    if heading.startswith(NEEDS_BLENDER):
        pytest.importorskip("bpy")
    body = sections(TEXT)[heading]
    assert unknown_names(heading, body) == [], "rename them on the page (or list a word that is no API in NOT_API)"
    assert wrong_arguments(heading, body) == []


def test_the_code_blocks_and_paths_name_what_exists():
    assert unknown_in_code(TEXT) == []
    assert missing_paths(TEXT) == []


def test_a_renamed_function_method_field_module_parameter_or_path_is_noticed():
    stale = {
        "canned_animations.core.rotations": "- `slerp_keyz`, `RotationCurve.evaluat(t)`, `slerp_rows(q0, q1, t)`.\n",
        "canned_animations.core.motion": "- `Animation.clozed`; `core.motion.compil(animation)`.\n",
        "canned_animations.core.splines": "- `CubicBezierChain`: `continuityy()`.\n- `hermitte(times, points)`.\n",
        "canned_animations.formats": "- `samples_csvv`: `to_csv_text(samples)`.\n",
    }
    missing = [name.split(" ")[0] for heading, body in stale.items() for name in unknown_names(heading, body)]
    assert missing == [
        "slerp_keyz",
        "RotationCurve.evaluat",
        "Animation.clozed",
        "core.motion.compil",
        "continuityy",
        "hermitte",
        "samples_csvv",
        "to_csv_text",  # then looked up in formats itself
    ]
    assert wrong_arguments("canned_animations.core.rotations", stale["canned_animations.core.rotations"]) == [
        "slerp_rows(q0, q1, t): ['t']"
    ]
    assert unknown_in_code("```\ncore.motion.compil(animation)\n```") == ["core.motion.compil"]
    assert missing_paths("`tests/core/test_layerz.py` and `addon/core/`") == ["tests/core/test_layerz.py"]
