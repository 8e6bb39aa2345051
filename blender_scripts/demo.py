"""`make demo`: bake every shipped preset into --out-dir with every format (and plots and previews where
available), the asset library `canned_animations.blend`, and a short report of what the math did.

    python blender_scripts/demo.py --out-dir out

It replaces its own previous output (the demo folder is disposable) and ends by listing what it wrote.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import bake_all  # noqa: E402
import bake_preset as bp  # noqa: E402


def report(out_dir: Path) -> Path:
    """A markdown table per preset: keys, length, and how far each animation passes from its keys."""
    bp.package()
    from canned_animations.core import animation as anim
    from canned_animations.core.fileio import write_text_atomic

    lines = [
        "# Canned Animations demo report",
        "",
        "| preset | keys | length (s) | frames | loop | through (interpolating) | near (approximating) | "
        "max key distance, interpolating / approximating (m) | junctions C1 (interp.) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for path in bake_all.preset_files(bp.REPO / "presets"):
        a = anim.load(path)
        distances = anim.key_distances(a)
        curves = anim.position_curves(a)
        continuity = curves["interpolating"].continuity() if hasattr(curves["interpolating"], "continuity") else []
        c1 = sum(1 for j in continuity if j.velocity_jump < 1e-6)
        frames = len(anim.frames_of(a)[0])
        lines.append(
            f"| {a.name} | {len(a.keys)} | {a.duration:.3f} | {frames} | {'yes' if a.loop else 'no'} | "
            f"{a.interpolating} | {a.approximating} | {distances['interpolating'].max():.2e} / "
            f"{distances['approximating'].max():.3f} | {c1}/{len(continuity)} |"
        )
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n", overwrite=True)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo.py", description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("out"))
    parser.add_argument("--no-pictures", action="store_true", help="skip plots and preview renders (faster)")
    args = parser.parse_args(argv)
    extra = [] if args.no_pictures else [flag for flag in ("--plots", "--preview") if flag in _supported_flags()]
    code = bake_all.main(["--out-dir", str(args.out_dir), "--library", "--force", *extra])
    if code != 0:
        return code
    report_path = report(args.out_dir)
    print(f"demo: wrote {args.out_dir}/ :")
    for path in sorted(args.out_dir.iterdir()):
        if path.is_file() and not path.name.startswith("."):
            print(f"  {path.name:48s} {path.stat().st_size / 1024:9.1f} KiB")
    print(f"demo: report: {report_path}")
    return 0


def _supported_flags() -> set[str]:
    parser = bake_all.build_parser()
    return {option for action in parser._actions for option in action.option_strings}


if __name__ == "__main__":
    bp.exit_with(main())
