"""`make demo`: bake every shipped preset into --out-dir with every format (USD too, where this Blender writes it),
plots and previews, the asset library `canned_animations.blend`, and a short report of what the math did.

    python blender_scripts/demo.py --out-dir out [--no-pictures]

It replaces its own previous output (the demo folder is disposable) and ends by listing what it wrote. Blender's own
chatter (exporter and render logs, software-GL warnings) goes to OUT/bake.log; the progress lines stay on the
terminal.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
from pathlib import Path

import bake_all
import bake_preset as bp
import bootstrap  # noqa: F401, I001  (first: `import canned_animations` finds addon/, also under the blender binary)

from canned_animations.core import animation as anim
from canned_animations.core import motion
from canned_animations.core.fileio import write_text_atomic

HERE = Path(__file__).resolve().parent


def report(out_dir: Path) -> Path:
    """A markdown table per preset: keys, length, and how far each animation passes from its keys."""
    lines = [
        "# Canned Animations demo report",
        "",
        "| preset | keys | length (s) | frames | loop | through (interpolating) | near (approximating) | "
        "max key distance, interpolating / approximating (m) | C1 junctions (interpolating) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for path in bake_all.preset_files(bp.REPO / "presets"):
        a = anim.load(path)
        compiled = motion.compile(a)
        distances = compiled.key_distances()
        continuity = compiled.curves["interpolating"].continuity()
        c1 = sum(1 for j in continuity if j.velocity_jump < 1e-6)
        frames = len(motion.frames_of(a)[0])
        lines.append(
            f"| {a.name} | {len(a.keys)} | {a.duration:.3f} | {frames} | {'yes' if a.loop else 'no'} | "
            f"{a.interpolating} | {a.approximating} | {distances['interpolating'].max():.2e} / "
            f"{distances['approximating'].max():.3f} | {c1}/{len(continuity)} |"
        )
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n", overwrite=True)
    return path


def picture_flags() -> list[str]:
    """The picture flags whose libraries are installed (bake_preset.EXTRA_OUTPUTS says which need what)."""
    flags = []
    for output, modules in bp.EXTRA_OUTPUTS.items():
        missing = [m for m in modules if importlib.util.find_spec(m) is None]
        if missing:
            print(
                f"demo: skipping --{output}: {', '.join(missing)} not installed (pip install '.[plots]')",
                file=sys.stderr,
            )
        else:
            flags.append(f"--{output}")
    return flags


def usd_formats() -> list[str]:
    """``["usd"]`` when this Blender can write USD (bake_preset.FORMAT_NEEDS says what it needs), else [] and a note."""
    problem = bp.FORMAT_NEEDS["usd"]()
    if problem:
        print(f"demo: skipping usd: {problem}", file=sys.stderr)
        return []
    return ["usd"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo.py", description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("out"))
    parser.add_argument("--no-pictures", action="store_true", help="skip plots and preview renders (faster)")
    args = parser.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    flags = [] if args.no_pictures else picture_flags()
    formats = ",".join((*bp.DEFAULT_FORMATS, *usd_formats()))
    command = [sys.executable, str(HERE / "bake_all.py"), "--out-dir", str(args.out_dir), "--library", "--force"]
    command += ["--formats", formats]
    log_path = args.out_dir / "bake.log"
    with log_path.open("w", encoding="utf-8") as log:
        # Progress lines (stderr) stay on the terminal; the software GL's harmless "EGL Error" lines join the log.
        with subprocess.Popen(command + flags, stdout=log, stderr=subprocess.PIPE, text=True) as proc:
            for line in proc.stderr:
                (log if line.startswith("EGL Error") else sys.stderr).write(line)
        code = proc.returncode
    if code != 0:
        print(f"demo: bake_all.py failed (exit {code}); Blender's output is in {log_path}", file=sys.stderr)
        return code
    report_path = report(args.out_dir)
    print(f"demo: wrote {args.out_dir}/ :")
    for path in sorted(args.out_dir.iterdir()):
        if path.is_file() and not path.name.startswith("."):
            print(f"  {path.name:48s} {path.stat().st_size / 1024:9.1f} KiB")
    print(f"demo: report: {report_path}; Blender's log: {log_path}")
    return 0


if __name__ == "__main__":
    bp.exit_with(main())
