"""`make demo`: bake every shipped preset into --out-dir with every format (USD too, where this Blender writes it),
plots and previews, the asset library `canned_animations.blend`, one preview per generator of the library in
OUT/library/NAME.preview.png, and a short report of what the math did.

    python blender_scripts/demo.py --out-dir out [--no-pictures]
    python blender_scripts/demo.py --library-figures docs/figures/library     # only the gallery's previews

The generators' previews (docs/library.md's gallery) are contact sheets of each generator at its defaults (and of
each shipped timeline, presets/NAME.json), baked as
``bake_preset.py --generate NAME`` bakes it and rendered as its ``--preview`` renders (Workbench, 480x270); one
that stays in place (a spin, a pulse) as a strip of its poses side by side.

It replaces its own previous output (the demo folder is disposable) and ends by listing what it wrote. Blender's own
chatter (exporter and render logs, software-GL warnings) goes to OUT/bake.log; the progress lines stay on the
terminal.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: I001  (first: `import canned_animations` finds addon/, also under the blender binary)

import bake_all
import bake_preset as bp

from canned_animations.core import animation as anim
from canned_animations.core import motion
from canned_animations.core.fileio import write_text_atomic

HERE = Path(__file__).resolve().parent
#: The generators' previews: small, so that the gallery costs make demo little.
LIBRARY_PREVIEW_SIZE = (480, 270)
LIBRARY_PREVIEW_FRAMES = 8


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
            f"| {a.name} | {len(a.keys)} | {a.duration:.3f} | {frames} | {'yes' if a.closed else 'no'} | "
            f"{a.interpolating} | {a.approximating} | {distances['interpolating'].max():.2e} / "
            f"{distances['approximating'].max():.3f} | {c1}/{len(continuity)} |"
        )
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n", overwrite=True)
    return path


def picture_flags() -> list[str]:
    """The picture flags (bake_preset's outputs with a flag) this run can make; a note for each it cannot."""
    flags = []
    for output in (o for o in bp.OUTPUTS.values() if o.flag):
        missing = output.needs()
        if missing:
            print(f"demo: skipping {output.flag}: {missing}", file=sys.stderr)
        else:
            flags.append(output.flag)
    return flags


def usd_formats() -> list[str]:
    """``["usd"]`` when this Blender can write USD (its output record says what it needs), else [] and a note."""
    problem = bp.OUTPUTS["usd"].needs()
    if problem:
        print(f"demo: skipping usd: {problem}", file=sys.stderr)
        return []
    return ["usd"]


def render_library_figures(folder: Path) -> list[Path]:
    """One contact sheet per generator at its defaults and per shipped timeline, NAME.preview.png in ``folder``
    (replaced)."""
    from canned_animations.blender import preview
    from canned_animations.core import library
    from canned_animations.core.library import timelines

    jobs = [bp.load_generated(name, [], name=None) for name in library.GENERATORS]  # every check before Blender
    jobs += bp.load_presets([bp.REPO / "presets" / f"{name}.json" for name in timelines.TIMELINES])
    folder.mkdir(parents=True, exist_ok=True)
    bp.start_blender()
    written = []
    for job in jobs:
        bp.fresh_file()
        baked = bp.bake_job(job, key_mode="sampled", avatar=None)
        path = folder / f"{job.name}.preview.png"
        scene = baked.object.users_scene[0]
        layout = "strip" if preview.stays_in_place(scene, baked.object) else "path"  # a spin: its poses side by side
        sheet = {"frames": LIBRARY_PREVIEW_FRAMES, "resolution": LIBRARY_PREVIEW_SIZE, "layout": layout}
        preview.render_contact_sheet(scene, baked.object, path, overwrite=True, **sheet)
        written.append(path)
    return written


#: The lines of ours a child prints (progress, summaries, the one error line); the rest is Blender's chatter.
OUR_LINES = re.compile(r"^(\[\d+/\d+\] |\[library\] |bake_all\.py: |bake_preset\.py: |demo: )")


def run_child(command: list[str], log) -> int:
    """Run a script in a child process: our lines on the terminal, Blender's own output (exporter and render logs,
    software-GL warnings) to ``log``; its exit code."""
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) as proc:
        for line in proc.stdout:
            (sys.stdout if OUR_LINES.match(line) else log).write(line)
    return proc.returncode


def library_figures(folder: Path, log) -> int:
    """Render the generators' previews in a child process; its exit code."""
    return run_child(bootstrap.script_command(HERE / "demo.py", "--library-figures", folder), log)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo.py", description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("out"))
    parser.add_argument("--no-pictures", action="store_true", help="skip plots and preview renders (faster)")
    parser.add_argument(
        "--library-figures", type=Path, metavar="DIR", help="only render the generators' previews into DIR"
    )
    args = parser.parse_args(bootstrap.script_argv(argv))
    if args.library_figures is not None:
        t = time.perf_counter()
        written = render_library_figures(args.library_figures)
        seconds = time.perf_counter() - t
        print(f"demo: {len(written)} previews (generators, timelines) in {args.library_figures} ({seconds:.1f} s)")
        return 0
    args.out_dir.mkdir(parents=True, exist_ok=True)
    flags = [] if args.no_pictures else picture_flags()
    formats = ",".join((*bp.DEFAULT_FORMATS, *usd_formats()))
    command = bootstrap.script_command(HERE / "bake_all.py", "--out-dir", args.out_dir, "--library", "--force")
    command += ["--formats", formats]
    log_path = args.out_dir / "bake.log"
    with log_path.open("w", encoding="utf-8") as log:
        code = run_child(command + flags, log)
        if code == 0 and "--preview" in flags:  # the pictures are wanted and can be made
            code = library_figures(args.out_dir / "library", log)
    if code != 0:
        print(f"demo: a bake failed (exit {code}); Blender's output is in {log_path}", file=sys.stderr)
        return code
    report_path = report(args.out_dir)
    print(f"demo: wrote {args.out_dir}/ :")
    for path in sorted(args.out_dir.iterdir()):
        if path.is_file() and not path.name.startswith("."):
            print(f"  {path.name:48s} {path.stat().st_size / 1024:9.1f} KiB")
    previews = sorted((args.out_dir / "library").glob("*.preview.png"))
    if previews:
        print(f"  library/{'*.preview.png':40s} {len(previews)} previews (generators, shipped timelines)")
    print(f"demo: report: {report_path}; Blender's log: {log_path}")
    return 0


if __name__ == "__main__":
    bootstrap.exit_with(main())
