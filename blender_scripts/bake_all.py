"""Bake every shipped preset (``presets/*.json`` but the JSON Schema) into --out-dir; with --library also one
``canned_animations.blend`` holding every preset's avatar and both actions as assets.

    python blender_scripts/bake_all.py --out-dir DIR [--library] [--presets-dir presets]
        [--formats blend,fbx,glb,csv] [--avatar cube|sphere] [--key-mode sampled|exact] [--force]
    blender --background --python blender_scripts/bake_all.py -- \
        --out-dir DIR --library

Same checks, progress lines and exit codes as bake_preset.py, whose code this is.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: I001  (first: `import canned_animations` finds addon/, also under the blender binary)

import bake_preset as bp

from canned_animations.core.animation import preset_files as presets_in

PROG = "bake_all.py"
LIBRARY_NAME = "canned_animations.blend"


def build_parser():
    parser = bp.Parser(prog=PROG, description="Bake every shipped preset; optionally one asset library .blend.")
    parser.add_argument(
        "--presets-dir", type=Path, default=bp.REPO / "presets", help="folder of presets (default: presets/)"
    )
    parser.add_argument("--library", action="store_true", help=f"also write {LIBRARY_NAME} with every preset")
    bp.add_arguments(parser)
    return parser


def preset_files(folder: Path) -> list[Path]:
    if not folder.is_dir():
        raise bp.BadInput(f"{folder}: --presets-dir: not a folder")
    files = presets_in(folder)
    if not files:
        raise bp.BadInput(f"{folder}: --presets-dir: no preset (*.json) in it")
    return files


def write_library(jobs: list[bp.Job], path: Path, *, key_mode: str, avatar: str | None, force: bool) -> int:
    """Bake every preset side by side into one fresh file and save it with all actions marked as assets."""
    from canned_animations.blender import export  # bpy: imported once the presets are checked

    t = time.perf_counter()
    bp.fresh_file()
    actions = []
    for job in jobs:
        baked = bp.bake_job(job, key_mode=key_mode, avatar=avatar)
        actions.extend(baked.actions.values())
    export.save_blend(path, overwrite=force, actions=actions)
    bp.log(
        f"[library] {LIBRARY_NAME} library {time.perf_counter() - t:.3f} s: {len(actions)} actions, {len(jobs)} avatars"
    )
    return 1


def main(argv: Sequence[str] | None = None) -> int:
    bp.PROG = PROG  # messages name the script the user ran

    def body():
        args = build_parser().parse_args(bootstrap.script_argv(argv))
        jobs = bp.load_presets(preset_files(args.presets_dir))
        library = args.out_dir / LIBRARY_NAME
        extra = [(library, "--library")] if args.library else []
        bp.plan(jobs, args.out_dir, args.formats, force=args.force, extra=extra)
        files = bp.run_jobs(jobs, args)
        if args.library:
            files += write_library(jobs, library, key_mode=args.key_mode, avatar=args.avatar, force=args.force)
        return f"{len(jobs)} preset(s), {files} file(s) in {args.out_dir}"

    return bp.guarded(body, argv)


if __name__ == "__main__":
    bootstrap.exit_with(main())
