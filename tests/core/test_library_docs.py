"""docs/library.md and presets/schema.json agree with the registry: make_library_docs.py --check passes, and fails
(naming the file) when a table or the schema's generator part is stale; every generator has its gallery picture."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

from canned_animations.core import library

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "blender_scripts" / "make_library_docs.py"
PAGE = ROOT / "docs" / "library.md"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, timeout=120)


def test_the_page_and_the_schema_agree_with_the_registry():
    proc = run("--check")
    assert proc.returncode == 0, proc.stderr


def test_a_stale_table_or_schema_is_noticed(tmp_path):
    page, schema = tmp_path / "library.md", tmp_path / "schema.json"
    shutil.copyfile(PAGE, page)
    shutil.copyfile(ROOT / "presets" / "schema.json", schema)
    text = page.read_text(encoding="utf-8")
    page.write_text(text.replace("| [0.05, 20] |", "| [0.05, 25] |", 1), encoding="utf-8")
    proc = run("--check", "--page", page, "--schema", schema)
    assert proc.returncode == 1 and f"{page}: differs" in proc.stderr
    assert run("--page", page, "--schema", schema).returncode == 0  # rewrites it ...
    assert page.read_text(encoding="utf-8") == text  # ... as it was
    schema.write_text(schema.read_text(encoding="utf-8").replace('"bounce",', '"bonce",', 1), encoding="utf-8")
    proc = run("--check", "--page", page, "--schema", schema)
    assert proc.returncode == 1 and f"{schema}: differs" in proc.stderr


def test_every_generator_has_its_section_table_and_picture():
    text = PAGE.read_text(encoding="utf-8")
    sections = re.findall(r"^## (\w+)$", text, flags=re.M)
    assert sections == list(library.GENERATORS)
    for name, generator in library.GENERATORS.items():
        block = text.split(f"## {name}\n", 1)[1].split("\n## ", 1)[0]
        rows = re.findall(r"^\| `(\w+)` \|", block, flags=re.M)
        assert rows == [p.name for p in generator.params]
        picture = PAGE.parent / "figures" / "library" / f"{name}.preview.png"
        assert f"](figures/library/{name}.preview.png)" in block
        assert picture.read_bytes()[:8] == PNG_SIGNATURE, picture


def test_every_shipped_timeline_has_its_section_clips_and_picture():
    from canned_animations.core.library import timelines

    text = PAGE.read_text(encoding="utf-8")
    part = text.split("## Shipped timelines\n", 1)[1]
    assert re.findall(r"^### (\w+)$", part, flags=re.M) == list(timelines.TIMELINES)
    for name in timelines.TIMELINES:
        block = part.split(f"### {name}\n", 1)[1].split("\n### ", 1)[0]
        clips = library.shipped_preset(name)["timeline"]
        assert re.findall(r"^\| (\d+) \|", block, flags=re.M) == [str(i) for i in range(len(clips))]
        assert f"](figures/library/{name}.preview.png)" in block
        picture = PAGE.parent / "figures" / "library" / f"{name}.preview.png"
        assert picture.read_bytes()[:8] == PNG_SIGNATURE, picture
