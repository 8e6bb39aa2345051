"""Regenerate the shipped presets (``presets/NAME.json``) from the library's table of them (``core.library.SHIPPED``).

    python blender_scripts/make_presets.py            # write every preset whose file differs (atomically)
    python blender_scripts/make_presets.py --check    # write nothing; exit 1 if a shipped file differs or is missing

Each file is exactly ``library.preset_text(library.shipped_preset(NAME))``: a generator at its defaults or a fixed
preset; it is validated by the loader before it is written. Needs only numpy (no Blender).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: I001  (first: `import canned_animations` finds addon/, also under the blender binary)


from canned_animations.core import animation, library
from canned_animations.core.fileio import write_text_atomic

PRESETS_DIR = Path(__file__).resolve().parent.parent / "presets"


def expected_texts() -> dict[str, str]:
    """``{file name: text}`` of every shipped preset, each validated by the loader (a bad generator fails here)."""
    texts = {}
    for name in library.SHIPPED:
        data = library.shipped_preset(name)
        animation.from_dict(data, source=f"library.shipped_preset({name!r})")
        if data["name"] != name:
            raise ValueError(f"library.SHIPPED[{name!r}] makes a preset named {data['name']!r}")
        texts[f"{name}.json"] = library.preset_text(data)
    return texts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if a shipped file differs")
    parser.add_argument("--dir", type=Path, default=PRESETS_DIR, help=f"the presets folder (default {PRESETS_DIR})")
    args = parser.parse_args(bootstrap.script_argv(argv))
    stale = []
    for file_name, text in expected_texts().items():
        path = args.dir / file_name
        current = path.read_text(encoding="utf-8") if path.exists() else None
        if current == text:
            continue
        stale.append(file_name)
        if args.check:
            print(f"{path}: {'missing' if current is None else 'differs from its generator'}", file=sys.stderr)
        else:
            write_text_atomic(path, text, overwrite=True)
            print(f"wrote {path}")
    if args.check and stale:
        print(f"{len(stale)} preset(s) out of date; run python blender_scripts/make_presets.py", file=sys.stderr)
        return 1
    if not stale:
        print(f"all {len(library.SHIPPED)} presets up to date in {args.dir}")
    return 0


if __name__ == "__main__":
    bootstrap.exit_with(main())
