"""The animation model: preset format versions 1 and 2 (load / validate / dump); :mod:`.motion` samples it.

A preset describes one canned animation twice: the *interpolating* animation passes **through** every key at its
time, the *approximating* one only passes **near** the keys (the keys act as control points). Both share the keys,
the timing and the rotation interpolation; they differ in the position (and scale) curve family.

Conventions: times in seconds; locations in metres; quaternions ``[w, x, y, z]`` (normalised on load); Euler angles
in degrees, Blender's convention (``[x, y, z]`` angles, the mode names the order the axes are applied about fixed
axes). Every validation error is a :class:`PresetError` naming the file, the JSON path and the reason.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import channels, limits, path_frames, rotations, splines
from . import easing as easings
from .fileio import write_text_atomic

FORMAT = "canned-animation"
#: The newest version this reader knows; ``dump`` writes 1 when an animation uses no version-2 field.
VERSION = 3
VERSIONS = (1, 2, 3)
#: The top-level fields of version 3: the artist's own F-curves (issue 22) and timelines of clips (issue 23).
V3_FIELDS = ("curves", "timeline")
#: Families through the keys: the spline families plus ``monotone`` (every key's tangent clamped, see .tangents).
INTERPOLATING_FAMILIES = (*splines.INTERPOLATING, "monotone")
#: Per-key control (version 2): how the segment that starts at a key is drawn, and the tangent at a key.
SEGMENT_KINDS = ("curve", "linear", "step")
TANGENTS = ("auto", "clamped", "corner", "auto_clamped", "vector")
#: Tangents new in version 3: Blender's own handle types, computed as Blender does (core.tangents.blender_curves).
V3_TANGENTS = ("auto_clamped", "vector")
TCB = ("tension", "continuity", "bias")
VELOCITY_FIELDS = ("velocity", "in_velocity", "out_velocity")
#: How the clip repeats (version 2 adds all but none / cycle): cycle is the closed path (``"loop": true``).
LOOP_MODES = ("none", "cycle", "ping_pong", "offset")
#: Rotation modes: the key interpolations of core.rotations, and follow_path (version 2: see core.path_frames).
ROTATION_MODES = (*rotations.ROTATION_MODES, "follow_path")
PATH_FRAME_FIELDS = ("forward_axis", "up", "frame", "bank", "max_bank", "offset_interpolation")
NAME_PATTERN = re.compile(r"[a-z0-9_]+")
# Blender names are at most 63 bytes: the longest one made from a name is "<name>.approximating".
NAME_MAX = 63 - len(".approximating")
AVATAR_SHAPES = ("sphere", "cube")
EULER_ORDERS = rotations.EULER_ORDERS
VARIANTS = ("interpolating", "approximating")
# A loop's last key is its seam: it must repeat the first key, up to this tolerance (locations in metres, rotations
# as the angle between them in radians, scale factors).
SEAM_TOLERANCE = 1e-6

DEFAULTS = {
    "description": "",
    "avatar": {"shape": "sphere", "size": 1.0},
    "fps": 24,
    "loop": False,
    "position": {"interpolating": "catmull_rom", "approximating": "bspline", "options": {}, "constant_speed": False},
    "rotation": {"interpolation": "slerp", "euler_order": "XYZ"},
    "timing": {"easing": "linear"},
}


#: The rules between fields the loader refuses at a field (``PresetError.rule``), each with its one text in the
#: code that checks it; the panel decides from these which fields it draws disabled (core.animation.problems).
RULES = (
    "ping_pong_follow_path",
    "repeat_needs_loop",
    "path_frame_needs_follow_path",
    "one_velocity_form",
    "velocity_replaces_tangent",
    "last_key_segment",
    "tcb_needs_kochanek_bartels",
    "natural_tangents",
    "monotone_tangents",
    "constant_speed_retimes",
    "constant_speed_easing",
    "open_end",
    "straight_segment_chord",
    "velocity_easing",
    "curves_own_interpolation",
    "curves_follow_path",
)


class PresetError(ValueError):
    """A preset that cannot be used. ``str(e)`` is ``"FILE: JSON.PATH: reason"``."""

    def __init__(self, file: str, path: str, reason: str, *, rule: str = ""):
        self.file = str(file)
        self.path = path or "(top level)"
        self.reason = reason
        #: a rule between fields that refused it (:data:`RULES`), "" for a field's own value
        self.rule = rule
        super().__init__(f"{self.file}: {self.path}: {self.reason}")


@dataclass(frozen=True)
class Key:
    """One key frame. ``rotation`` / ``scale`` are always resolved (a key that gives none holds the previous key's);
    ``rotation_given`` / ``scale_given`` remember what the preset said, so that dumping gives the same JSON back."""

    time: float
    location: tuple[float, float, float]
    rotation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)  # unit, wxyz
    euler: tuple[float, float, float] | None = None  # degrees, when the preset gave Euler angles
    euler_order: str | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    easing: easings.Easing | None = None  # of the segment that starts at this key (None: the animation's default)
    rotation_given: bool = True
    scale_given: bool = True
    quaternion_given: tuple[float, float, float, float] | None = None  # the preset's own numbers, dumped back
    # Version 2: per-key control of the interpolating curve (None: not given, the family's own behaviour).
    interpolation: str | None = None  # of the segment that starts at this key: curve, linear, step
    tangent: str | None = None  # auto, clamped, corner
    in_velocity: tuple[float, float, float] | None = None  # m/s arriving at the key
    out_velocity: tuple[float, float, float] | None = None  # m/s leaving it
    velocity_broken: bool = False  # given as in_ / out_velocity (else as one velocity, or not at all)
    scale_velocity: tuple[float, float, float] | None = None  # 1/s, both sides
    tcb: tuple[float | None, float | None, float | None] = (None, None, None)  # tension, continuity, bias

    @property
    def segment(self) -> str:
        return self.interpolation or "curve"

    @classmethod
    def poses(cls, rows) -> list[Key]:
        """Keys of checked poses, each row ``(time, location, scale, fields)`` (``fields``: more of the keys' own,
        e.g. ``rotation``): every other field at its default, without the dataclass's per-field checks (a long
        list's keys in a fraction of the time)."""
        blank = cls(time=0.0, location=(0.0, 0.0, 0.0)).__dict__
        out = []
        for time, location, scale, fields in rows:
            key = object.__new__(cls)
            key.__dict__.update(blank, time=time, location=tuple(location), scale=tuple(scale), **fields)
            out.append(key)
        return out


@dataclass(frozen=True)
class Animation:
    name: str
    keys: tuple[Key, ...]
    description: str = ""
    avatar_shape: str = "sphere"
    avatar_size: float = 1.0
    fps: float = 24
    closed: bool = False
    interpolating: str = "catmull_rom"
    approximating: str = "bspline"
    options: dict = field(default_factory=dict)
    constant_speed: bool = False
    rotation_mode: str = "slerp"
    euler_order: str = "XYZ"
    easing: easings.Easing = easings.LINEAR
    loop_mode: str = "none"  # none, cycle (the closed path: closed is True), ping_pong, offset
    repeat: int = 1  # cycles baked (ping_pong: each forward and back)
    path_frame: path_frames.PathFrame | None = None  # with rotation_mode follow_path
    source: str = "<memory>"
    # Version 3: the artist's own F-curves of the interpolating motion (core.channels.ArtistCurves), and a timeline of
    # clips (core.timeline.Timeline; then ``keys`` are the composed poses at the clips' keys, for markers and guides).
    curves: Any = None
    timeline: Any = None

    @property
    def times(self) -> np.ndarray:
        return np.array([k.time for k in self.keys], dtype=float)

    @property
    def duration(self) -> float:
        return self.keys[-1].time - self.keys[0].time

    def family(self, variant: str) -> str:
        return {"interpolating": self.interpolating, "approximating": self.approximating}[variant]

    def action_name(self, variant: str) -> str:
        return f"{self.name}.{variant}"

    def segment_easings(self) -> list[easings.Easing]:
        """The easing of each segment (a key's own, else the animation's default)."""
        return [k.easing or self.easing for k in self.keys[:-1]]

    @property
    def cycles(self) -> int:
        """How many times the keys' span plays in the clip (ping_pong: there and back count as two)."""
        return {"none": 1, "cycle": self.repeat, "offset": self.repeat, "ping_pong": 2 * self.repeat}[self.loop_mode]

    @property
    def clip_end(self) -> float:
        """The time the clip ends: the last key's for a single pass, else after every cycle."""
        return self.keys[0].time + self.cycles * self.duration


# --------------------------------------------------------------------------------------------------------------------
# Loading and validation


#: Expands a preset that names a ``generator`` into the full preset dict (``f(data, source=...) -> dict``). The
#: generator library builds its presets with this module, so it installs its expander here when it is imported
#: (``core/__init__`` imports it) instead of this module importing it: no import cycle.
_generator_expander = None


#: Reads a preset that gives a ``timeline`` of clips (format 3): ``f(validator, top) -> Animation`` with its
#: ``timeline`` set; :mod:`core.timeline` installs it when imported (it builds clips with this module: no cycle).
_timeline_reader = None


def set_timeline_reader(reader) -> None:
    """Install ``reader(validator, top) -> Animation`` (:func:`core.timeline.read`) for presets with a timeline."""
    global _timeline_reader
    _timeline_reader = reader


def set_generator_expander(expander) -> None:
    """Install ``expander(data, *, source) -> dict`` (:func:`core.library.expand`) for presets naming a generator."""
    global _generator_expander
    _generator_expander = expander


def load(path: str | os.PathLike) -> Animation:
    """Read and validate a preset file (a regular file of at most ``limits.MAX_FILE_BYTES``)."""
    source = str(path)
    try:
        text = _read_regular_file(Path(path)).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PresetError(source, "", f"not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise PresetError(source, "", f"cannot read the file ({exc.strerror or exc})") from None
    return loads(text, source=source)


def _read_regular_file(path: Path) -> bytes:
    """The bytes of ``path``; a FIFO, a device or a folder is refused before it is opened (reading one could block
    forever or never end), and so is a file over the size cap (read with a bound, in case it grows meanwhile)."""
    info = path.stat()
    if not stat.S_ISREG(info.st_mode):
        raise PresetError(str(path), "", f"not a regular file ({_file_kind(info.st_mode)}); give a preset .json file")
    limit = limits.MAX_FILE_BYTES
    with path.open("rb") as handle:
        data = handle.read(limit + 1)
    if len(data) > limit:
        raise PresetError(str(path), "", f"the file is larger than {limit // 2**20} MiB, the cap for a preset")
    return data


def _file_kind(mode: int) -> str:
    kinds = {stat.S_ISDIR: "a folder", stat.S_ISFIFO: "a FIFO", stat.S_ISCHR: "a character device"}
    kinds |= {stat.S_ISBLK: "a block device", stat.S_ISSOCK: "a socket"}
    return next((name for test, name in kinds.items() if test(mode)), "not a regular file")


def loads(text: str, *, source: str = "<string>") -> Animation:
    """Parse and validate preset JSON text."""
    if not text.strip():
        raise PresetError(source, "", "the file is empty (expected a JSON object)")
    if len(text) > limits.MAX_FILE_BYTES:
        raise PresetError(source, "", f"the text is larger than {limits.MAX_FILE_BYTES // 2**20} MiB, the cap")
    depth = _nesting_depth(text)
    if depth > limits.MAX_NESTING:
        raise PresetError(
            source, "", f"JSON nested {depth} levels deep; a preset needs few (at most {limits.MAX_NESTING})"
        )
    try:
        # NaN / Infinity (not JSON, but Python writes them) parse to floats, so the validator refuses them at their
        # field: "keys[1].location[1]: must be finite". Huge integers and duplicate fields are kept as markers for
        # the validator, which refuses them at their path.
        data = json.loads(text, object_pairs_hook=_JsonObject.from_pairs, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise PresetError(source, "", f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    return from_dict(data, source=source)


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


def _nesting_depth(text: str) -> int:
    """The deepest nesting of ``[`` / ``{`` outside strings, counted in bulk (no recursion, no per-character loop)."""
    codes = np.frombuffer(_JSON_STRING.sub("", text).encode("utf-8", "replace"), dtype=np.uint8)
    steps = np.isin(codes, (ord("["), ord("{"))).astype(np.int32) - np.isin(codes, (ord("]"), ord("}")))
    return int(np.cumsum(steps).max(initial=0))


class _JsonObject(dict):
    """A parsed JSON object that remembers the fields given more than once (``json`` keeps the last silently)."""

    duplicates: tuple[str, ...] = ()

    @classmethod
    def from_pairs(cls, pairs):
        obj = cls(pairs)
        if len(obj) != len(pairs):
            seen: set[str] = set()
            obj.duplicates = tuple(k for k, _ in pairs if k in seen or seen.add(k))
        return obj


class HugeInt(str):
    """The digits of a JSON integer too long to be a number we store (refused at its field)."""


def _parse_int(digits: str):
    return HugeInt(digits) if len(digits.lstrip("-")) > limits.MAX_INT_DIGITS else int(digits)


def from_dict(data: Any, *, source: str = "<memory>") -> Animation:
    """Validate a parsed preset (a dict as from ``json.load``) and return the :class:`Animation`. A preset that names
    a ``generator`` (and its ``params``) instead of giving keys is expanded first (:func:`core.library.expand`)."""
    if isinstance(data, dict) and "generator" in data:
        if _generator_expander is None:
            raise PresetError(source, "generator", "generator presets need canned_animations.core.library")
        data = _generator_expander(data, source=source)
    return _parse(Validator(source), data)


def format_version(data: dict) -> int:
    """The format version ``data`` needs: 3 when it has a version-3 field (:data:`V3_FIELDS`), else 1 unless it uses a
    field of version 2, as the loader itself decides (it reads ``data`` noting the version-2 fields instead of
    refusing them); 2 for data it cannot read through."""
    if any(name in data for name in V3_FIELDS):
        return 3
    v = Validator("<format_version>", recording=True)
    try:
        _parse(v, {**data, "version": VERSION})
    except PresetError:
        return 2
    if v.version_3_fields:
        return 3
    return 2 if v.version_2_fields else 1


def problems(data: Any, *, source: str = "<memory>") -> list[PresetError]:
    """Every problem of a parsed preset, not just the first: each rule between fields it breaks (a velocity where
    nothing arrives, a tangent a family refuses, a repeat without a loop ...) at its field, and then the first
    problem that stops reading (a missing field, a value of the wrong kind), if any. ``[]``: :func:`from_dict`
    accepts it. The panel derives which fields are refused, and why, from this."""
    v = Validator(source, collecting=True)
    try:
        _parse(v, data)
    except PresetError as exc:
        return [*v.refusals, exc]
    return v.refusals


@dataclass(frozen=True)
class Header:
    """What every preset (keys or a timeline) says about itself: its name, description, avatar and frame rate."""

    name: str
    description: str
    avatar_shape: str
    avatar_size: float
    fps: float


def read_header(v: Validator, top: dict) -> Header:
    """The checked ``format``, ``version``, ``name``, ``description``, ``avatar`` and ``fps`` of a preset object
    (``top`` already checked to be a mapping with its allowed fields)."""
    if top["format"] != FORMAT:
        v.fail("format", f"must be {FORMAT!r}, got {top['format']!r}")
    version = top["version"]
    if not isinstance(version, int) or isinstance(version, bool) or version not in VERSIONS:
        v.fail("version", f"unsupported version {version!r}; this reader knows versions 1, 2 and 3")
    if not v.recording:
        v.version = version
    name = v.string(top["name"], "name")
    if not NAME_PATTERN.fullmatch(name):
        v.fail("name", f"{name!r} must match [a-z0-9_]+ (it is a file stem and an action name: no paths, no spaces)")
    if len(name) > NAME_MAX:
        v.fail("name", f"{len(name)} characters is too long: at most {NAME_MAX} (Blender names hold 63 bytes)")
    if name in limits.WINDOWS_RESERVED:
        v.fail("name", f"{name!r} is a device name on Windows, which cannot hold a file {name}.fbx; choose another")
    description = v.string(top.get("description", ""), "description")
    if len(description) > limits.MAX_DESCRIPTION:
        v.fail("description", f"{len(description)} characters is too long: at most {limits.MAX_DESCRIPTION}")
    avatar = v.mapping(top.get("avatar", DEFAULTS["avatar"]), "avatar")
    v.allowed(avatar, "avatar", optional={"shape", "size"})
    shape = v.choice(avatar.get("shape", "sphere"), "avatar.shape", AVATAR_SHAPES)
    size = v.within(avatar.get("size", 1.0), "avatar.size", limits.MIN_AVATAR_SIZE, limits.MAX_AVATAR_SIZE, " m")
    fps = v.within(top.get("fps", DEFAULTS["fps"]), "fps", limits.MIN_FPS, limits.MAX_FPS, " fps")
    return Header(name, description, shape, size, fps)


def _parse(v: Validator, data: Any) -> Animation:
    source = v.source
    top = v.mapping(data, "")
    if "timeline" in top:  # a timeline of clips (format 3): its own reader (core.timeline), installed by core
        if _timeline_reader is None:
            v.fail("timeline", "timeline presets need canned_animations.core.timeline")
        return _timeline_reader(v, top)
    v.allowed(
        top,
        "",
        required={"format", "version", "name", "keys"},
        optional={"description", "avatar", "fps", "loop", "repeat", "position", "rotation", "timing", *V3_FIELDS},
    )
    header = read_header(v, top)
    name, description, fps = header.name, header.description, header.fps
    shape, size = header.avatar_shape, header.avatar_size
    loop_mode, repeat = _loop_mode(v, top)
    loop = loop_mode == "cycle"

    position = v.mapping(top.get("position", {}), "position")
    v.allowed(position, "position", optional={"interpolating", "approximating", "options", "constant_speed"})
    interpolating = v.choice(
        position.get("interpolating", "catmull_rom"), "position.interpolating", INTERPOLATING_FAMILIES
    )
    if interpolating == "monotone":
        v.needs_version_2("position.interpolating")
    approximating = v.choice(
        position.get("approximating", "bspline"), "position.approximating", tuple(splines.APPROXIMATING)
    )
    options = v.mapping(position.get("options", {}), "position.options")
    allowed_options = set(splines.FAMILY_OPTIONS.get(interpolating, ())) | set(
        splines.FAMILY_OPTIONS.get(approximating, ())
    )
    for option, value in options.items():
        if option not in allowed_options:
            valid = ", ".join(sorted(allowed_options)) or "none"
            v.fail(
                f"position.options.{option}",
                f"unknown option for {interpolating} / {approximating} (valid: {valid})",
            )
        v.number(value, f"position.options.{option}", limit=limits.MAX_OPTION)
    options = {k: float(val) for k, val in options.items()}
    constant_speed = v.boolean(position.get("constant_speed", False), "position.constant_speed")

    rotation = v.mapping(top.get("rotation", {}), "rotation")
    v.allowed(rotation, "rotation", optional={"interpolation", "euler_order", *PATH_FRAME_FIELDS})
    rotation_mode = v.choice(rotation.get("interpolation", "slerp"), "rotation.interpolation", ROTATION_MODES)
    euler_order = v.choice(rotation.get("euler_order", "XYZ"), "rotation.euler_order", EULER_ORDERS)
    path_frame = _path_frame(v, rotation, rotation_mode)
    if rotation_mode == "follow_path" and loop_mode == "ping_pong":
        v.refuse(
            "loop",
            "ping_pong with follow_path would turn the avatar round in one frame at each end; use cycle",
            rule="ping_pong_follow_path",
        )

    timing_spec = v.mapping(top.get("timing", {}), "timing")
    v.allowed(timing_spec, "timing", optional={"easing"})
    easing = v.easing(timing_spec.get("easing", "linear"), "timing.easing")

    raw_keys = top["keys"]
    if not isinstance(raw_keys, list):
        v.fail("keys", f"must be a list of key objects, got {_kind(raw_keys)}")
    if len(raw_keys) < 2:
        v.fail("keys", f"at least 2 keys are needed, got {len(raw_keys)}")
    if len(raw_keys) > limits.MAX_KEYS:
        v.fail("keys", f"{len(raw_keys)} keys is more than the cap of {limits.MAX_KEYS:,}")
    if approximating == "bezier" and len(raw_keys) - 1 > limits.MAX_BEZIER_ORDER:
        v.fail(
            "position.approximating",
            f"bezier with {len(raw_keys)} keys is one curve of order {len(raw_keys) - 1}; at most order "
            f"{limits.MAX_BEZIER_ORDER} (use bspline for long key lists)",
        )
    keys = _pose_keys(raw_keys, fps, euler_order)  # the common long list (poses only) in bulk; else key by key
    if keys is None:
        keys = []
        for i, raw in enumerate(raw_keys):
            keys.append(_key(v, raw, f"keys[{i}]", keys[-1] if keys else None, euler_order))
            _check_time(v, keys, fps)
        keys = _with_euler_rotations(keys)
    _check_frame_count(v, keys, fps)
    _check_controls(v, keys, interpolating=interpolating, easing=easing, constant_speed=constant_speed)
    _check_open_ends(v, keys, closed=loop)
    if loop:
        if len(keys) < 3:
            v.fail("keys", f"a loop needs at least 3 keys (the last one is the seam), got {len(keys)}")
        _check_seam(v, keys)
        keys[-1] = _seam_key(keys[0], keys[-1])
    if loop_mode != "none":
        _check_whole_frames(v, keys, fps)
        _check_clip_frames(v, keys, fps, cycles={"cycle": repeat, "offset": repeat, "ping_pong": 2 * repeat}[loop_mode])
    if path_frame is not None and path_frame.frame == "up":
        _check_up_segments(v, keys, path_frame, interpolating)
    curves = _curves(v, top, keys, fps=fps, easing=easing, follow_path=path_frame is not None)
    return Animation(
        name=name,
        keys=tuple(keys),
        description=description,
        avatar_shape=shape,
        avatar_size=size,
        fps=fps,
        closed=loop,
        interpolating=interpolating,
        approximating=approximating,
        options=options,
        constant_speed=constant_speed,
        rotation_mode=rotation_mode,
        euler_order=euler_order,
        easing=easing,
        loop_mode=loop_mode,
        repeat=repeat,
        path_frame=path_frame,
        source=source,
        curves=curves,
    )


#: Per-key fields that shape the keys' own curves, with the property whose curve each shapes (None: every one).
_SHAPING_FIELDS = {
    "interpolation": None,
    "easing": None,
    "tangent": "location",
    "velocity": "location",
    "in_velocity": "location",
    "out_velocity": "location",
    "tension": "location",
    "continuity": "location",
    "bias": "location",
    "scale_velocity": "scale",
}


def _curves(
    v: Validator, top: dict, keys: list[Key], *, fps: float, easing, follow_path: bool
) -> channels.ArtistCurves | None:
    """The preset's ``curves`` (format 3), checked against what would re-shape or re-time them."""
    if "curves" not in top:
        return None
    v.needs_version_3("curves")
    curves = channels.read(v, top["curves"], fps=fps)
    reason = "the curves give the interpolating motion its own interpolation; per-key control shapes the keys' curves"
    if not easing.is_linear:
        v.refuse(
            "timing.easing",
            f"{reason}, and an easing would re-time the artist's curves",
            rule="curves_own_interpolation",
        )
    shaping = [
        (i, key) for i, key in enumerate(top["keys"]) if isinstance(key, dict) and not key.keys() <= _POSE_FIELDS
    ]
    for i, key in shaping:
        for name, prop in _SHAPING_FIELDS.items():
            if name in key and (prop is None or curves.given(prop)):
                v.refuse(f"keys[{i}].{name}", reason, rule="curves_own_interpolation")
    if follow_path and curves.given("rotation"):
        v.refuse(
            "curves.rotation",
            "follow_path turns the avatar along its path; give the curves' rotation or follow_path, not both",
            rule="curves_follow_path",
        )
    return curves


def _loop_mode(v: Validator, top: dict) -> tuple[str, int]:
    """``loop``: false, true (= cycle) or one of LOOP_MODES; ``repeat``: cycles baked (version 2)."""
    raw = top.get("loop", False)
    if isinstance(raw, bool):
        mode = "cycle" if raw else "none"
    elif isinstance(raw, str) and raw in LOOP_MODES:
        mode = raw
        if mode in ("ping_pong", "offset"):
            v.needs_version_2("loop")
    else:
        shown = repr(raw) if isinstance(raw, str) else _kind(raw)
        v.fail("loop", f"must be true or false, or one of {', '.join(LOOP_MODES)}; got {shown}")
    repeat = 1
    if "repeat" in top:
        v.needs_version_2("repeat")
        value = top["repeat"]
        if isinstance(value, bool) or not isinstance(value, int) or isinstance(value, HugeInt):
            v.fail("repeat", f"must be a whole number of cycles, got {_kind(value)}")
        if value < 1:
            v.fail("repeat", f"must be at least 1 cycle, got {value}")
        if mode == "none" and value != 1:
            v.refuse("repeat", "repeats a loop: give loop cycle, ping_pong or offset", rule="repeat_needs_loop")
        repeat = value
    return mode, repeat


def _path_frame(v: Validator, rotation: dict, mode: str) -> path_frames.PathFrame | None:
    """The follow_path options (refused with any other mode: they would be ignored)."""
    given = [name for name in PATH_FRAME_FIELDS if name in rotation]
    if mode != "follow_path":
        if given:
            for name in given:
                v.refuse(
                    f"rotation.{name}",
                    f"a path-frame option: needs rotation.interpolation follow_path, not {mode}",
                    rule="path_frame_needs_follow_path",
                )
        return None
    v.needs_version_2("rotation.interpolation")
    options: dict[str, Any] = {}
    if "forward_axis" in rotation:
        options["forward_axis"] = v.choice(rotation["forward_axis"], "rotation.forward_axis", tuple(path_frames.AXES))
    if "frame" in rotation:
        options["frame"] = v.choice(rotation["frame"], "rotation.frame", path_frames.FRAMES)
    if "up" in rotation:
        up = v.vector(rotation["up"], "rotation.up", 3, limit=limits.MAX_COORDINATE)
        if not math.hypot(*up) > 1e-9:
            v.fail("rotation.up", "a zero up vector gives no direction")
        options["up"] = up
    if "bank" in rotation:
        options["bank"] = v.within(rotation["bank"], "rotation.bank", 0.0, 1.0)
    if "max_bank" in rotation:
        options["max_bank"] = v.within(rotation["max_bank"], "rotation.max_bank", 0.0, 90.0, "°")
    if "offset_interpolation" in rotation:
        options["offset_interpolation"] = v.choice(
            rotation["offset_interpolation"], "rotation.offset_interpolation", rotations.ROTATION_MODES
        )
    return path_frames.PathFrame(**options)


def _check_clip_frames(v: Validator, keys: list[Key], fps: float, *, cycles: int) -> None:
    end = keys[0].time + cycles * (keys[-1].time - keys[0].time)
    first, last = frame_span(keys[0].time, end, fps)
    if last > limits.MAX_FRAME or last - first + 1 > limits.MAX_FRAMES:
        v.fail(
            "repeat",
            f"{cycles} cycles end at frame {last:,}: at most {limits.MAX_FRAMES:,} frames, up to frame "
            f"{limits.MAX_FRAME:,}",
        )


def _check_up_segments(v: Validator, keys: list[Key], frame: path_frames.PathFrame, interpolating: str) -> None:
    """A straight segment along the up vector gives no heading on its whole length (the frame has no sideways)."""
    up = np.asarray(frame.up, dtype=float)
    up /= np.linalg.norm(up)
    for i in range(len(keys) - 1):
        straight = keys[i].segment == "linear" or interpolating == "linear"
        chord = np.subtract(keys[i + 1].location, keys[i].location)
        length = float(np.linalg.norm(chord))
        if straight and length > 0 and np.linalg.norm(np.cross(chord / length, up)) < 1e-9:
            v.fail(
                f"keys[{i + 1}].location",
                f"the straight segment from keys[{i}] runs along rotation.up {list(frame.up)}: no heading there "
                '(use frame "minimal", or another up)',
            )


def _key(v: Validator, raw: Any, path: str, previous: Key | None, default_order: str) -> Key:
    key = v.mapping(raw, path)
    v.allowed(key, path, required={"time", "location"}, optional={"rotation", "scale", "easing", *CONTROL_FIELDS})
    time = v.number(key["time"], f"{path}.time")
    location = v.vector(key["location"], f"{path}.location", 3, limit=limits.MAX_COORDINATE)
    euler = euler_order = given_quaternion = None
    if "rotation" in key:
        spec = v.mapping(key["rotation"], f"{path}.rotation")
        if "quaternion" in spec and "euler" in spec:
            v.fail(f"{path}.rotation", "give either quaternion or euler, not both")
        if "quaternion" in spec:
            v.allowed(spec, f"{path}.rotation", required={"quaternion"})
            q = np.array(v.vector(spec["quaternion"], f"{path}.rotation.quaternion", 4))
            biggest = float(np.abs(q).max())
            if biggest == 0:
                v.fail(f"{path}.rotation.quaternion", "a zero quaternion is not a rotation")
            given_quaternion = tuple(float(c) for c in q)  # dumped as given: normalising is not idempotent
            q = q / biggest  # scaled first: components of 1e200 or 1e-200 normalise without overflow
            quat = tuple(float(c) for c in q / math.sqrt(q @ q))
        elif "euler" in spec:
            v.allowed(spec, f"{path}.rotation", required={"euler"}, optional={"order"})
            euler = v.vector(spec["euler"], f"{path}.rotation.euler", 3, limit=limits.MAX_EULER_DEGREES)
            euler_order = v.choice(spec.get("order", default_order), f"{path}.rotation.order", EULER_ORDERS)
            quat = (1.0, 0.0, 0.0, 0.0)  # from the angles once every key is read: _with_euler_rotations
        else:
            v.fail(f"{path}.rotation", 'give either {"quaternion": [w, x, y, z]} or {"euler": [x, y, z], "order": …}')
        rotation_given = True
    else:
        quat = previous.rotation if previous else (1.0, 0.0, 0.0, 0.0)
        if previous is not None:  # a held orientation holds its Euler angles too (270° must not become −90°)
            euler, euler_order = previous.euler, previous.euler_order
        rotation_given = False
    if "scale" in key:
        scale = v.vector(key["scale"], f"{path}.scale", 3, limit=limits.MAX_SCALE)
        for axis, factor in enumerate(scale):
            if factor == 0:
                v.fail(f"{path}.scale[{axis}]", "a zero scale factor collapses the avatar")
            if abs(factor) < limits.MIN_SCALE:
                v.fail(f"{path}.scale[{axis}]", f"{factor:g} is too small: at least {limits.MIN_SCALE:g} in magnitude")
            if previous is not None and (factor < 0) != (previous.scale[axis] < 0):
                v.fail(
                    f"{path}.scale[{axis}]",
                    f"{factor:g} has the other sign than the previous key's {previous.scale[axis]:g}: the scale would "
                    "pass through 0 (the avatar collapses) between them; mirror every key, or turn it 180° instead",
                )
        scale_given = True
    else:
        scale = previous.scale if previous else (1.0, 1.0, 1.0)
        scale_given = False
    easing = v.easing(key["easing"], f"{path}.easing") if "easing" in key else None
    return Key(
        **_controls(v, key, path),
        time=time,
        location=location,
        rotation=quat,
        euler=euler,
        euler_order=euler_order,
        scale=scale,
        easing=easing,
        rotation_given=rotation_given,
        scale_given=scale_given,
        quaternion_given=given_quaternion,
    )


def _with_euler_rotations(keys: list[Key]) -> list[Key]:
    """``keys`` with the quaternion of every key that has Euler angles (given, or held from the key before): one
    ``rotations.from_euler`` call per order for all of them, as a key at a time cost 0.1 ms a key (most of loading
    a long Euler-keyed preset)."""
    keys = list(keys)
    for order in {k.euler_order for k in keys if k.euler is not None}:
        which = [i for i, k in enumerate(keys) if k.euler is not None and k.euler_order == order]
        quats = rotations.from_euler(np.radians([keys[i].euler for i in which]), order=order)
        for i, q in zip(which, quats.tolist(), strict=True):
            keys[i] = _with_rotation(keys[i], tuple(q))
    return keys


_POSE_FIELDS = frozenset(("time", "location", "rotation", "scale"))
_PLAIN_NUMBER_TYPES = frozenset((float, int))  # not bool (type(True) is bool), not strings numpy would convert


def _pose_keys(raw_keys: list, fps: float, default_order: str) -> list[Key] | None:
    """The keys as :func:`_key` reads them when each gives exactly a time, a location, a rotation (all Euler in one
    order, or all quaternions) and a scale, and all are plainly valid (checked in bulk: 10,000 keys from an action
    in milliseconds), else None: :func:`_key` then reads them one by one and names the first bad field."""
    if not all(type(k) is dict and k.keys() == _POSE_FIELDS and type(k["rotation"]) is dict for k in raw_keys):
        return None
    times = _plain_floats([k["time"] for k in raw_keys], limits.MAX_FRAME / fps, (len(raw_keys),))
    locations = _plain_floats([k["location"] for k in raw_keys], limits.MAX_COORDINATE, (len(raw_keys), 3))
    scales = _plain_floats([k["scale"] for k in raw_keys], limits.MAX_SCALE, (len(raw_keys), 3))
    rotations_given = _plain_rotations([k["rotation"] for k in raw_keys], default_order)
    if times is None or locations is None or scales is None or rotations_given is None or times[0] < 0:
        return None
    spacing = max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / fps)
    if np.any(np.diff(times) < spacing) or np.any(np.abs(scales) < limits.MIN_SCALE):
        return None
    if np.any(np.diff(np.signbit(scales), axis=0)):
        return None
    if "euler" in rotations_given[0]:  # the quaternions as _with_euler_rotations makes them, in one call
        angles = np.radians([r["euler"] for r in rotations_given])
        quats = rotations.from_euler(angles, order=rotations_given[0]["euler_order"]).tolist()
        rotations_given = [{**r, "rotation": tuple(q)} for r, q in zip(rotations_given, quats, strict=True)]
    return Key.poses(zip(times.tolist(), locations.tolist(), scales.tolist(), rotations_given, strict=True))


def _plain_floats(values: list, bound: float, shape: tuple) -> np.ndarray | None:
    """``values`` (numbers, or lists of them) as a float array of ``shape`` when every number is a finite int or float
    of magnitude at most ``bound``, else None."""
    if len(shape) > 1 and (set(map(type, values)) != {list} or set(map(len, values)) != {shape[1]}):
        return None
    flat = values if len(shape) == 1 else itertools.chain.from_iterable(values)
    if len(values) != shape[0] or not set(map(type, flat)) <= _PLAIN_NUMBER_TYPES:
        return None
    array = np.array(values, dtype=float).reshape(shape)
    return array if bool(np.all(np.abs(array) <= bound)) else None


def _plain_rotations(specs: list, default_order: str) -> list[dict] | None:
    """Each key's rotation fields (as :func:`_key` sets them) when all are Euler angles in one order or all
    quaternions, plainly valid; else None."""
    if all(spec.keys() == {"quaternion"} for spec in specs):
        quats = _plain_floats([spec["quaternion"] for spec in specs], math.inf, (len(specs), 4))
        if quats is None or np.any(np.abs(quats).max(axis=1) == 0):
            return None
        out = []
        for q in quats:  # per key, as _key normalises it (the same bits)
            q = q / np.abs(q).max()
            out.append({"rotation": tuple(float(c) for c in q / math.sqrt(q @ q)), "quaternion_given": None})
        for rotation, spec in zip(out, specs, strict=True):
            rotation["quaternion_given"] = tuple(float(c) for c in spec["quaternion"])
        return out
    orders = {spec.get("order", default_order) for spec in specs}
    if len(orders) != 1 or not orders <= set(EULER_ORDERS) or not all(s.keys() <= {"euler", "order"} for s in specs):
        return None
    if not all("euler" in spec for spec in specs):
        return None
    angles = _plain_floats([spec["euler"] for spec in specs], limits.MAX_EULER_DEGREES, (len(specs), 3))
    if angles is None:
        return None
    (order,) = orders
    return [{"euler": tuple(row), "euler_order": order} for row in angles.tolist()]


def _with_rotation(key: Key, rotation: tuple) -> Key:
    """``dataclasses.replace(key, rotation=rotation)`` without its per-call field checks (a third of the cost)."""
    copy = object.__new__(Key)
    copy.__dict__.update(key.__dict__, rotation=rotation)
    return copy


CONTROL_FIELDS = ("interpolation", "tangent", *VELOCITY_FIELDS, "scale_velocity", *TCB)


def _controls(v: Validator, key: dict, path: str) -> dict:
    """The version-2 per-key fields of ``key`` as :class:`Key` arguments (each one marks the file as version 2)."""
    for name in CONTROL_FIELDS:
        if name in key:
            v.needs_version_2(f"{path}.{name}")
    if "velocity" in key and ("in_velocity" in key or "out_velocity" in key):
        side = "in_velocity" if "in_velocity" in key else "out_velocity"
        v.refuse(
            f"{path}.{side}",
            "give velocity (both sides) or in_velocity / out_velocity (broken), not both",
            rule="one_velocity_form",
        )
    if "tangent" in key and any(name in key for name in VELOCITY_FIELDS):
        v.refuse(
            f"{path}.tangent",
            "a velocity replaces the tangent: give one or the other",
            rule="velocity_replaces_tangent",
        )
    speed = limits.MAX_VELOCITY
    vectors = {
        n: v.vector(key[n], f"{path}.{n}", 3, limit=speed) for n in (*VELOCITY_FIELDS, "scale_velocity") if n in key
    }
    both = vectors.get("velocity")
    return {
        "interpolation": v.choice(key["interpolation"], f"{path}.interpolation", SEGMENT_KINDS)
        if "interpolation" in key
        else None,
        "tangent": _tangent(v, key["tangent"], f"{path}.tangent") if "tangent" in key else None,
        "in_velocity": both or vectors.get("in_velocity"),
        "out_velocity": both or vectors.get("out_velocity"),
        "velocity_broken": both is None and ("in_velocity" in vectors or "out_velocity" in vectors),
        "scale_velocity": vectors.get("scale_velocity"),
        "tcb": tuple(v.number(key[n], f"{path}.{n}", limit=limits.MAX_OPTION) if n in key else None for n in TCB),
    }


def _tangent(v: Validator, value: Any, path: str) -> str:
    tangent = v.choice(value, path, TANGENTS)
    if tangent in V3_TANGENTS:
        v.needs_version_3(path)
    return tangent


_NO_TCB = (None, None, None)


def _check_controls(v: Validator, keys: list[Key], *, interpolating: str, easing, constant_speed: bool) -> None:
    """What per-key fields mean together (the family, the easings, constant speed)."""
    last = len(keys) - 1
    if keys[last].interpolation is not None:
        v.refuse(
            f"keys[{last}].interpolation",
            "the last key starts no segment (interpolation shapes the segment after a key)",
            rule="last_key_segment",
        )
    segment_easings = [k.easing or easing for k in keys[:-1]]
    for i, key in enumerate(keys):
        if key.in_velocity is key.out_velocity is key.scale_velocity is key.tangent is key.interpolation is None:
            if key.tcb == _NO_TCB:  # a plain pose key: none of the rules below is about it
                continue
        path = f"keys[{i}]"
        tcb_given = [n for n, x in zip(TCB, key.tcb, strict=True) if x is not None]
        if tcb_given and interpolating != "kochanek_bartels":
            v.refuse(
                f"{path}.{tcb_given[0]}",
                f"per-key TCB needs kochanek_bartels (position.interpolating is {interpolating})",
                rule="tcb_needs_kochanek_bartels",
            )
        velocity = _velocity_field(key)
        if interpolating == "natural" and (velocity or key.tangent not in (None, "auto")):
            field = velocity or "tangent"
            v.refuse(
                f"{path}.{field}",
                "natural takes its tangents from the whole curve: no per-key tangent or velocity",
                rule="natural_tangents",
            )
        if interpolating == "monotone" and key.tangent not in (None, "auto"):
            v.refuse(
                f"{path}.tangent",
                "monotone clamps every key's tangent already: leave tangent out (or auto)",
                rule="monotone_tangents",
            )
        if velocity or key.scale_velocity:
            _check_velocity_easing(v, path, velocity or "scale_velocity", segment_easings, i)
        if velocity:
            _check_velocity_sides(v, path, key, keys, i)
        if constant_speed and (velocity or key.interpolation == "step"):
            v.refuse(
                f"{path}.{velocity or 'interpolation'}",
                "position.constant_speed re-times the whole path: no velocities or steps with it",
                rule="constant_speed_retimes",
            )
    if constant_speed and any(not e.is_linear for e in segment_easings):
        v.refuse(
            "position.constant_speed",
            "constant speed re-times the whole path and cannot be combined with easing",
            rule="constant_speed_easing",
        )


def _check_open_ends(v: Validator, keys: list[Key], *, closed: bool) -> None:
    """On an open path nothing arrives at the first key and nothing leaves the last: a velocity for that side would
    be ignored, so it is refused, as interpolation on the last key is (a closed loop's seam has both sides)."""
    if closed:
        return
    last = len(keys) - 1
    if keys[0].velocity_broken and keys[0].in_velocity is not None:
        v.refuse(
            "keys[0].in_velocity",
            "nothing arrives at the first key of an open path (loop it, or give out_velocity)",
            rule="open_end",
        )
    if keys[last].velocity_broken and keys[last].out_velocity is not None:
        v.refuse(
            f"keys[{last}].out_velocity",
            "nothing leaves the last key of an open path (loop it, or give in_velocity)",
            rule="open_end",
        )


def _velocity_field(key: Key) -> str | None:
    if key.in_velocity is None and key.out_velocity is None:
        return None
    if not key.velocity_broken:
        return "velocity"
    return "in_velocity" if key.in_velocity is not None else "out_velocity"


def _check_velocity_sides(v: Validator, path: str, key: Key, keys: list[Key], index: int) -> None:
    """A straight (linear or step) segment keeps its own chord: a velocity on that side of a key would be lost."""
    sides = {"in": (index - 1, key.in_velocity), "out": (index, key.out_velocity)}
    for side, (segment, given) in sides.items():
        if given is None or not 0 <= segment < len(keys) - 1 or keys[segment].segment == "curve":
            continue
        field_name = "velocity" if not key.velocity_broken else f"{side}_velocity"
        other = "in_velocity" if side == "out" else "out_velocity"
        hint = f"; give {other} alone for the curve side" if not key.velocity_broken else ""
        v.refuse(
            f"{path}.{field_name}",
            f"the {'incoming' if side == 'in' else 'outgoing'} segment (keys[{segment}] to keys[{segment + 1}]) is "
            f"{keys[segment].segment}: it keeps its "
            f"own straight chord, so this velocity would be lost{hint}",
            rule="straight_segment_chord",
        )


def _check_velocity_easing(v: Validator, path: str, field_name: str, segment_easings, index: int) -> None:
    """An explicit velocity is the velocity of the final motion: an easing on a segment at that key would change it."""
    for segment in (index - 1, index):
        if 0 <= segment < len(segment_easings) and not segment_easings[segment].is_linear:
            v.refuse(
                f"{path}.{field_name}",
                f"an explicit velocity is the final motion's; the easing {segment_easings[segment].kind} of segment "
                f"{segment} (keys[{segment}] to keys[{segment + 1}]) would change it",
                rule="velocity_easing",
            )


def _check_time(v: Validator, keys: list[Key], fps: float) -> None:
    """The newest key's time: on Blender's timeline (frames 0 to MAXFRAME) and far enough after the previous key."""
    i, time = len(keys) - 1, keys[-1].time
    path = f"keys[{i}].time"
    if time < 0:
        v.fail(path, f"{time:g} is negative; Blender's timeline starts at frame 0")
    if time * fps > limits.MAX_FRAME:
        v.fail(path, f"{time:g} s is past Blender's last frame {limits.MAX_FRAME:,} at {fps:g} fps")
    if not i:
        return
    previous = keys[-2].time
    if time <= previous:
        relation = "duplicates" if time == previous else "comes before"
        v.fail(path, f"{time:g} {relation} keys[{i - 1}].time = {previous:g}; times must strictly increase")
    spacing = max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / fps)
    if time - previous < spacing:
        v.fail(
            path,
            f"{time - previous:.3g} s after keys[{i - 1}].time; keys must be at least {spacing:.3g} s apart "
            f"({limits.MIN_KEY_SPACING:g} s and {limits.MIN_KEY_SPACING_FRAMES:g} frame at {fps:g} fps)",
        )


def _check_frame_count(v: Validator, keys: list[Key], fps: float) -> None:
    first, last = frame_span(keys[0].time, keys[-1].time, fps)
    count = last - first + 1
    if count > limits.MAX_FRAMES:
        v.fail(
            f"keys[{len(keys) - 1}].time",
            f"the animation spans {count:,} frames at {fps:g} fps; at most {limits.MAX_FRAMES:,} "
            f"({limits.MAX_FRAMES / fps:.6g} s at this rate)",
        )


def frame_span(first_time: float, last_time: float, fps: float) -> tuple[int, int]:
    """The first and last whole frame that cover key times ``first_time`` to ``last_time`` at ``fps``."""
    # A small slack so that a key time that is a whole frame in decimal (0.1 s at 30 fps) is not lost to rounding.
    return math.floor(first_time * fps + 1e-9), math.ceil(last_time * fps - 1e-9)


def _check_seam(v: Validator, keys: list[Key]) -> None:
    first, last = keys[0], keys[-1]
    path = f"keys[{len(keys) - 1}]"
    gap = float(np.max(np.abs(np.subtract(first.location, last.location))))
    if gap > SEAM_TOLERANCE:
        v.fail(f"{path}.location", f"in a loop the last key is the seam and must repeat keys[0] (differs by {gap:g})")
    angle = float(rotations.angle_between(np.array(first.rotation), np.array(last.rotation)))
    if angle > SEAM_TOLERANCE:
        v.fail(
            f"{path}.rotation",
            f"in a loop the last key must repeat keys[0]'s orientation (differs by {math.degrees(angle):.3g}°)",
        )
    gap = float(np.max(np.abs(np.subtract(first.scale, last.scale))))
    if gap > SEAM_TOLERANCE:
        v.fail(f"{path}.scale", f"in a loop the last key must repeat keys[0]'s scale (differs by {gap:g})")


def _seam_key(first: Key, last: Key) -> Key:
    """The seam key as exactly the first key's pose (it was checked to within SEAM_TOLERANCE): values typed with a
    few decimals, or stored as float32 by Blender's UI, must not leave a gap the closed curves would refuse. The
    quaternion keeps the seam's own sign (q and −q are one rotation); Euler angles stay as typed (270° vs −90°)."""
    sign = 1.0 if np.dot(first.rotation, last.rotation) >= 0 else -1.0
    euler = last.euler
    if euler is not None and first.euler is not None and last.euler_order == first.euler_order:
        # The same angles up to whole turns (413.346° for 53.346°, a float32 hair off): exactly those turns.
        turns = np.round(np.subtract(euler, first.euler) / 360.0)
        snapped = np.add(first.euler, 360.0 * turns)
        if np.max(np.abs(snapped - euler)) <= math.degrees(SEAM_TOLERANCE):
            euler = tuple(float(a) for a in snapped)
    return dataclasses.replace(
        last,
        location=first.location,
        rotation=tuple(sign * c for c in first.rotation),
        euler=euler,
        scale=first.scale,
    )


def _check_whole_frames(v: Validator, keys: list[Key], fps: float) -> None:
    """A frame-based player (Blender, Unity, Godot) repeats a loop after a whole number of frames: a seam between two
    frames would be skipped and the loop would stutter."""
    for index in (0, len(keys) - 1):
        frames = keys[index].time * fps
        if abs(frames - round(frames)) > 1e-6:
            below, above = math.floor(frames) / fps, math.ceil(frames) / fps
            v.fail(
                f"keys[{index}].time",
                f"a loop must start and end on whole frames to repeat seamlessly: {keys[index].time:.9g} s is frame "
                f"{frames:.9g} at {fps:g} fps (use {below:.9g} s or {above:.9g} s)",
            )


#: Magnitudes below this are finite floats (NaN fails every comparison): the loader's fast path.
_BIG = float("inf")


def _kind(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(value), "a number" if isinstance(value, (int, float)) else type(value).__name__
    )


class Validator:
    """Small typed readers that raise :class:`PresetError` with the file and JSON path: the loader's, and the
    library's for a preset that names a generator (``core.library.expand``)."""

    def __init__(self, source: str, *, recording: bool = False, collecting: bool = False):
        self.source = source
        self.version = VERSION
        #: recording: the fields that need version 2 are noted, not refused (:func:`format_version`)
        self.recording = recording
        self.version_2_fields: list[str] = []
        self.version_3_fields: list[str] = []
        #: collecting: a rule's refusal (:meth:`refuse`) is noted and reading goes on (:func:`problems`)
        self.collecting = collecting
        self.refusals: list[PresetError] = []

    def refuse(self, path: str, reason: str, *, rule: str) -> None:
        """A rule between fields (one of :data:`RULES`) refused at ``path``: raised, or noted while collecting (the
        fields themselves are read and valid, so reading can go on and find the next problem)."""
        error = PresetError(self.source, path, reason, rule=rule)
        if not self.collecting:
            raise error
        if all((known.path, known.rule) != (path, rule) for known in self.refusals):
            self.refusals.append(error)

    def needs_version_2(self, path: str) -> None:
        if self.recording:
            self.version_2_fields.append(path)
        elif self.version < 2:
            self.fail(path, 'needs format version 2 (this file says "version": 1)')

    def needs_version_3(self, path: str) -> None:
        if self.recording:
            self.version_3_fields.append(path)
        elif self.version < 3:
            self.fail(path, f'needs format version 3 (this file says "version": {self.version})')

    def easing(self, value: Any, path: str) -> easings.Easing:
        """A string kind or an object ``{"kind": ..., parameters}``."""
        if isinstance(value, dict):
            self.mapping(value, path)
            self.allowed(value, path, required={"kind"}, optional=set(easings.PARAMETER_NAMES))
            params = {name: self.number(x, f"{path}.{name}") for name, x in value.items() if name != "kind"}
            kind = value["kind"]
        else:
            kind, params = value, {}
        if not isinstance(kind, str) or kind not in easings.KINDS:
            shown = repr(kind) if isinstance(kind, str) else _kind(kind)
            self.fail(
                path if not isinstance(value, dict) else f"{path}.kind",
                f"unknown value {shown} (valid: {', '.join(easings.KINDS)})",
            )
        try:
            result = easings.Easing(kind, **params)
        except (TypeError, ValueError) as exc:
            self.fail(path, str(exc))
        if isinstance(value, dict) or not result.is_v1:
            self.needs_version_2(path)
        return result

    def fail(self, path: str, reason: str):
        raise PresetError(self.source, path, reason)

    def mapping(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            self.fail(path, f"must be a JSON object, got {_kind(value)}")
        for name in getattr(value, "duplicates", ()):
            prefix = f"{path}." if path else ""
            self.fail(f"{prefix}{name}", "given more than once in this object (which one is meant?)")
        return value

    def allowed(self, value: dict, path: str, *, required=frozenset(), optional=frozenset()) -> None:
        prefix = f"{path}." if path else ""
        for name in value:
            if name not in required and name not in optional:
                valid = ", ".join(sorted(set(required) | set(optional)))
                self.fail(f"{prefix}{name}", f"unknown field (valid here: {valid})")
        for name in sorted(required):
            if name not in value:
                self.fail(f"{prefix}{name}", "required field is missing")

    def number(self, value: Any, path: str, *, positive: bool = False, limit: float | None = None) -> float:
        """A finite number; ``limit``: its magnitude at most that."""
        if type(value) is float and -_BIG < value < _BIG and not positive and (limit is None or abs(value) <= limit):
            return value  # the common case, checked in one line (long key lists: most of loading)
        if isinstance(value, HugeInt):
            self.fail(path, f"an integer of {len(value.lstrip('-'))} digits is far too large")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(path, f"must be a number, got {_kind(value)}")
        try:
            number = float(value)
        except OverflowError:
            self.fail(path, "number is too large")
        if not math.isfinite(number):
            self.fail(path, "must be finite (no NaN or infinity)")
        if positive and number <= 0:
            self.fail(path, f"must be greater than 0, got {number:g}")
        if limit is not None and abs(number) > limit:
            self.fail(path, f"{number:g} is out of range: at most {limit:g} in magnitude")
        return number

    def within(self, value: Any, path: str, lo: float, hi: float, unit: str = "") -> float:
        """A finite number in [lo, hi]."""
        number = self.number(value, path)
        if not lo <= number <= hi:
            self.fail(path, f"{number:g}{unit} is out of range: must be from {lo:g}{unit} to {hi:g}{unit}")
        return number

    def vector(self, value: Any, path: str, length: int, *, limit: float | None = None) -> tuple[float, ...]:
        if type(value) is list and len(value) == length and all(type(c) is float for c in value):
            bound = _BIG if limit is None else limit
            if all(-bound <= c <= bound for c in value) and all(-_BIG < c < _BIG for c in value):
                return tuple(value)  # the common case (see number)
        if not isinstance(value, list):
            self.fail(path, f"must be a list of {length} numbers, got {_kind(value)}")
        if len(value) != length:
            self.fail(path, f"must have {length} numbers, got {len(value)}")
        return tuple(self.number(c, f"{path}[{i}]", limit=limit) for i, c in enumerate(value))

    def string(self, value: Any, path: str) -> str:
        if not isinstance(value, str):
            self.fail(path, f"must be a string, got {_kind(value)}")
        return value

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            self.fail(path, f"must be true or false, got {_kind(value)}")
        return value

    def choice(self, value: Any, path: str, choices) -> str:
        if not isinstance(value, str) or value not in choices:
            shown = repr(value) if isinstance(value, str) else _kind(value)
            self.fail(path, f"unknown value {shown} (valid: {', '.join(choices)})")
        return value


# --------------------------------------------------------------------------------------------------------------------
# Writing


def preset_dict(
    name: str,
    keys: list[dict],
    *,
    description: str = "",
    shape: str = "sphere",
    size: float = 1.0,
    fps: float = 24,
    loop: bool | str = False,
    repeat: int = 1,
    interpolating: str = "catmull_rom",
    approximating: str = "bspline",
    options: dict | None = None,
    constant_speed: bool = False,
    rotation: str = "slerp",
    euler_order: str = "XYZ",
    path_frame: dict | None = None,
    easing: str | dict = "linear",
    curves: dict | None = None,
    version: int | None = None,
) -> dict:
    """The one writer of the preset format: the full preset JSON object, every field written out in its canonical
    layout (so ``to_dict(from_dict(p)) == p``) and the version chosen by the fields used (:func:`format_version`).
    ``keys`` as :func:`key_dict` writes them; ``loop`` False, True (a cycle) or a loop mode; ``path_frame`` the
    options of ``rotation="follow_path"`` (:func:`path_frame_dict`); ``curves`` the artist's F-curves
    (format 3, :func:`core.channels.curves_dict`). The library, the panel, keys from an action and
    :func:`to_dict` all call it; nothing is validated here (:func:`from_dict` does that). ``version``: given by a
    caller that validates the dict at once and keeps no file (the panel's Live: one parse instead of two)."""
    data = {
        "format": FORMAT,
        "version": VERSION,
        "name": name,
        "description": description,
        "avatar": {"shape": shape, "size": size},
        "fps": int(fps) if float(fps).is_integer() else fps,
        "loop": loop,
        **({"repeat": repeat} if repeat != 1 else {}),
        "position": {
            "interpolating": interpolating,
            "approximating": approximating,
            "options": dict(options or {}),
            "constant_speed": constant_speed,
        },
        "rotation": {"interpolation": rotation, "euler_order": euler_order, **(path_frame or {})},
        "timing": {"easing": easing},
        "keys": keys,
        **({"curves": curves} if curves is not None else {}),
    }
    data["version"] = format_version(data) if version is None else version
    return data


def key_dict(
    time: float,
    location,
    *,
    euler=None,
    order: str = "XYZ",
    quaternion=None,
    scale=None,
    easing: str | dict | None = None,
    **controls,
) -> dict:
    """One key as the preset format writes it: Euler degrees with their order or a wxyz quaternion, the optional
    scale and easing, then the version-2 per-key fields ``controls`` (``interpolation="linear"``,
    ``velocity=[...]``, ``tension=0.5`` ...) in their canonical order."""
    unknown = sorted(set(controls) - set(CONTROL_FIELDS))
    if unknown:
        raise ValueError(f"unknown per-key field {unknown[0]!r} (valid: {', '.join(CONTROL_FIELDS)})")
    entry: dict[str, Any] = {"time": time, "location": list(location)}
    if euler is not None:
        entry["rotation"] = {"euler": list(euler), "order": order}
    elif quaternion is not None:
        entry["rotation"] = {"quaternion": list(quaternion)}
    if scale is not None:
        entry["scale"] = list(scale)
    if easing is not None:
        entry["easing"] = easing
    for name in CONTROL_FIELDS:
        value = controls.get(name)
        if value is not None:
            entry[name] = list(value) if isinstance(value, (list, tuple)) else value
    return entry


def path_frame_dict(
    forward_axis: str = "X",
    *,
    up=(0.0, 0.0, 1.0),
    frame: str = "up",
    bank: float = 0.0,
    max_bank: float = 90.0,
    offset_interpolation: str = "slerp",
) -> dict:
    """The ``follow_path`` options of a preset, every one written out in the canonical order."""
    return {
        "forward_axis": forward_axis,
        "up": list(up),
        "frame": frame,
        "bank": bank,
        "max_bank": max_bank,
        "offset_interpolation": offset_interpolation,
    }


def to_dict(animation: Animation) -> dict:
    """The preset JSON object of ``animation`` (only what the preset said; defaults are written out explicitly)."""
    if animation.timeline is not None:
        return animation.timeline.to_dict()
    # format 3 writes a quaternion as given (normalising is not idempotent: dump, load, dump keeps the bytes);
    # versions 1 and 2 as before, normalised
    as_given = animation.curves is not None
    keys = [_key_to_dict(key, quaternion_as_given=as_given) for key in animation.keys]
    frame = animation.path_frame
    return preset_dict(
        animation.name,
        keys,
        description=animation.description,
        shape=animation.avatar_shape,
        size=animation.avatar_size,
        fps=animation.fps,
        loop={"none": False, "cycle": True}.get(animation.loop_mode, animation.loop_mode),
        repeat=animation.repeat,
        interpolating=animation.interpolating,
        approximating=animation.approximating,
        options=animation.options,
        constant_speed=animation.constant_speed,
        rotation=animation.rotation_mode,
        euler_order=animation.euler_order,
        path_frame=None if frame is None else _path_frame_to_dict(frame),
        easing=animation.easing.to_json(),
        curves=None if animation.curves is None else channels.curves_dict(animation.curves),
    )


def _key_to_dict(key: Key, *, quaternion_as_given: bool = False) -> dict:
    given = key.rotation_given
    return key_dict(
        key.time,
        key.location,
        euler=key.euler if given and key.euler is not None else None,
        order=key.euler_order,
        quaternion=_quaternion_to_write(key, quaternion_as_given) if given and key.euler is None else None,
        scale=key.scale if key.scale_given else None,
        easing=None if key.easing is None else key.easing.to_json(),
        **_controls_to_dict(key),
    )


def _quaternion_to_write(key: Key, as_given: bool) -> tuple:
    return key.quaternion_given if as_given and key.quaternion_given is not None else key.rotation


def _path_frame_to_dict(frame: path_frames.PathFrame) -> dict:
    return path_frame_dict(
        frame.forward_axis,
        up=frame.up,
        frame=frame.frame,
        bank=frame.bank,
        max_bank=frame.max_bank,
        offset_interpolation=frame.offset_interpolation,
    )


def _controls_to_dict(key: Key) -> dict:
    entry: dict[str, Any] = {}
    if key.interpolation is not None:
        entry["interpolation"] = key.interpolation
    if key.tangent is not None:
        entry["tangent"] = key.tangent
    if key.velocity_broken:
        entry.update(
            {n: list(x) for n, x in (("in_velocity", key.in_velocity), ("out_velocity", key.out_velocity)) if x}
        )
    elif key.in_velocity is not None:
        entry["velocity"] = list(key.in_velocity)
    if key.scale_velocity is not None:
        entry["scale_velocity"] = list(key.scale_velocity)
    entry.update({n: x for n, x in zip(TCB, key.tcb, strict=True) if x is not None})
    return entry


def dumps(animation: Animation) -> str:
    """Preset JSON text: indented, one key per line block, ending with a newline."""
    return json.dumps(to_dict(animation), indent=2) + "\n"


def dump(animation: Animation, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write ``animation`` as a preset file, atomically; refuses to replace an existing file unless ``overwrite``."""
    return write_text_atomic(path, dumps(animation), overwrite=overwrite)


def is_json_schema(path: str | os.PathLike) -> bool:
    """True for a JSON Schema document (``presets/schema.json``): it sits among the presets but is not one."""
    try:
        data = json.loads(_read_regular_file(Path(path)))
    except (OSError, ValueError, RecursionError):  # PresetError is a ValueError (a FIFO is never opened)
        return False  # not a readable JSON file: the loader says what is wrong with it
    return isinstance(data, dict) and "$schema" in data and "format" not in data


def preset_files(folder: str | os.PathLike) -> list[Path]:
    """The preset files (``*.json`` but JSON Schemas) of ``folder``, sorted by name; none if it is not a folder."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.suffix.lower() == ".json" and not is_json_schema(p))


def shipped_presets_dir() -> Path:
    """The folder of shipped presets: inside the installed extension, or the repository's ``presets/``."""
    here = Path(__file__).resolve().parent.parent
    for candidate in (here / "presets", here.parent / "presets"):
        if candidate.is_dir():
            return candidate
    return here / "presets"
