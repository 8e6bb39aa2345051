"""The README's pictures of the sidebar, taken in the real Blender window (``/work/shared/tools/real-blender``, a
1600x900 virtual screen) by ``blender_scripts/ui_check.py --shot``:

- ``docs/figures/sidebar.png``: one column per sub-panel of the Canned tab, each open and whole at the sidebar's
  default width with the others folded (clicks on their headers), side by side;
- ``docs/figures/marker_drag.png``: a key marker under the interactive move, Live on (``--shot --drag-marker``).

Run from the project root as root (the tool chroots), with PIL (``.venv``):

    .venv/bin/python tools/sidebar_figures.py [--only NAME ...] [--keep DIR]

``--keep DIR`` keeps the full-window shots there. One Blender window at a time: the shots run one after another.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image, ImageDraw, ImageFont

ROOT = Path(__file__).resolve().parents[1]
TOOL = "/work/shared/tools/real-blender"
SHOT_ARGS = ["--python", "/project/blender_scripts/ui_check.py"]
#: Seconds from Blender's start to the clicks: the shot's timers have baked and framed by then.
WAIT_S = 15

#: Where each sub-panel's header is, in screen pixels, once every sub-panel above it is folded (26 px a header):
#: the x of the header labels and each header's y.
HEADER_X = 1400
FOLDED_Y = {
    "About": 130,
    "Avatar": 156,
    "Key Frames": 182,
    "Curves": 208,
    "Guides": 234,
    "Bake": 260,
    "Library": 286,
    "Apply to Selected": 312,
}
#: The sub-panels open when Blender starts (About and Apply to Selected start folded); clicked top to bottom, each
#: click folds one and leaves the next header at its folded place.
OPEN_AT_START = ("Avatar", "Key Frames", "Curves", "Guides", "Bake", "Library")


def clicks_opening(panel: str, *then_y: int) -> str:
    """The CLICKS that fold every sub-panel, open ``panel``, then click the headers at ``then_y`` (its own
    sub-panels)."""
    ys = [FOLDED_Y[p] for p in OPEN_AT_START] + [FOLDED_Y[panel], *then_y]
    return " ".join(f"{HEADER_X},{y}" for y in ys)


#: The sheet's columns: caption -> CLICKS. Key Frames' own sub-panels (Key N, open at start, and Segment, Tangent,
#: TCB at y 659 under it) do not fit both open (956 px): one column each, the other folded (Key N's header at 369).
SIDEBAR_SHOTS = {
    "About": clicks_opening("About"),
    "Avatar": clicks_opening("Avatar"),
    "Key Frames, Key 2": clicks_opening("Key Frames"),
    "Key Frames, Segment": clicks_opening("Key Frames", 369, 395),
    "Curves, Follow Path": clicks_opening("Curves", 486),
    "Guides": clicks_opening("Guides"),
    "Bake": clicks_opening("Bake"),
    "Library": clicks_opening("Library"),
    "Apply to Selected": clicks_opening("Apply to Selected"),
}
#: The sidebar column of a 1600x900 shot (its left edge a little into the viewport) and the sheet's layout.
CROP_X0 = 1300
COLUMNS = 5
CAPTION_H = 30
NOTE = (
    "Blender 5.2, the 1600 x 900 window,\nthe sidebar at its default width:\neach column one sub-panel open,\n"
    "the others folded by clicks\non their headers\n(tools/sidebar_figures.py)"
)


def shoot(out: Path, clicks: str, *options: str) -> Image.Image:
    """A screenshot of the real Blender window after ``clicks``, from ``ui_check.py -- --shot OPTIONS``."""
    env = {**os.environ, "CLICKS": clicks}
    command = [TOOL, "shot", str(out), str(WAIT_S), *SHOT_ARGS, "--", "--shot", *options]
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0 or not out.exists():
        sys.exit(f"real-blender shot failed ({done.returncode}):\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    print("\n".join(line for line in done.stdout.splitlines() if "ui_check" in line or "screenshot" in line))
    return Image.open(out).convert("RGB")


def captioned(shot: Image.Image, caption: str, font) -> Image.Image:
    column = Image.new("RGB", (shot.width - CROP_X0, shot.height + CAPTION_H), (24, 24, 24))
    column.paste(shot.crop((CROP_X0, 0, shot.width, shot.height)), (0, CAPTION_H))
    ImageDraw.Draw(column).text((10, 6), caption, fill=(235, 235, 235), font=font)
    return column


def sheet(columns: list[Image.Image], font) -> Image.Image:
    """The columns in rows of :data:`COLUMNS`, the note in the first free cell (or a row of its own)."""
    width, height = columns[0].size
    rows = len(columns) // COLUMNS + 1
    out = Image.new("RGB", (COLUMNS * width, rows * height), (24, 24, 24))
    for i, column in enumerate(columns):
        out.paste(column, ((i % COLUMNS) * width, (i // COLUMNS) * height))
    cell = len(columns)
    ImageDraw.Draw(out).multiline_text(
        ((cell % COLUMNS) * width + 14, (cell // COLUMNS) * height + 60), NOTE, fill=(200, 200, 200), font=font
    )
    return out.crop((0, 0, out.width, (cell // COLUMNS + 1) * height))


def save_small(image: Image.Image, path: Path) -> None:
    """A UI screenshot in 256 colours (no visible loss on flat UI colours, a third of the bytes)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    image.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    print(f"{path.relative_to(ROOT)}: {image.width}x{image.height}, {path.stat().st_size // 1024} KiB")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", choices=["sidebar", "marker_drag"], default=["sidebar", "marker_drag"])
    parser.add_argument("--keep", type=Path, help="keep the full-window shots in this folder")
    args = parser.parse_args(argv)
    font = ImageFont.load_default(size=17)
    with tempfile.TemporaryDirectory() as scratch:
        shots = args.keep or Path(scratch)
        shots.mkdir(parents=True, exist_ok=True)
        if "sidebar" in args.only:
            columns = []
            for caption, clicks in SIDEBAR_SHOTS.items():
                shot = shoot(shots / f"{caption.replace(', ', '_').replace(' ', '_').lower()}.png", clicks, "--guides")
                columns.append(captioned(shot, caption, font))
            save_small(sheet(columns, font), ROOT / "docs" / "figures" / "sidebar.png")
        if "marker_drag" in args.only:
            shot = shoot(shots / "marker_drag.png", "", "--drag-marker")
            save_small(shot, ROOT / "docs" / "figures" / "marker_drag.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
