"""Bake canned-animation presets headless and save them for later use: .blend assets, Unity .fbx, .glb, CSV, USD.

    python blender_scripts/bake_preset.py PRESET.json [PRESET.json ...] --out-dir DIR
        [--formats blend,fbx,glb,csv,usd] [--avatar cube|sphere] [--key-mode sampled|exact] [--nla] [--force]
    blender --background --python blender_scripts/bake_preset.py -- \
        PRESET.json ... --out-dir DIR
    python blender_scripts/bake_preset.py --from-blend FILE.blend --objects NAME [--write-preset PATH] [--out-dir DIR]
    python blender_scripts/bake_preset.py --generate GENERATOR [--param NAME=VALUE ...] [--name NAME]
        [--write-preset PATH] [--out-dir DIR]
    python blender_scripts/bake_preset.py --list-generators

``--generate`` takes the place of the preset files: the preset a generator of the library makes (core.library, see
docs/library.md; ``--param`` sets its parameters, the others keep their defaults; the name is the generator's unless
``--name`` gives one), baked exactly as that preset's file would be. ``--list-generators`` prints every generator with
its parameters (unit, default, range) to stdout. ``--write-preset PATH`` writes the generated preset, keys and all,
for further editing (alone it needs no ``--out-dir`` and bakes nothing).

``--from-blend`` makes one more preset from the keys of object NAME's action in FILE.blend (its location, rotation
and scale keys, see canned_animations.blender.from_action; the file is only read): ``--write-preset`` writes it as a
preset file, ``--out-dir`` bakes it like the others (one of the two, or both).
    python blender_scripts/bake_preset.py PRESET.json --apply-to FILE.blend --objects NAME [NAME ...] --out-dir DIR
        [--relative | --layer combine|replace [--start S]] [--stagger S] [--stagger-order name|distance]
        [--random-offset S --seed N]

``--apply-to`` puts the preset's animation onto the named objects of FILE.blend (any kind: meshes, empties,
curves, armatures) instead of an avatar, as ``canned_animations.blender.apply`` does: both variants, each object's
previous action kept; DIR/NAME.blend is the file with the animation applied (never the input file itself) and
NAME.interpolating.fbx, NAME.approximating.fbx and NAME.glb hold the mesh objects among them (formats blend, fbx,
glb). The .glb has one clip per variant with every mesh in it, NAME.interpolating and NAME.approximating, as a
single bake's; each .fbx has one take, named so too, in which every mesh moves as in the saved .blend (its stagger
kept, key times in the scene's frames; see docs/apply.md). ``--layer combine|replace`` keeps each object's own
action (moved onto the NLA track canim.base) and layers the animation on a strip above it from the scene's first
frame (``--start`` seconds; each object its stagger later): the .glb and .fbx hold what Blender evaluates, base and
layer (canned_animations.blender.nla.apply_as_layer). With ``--generate``, ``--write-preset``
also writes the generated preset (once the file's objects are found and the animation applied).

Per preset NAME: NAME.blend, NAME.fbx, NAME.glb, NAME.interpolating.csv, NAME.approximating.csv; with --formats usd
also NAME.usdc (both animations as its variant set ``animation``, see docs/engines.md). Every preset is validated and
every target path checked before anything is written, so bad input leaves the output folder as it was. Progress goes
to stdout, one line per preset and stage: ``[i/n] NAME STAGE SECONDS s: detail`` (benchmarks parse it), with
whatever Blender itself prints; stderr holds only the one line of a refusal or a failure.

Exit codes: 0 done; 2 bad input (invalid preset, unknown option, an output exists without --force, a format this
Blender cannot write: the message names what to install), with one message naming file, field and reason; 1 any other
failure (a full disk, a writer that broke), with one line naming what failed and the log file that holds the traceback
(``--debug`` prints it instead). Every file is checked whole before it gets its final name, so a failed run never
replaces a good file with a worse one.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import os
import re
import stat
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the blender binary puts no script folder on sys.path
import bootstrap  # noqa: I001  (first: `import canned_animations` finds addon/, also under the blender binary)


from canned_animations.core import animation as core_animation
from canned_animations.core import library as core_library
from canned_animations.core import limits as core_limits
from canned_animations.core import motion as core_motion
from canned_animations.core import placement as core_placement
from canned_animations.formats.samples_csv import write_csv

T0 = time.perf_counter()
REPO = Path(__file__).resolve().parents[1]
PROG = "bake_preset.py"
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
VARIANTS = core_animation.VARIANTS


class BadInput(Exception):
    """Refused input: the message names file, field and reason; exit code 2."""


# --------------------------------------------------------------------------------------------------------------------
# Outputs: one record per output format (its name, files, writer, what it needs, its flag), in OUTPUTS. plan() checks
# their targets, run_job() calls their writers; a new output is one more record.


def _nothing_missing() -> str | None:
    return None


@dataclass(frozen=True)
class Output:
    name: str  # its --formats word (or, with a flag, the flag's name)
    suffixes: tuple[str, ...]  # one file per suffix: NAME + suffix
    write: Callable  # write(baked, targets: dict[suffix, Path], overwrite: bool, args) -> str (a detail for the log)
    #: what this run lacks to write it (None: nothing), asked when it is requested: refused before anything is baked
    needs: Callable[[], str | None] = _nothing_missing
    flag: str | None = None  # asked for by its own flag (--plots) rather than by --formats
    help: str = ""  # the flag's help
    default: bool = False  # written when --formats is not given
    #: --apply-to's writer, apply_write(run: AppliedRun, targets) -> str, and its files (None: not with --apply-to)
    apply_write: Callable | None = None
    apply_suffixes: tuple[str, ...] | None = None


# The Blender layers are imported where they are used: importing bpy takes most of a second, and bad input is refused
# before that (start_blender logs when Blender is ready).


def _write_blend(baked, targets, overwrite, _args):
    from canned_animations.blender import export

    (path,) = targets.values()
    export.save_blend(path, overwrite=overwrite, actions=list(baked.actions.values()))
    return f"{path.name} ({len(baked.actions)} action assets)"


def _write_fbx(baked, targets, overwrite, _args):
    from canned_animations.blender import export

    (path,) = targets.values()
    export.export_fbx(path, [baked.object], overwrite=overwrite)
    return path.name


def _write_glb(baked, targets, overwrite, _args):
    from canned_animations.blender import export

    (path,) = targets.values()
    # the clips from the motion (what the bake keyed); --key-mode exact: location and scale from its curves
    export.export_glb(
        path,
        [baked.object],
        overwrite=overwrite,
        fps=baked.animation.fps,
        motions={baked.object.name: baked.motion},
        exact=baked.key_mode == "exact",
    )
    return path.name


def _write_csv(baked, targets, overwrite, _args):
    for variant in VARIANTS:
        write_csv(baked.samples[variant], targets[f".{variant}.csv"], overwrite=overwrite)
    return ", ".join(p.name for p in targets.values())


def _write_usd(baked, targets, overwrite, _args):
    from canned_animations.blender import usd_export

    (path,) = targets.values()
    usd_export.export_usd(
        path, [baked.object], overwrite=overwrite, fps=baked.animation.fps, frame_range=baked.frame_range
    )
    return f"{path.name} (variant set {usd_export.VARIANT_SET}: {', '.join(usd_export.VARIANTS)})"


def _usd_missing() -> str | None:
    try:
        from canned_animations.blender import usd_export  # imports bpy (the slow part), only when usd is asked for
    except ImportError as exc:
        return f"needs Blender's bpy module ({exc})"
    return usd_export.missing()


def _write_plots(baked, targets, overwrite, _args):
    from canned_animations.viz import plots

    (path,) = targets.values()
    plots.plot_sheet(baked.motion, path, overwrite=overwrite)
    return path.name


def _write_preview(baked, targets, overwrite, args):
    from canned_animations.blender import preview

    scene = baked.object.users_scene[0]
    sheet = {"resolution": args.preview_size} if args.preview_size else {}
    gif = {"resolution": args.gif_size} if args.gif_size else {}
    preview.render_contact_sheet(
        scene, baked.object, targets[".preview.png"], frames=args.preview_frames, overwrite=overwrite, **sheet
    )
    preview.render_gif(
        scene,
        baked.object,
        targets[".gif"],
        step=args.gif_step,
        loop=baked.animation.closed,
        overwrite=overwrite,
        **gif,
    )
    return ", ".join(p.name for p in targets.values())


@dataclass
class AppliedRun:
    """What an apply's writers share: the result, its job, the file's named objects and --force."""

    applied: object  # canned_animations.blender.apply.ApplyResult
    job: Job
    objects: list
    force: bool

    @property
    def meshes(self) -> list:
        return [o for o in self.objects if o.type == "MESH"]

    @property
    def actions(self) -> list:
        return [a for per in self.applied.actions.values() for a in per.values()]


def _apply_blend(run: AppliedRun, paths: dict) -> str:
    from canned_animations.blender import export

    return export.save_blend(paths[".blend"], overwrite=run.force, actions=run.actions, objects=run.objects).name


def _apply_glb(run: AppliedRun, paths: dict) -> str:
    """One glTF clip per variant with every mesh in it, named as a single bake's (NAME.interpolating): an engine
    plays the staggered group as one clip, written from the poses the apply keyed (each mesh on its own frames)."""
    from canned_animations.blender import apply, export

    fps = apply.scene_fps(run.meshes[0].users_scene[0])
    clips = export.applied_clips(run.applied, run.meshes, fps=fps)
    return export.export_glb(paths[".glb"], run.meshes, overwrite=run.force, clips=clips).name


def _apply_fbx(run: AppliedRun, paths: dict) -> str:
    """NAME.<variant>.fbx: one take per file, NAME.<variant> as a single bake's, in which every mesh plays its own
    action of that variant (its stagger kept, key times in the scene's frames / fps)."""
    from canned_animations.blender import export

    for variant in VARIANTS:
        playing = {o.name: run.applied.actions[o.name][variant] for o in run.meshes}
        take = run.job.animation.action_name(variant)
        export.export_fbx_take(paths[f".{variant}.fbx"], run.meshes, actions=playing, take=take, overwrite=run.force)
    return ", ".join(p.name for p in paths.values())


def _modules_missing(*modules: str):
    """A ``needs`` function: the Python modules of ``modules`` this run cannot import, named for pip."""

    def missing() -> str | None:
        absent = [m for m in modules if importlib.util.find_spec(m) is None]
        return f"needs {', '.join(absent)} (pip install matplotlib pillow)" if absent else None

    return missing


#: An apply's .fbx: one file per variant, each one take of the whole group (Blender's FBX exporter writes a group's
#: objects together only in its one scene take; its other modes give each object a take of its own).
APPLY_FBX = tuple(f".{v}.fbx" for v in VARIANTS)


def _outputs() -> dict[str, Output]:
    """Every output, one record each."""
    records = (
        Output("blend", (".blend",), _write_blend, default=True, apply_write=_apply_blend),
        Output("fbx", (".fbx",), _write_fbx, default=True, apply_write=_apply_fbx, apply_suffixes=APPLY_FBX),
        Output("glb", (".glb",), _write_glb, default=True, apply_write=_apply_glb),
        Output("csv", tuple(f".{v}.csv" for v in VARIANTS), _write_csv, default=True),
        Output("usd", (".usdc",), _write_usd, needs=_usd_missing),  # both animations: the variant set "animation"
        Output(
            "plots",
            (".plots.png",),
            _write_plots,
            needs=_modules_missing("matplotlib", "PIL"),
            flag="--plots",
            help="also write NAME.plots.png (matplotlib)",
        ),
        Output(
            "preview",
            (".preview.png", ".gif"),
            _write_preview,
            needs=_modules_missing("PIL"),
            flag="--preview",
            help="also write NAME.preview.png and NAME.gif (Workbench)",
        ),
    )
    return {output.name: output for output in records}


OUTPUTS: dict[str, Output] = _outputs()
#: What a run without --formats writes; what --apply-to writes.
DEFAULT_FORMATS = tuple(name for name, output in OUTPUTS.items() if output.default)
APPLY_FORMATS = tuple(name for name, output in OUTPUTS.items() if output.apply_write is not None)


def _whole_number(text: str, *, minimum: int, words: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"{value} must be {words}")
    return value


def _positive_int(text: str) -> int:
    return _whole_number(text, minimum=1, words="at least 1")


def _size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"(\d+)x(\d+)", text.strip().lower())
    if not match or not (16 <= int(match[1]) <= 4096 and 16 <= int(match[2]) <= 4096):
        raise argparse.ArgumentTypeError(f"{text!r} must be WIDTHxHEIGHT, each 16 to 4096 pixels (e.g. 640x360)")
    return int(match[1]), int(match[2])


class _AddOutput(argparse.Action):
    """``--plots`` / ``--preview``: add the output to the formats (before or after --formats), if it can be made."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        missing = OUTPUTS[self.dest].needs()
        if missing:
            parser.error(f"{option_string} {missing}")
        namespace.extra_outputs = (*namespace.extra_outputs, self.dest)
        namespace.formats = tuple(dict.fromkeys((*namespace.formats, self.dest)))


class _SetFormats(argparse.Action):
    """``--formats``: the words given, plus any output a flag before it added."""

    def __call__(self, parser, namespace, values, option_string=None):
        namespace.formats = tuple(dict.fromkeys((*values, *namespace.extra_outputs)))


# --------------------------------------------------------------------------------------------------------------------
# Arguments


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's default prints the whole usage first)
        raise BadInput(f"{message} (see --help)")


def _formats(text: str) -> tuple[str, ...]:
    words = [w.strip() for w in text.split(",") if w.strip()]
    unknown = [w for w in words if w not in OUTPUTS]
    if unknown or not words:
        raise argparse.ArgumentTypeError(
            f"unknown format {', '.join(unknown) or '(none given)'}; choose from {','.join(OUTPUTS)}"
        )
    for word in words:
        problem = OUTPUTS[word].needs()
        if problem:
            raise argparse.ArgumentTypeError(f"{word}: {problem}")
    return tuple(dict.fromkeys(words))


#: Blender's longest file path (FILE_MAX is 1024 bytes with the terminating zero); a file name's longest part.
MAX_PATH_BYTES, MAX_NAME_BYTES = 1023, 255
#: The longest name we write in --out-dir: a temporary (".canim-PID-" stem[:40] ".XXXXXXXX.tmp" suffix) and Blender's
#: own temporary beside it ("@").
LONGEST_OUTPUT_NAME = len(".canim-4194304-") + 40 + len(".xxxxxxxx.tmp.approximating.csv@")


def _out_dir(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError("is empty; give a folder (use . for the current one)")
    path = Path(text)
    longest = len(os.fsencode(os.path.abspath(path))) + 1 + LONGEST_OUTPUT_NAME
    if longest > MAX_PATH_BYTES:
        raise argparse.ArgumentTypeError(
            f"{text[:60]}…: too long: its files' paths would be {longest} bytes, Blender holds {MAX_PATH_BYTES}"
        )
    if any(len(os.fsencode(part)) > MAX_NAME_BYTES for part in path.parts):
        raise argparse.ArgumentTypeError(f"{text[:60]}…: a folder name is longer than {MAX_NAME_BYTES} bytes")
    return path


def add_arguments(parser: argparse.ArgumentParser, *, out_dir_required: bool = True) -> None:
    """The options both scripts share."""
    parser.add_argument(
        "--out-dir", required=out_dir_required, type=_out_dir, help="folder for the files (created if missing)"
    )
    parser.add_argument(
        "--formats",
        type=_formats,
        action=_SetFormats,
        default=DEFAULT_FORMATS,
        help=f"comma list of {','.join(OUTPUTS)} (default: {','.join(DEFAULT_FORMATS)})",
    )
    parser.set_defaults(extra_outputs=())
    for output in (o for o in OUTPUTS.values() if o.flag):
        parser.add_argument(output.flag, dest=output.name, action=_AddOutput, help=output.help)
    parser.add_argument("--preview-frames", type=_positive_int, default=8, help="avatars on the contact sheet (8)")
    parser.add_argument("--preview-size", type=_size, help="contact sheet WIDTHxHEIGHT in pixels (640x360)")
    parser.add_argument("--gif-size", type=_size, help="GIF WIDTHxHEIGHT in pixels (320x180)")
    parser.add_argument("--gif-step", type=_positive_int, help="render every N-th frame into the GIF (auto: 2 or more)")
    parser.add_argument("--avatar", choices=("cube", "sphere"), help="avatar shape (default: the preset's)")
    parser.add_argument("--key-mode", choices=("sampled", "exact"), default="sampled", help="how keys are written")
    parser.add_argument("--force", action="store_true", help="replace existing output files")
    parser.add_argument("--debug", action="store_true", help="on a failure, print the traceback (else: to a log)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog=PROG, description="Bake canned-animation presets and save them (.blend, .fbx, .glb, CSV).")
    parser.add_argument("presets", nargs="*", type=Path, metavar="PRESET.json")
    add_arguments(parser, out_dir_required=False)  # --write-preset alone writes no outputs
    parser.add_argument(
        "--nla", action="store_true", help="a timeline preset's clips as NLA strips in the .blend (one track each)"
    )
    add_from_blend_arguments(parser)
    add_generate_arguments(parser)
    add_apply_arguments(parser)
    return parser


# --------------------------------------------------------------------------------------------------------------------
# Planning: everything checked before anything is written


@dataclass
class Job:
    source: Path
    motion: core_motion.Motion  # compiled while checking the preset; the bake and every writer use it
    samples: dict  # variant -> core Samples, made while checking the preset and used by the bake
    targets: dict[str, dict[str, Path]] = field(default_factory=dict)  # output name -> suffix -> path

    @property
    def animation(self) -> core_animation.Animation:
        return self.motion.animation

    @property
    def name(self) -> str:
        return self.animation.name

    def paths(self) -> list[Path]:
        return [p for per in self.targets.values() for p in per.values()]


def load_presets(paths: Sequence[Path]) -> list[Job]:
    jobs, seen = [], {}
    for path in paths:
        if core_animation.is_json_schema(path):  # `presets/*.json` also matches presets/schema.json: skip it, say so
            log(f"{PROG}: skipping {path}: a JSON Schema, not a preset")
            continue
        try:
            anim = core_animation.load(path)
        except core_animation.PresetError as exc:
            raise BadInput(str(exc)) from None
        except (ValueError, OSError) as exc:  # anything else the loader lets through is still bad input
            raise BadInput(f"{path}: {exc}") from None
        if anim.name in seen:
            if Path(path).resolve() == Path(seen[anim.name]).resolve():
                raise BadInput(f"{path}: given twice")
            raise BadInput(
                f"{path}: name: {anim.name!r} is also the name of {seen[anim.name]}; their files would clash"
            )
        seen[anim.name] = path
        jobs.append(_sampled_job(path, anim))  # sampled now: nothing is written for a run a later preset stops
    if not jobs:
        raise BadInput(f"{', '.join(map(str, paths))}: no preset among the files given")
    return jobs


# --------------------------------------------------------------------------------------------------------------------
# --from-blend: a preset from the keys of an object's action in a .blend file


def add_from_blend_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--from-blend", type=Path, metavar="FILE.blend", help="a preset from an object's action")
    parser.add_argument(
        "--objects",
        nargs="+",
        metavar="NAME",
        help="the object of --from-blend (exactly one) or the objects of --apply-to",
    )
    parser.add_argument(
        "--write-preset", type=Path, metavar="PATH", help="write the --from-blend or --generate preset there"
    )


#: Objects a refusal lists at most.
LISTED_OBJECTS = 20


def check_sources(args) -> None:
    """What the arguments ask for makes sense together (before anything is read)."""
    # --objects also names the targets of --apply-to where that exists (getattr: the option may not be there).
    if args.objects and args.from_blend is None and getattr(args, "apply_to", None) is None:
        raise BadInput("--objects: names the object of --from-blend FILE.blend (see --help)")
    if args.from_blend is not None and len(args.objects or ()) != 1:
        given = ", ".join(args.objects or ()) or "none"
        raise BadInput(f"{args.from_blend}: --from-blend: give exactly one object with --objects NAME (got: {given})")
    check_option_needs(args)
    check_generate(args)
    if args.write_preset is not None and args.from_blend is None and args.generate is None:
        raise BadInput(
            f"{args.write_preset}: --write-preset: writes the preset --from-blend makes (or --generate); give one"
        )
    if not args.presets and args.from_blend is None and args.generate is None:
        raise BadInput(
            "give PRESET.json files, --generate GENERATOR, or --from-blend FILE.blend --objects NAME (see --help)"
        )
    if args.out_dir is None and args.write_preset is None:
        raise BadInput("--out-dir: required (or --write-preset PATH to write only the made preset)")
    if args.write_preset is not None:
        parent = args.write_preset.parent
        made = args.out_dir is not None and parent.resolve() == args.out_dir.resolve()  # plan() makes --out-dir
        if not (parent.is_dir() or made or args.write_preset.is_dir()):
            raise BadInput(f"{args.write_preset}: --write-preset: the folder {args.write_preset.parent} does not exist")
        check_replaceable(args.write_preset, "--write-preset", force=args.force)


def planned_extra(args) -> list[tuple[Path, str]]:
    """The files a run writes beside its outputs: --write-preset's."""
    return [(args.write_preset, "--write-preset")] if args.write_preset is not None else []


def read_inputs(args) -> list[tuple[Path, str]]:
    """The files a run reads (never written): the preset files, --from-blend's and --apply-to's."""
    inputs = [(p, "PRESET.json") for p in args.presets]
    inputs += [(path, option) for path, option in ((args.from_blend, "--from-blend"), (args.apply_to, "--apply-to"))]
    return [(path, option) for path, option in inputs if path is not None]


def load_from_blend(path: Path, name: str) -> Job:
    """The job of ``--from-blend FILE --objects NAME``: the keys of NAME's action in FILE (opened, never saved)."""
    if not path.is_file():
        raise BadInput(f"{path}: --from-blend: {'not a regular file' if path.exists() else 'no such file'}")
    import bpy

    from canned_animations.blender import from_action

    open_blend(path, "--from-blend")
    obj = bpy.data.objects.get(name)
    if obj is None or from_action.object_action(obj) is None:
        listed = [o.name for o in bpy.data.objects if obj is None or from_action.object_action(o) is not None]
        what = f"no object {name!r} in the file" if obj is None else f"{name} has no action"
        kind = "its objects" if obj is None else "objects with an action"
        raise BadInput(f"{path}: --objects: {what} ({kind}: {_listed(listed)})")
    scene = obj.users_scene[0] if obj.users_scene else bpy.context.scene
    check_scene_input(path, scene)
    try:
        animation = from_action.animation_from_action(obj, scene=scene)
    except from_action.ActionKeysError as exc:
        raise BadInput(f"{path}: {name}: {exc}") from None
    except core_animation.PresetError as exc:  # a value a preset cannot hold (a zero scale): named by key
        raise BadInput(f"{path}: {name}: {exc.path}: {exc.reason}") from None
    return _sampled_job(path, animation)


def _listed(names: Sequence[str], *, quoted: bool = False, sort: bool = True) -> str:
    """At most LISTED_OBJECTS names (each cut to 60 characters), then how many more."""
    names = sorted(names) if sort else list(names)
    shown = [repr(n[:60]) if quoted else n[:60] for n in names[:LISTED_OBJECTS]]
    more = f" and {len(names) - LISTED_OBJECTS} more" if len(names) > LISTED_OBJECTS else ""
    return (", ".join(shown) + more) or "none"


def _sampled_job(source: Path, animation: core_animation.Animation) -> Job:
    try:  # sampled and checked over the whole motion now: nothing is written for a run that cannot be baked
        return Job(source, *core_motion.compile_checked(animation))
    except core_animation.PresetError as exc:
        raise BadInput(str(exc)) from None
    except ValueError as exc:
        raise BadInput(f"{source}: keys: cannot be sampled: {exc}") from None


def load_jobs(args) -> list[Job]:
    """The jobs of the preset files, then the one of --from-blend (its name must not clash with theirs)."""
    check_sources(args)
    jobs = load_presets(args.presets) if args.presets else []
    if args.from_blend is not None:
        job = load_from_blend(args.from_blend, args.objects[0])
        clash = next((j for j in jobs if j.name == job.name), None)
        if clash is not None:
            raise BadInput(
                f"{args.from_blend}: --objects: the preset name {job.name!r} of {args.objects[0]} is also the name of "
                f"{clash.source}; their files would clash"
            )
        jobs.append(job)
    if args.generate is not None:  # in place of the preset files (check_generate)
        jobs.append(load_generated(args.generate, args.param, name=args.name))
    return jobs


def write_preset(jobs: list[Job], args) -> None:
    """After plan(): write --write-preset, the --from-blend or --generate preset (the last job), atomically."""
    if args.write_preset is None:
        return
    core_animation.dump(jobs[-1].animation, args.write_preset, overwrite=args.force)
    log(f"{PROG}: wrote {args.write_preset} ({len(jobs[-1].animation.keys)} keys from {jobs[-1].source})")


# --------------------------------------------------------------------------------------------------------------------
# --generate: a preset from a generator of the library (core.library)


def add_generate_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("generate a preset (core.library, see docs/library.md)")
    group.add_argument("--generate", metavar="GENERATOR", help="bake this generator's preset (not preset files)")
    group.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE", help="a parameter of --generate (repeatable)"
    )
    group.add_argument("--name", help="the generated preset's name (default: the generator's)")
    group.add_argument("--list-generators", action="store_true", help="print the generators and their parameters")


#: Which options go with which, declared once: (the options, the option they need, the refusal's reason).
OPTION_NEEDS = (
    (("--param", "--name"), "--generate", "only with --generate GENERATOR (see --list-generators)"),
    (
        ("--relative", "--stagger", "--random-offset", "--seed", "--stagger-order", "--layer"),
        "--apply-to",
        "only with --apply-to FILE.blend",
    ),
    (("--start",), "--layer", "only with --layer combine|replace (where the layer's strip starts)"),
)


def _given(args, option: str) -> bool:
    """True when ``option`` was given (differs from its default)."""
    dest = _dest(option)
    value = getattr(args, dest, None)
    if dest == "stagger_order":
        return value not in (None, core_placement.ORDERS[0])
    if dest == "start":
        return value is not None
    return bool(value)


def check_option_needs(args) -> None:
    """BadInput naming the options given without the option they go with (:data:`OPTION_NEEDS`)."""
    for options, needed, reason in OPTION_NEEDS:
        given = [option for option in options if hasattr(args, _dest(option)) and _given(args, option)]
        if given and not _given(args, needed):
            joiner = " / " if needed == "--generate" else " "
            raise BadInput(f"{joiner.join(given)}: {reason}")


def _dest(option: str) -> str:
    return option.removeprefix("--").replace("-", "_")


def check_generate(args) -> None:
    """--generate stands in for the preset files."""
    if args.generate is None:
        return
    if args.presets:
        raise BadInput(f"{args.presets[0]}: --generate takes the place of PRESET.json files: give one or the other")
    if args.from_blend is not None:
        raise BadInput("--generate and --from-blend: one at a time (each makes the one preset of --write-preset)")


def parse_params(items: Sequence[str], source: str) -> dict:
    """``NAME=VALUE`` pairs as a params dict; the values as JSON reads them (2, 2.5, true), else as text (which the
    generator refuses, naming the type it wants)."""
    params: dict = {}
    for item in items:
        name, equals, text = item.partition("=")
        name = name.strip()
        if not equals or not name:
            raise BadInput(f"{source}: --param: {item!r} must be NAME=VALUE (see --list-generators)")
        if name in params:
            raise BadInput(f"{source}: params.{name}: given twice")
        try:
            params[name] = json.loads(text)
        except ValueError:
            params[name] = text
    return params


def load_generated(generator_name: str, items: Sequence[str], *, name: str | None) -> Job:
    """The job of ``--generate GENERATOR --param NAME=VALUE ...``: its preset, checked as a preset file's would be."""
    source = f"--generate {generator_name}"
    try:
        generator = core_library.get(generator_name)
    except ValueError as exc:
        raise BadInput(f"--generate: {exc}") from None
    try:
        animation = generator.animation(parse_params(items, source), name=name, source=source)
    except core_animation.PresetError as exc:
        raise BadInput(str(exc)) from None
    return _sampled_job(Path(source), animation)


def generator_listing() -> str:
    """Every generator, its description and one line per parameter: name, unit, default, range, what it does."""
    lines = []
    for generator in core_library.GENERATORS.values():
        lines += [f"{generator.name}: {generator.description}"]
        for p in generator.params:
            default = json.dumps(p.default)
            lines.append(
                f"  {p.name:<14} {p.kind.__name__:<5} {p.unit or '-':<5} {default:<8} {p.range_text():<16} "
                f"{p.description}"
            )
        lines.append("")
    return "\n".join(lines).rstrip("\n")


def plan(
    jobs: list[Job],
    out_dir: Path | None,
    formats: Sequence[str],
    *,
    force: bool,
    extra: Sequence[tuple[Path, str]] = (),
    suffixes: dict[str, tuple[str, ...]] | None = None,
    inputs: Sequence[tuple[Path, str]] = (),
) -> None:
    """Fill each job's targets (none without ``out_dir``) and check every path the run will write, the targets and
    ``extra`` ((path, option) pairs: --write-preset, bake_all's library): refused (BadInput) when two are one file,
    when one is an ``inputs`` file ((path, option): only ever read), when one exists and is not a regular file (a
    folder, device or FIFO is never replaced, --force or not), or exists without --force.
    ``suffixes``: a format's files other than its output's (``--apply-to``'s .fbx: one file per variant)."""
    if out_dir is not None:
        if out_dir.exists() and not out_dir.is_dir():
            raise BadInput(f"{out_dir}: --out-dir: exists and is not a folder")
        suffixes = {f: OUTPUTS[f].suffixes for f in formats} | (suffixes or {})
        for job in jobs:
            job.targets = {f: {s: out_dir / f"{job.name}{s}" for s in suffixes[f]} for f in formats}
    planned = [(p, "output") for job in jobs for p in job.paths()] + list(extra)
    for index, (path, option) in enumerate(planned):
        for other, its in inputs:
            if _same_file(path, other):
                raise BadInput(f"{path}: {option}: is the input file of {its}, only ever read; give another path")
        for other, its in planned[:index]:
            if _same_file(path, other):
                what = "an output of the bake" if its == "output" else f"the file of {its}"
                raise BadInput(f"{path}: {option}: is also {what}; give another path")
        check_replaceable(path, option, force=force)
    if out_dir is not None:
        _check_writable(out_dir)  # made only now: a refused plan leaves no folder behind


def check_replaceable(path: Path, option: str, *, force: bool) -> None:
    """A path we may write: a new name, or (with ``force``) an existing regular file or symlink (the rename
    replaces the link, never what it points to); never a folder, device, FIFO or socket."""
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):  # a new name (its folder, if not one, is --out-dir's refusal)
        return
    except OSError as exc:
        raise BadInput(f"{path}: {option}: cannot be checked ({exc.strerror or exc})") from None
    if path.is_dir():  # a folder, or a link to one
        raise BadInput(f"{path}: {option}: a folder has this name; remove or rename it")
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        raise BadInput(f"{path}: {option}: is a {_file_kind(mode)}, not a regular file: never replaced, --force or not")
    if not force:
        raise BadInput(f"{path}: {option}: exists; pass --force to replace it")


def _file_kind(mode: int) -> str:
    kinds = ((stat.S_ISCHR, "character device"), (stat.S_ISBLK, "block device"), (stat.S_ISFIFO, "FIFO"))
    return next((name for test, name in kinds if test(mode)), "socket" if stat.S_ISSOCK(mode) else "special file")


#: Folders this run made (--out-dir and missing parents, innermost first): a run that ends refused or failed
#: removes those still empty, so bad input leaves no trace.
MADE_FOLDERS: list[Path] = []


def _check_writable(out_dir: Path) -> None:
    """Create ``out_dir`` if needed and make sure a file can be written in it, before any bake starts."""
    try:
        missing = [p for p in (out_dir, *out_dir.parents) if not p.exists()]
        out_dir.mkdir(parents=True, exist_ok=True)
        MADE_FOLDERS.extend(missing)
        probe = tempfile.NamedTemporaryFile(dir=out_dir, prefix=f".canim-{os.getpid()}-probe.", delete=True)  # noqa: SIM115
        probe.close()
    except OSError as exc:
        raise BadInput(f"{out_dir}: --out-dir: cannot write there ({exc.strerror or exc})") from None


# --------------------------------------------------------------------------------------------------------------------
# Running


def log(message: str) -> None:
    """A progress line: stdout (stderr holds only the one line of a refusal or failure)."""
    print(message, file=sys.stdout, flush=True)


def say_error(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


@contextlib.contextmanager
def stderr_to_stdout():
    """While the run works, whatever writes to stderr (Blender's C code, its exporters' logging, a stray print)
    writes to stdout, at the file-descriptor level: stderr is left for the one line that ends a refused or failed
    run."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(2)
    os.dup2(1, 2)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)


class Progress:
    def __init__(self, total: int):
        self.total = total

    def stage(self, index: int, name: str, stage: str, seconds: float, detail: str = "") -> None:
        log(f"[{index}/{self.total}] {name} {stage} {seconds:.3f} s" + (f": {detail}" if detail else ""))


def start_blender():
    """Import bpy (the slow part of starting) and log how long the process took to get here."""
    import bpy

    log(f"{PROG}: Blender {bpy.app.version_string} ready after {time.perf_counter() - T0:.3f} s")
    return bpy


def bake_job(job: Job, *, key_mode: str, avatar: str | None):
    """Bake one preset into the current file (run_job starts each preset in a fresh one)."""
    from canned_animations.blender import bake

    return bake.bake_animation(job.motion, key_mode=key_mode, avatar_shape=avatar, samples=job.samples)


def fresh_file() -> None:
    """A new empty file with factory scene settings, so nothing of the previous preset is left to be exported.

    ``read_homefile`` with the factory startup data does this without re-registering every add-on as
    ``read_factory_settings`` does: 7 ms instead of 45 ms here, and no add-on register errors (Debian's Blender 5.2
    prints bl_pkg tracebacks on each). Preferences are kept; nothing baked or exported depends on them.
    """
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


def check_nla(args, jobs: list[Job]) -> None:
    """--nla: every preset a timeline, its strips written into the .blend, on the baked avatar (not --apply-to)."""
    if not getattr(args, "nla", False):
        return
    if apply_requested(args):
        raise BadInput("--nla: the NLA strips go on the baked avatar; not with --apply-to")
    for job in jobs:
        if job.animation.timeline is None:
            raise BadInput(f'{job.source}: --nla: not a timeline (its clips become the strips: give a "timeline")')
    if args.out_dir is not None and "blend" not in args.formats:
        raise BadInput("--nla: the NLA strips are written into the .blend; add blend to --formats")


def add_nla(baked) -> str:
    """--nla: the timeline's clips as NLA tracks on the avatar (the interpolating animation), which then plays them:
    its baked action (the same poses) stays in the file, unassigned (a fake user keeps it)."""
    from canned_animations.blender import compat, nla

    result = nla.build_tracks(baked.motion, baked.object, variant="interpolating")
    compat.assign_action(baked.object, None)
    return f"{len(result.tracks)} NLA track(s), one per clip"


def run_job(job: Job, index: int, progress: Progress, args) -> int:
    """Bake and write every output of one job; returns the number of files written."""
    t = time.perf_counter()
    fresh_file()
    progress.stage(index, job.name, "reset", time.perf_counter() - t, "empty file")
    t = time.perf_counter()
    baked = bake_job(job, key_mode=args.key_mode, avatar=args.avatar)
    progress.stage(index, job.name, "bake", time.perf_counter() - t, baked.summary())
    written = 0
    nla = getattr(args, "nla", False)
    for name in sorted(job.targets, key=lambda output: nla and output == "blend"):  # --nla: the .blend last
        targets = job.targets[name]
        if nla and name == "blend":
            t = time.perf_counter()
            progress.stage(index, job.name, "nla", time.perf_counter() - t, add_nla(baked))
        t = time.perf_counter()
        detail = OUTPUTS[name].write(baked, targets, args.force, args)
        progress.stage(index, job.name, name, time.perf_counter() - t, detail)
        written += len(targets)
    return written


def run_jobs(jobs: list[Job], args) -> int:
    progress = Progress(len(jobs))
    start_blender()
    files = 0
    for index, job in enumerate(jobs, 1):
        files += run_job(job, index, progress, args)
    return files


def guarded(body: Callable[[], str | None], argv: Sequence[str] | None = None) -> int:
    """Run ``body`` (returns the summary line) and map its outcome to the exit code, with one message on stderr.

    Warnings (numpy's RuntimeWarning, Blender's deprecations) never reach stderr around that message: they go to the
    log kept for a failure."""
    debug = "--debug" in bootstrap.script_argv(argv)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with stderr_to_stdout():
                summary = body()
        except (BadInput, FileExistsError) as exc:  # FileExistsError: a target appeared while we worked
            _remove_made_folders()
            say_error(f"{PROG}: error: {_capped(str(exc))}")
            return EXIT_BAD_INPUT
        except Exception as exc:
            _remove_made_folders()
            say_error(f"{PROG}: failed: {_capped(_one_line(exc))}{_traceback_note(debug, caught)}")
            return EXIT_FAILED
        finally:
            MADE_FOLDERS.clear()
    if summary is not None:
        log(f"{PROG}: done: {summary} ({time.perf_counter() - T0:.2f} s)")
    return EXIT_OK


def _remove_made_folders() -> None:
    for folder in MADE_FOLDERS:  # innermost first; one that holds anything stays, with its parents
        try:
            folder.rmdir()
        except OSError:
            return


#: The longest message we print, in characters: a list of thousands of names (objects, files) stops well before.
MAX_MESSAGE = 2000


def _capped(text: str) -> str:
    """One line, at most MAX_MESSAGE characters (the lists in messages are capped where they are made)."""
    text = " ".join(text.split())
    return text if len(text) <= MAX_MESSAGE else f"{text[: MAX_MESSAGE - 1]}…"


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if isinstance(exc, OSError) else f"{type(exc).__name__}: {text}"


def _traceback_note(debug: bool, caught: list) -> str:
    """The traceback of the exception being handled: printed with --debug, else written to a log file outside the
    output folder (whose path the message gives)."""
    details = traceback.format_exc() + "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
    )
    if debug:
        say_error(details.rstrip())
        return ""
    with contextlib.suppress(OSError):
        folder = Path(tempfile.gettempdir()) / "canned_animations"
        folder.mkdir(exist_ok=True)
        path = folder / f"{PROG.removesuffix('.py')}-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
        path.write_text(details, encoding="utf-8")
        return f" (traceback in {path}; --debug prints it)"
    return " (--debug prints the traceback)"


# --------------------------------------------------------------------------------------------------------------------
# --apply-to: the animation onto the objects of a .blend file


class Given(float):
    """A number as the user typed it: messages quote ``text``, never a conversion of the value."""

    text: str

    def __new__(cls, value: float, text: str):
        number = super().__new__(cls, value)
        number.text = text
        return number


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number of seconds") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text[:40]} must be a finite number of seconds >= 0")
    return Given(value, text)


def check_stagger(args, count: int, job: Job, scene) -> None:
    """The last object's start (``(count - 1) * stagger + random_offset`` at most) keeps the keys on Blender's
    frames: refused at the option, in the user's own numbers, before any frame is computed."""
    from canned_animations.blender import apply

    fps = apply.scene_fps(scene)
    frames, _ = core_motion.frames_of(job.animation, fps)
    late = (count - 1) * float(args.stagger) + float(args.random_offset)
    try:
        apply.check_span(frames, np.array([late]), fps, 0)
    except ValueError:
        option = "--stagger" if args.stagger * (count - 1) >= args.random_offset else "--random-offset"
        given = getattr(args.stagger if option == "--stagger" else args.random_offset, "text", "")
        raise BadInput(
            f"{option} {given}: {count} objects would start up to {late:.6g} s late; the keys would pass Blender's "
            f"last frame {core_limits.MAX_FRAME:,} at the scene's {fps:g} fps"
        ) from None


def _seed(text: str) -> int:
    return _whole_number(text, minimum=0, words="0 or more")


def add_apply_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("apply to a file's objects")
    group.add_argument(
        "--apply-to", type=Path, metavar="FILE.blend", help="apply the animation to objects of this file"
    )
    group.add_argument("--relative", action="store_true", help="on top of each object's own transform")
    group.add_argument("--stagger", type=_seconds, default=0.0, help="seconds each object starts after the one before")
    group.add_argument(
        "--stagger-order",
        choices=core_placement.ORDERS,
        default=core_placement.ORDERS[0],
        help="the objects' order: by name, or by distance from the first object named (default: name)",
    )
    group.add_argument("--random-offset", type=_seconds, default=0.0, help="up to this many seconds more per object")
    group.add_argument(
        "--seed", type=_seed, default=0, help="the random offsets' seed (the same seed, the same offsets)"
    )
    group.add_argument(
        "--layer",
        choices=LAYER_BLENDS,
        help="layer the animation over each object's own action as an NLA strip (combine or replace)",
    )
    group.add_argument("--start", type=_seconds, help="the layer's start in seconds (default: the scene's first frame)")


def apply_requested(args) -> bool:
    """True with --apply-to (its options without it are refused by check_option_needs)."""
    return args.apply_to is not None


def plan_apply(jobs: list[Job], args) -> tuple[Job, tuple[str, ...]]:
    """The one job and the formats of an apply; every refusal before Blender starts."""
    if args.from_blend is not None:
        raise BadInput("--apply-to and --from-blend: one at a time (--objects names the objects of one file)")
    if args.out_dir is None:
        raise BadInput("--out-dir: required with --apply-to (the file with the animation applied goes there)")
    if len(jobs) != 1:
        raise BadInput(f"--apply-to applies one animation: give one preset, got {len(jobs)}")
    if not args.objects:
        raise BadInput("--apply-to: name the objects to animate with --objects NAME [NAME ...]")
    source = args.apply_to
    if not source.is_file() or source.suffix.lower() != ".blend":
        raise BadInput(f"{source}: --apply-to: {'no such file' if not source.exists() else 'not a .blend file'}")
    formats = APPLY_FORMATS if args.formats is DEFAULT_FORMATS else args.formats
    other = [f for f in formats if f not in APPLY_FORMATS]
    if other:
        raise BadInput(f"--formats {','.join(other)}: --apply-to writes {','.join(APPLY_FORMATS)} only")
    apply_suffixes = {f: OUTPUTS[f].apply_suffixes for f in formats if OUTPUTS[f].apply_suffixes}
    plan(
        jobs,
        args.out_dir,
        formats,
        force=args.force,
        suffixes=apply_suffixes,
        extra=planned_extra(args),  # --generate's preset (check_sources allows it with no other source)
        inputs=read_inputs(args),
    )
    return jobs[0], formats


def _same_file(path: Path, other: Path) -> bool:
    """True when writing ``path`` (a rename onto its folder entry) would replace ``other``'s entry or the file
    ``other`` names: a link at ``path`` is replaced itself, never what it points to."""
    entry = path.parent.resolve() / path.name
    return entry in (other.parent.resolve() / other.name, other.resolve())


def open_objects(source: Path, names: Sequence[str]) -> list:
    """Open ``source`` and return its objects ``names`` (of the file's scene); BadInput naming the unknown ones and
    listing the file's objects."""
    import bpy

    open_blend(source, "--apply-to")
    scene = bpy.context.scene
    unknown = [n for n in dict.fromkeys(names) if scene.objects.get(n) is None]
    if unknown:
        raise BadInput(
            f"{source}: --objects: no object {_listed(unknown, quoted=True, sort=False)} in the scene {scene.name} "
            f"(its objects: {_listed([o.name for o in scene.objects])})"
        )
    return [scene.objects[n] for n in dict.fromkeys(names)]


def check_scene_input(source: Path, scene, objects: Sequence = (), *, relative: bool = False) -> None:
    """A file's scene is input: its frame rate and range, and the named objects' own transforms, checked as a
    preset's fields are (BadInput ``FILE: scene NAME: FIELD: reason`` / ``FILE: OBJECT: FIELD: reason``)."""
    from canned_animations.blender import apply

    try:
        apply.check_scene(scene)
        apply.check_transforms(objects, relative=relative)
    except ValueError as exc:
        raise BadInput(f"{source}: {exc}") from None


def open_blend(path: Path, option: str) -> None:
    """Open ``path`` as the current file; BadInput naming ``option`` when Blender cannot read it (not a .blend, or a
    truncated one: "Missing DNA block")."""
    import bpy

    try:
        bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    except RuntimeError as exc:
        raise BadInput(f"{path}: {option}: cannot be read as a .blend file ({_blender_reason(exc)})") from None


def _blender_reason(exc: RuntimeError) -> str:
    """Blender's words for a file it cannot open, without its paths: "File format is not supported in file PATH",
    "Loading PATH failed: Failed to read blend file PATH: Missing DNA block"."""
    text = str(exc).strip().removeprefix("Error: ").split(" in file ")[0]
    return text.rsplit(": ", 1)[-1]


def _write_applied(run: AppliedRun, formats, progress: Progress) -> int:
    for name in formats:
        t = time.perf_counter()
        detail = OUTPUTS[name].apply_write(run, run.job.targets[name])
        progress.stage(1, run.job.name, name, time.perf_counter() - t, detail)
    return sum(len(run.job.targets[name]) for name in formats)


def run_apply(jobs: list[Job], args) -> str:
    """Apply the one preset to ``--objects`` of ``--apply-to`` and write the formats; returns the summary."""
    check_layer(args)
    job, formats = plan_apply(jobs, args)
    progress = Progress(1)
    bpy = start_blender()
    t = time.perf_counter()
    objects = open_objects(args.apply_to, args.objects)
    check_scene_input(args.apply_to, bpy.context.scene, objects, relative=args.relative)
    check_stagger(args, len(objects), job, bpy.context.scene)
    if any(f in formats for f in ("fbx", "glb")) and not any(o.type == "MESH" for o in objects):
        raise BadInput("--formats fbx,glb export meshes and none of --objects is one; use --formats blend")
    progress.stage(1, job.name, "open", time.perf_counter() - t, f"{args.apply_to} ({len(objects)} objects)")
    if args.layer is not None:
        return run_layer(job, formats, objects, args, progress)
    from canned_animations.blender import apply

    t = time.perf_counter()
    try:
        applied = apply.apply_motion(
            job.motion,
            objects,
            relative=args.relative,
            stagger=args.stagger,
            order=args.stagger_order,
            active=objects[0],
            random_offset=args.random_offset,
            seed=args.seed,
            variant="both",
        )
    except ValueError as exc:  # the file's objects and the options together
        raise BadInput(f"{args.apply_to}: {exc}") from None
    progress.stage(1, job.name, "apply", time.perf_counter() - t, applied.summary())
    write_preset(jobs, args)  # --generate's preset, now that every input is known good
    files = _write_applied(AppliedRun(applied, job, objects, args.force), formats, progress)
    return f"{job.name} applied to {len(objects)} object(s), {files} file(s) in {args.out_dir}"


# --------------------------------------------------------------------------------------------------------------------
# --apply-to ... --layer: the animation as an NLA strip over each object's own action (blender.nla.apply_as_layer)

#: The blends of --layer (blender.nla.LAYER_BLENDS; here too, so the parser needs no bpy).
LAYER_BLENDS = ("combine", "replace")


def check_layer(args) -> None:
    """--layer's refusals that need no file: a layer is relative to the object's animation already."""
    if getattr(args, "layer", None) is not None and args.relative:
        raise BadInput(
            f"--layer {args.layer} and --relative: a layer goes over the object's own animation already (Combine "
            "adds the clip's change from its first pose); give one of them"
        )


def _layer_starts(objects, args, scene) -> list[float]:
    """Each object's layer start in seconds: --start (default the scene's first frame) plus its stagger offset."""
    from canned_animations.blender import apply

    fps = apply.scene_fps(scene)
    distances = None
    if args.stagger_order == "distance":
        bpy_view = objects[0].users_scene[0].view_layers[0]
        bpy_view.update()
        origin = np.array(objects[0].matrix_world.translation)
        distances = np.array([np.linalg.norm(np.array(o.matrix_world.translation) - origin) for o in objects])
    offsets = core_placement.time_offsets(
        [o.name for o in objects],
        stagger=args.stagger,
        order=args.stagger_order,
        distances=distances,
        random_offset=args.random_offset,
        seed=args.seed,
    )
    first = float(args.start) if args.start is not None else scene.frame_start / fps
    return [first + float(offset) for offset in offsets]


def run_layer(job: Job, formats, objects: list, args, progress: Progress) -> str:
    """Layer the one preset over every object's own action, both variants (the interpolating one playing, the
    approximating one on its muted track), then write the formats: the .blend with the NLA as it is, the .glb and
    .fbx with what Blender evaluates (base action + layer) at every frame."""
    import bpy

    from canned_animations.blender import nla

    scene = bpy.context.scene
    t = time.perf_counter()
    starts = _layer_starts(objects, args, scene)
    try:  # every object's layer checked before the first changes
        plans = [
            nla.plan_layer(o, job.motion, blend=args.layer, start=s, scene=scene)
            for o, s in zip(objects, starts, strict=True)
        ]
    except ValueError as exc:
        raise BadInput(f"{args.apply_to}: {exc}") from None
    for plan, obj, start in zip(plans, objects, starts, strict=True):
        nla.write_layer(plan, scene=scene)
        nla.apply_as_layer(
            obj, job.motion, blend=args.layer, start=start, scene=scene, variant="approximating", mute=True
        )
    detail = f"{args.layer} layer over the own action of {len(objects)} object(s), from {min(starts):.6g} s"
    progress.stage(1, job.name, "layer", time.perf_counter() - t, detail)
    write_preset([job], args)
    run = LayeredRun(job, objects, args.force, scene)
    files = 0
    for name in formats:
        t = time.perf_counter()
        detail = LAYER_WRITERS[name](run, job.targets[name])
        progress.stage(1, job.name, name, time.perf_counter() - t, detail)
        files += len(job.targets[name])
    return f"{job.name} layered ({args.layer}) over {len(objects)} object(s), {files} file(s) in {args.out_dir}"


@dataclass
class LayeredRun:
    """What the layer's writers share; ``evaluated(variant)``: Blender's evaluation of the meshes with that
    variant's layer playing, once per variant."""

    job: Job
    objects: list
    force: bool
    scene: object
    _evaluated: dict = field(default_factory=dict)

    @property
    def meshes(self) -> list:
        return [o for o in self.objects if o.type == "MESH"]

    @property
    def frames(self) -> np.ndarray:
        """The scene's frames, from frame 0 when it starts later: an .fbx take's key times count from its first
        frame (as assimp reads them), so a take from frame 0 keeps them the scene's frames / fps, as the .glb's."""
        return np.arange(min(self.scene.frame_start, 0), self.scene.frame_end + 1)

    def evaluated(self, variant: str) -> dict:
        from canned_animations.blender import nla

        if variant not in self._evaluated:
            name = self.job.animation.name
            try:
                for obj in self.meshes:
                    nla.play_layer(obj, name, variant)
                self._evaluated[variant] = nla.evaluated_channels(self.scene, self.meshes, self.frames)
            finally:
                for obj in self.meshes:
                    nla.play_layer(obj, name, VARIANTS[0])
        return self._evaluated[variant]


def _layer_blend(run: LayeredRun, paths: dict) -> str:
    from canned_animations.blender import export, nla

    actions = [t.strips[0].action for o in run.objects for t in nla.layer_tracks(o, run.job.animation.name).values()]
    path = export.save_blend(paths[".blend"], overwrite=run.force, actions=actions, objects=run.objects)
    return f"{path.name} (each object's own action on {nla.BASE_TRACK}, the layers above it)"


def _layer_glb(run: LayeredRun, paths: dict) -> str:
    """One clip per variant (NAME.interpolating, NAME.approximating) with every mesh in it: what Blender evaluates,
    base action and layer, at every frame of the scene."""
    import types

    from canned_animations.blender import apply, export

    fps = apply.scene_fps(run.scene)
    poses = {o.name: {} for o in run.meshes}
    for variant in VARIANTS:
        for name, (location, _, quaternion, scale) in run.evaluated(variant).items():
            poses[name][variant] = (run.frames, location, quaternion, scale)
    applied = types.SimpleNamespace(poses=poses, animation=run.job.animation)
    clips = export.applied_clips(applied, run.meshes, fps=fps)
    return export.export_glb(paths[".glb"], run.meshes, overwrite=run.force, clips=clips).name


def _layer_fbx(run: LayeredRun, paths: dict) -> str:
    """NAME.<variant>.fbx, one take each: every mesh plays what Blender evaluates (base action and that variant's
    layer), keyed every frame into a temporary action the exporter plays alone (removed afterwards)."""
    import bpy

    from canned_animations.blender import compat, export, keys

    for variant in VARIANTS:
        temporary = {}
        try:
            for obj in run.meshes:
                location, raw, _, scale = run.evaluated(variant)[obj.name]
                action = compat.new_action(f"canim.flattened.{variant}")
                temporary[obj.name] = action
                keys.write_sampled(action, obj, "location", run.frames, location, group=keys.GROUP)
                keys.write_sampled(action, obj, keys.rotation_path(obj.rotation_mode), run.frames, raw)
                keys.write_sampled(action, obj, "scale", run.frames, scale, group=keys.GROUP)
                action.use_frame_range = True
                action.frame_range = (float(run.frames[0]), float(max(run.frames[-1], run.frames[0] + 1)))
                compat.assign_action(obj, action)
            take = run.job.animation.action_name(variant)
            export.export_fbx_take(
                paths[f".{variant}.fbx"], run.meshes, actions=temporary, take=take, overwrite=run.force
            )
        finally:
            for obj in run.meshes:
                if obj.animation_data is not None and obj.animation_data.action in temporary.values():
                    compat.assign_action(obj, None)
            for action in temporary.values():
                bpy.data.actions.remove(action)
    return ", ".join(p.name for p in paths.values())


LAYER_WRITERS = {"blend": _layer_blend, "glb": _layer_glb, "fbx": _layer_fbx}


def main(argv: Sequence[str] | None = None) -> int:
    def body():
        args = build_parser().parse_args(bootstrap.script_argv(argv))
        if args.list_generators:  # needs no preset and writes nothing; stdout is the listing alone
            print(generator_listing(), flush=True)
            return None
        jobs = load_jobs(args)
        check_nla(args, jobs)
        if apply_requested(args):  # --apply-to: onto a file's objects instead of an avatar
            return run_apply(jobs, args)
        plan(jobs, args.out_dir, args.formats, force=args.force, extra=planned_extra(args), inputs=read_inputs(args))
        write_preset(jobs, args)
        if args.out_dir is None:
            return f"1 preset written to {args.write_preset}"
        files = run_jobs(jobs, args)
        return f"{len(jobs)} preset(s), {files} file(s) in {args.out_dir}"

    return guarded(body, argv)


if __name__ == "__main__":
    bootstrap.exit_with(main())
