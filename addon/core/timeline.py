"""Timelines of clips (preset format 3): canned animations placed one after another or layered, as Blender's NLA does.

A timeline preset gives ``"timeline": [CLIP, ...]`` instead of ``keys``; each clip is a generator
(``{"generator": NAME, "params": {...}}``), a preset file (``{"preset": "file.json"}``: next to the timeline's own
file, else a shipped preset's name) or an inline preset (``{"animation": {...}}``), placed and mixed as an NLA strip
is (``at``, ``blend``, ``influence``, ``blend_in`` / ``blend_out``, ``repeat``, ``speed``, ``reverse``).

Composition, per sample, per variant (the interpolating animation from the clips' interpolating ones, the
approximating one from theirs), bottom clip first, starting from the rest pose (location 0, identity, scale 1) as
Blender's NLA starts from the properties' defaults:

- the clip's own time: ``tau = fmod(t - start, D / speed) * speed`` (``D`` the clip's length; the end of a whole
  number of repeats is ``D``; ``reverse``: ``D - tau``); outside its span the first clip holds its pose both ways
  (the NLA's Hold), every other clip holds its last pose after it ends (Hold Forward) and gives nothing before it;
- its weight ``w = influence * ramp``, the ramp the NLA's: ``(t - start) / blend_in`` in the first ``blend_in``
  seconds, ``(end - t) / blend_out`` in the last ``blend_out`` seconds, else 1, at the time clamped to the span;
- ``replace`` mixes the clip's pose over what is below component by component, quaternions too
  (``below (1 - w) + pose w``, not normalised: Blender's ``nla_blend_value``; the rotation is normalised when the
  object's matrix is built, and so are the samples here, at the end);
- ``combine`` layers the clip's change from its own first pose (``L0, q0, S0`` at the clip's first key):
  ``below + w (L - L0)``, ``normalise(q_below) (q0^-1 q)^w``, ``S_below (S / S0)^w`` (Blender's
  ``nla_combine_value`` / ``nla_combine_quaternion``: the power turns by ``w acos(d_w)``, the long way when ``d_w``
  is negative, as Blender's ``pow_qt_fl_normalized`` does).

A weight of 0 leaves what is below untouched (as Blender skips the strip). The quaternion signs a clip mixes with
are those of its own rotation sampled once per frame in order (sign-continuous from its first key): the signs its
NLA strip's action holds (:mod:`canned_animations.blender.nla`), so the NLA evaluates to the same poses.

``read(validator, top)`` is the loader's timeline reader (:func:`core.animation.set_timeline_reader`);
``Timeline.compile(animation)`` gives :class:`TimelineMotion`, which samples as a :class:`core.motion.Motion` does.
"""

from __future__ import annotations

import contextvars
import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import animation as core_animation
from . import limits, rotations, splines
from . import motion as core_motion
from .animation import VARIANTS, Animation, Header, Key, PresetError, Validator

__all__ = [
    "BLENDS",
    "CLIP_FIELDS",
    "CLIP_SOURCES",
    "Clip",
    "Timeline",
    "TimelineMotion",
    "read",
]

#: A clip gives exactly one of these: a generator's name (with optional ``params``), a preset file, an inline preset.
CLIP_SOURCES = ("generator", "preset", "animation")
#: The placement and mixing fields of a clip, in the order they are written.
CLIP_FIELDS = ("label", "at", "blend", "influence", "blend_in", "blend_out", "repeat", "speed", "reverse")
#: How a clip mixes with what is below it (Blender's NLA blend types of the same names).
BLENDS = ("replace", "combine")
#: ``speed`` and ``repeat`` within what an NLA strip holds (its scale, 1 / speed, is 0.001 to 1000; its repeat 0.01
#: to 1000), so every timeline becomes NLA strips.
SPEED_RANGE = (1e-3, 1e3)
REPEAT_RANGE = (0.01, 1000.0)
#: ``at`` as a string: ``>`` (when the previous clip ends), ``<`` (when it starts) or a label, and an offset.
AT_PATTERN = re.compile(r"(?P<anchor>>|<|[a-z0-9_]+)(?P<offset>[+-](?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)?")
REST_POSE = (np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), np.ones(3))

# The timeline files being read (resolved paths, outermost first) and how deep timelines are nested in this read:
# a preset that includes itself, or nesting past limits.MAX_TIMELINE_NESTING, is refused at its clip.
_READING: contextvars.ContextVar[tuple[str, ...]] = contextvars.ContextVar("canim_timeline_files", default=())
_DEPTH: contextvars.ContextVar[int] = contextvars.ContextVar("canim_timeline_depth", default=0)


@dataclass(frozen=True)
class Clip:
    """One clip of a timeline: its animation and where and how it plays (times in the timeline's seconds)."""

    entry: dict  # the clip's JSON object as it is written back (its source and the fields given)
    animation: Animation
    start: float
    blend: str = "replace"
    influence: float = 1.0
    blend_in: float = 0.0
    blend_out: float = 0.0
    repeat: float = 1.0
    speed: float = 1.0
    reverse: bool = False
    label: str | None = None

    @property
    def first_time(self) -> float:
        """The clip's own first key time (its time 0 is this)."""
        return self.animation.keys[0].time

    @property
    def duration(self) -> float:
        """One pass of the clip in its own seconds (its loops included: ``Animation.clip_end``)."""
        return self.animation.clip_end - self.first_time

    @property
    def period(self) -> float:
        """One pass in the timeline's seconds."""
        return self.duration / self.speed

    @property
    def length(self) -> float:
        return self.period * self.repeat

    @property
    def end(self) -> float:
        return self.start + self.length

    def local(self, t: np.ndarray, *, holds_back: bool) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, w)`` at timeline times ``t``: the clip's own time (seconds from its first key) and its weight, 0
        where it gives nothing (before its start unless it ``holds_back``; the time is clamped to its span)."""
        clamped = np.clip(t, self.start, self.end)
        since = clamped - self.start
        tau = np.fmod(since, self.period) * self.speed
        if float(self.repeat).is_integer():  # the end of whole repeats is the clip's end, not its start again
            tau = np.where(since >= self.length, self.duration, tau)
        if self.reverse:
            tau = self.duration - tau
        w = np.full(len(t), self.influence)
        if self.blend_in > 0:
            ramp_in = clamped <= self.start + self.blend_in
            w = np.where(ramp_in, self.influence * since / self.blend_in, w)
        else:
            ramp_in = np.zeros(len(t), dtype=bool)
        if self.blend_out > 0:
            ramp_out = ~ramp_in & (clamped >= self.end - self.blend_out)
            w = np.where(ramp_out, self.influence * (self.end - clamped) / self.blend_out, w)
        if not holds_back:
            w = np.where(t < self.start, 0.0, w)
        return np.clip(tau, 0.0, self.duration), w

    def key_times(self) -> np.ndarray:
        """The clip's keys in the timeline's seconds, every repeat, within its span."""
        own = self.animation.times - self.first_time
        if self.reverse:
            own = self.duration - own
        passes = np.arange(math.ceil(self.repeat - 1e-12))
        times = self.start + (passes[:, None] * self.duration + own[None, :]).reshape(-1) / self.speed
        return times[times <= self.end + 1e-9]


@dataclass(frozen=True)
class Timeline:
    """The clips of a timeline preset in their order (the first is the bottom layer) and its header."""

    header: Header
    clips: tuple[Clip, ...]
    source: str = "<memory>"

    @property
    def start(self) -> float:
        return min(clip.start for clip in self.clips)

    @property
    def end(self) -> float:
        return max(clip.end for clip in self.clips)

    def to_dict(self) -> dict:
        """The timeline preset's JSON object: the header written out in full, each clip as given."""
        h = self.header
        return {
            "format": core_animation.FORMAT,
            "version": 3,
            "name": h.name,
            "description": h.description,
            "avatar": {"shape": h.avatar_shape, "size": h.avatar_size},
            "fps": int(h.fps) if float(h.fps).is_integer() else h.fps,
            "timeline": [dict(clip.entry) for clip in self.clips],
        }

    @functools.cached_property
    def composer(self) -> _Composer:
        return _Composer(self)

    def compile(self, animation: Animation) -> TimelineMotion:
        """The composed motion (``core.motion.compile`` hands a timeline's animation here)."""
        return TimelineMotion(animation, self)


class _ClipSampler:
    """One clip compiled once, with its rotation sampled once per frame (sign-continuous: the signs it mixes with)
    and its first pose, per variant."""

    def __init__(self, clip: Clip, prepared: np.ndarray | None = None):
        self.clip = clip
        self.motion = core_motion.compile(clip.animation)
        self.fps = float(clip.animation.fps)
        frames = max(1, math.ceil(clip.duration * self.fps - 1e-9))
        self.grid_tau = np.minimum(np.arange(frames + 1) / self.fps, clip.duration)
        prepared = np.unique(np.zeros(0) if prepared is None else prepared)
        self.prepared_tau = prepared[self.off_grid(prepared)]
        # one call for both: along a path a heading holds through a rest from the last moving sample of the call,
        # so the frames and the keys that play a rest hold the same heading (its NLA strip is made of these poses)
        sampled = self.motion.sample(clip.first_time + np.concatenate([self.grid_tau, self.prepared_tau]))
        g = len(self.grid_tau)
        #: per variant the clip's poses at its own frames (``grid_tau``): the signs it mixes with, and the poses
        #: :meth:`poses` gives wherever it is asked at one of those times (a clip that starts on a frame of the
        #: timeline is asked at its own frames)
        self.grid = {v: (sampled[v].location[:g], sampled[v].rotation[:g], sampled[v].scale[:g]) for v in VARIANTS}
        self.signs_of = {v: sampled[v].rotation[:g] for v in VARIANTS}
        self.first = {v: (sampled[v].location[0], sampled[v].rotation[0], sampled[v].scale[0]) for v in VARIANTS}
        #: per variant the poses at ``prepared_tau`` (the times the composer will ask for off the frames: the
        #: timeline's keys), sampled with the grid, each rotation in its grid neighbour's hemisphere
        self.prepared = {v: self._signed(v, sampled[v], slice(g, None), self.prepared_tau) for v in VARIANTS}

    #: How close (seconds) a time must be to one of the clip's own frames to take the pose sampled there.
    ON_GRID = 1e-12

    def _nearest(self, tau: np.ndarray) -> np.ndarray:
        return np.clip(np.rint(tau * self.fps).astype(np.int64), 0, len(self.grid_tau) - 1)

    def off_grid(self, tau: np.ndarray) -> np.ndarray:
        return np.abs(self.grid_tau[self._nearest(tau)] - tau) > self.ON_GRID

    def _signed(self, variant: str, sampled, rows, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sampled poses ``rows`` at ``tau``, each quaternion in the hemisphere of its nearest grid rotation."""
        rotation = sampled.rotation[rows]
        reference = self.signs_of[variant][self._nearest(tau)]
        flip = np.where(np.einsum("ij,ij->i", rotation, reference) < 0, -1.0, 1.0)
        return sampled.location[rows], rotation * flip[:, None], sampled.scale[rows]

    def poses(self, tau: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``(location, rotation, scale)`` per variant at the clip's own times ``tau`` (seconds from its first key);
        each quaternion in the hemisphere of the clip's own per-frame rotation nearest it in time. At the clip's own
        frames and its prepared times the poses sampled there once (the same values); elsewhere sampled now."""
        nearest = self._nearest(tau)
        off = np.flatnonzero(np.abs(self.grid_tau[nearest] - tau) > self.ON_GRID)
        found = np.zeros(0, dtype=np.int64)
        if off.size and self.prepared_tau.size:
            at = np.clip(np.searchsorted(self.prepared_tau, tau[off]), 0, self.prepared_tau.size - 1)
            below = np.maximum(at - 1, 0)
            at = np.where(
                np.abs(self.prepared_tau[below] - tau[off]) < np.abs(self.prepared_tau[at] - tau[off]), below, at
            )
            hit = np.abs(self.prepared_tau[at] - tau[off]) <= self.ON_GRID
            found, off, at = off[hit], off[~hit], at[hit]
        sampled = self.motion.sample(tau[off] + self.clip.first_time) if off.size else None
        result = {}
        for variant in VARIANTS:
            location, rotation, scale = (values[nearest] for values in self.grid[variant])
            if found.size:
                for values, prepared in zip((location, rotation, scale), self.prepared[variant], strict=True):
                    values[found] = prepared[at]
            if sampled is not None:
                location[off], rotation[off], scale[off] = self._signed(
                    variant, sampled[variant], slice(None), tau[off]
                )
            result[variant] = (location, rotation, scale)
        return result


def nla_power(q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``q^w`` of unit quaternions as Blender's ``pow_qt_fl_normalized``: the angle ``w acos(q_w)`` about q's axis
    (the long way when ``q_w < 0``). A q with no axis (``±1, 0, 0, 0``) gives ``(cos(w acos(q_w)), 0, 0, 0)``, as
    Blender's does: for a whole turn (-1) a rotation by nothing, once normalised."""
    angle = w * np.arccos(np.clip(q[:, 0], -1.0, 1.0))
    vector = q[:, 1:]
    length = np.sqrt(np.einsum("ij,ij->i", vector, vector))
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(length > 0, np.sin(angle) / length, 0.0)
    return np.concatenate([np.cos(angle)[:, None], vector * factor[:, None]], axis=1)


class _Composer:
    """The timeline's clips compiled once; :meth:`compose` mixes them at any times."""

    def __init__(self, timeline: Timeline):
        self.timeline = timeline
        # what the read asks for first (the keys and frames, _animation): off a clip's frames sampled with them
        fps = float(timeline.header.fps)
        first, last = core_animation.frame_span(timeline.start, timeline.end, fps)
        asked = np.concatenate([*(clip.key_times() for clip in timeline.clips), np.arange(first, last + 1) / fps])
        self.samplers = tuple(
            _ClipSampler(clip, self._prepared(clip, asked, holds_back=index == 0))
            for index, clip in enumerate(timeline.clips)
        )
        #: ``(time, composed)``: the timeline's frames at its own fps, composed with its keys when it is read (a
        #: bake, a check of the limits, the CSV all sample them next: one composition instead of two)
        self.remembered: tuple[np.ndarray, dict] | None = None

    @staticmethod
    def _prepared(clip: Clip, time: np.ndarray, *, holds_back: bool) -> np.ndarray:
        """The clip's own times at the timeline ``time`` where it weighs and plays (not held)."""
        tau, w = clip.local(time, holds_back=holds_back)
        return tau[(w > 0) & (time > clip.start) & (time < clip.end)]

    def remember(self, time: np.ndarray, composed: dict) -> None:
        self.remembered = (np.array(time, dtype=float), composed)

    def layers(self, time: np.ndarray):
        """Per clip ``(clip, rows, w, poses)``: the rows of ``time`` where it weighs (None: all), their weights and
        the clip's poses there (sampled only inside its span; its held poses sampled once)."""
        for index, sampler in enumerate(self.samplers):
            clip = sampler.clip
            tau, w = clip.local(time, holds_back=index == 0)
            weighs = w > 0
            if weighs.all():
                rows = None
            else:
                rows = np.flatnonzero(weighs)
                if rows.size == 0:
                    continue
                tau, w, t = tau[rows], w[rows], time[rows]
            t = time if rows is None else t
            held = (t <= clip.start) | (t >= clip.end)
            if held.any():
                poses = self._with_held(sampler, tau, held)
            else:
                poses = sampler.poses(tau)
            yield sampler, rows, w, poses

    @staticmethod
    def _with_held(sampler: _ClipSampler, tau: np.ndarray, held: np.ndarray):
        """The poses at ``tau`` where the clip plays, and at its two held times (start, end) sampled once each (or
        looked up, as the others, where they are on the clip's own frames: its first and last are)."""
        ends = np.array([tau[held].min(), tau[held].max()])
        if not sampler.off_grid(ends).any():
            return sampler.poses(tau)
        inside = np.flatnonzero(~held)
        sampled = sampler.poses(np.concatenate([tau[inside], ends]))
        order = np.empty(len(tau), dtype=np.intp)
        order[inside] = np.arange(len(inside))
        order[held] = np.where(tau[held] == ends[1], len(inside) + 1, len(inside))
        return {
            variant: tuple(np.take(values, order, axis=0) for values in arrays) for variant, arrays in sampled.items()
        }

    def compose(self, time: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``(location, rotation, scale)`` per variant at ``time``; the rotation as the NLA leaves it (not unit)."""
        if self.remembered is not None and np.array_equal(time, self.remembered[0]):
            return {v: tuple(values.copy() for values in arrays) for v, arrays in self.remembered[1].items()}
        n = len(time)
        state = {v: [np.zeros((n, 3)), np.tile(REST_POSE[1], (n, 1)), np.ones((n, 3))] for v in VARIANTS}
        owned = dict.fromkeys(VARIANTS, True)  # False: the state holds a clip's own arrays (copied before writing)
        for sampler, rows, w, poses in self.layers(time):
            whole = bool((w == 1.0).all())  # the mix at full weight, without its arithmetic
            wc = w[:, None]
            for variant in VARIANTS:
                below = state[variant] if rows is None else [values[rows] for values in state[variant]]
                mixed = self._mix(sampler, variant, below, poses[variant], w, wc, whole)
                if rows is None:
                    state[variant] = mixed
                    owned[variant] = not (whole and sampler.clip.blend == "replace")
                else:
                    if not owned[variant]:
                        state[variant] = [values.copy() for values in state[variant]]
                        owned[variant] = True
                    for values, part in zip(state[variant], mixed, strict=True):
                        values[rows] = part
        return {v: tuple(state[v]) for v in VARIANTS}

    @staticmethod
    def _mix(sampler, variant, below, pose, w, wc, whole) -> list[np.ndarray]:
        """One clip's pose mixed over ``below`` (new arrays: nothing is changed in place)."""
        location, rotation, scale = below
        lc, qc, sc = pose
        if sampler.clip.blend == "replace":
            if whole:
                return [lc, qc, sc]
            return [location + (lc - location) * wc, rotation + (qc - rotation) * wc, scale + (sc - scale) * wc]
        l0, q0, s0 = sampler.first[variant]
        change = rotations.normalize_as_blender(rotations.multiply_rows(rotations.conjugate(q0)[None, :], qc))
        ratio = sc / s0
        if not whole:
            change, ratio = nla_power(change, w), ratio**wc
        return [
            location + (lc - l0) * wc,
            rotations.multiply_rows(rotations.normalize_as_blender(rotation), change),
            scale * ratio,
        ]


class TimelineMotion(core_motion.Motion):
    """The composed motion of a timeline, with the interface of :class:`core.motion.Motion`: ``sample_frames``,
    ``sample``, ``key_times`` / ``key_locations`` (the composed poses at the clips' keys), ``curves`` (per variant a
    Hermite chain through those poses with the composed velocity there: for drawing guides and plots),
    ``control_polygons``, ``key_distances``; every channel sampled (``native_channels`` gives None)."""

    def __init__(self, animation: Animation, timeline: Timeline):  # Motion's own __init__ builds key curves: none here
        self.animation = animation
        self.timeline = timeline
        self.composer = timeline.composer
        self.key_times = animation.times
        self.key_locations = np.array([k.location for k in animation.keys])
        self.easings = animation.segment_easings()
        self.segments = ("curve",) * (len(animation.keys) - 1)
        self.scale_curves = {v: None for v in VARIANTS}
        self.rotation_curve = None

    @functools.cached_property
    def curves(self) -> dict[str, splines.CubicBezierChain]:
        """The drawn curves, made when first asked for (guides, plots, key distances): a bake never needs them."""
        times = self.key_times
        h = min(1e-4, float(np.diff(times).min()) / 4)
        sampled = self.sample(np.concatenate([times, np.clip(times - h, times[0], None), times + h]))
        n = len(times)
        curves = {}
        for variant in VARIANTS:
            location = sampled[variant].location
            at, before, after = location[:n], location[n : 2 * n], location[2 * n :]
            arrive, leave = _drawn_slopes(times, at, before, after, h)
            curves[variant] = splines.hermite(times, at, in_tangents=arrive, out_tangents=leave)
        return curves

    def _sample(self, frame: np.ndarray, time: np.ndarray, fps: float) -> dict[str, core_motion.Samples]:
        composed = self.composer.compose(time)
        result = {}
        for variant in VARIANTS:
            location, rotation, scale = composed[variant]
            result[variant] = core_motion.Samples(
                name=self.animation.action_name(variant),
                variant=variant,
                fps=fps,
                frame=frame,
                time=time,
                location=location,
                rotation=rotations.make_sign_continuous(rotations.normalize_as_blender(rotation)),
                scale=scale,
            )
        return result

    def native_channels(self, variant: str) -> dict[str, None]:
        """Every channel of a timeline is sampled."""
        return {"location": None, "scale": None}

    def artist_channels(self, variant: str) -> dict:
        """None of a timeline's channels is an artist's F-curve written back as it is (every one is sampled)."""
        return {}

    def limit_field(self, time: float, quantity: str) -> tuple[str, str]:
        """``(field, why)`` of a limit ``core.motion.check_limits`` finds passed at ``time``: the clip with the
        largest share of ``quantity`` there (a replace clip's pose, a combine clip's change from its first pose, each
        times its weight; a scale as its logarithm), named ``timeline[i]`` (the composed keys are no field)."""
        t = np.array([float(time)])
        best, found = -1.0, 0
        for sampler, _rows, w, poses in self.composer.layers(t):
            combine = sampler.clip.blend == "combine"
            for variant in VARIANTS:
                location, _, scale = poses[variant]
                first_location, _, first_scale = sampler.first[variant]
                if quantity == "scale":
                    ratio = np.abs(scale[0] / first_scale if combine else scale[0])
                    share = float(np.abs(np.log(np.maximum(ratio, 1e-300))).max() * w[0])
                else:
                    share = float(np.abs(location[0] - first_location if combine else location[0]).max() * w[0])
                if share > best:
                    best, found = share, self.composer.samplers.index(sampler)
        clip = self.timeline.clips[found]
        return f"timeline[{found}]", f" (the clip {clip.animation.name}, {clip.blend}, from {clip.start:g} s)"


# --------------------------------------------------------------------------------------------------------------------
# Reading


def read(v: Validator, top: dict) -> Animation:
    """The loader's reader of a timeline preset (``top`` has a ``timeline``): the clips checked at their fields,
    loaded and placed; the :class:`Animation` whose ``timeline`` is the :class:`Timeline` and whose ``keys`` are the
    composed poses at every clip's keys and at the timeline's start and end."""
    v.allowed(top, "", required={"format", "version", "name", "timeline"}, optional={"description", "avatar", "fps"})
    header = core_animation.read_header(v, top)
    v.needs_version_3("timeline")
    raw = top["timeline"]
    if not isinstance(raw, list) or not raw:
        v.fail("timeline", f"must be a non-empty list of clips, got {_kind(raw)}")
    depth = _DEPTH.get() + 1
    if depth > limits.MAX_TIMELINE_NESTING:
        v.fail("timeline", f"timelines nested {depth} deep; at most {limits.MAX_TIMELINE_NESTING}")
    reading = _READING.get()
    own = _file_of(v.source)
    tokens = (_DEPTH.set(depth), _READING.set((*reading, own) if own and own not in reading else reading))
    try:
        clips = _clips(v, raw)
    finally:
        _READING.reset(tokens[1])
        _DEPTH.reset(tokens[0])
    timeline = Timeline(header, tuple(clips), source=v.source)
    _check_span(v, timeline)
    return _animation(v, timeline)


def _kind(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(value), "a number" if isinstance(value, (int, float)) else type(value).__name__
    )


def _file_of(source: str) -> str | None:
    """The resolved path of a source that is a file (not ``<string>`` / ``<memory>``), else None."""
    path = Path(source)
    return str(path.resolve()) if not source.startswith("<") and path.is_file() else None


def _clips(v: Validator, raw: list) -> list[Clip]:
    clips: list[Clip] = []
    labels: dict[str, Clip] = {}
    for index, entry in enumerate(raw):
        path = f"timeline[{index}]"
        v.mapping(entry, path)
        given = [name for name in CLIP_SOURCES if name in entry]
        if len(given) != 1:
            what = "none" if not given else " and ".join(given)
            v.fail(path, f"a clip gives exactly one of {', '.join(CLIP_SOURCES)} (this one gives {what})")
        optional = set(CLIP_FIELDS) | ({"params"} if given[0] == "generator" else set())
        v.allowed(entry, path, required={given[0]}, optional=optional)
        clip_animation = _clip_animation(v, entry, given[0], path)
        label = None
        if "label" in entry:
            label = v.string(entry["label"], f"{path}.label")
            if not core_animation.NAME_PATTERN.fullmatch(label):
                v.fail(f"{path}.label", f"{label!r} must match [a-z0-9_]+")
            if label in labels:
                v.fail(f"{path}.label", f"{label!r} labels timeline[{raw.index(labels[label].entry)}] already")
        start = _start(v, entry.get("at", ">"), f"{path}.at", clips, labels)
        options = _mixing(v, entry, path)
        clip = Clip(entry=_entry(entry, given[0]), animation=clip_animation, start=start, label=label, **options)
        _check_blends(v, clip, path, entry)
        clips.append(clip)
        if label is not None:
            labels[label] = clip
    return clips


def _entry(entry: dict, source: str) -> dict:
    """The clip as it is written back: its source, then the fields given in :data:`CLIP_FIELDS` order."""
    written = {source: entry[source]}
    if source == "generator" and "params" in entry:
        written["params"] = entry["params"]
    written.update({name: entry[name] for name in CLIP_FIELDS if name in entry})
    return written


def _prefixed(v: Validator, exc: PresetError, prefix: str) -> PresetError:
    """A refusal inside a clip's own preset, at its place in the timeline (``timeline[2].params.height``)."""
    inner = "" if exc.path == "(top level)" else f".{exc.path}"
    return PresetError(v.source, f"{prefix}{inner}", exc.reason, rule=exc.rule)


def _clip_animation(v: Validator, entry: dict, source: str, path: str) -> Animation:
    if source == "generator":
        name = v.string(entry["generator"], f"{path}.generator")
        data = {"format": core_animation.FORMAT, "version": 2, "generator": name}
        if "params" in entry:
            data["params"] = v.mapping(entry["params"], f"{path}.params")
        try:
            return core_animation.from_dict(data, source=v.source)
        except PresetError as exc:
            raise _prefixed(v, exc, path) from None
    if source == "animation":
        data = v.mapping(entry["animation"], f"{path}.animation")
        try:
            return core_animation.from_dict(data, source=v.source)
        except PresetError as exc:
            raise _prefixed(v, exc, f"{path}.animation") from None
    name = v.string(entry["preset"], f"{path}.preset")
    file = _preset_file(v, name, f"{path}.preset")
    resolved = str(file.resolve())
    reading = _READING.get()
    if resolved in reading:
        chain = " -> ".join(Path(p).name for p in (*reading[reading.index(resolved) :], resolved))
        v.fail(f"{path}.preset", f"{name!r} includes itself ({chain}); a timeline cannot contain itself")
    try:
        return core_animation.load(file)
    except PresetError as exc:
        v.fail(f"{path}.preset", f"{name!r} is not a usable preset: {exc}")


def _preset_file(v: Validator, name: str, path: str) -> Path:
    """A preset file next to the timeline's own file, else a shipped preset of that name (``.json`` optional)."""
    candidates = []
    own = _file_of(v.source)
    if own is not None or Path(name).is_absolute():
        candidates.append(Path(own).parent / name if own is not None else Path(name))
    shipped = core_animation.shipped_presets_dir()
    candidates += [shipped / name, shipped / f"{name}.json"]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    names = ", ".join(p.stem for p in core_animation.preset_files(shipped))
    where = "next to this timeline or " if own is not None else ""
    v.fail(path, f"unknown clip source {name!r}: no such file {where}among the shipped presets ({names})")


def _start(v: Validator, at: Any, path: str, clips: list[Clip], labels: dict[str, Clip]) -> float:
    """The clip's start in seconds from ``at``: a number, or ``>`` / ``<`` / a label with an optional offset."""
    if isinstance(at, str):
        match = AT_PATTERN.fullmatch(at)
        if match is None:
            v.fail(path, f'{at!r} is not a start: a number of seconds, ">", "<", or a label, each with "+S" or "-S"')
        anchor, offset = match["anchor"], float(match["offset"] or 0.0)
        if not math.isfinite(offset):
            v.fail(path, f"{at!r}: the offset must be finite")
        previous = clips[-1] if clips else None
        if anchor == ">":
            base = previous.end if previous else 0.0
        elif anchor == "<":
            base = previous.start if previous else 0.0
        elif anchor in labels:
            base = labels[anchor].start
        else:
            known = ", ".join(labels) or "none"
            v.fail(path, f"unknown label {anchor!r} (labels of the clips before this one: {known})")
        start = base + offset
    else:
        start = v.number(at, path)
    if start < 0:
        v.fail(path, f"{at!r} starts the clip at {start:g} s: a timeline starts at 0 s or later")
    return start


def _mixing(v: Validator, entry: dict, path: str) -> dict:
    options: dict[str, Any] = {}
    if "blend" in entry:
        options["blend"] = v.choice(entry["blend"], f"{path}.blend", BLENDS)
    if "influence" in entry:
        options["influence"] = v.within(entry["influence"], f"{path}.influence", 0.0, 1.0)
    for name in ("blend_in", "blend_out"):
        if name in entry:
            value = v.number(entry[name], f"{path}.{name}")
            if value < 0:
                v.fail(f"{path}.{name}", f"must be 0 or more seconds, got {value:g}")
            options[name] = value
    for name, (lo, hi) in (("repeat", REPEAT_RANGE), ("speed", SPEED_RANGE)):
        if name in entry:
            value = v.number(entry[name], f"{path}.{name}", positive=True)
            if not lo <= value <= hi:
                v.fail(f"{path}.{name}", f"{value:g} is out of range: must be from {lo:g} to {hi:g}")
            options[name] = value
    if "reverse" in entry:
        options["reverse"] = v.boolean(entry["reverse"], f"{path}.reverse")
    return options


def _check_blends(v: Validator, clip: Clip, path: str, entry: dict) -> None:
    total = clip.blend_in + clip.blend_out
    if total > clip.length * (1 + 1e-9):
        field = "blend_out" if "blend_out" in entry else "blend_in"
        v.fail(
            f"{path}.{field}",
            f"blend_in {clip.blend_in:g} s + blend_out {clip.blend_out:g} s is longer than the clip "
            f"({clip.length:g} s)",
        )


def _check_span(v: Validator, timeline: Timeline) -> None:
    fps = timeline.header.fps
    first, last = core_animation.frame_span(timeline.start, timeline.end, fps)
    if last > limits.MAX_FRAME or last - first + 1 > limits.MAX_FRAMES:
        index = max(range(len(timeline.clips)), key=lambda i: timeline.clips[i].end)
        v.fail(
            f"timeline[{index}]",
            f"the timeline ends at {timeline.end:.6g} s, frame {last:,} at {fps:g} fps: at most "
            f"{limits.MAX_FRAMES:,} frames, up to frame {limits.MAX_FRAME:,}",
        )


def _animation(v: Validator, timeline: Timeline) -> Animation:
    """The timeline's Animation: its keys the composed (interpolating) poses at every clip's keys and at its ends,
    keys closer than the loader's spacing merged (the earlier kept, the end always)."""
    fps = timeline.header.fps
    times = np.unique(np.concatenate([[timeline.start, timeline.end], *(c.key_times() for c in timeline.clips)]))
    times = times[(times >= timeline.start) & (times <= timeline.end)]
    spacing = max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / fps)
    end = timeline.end
    kept = [float(times[0])]
    for t in times[1:-1].tolist():  # a loop over keys at read time (not samples)
        if t - kept[-1] >= spacing and end - t >= spacing:
            kept.append(t)
    if end > kept[0]:
        kept.append(float(end))
    if len(kept) > limits.MAX_KEYS:
        v.fail("timeline", f"the clips compose {len(kept):,} keys, more than the cap of {limits.MAX_KEYS:,}")
    if len(kept) < 2:
        v.fail("timeline", "the clips span no time")
    key_times = np.array(kept)
    h = timeline.header
    # the keys and the frames (as core.motion.frames_of gives them) composed at once; the frames' part remembered
    first, last = core_animation.frame_span(timeline.start, end, float(fps))
    frame_times = np.arange(first, last + 1) / float(fps)
    composed = timeline.composer.compose(np.concatenate([key_times, frame_times]))
    n = len(key_times)
    timeline.composer.remember(frame_times, {v: tuple(a[n:] for a in arrays) for v, arrays in composed.items()})
    location, rotation, scale = (a[:n] for a in composed["interpolating"])
    rotation = rotations.make_sign_continuous(rotations.normalize_as_blender(rotation))
    rows = zip(key_times.tolist(), location.tolist(), scale.tolist(), rotation.tolist(), strict=True)
    keys = tuple(Key.poses((t, p, s, {"rotation": tuple(q)}) for t, p, s, q in rows))  # Python floats at once
    return Animation(
        name=h.name,
        keys=keys,
        description=h.description,
        avatar_shape=h.avatar_shape,
        avatar_size=h.avatar_size,
        fps=h.fps,
        source=v.source,
        timeline=timeline,
    )


core_animation.set_timeline_reader(read)


def _drawn_slopes(times, at, before, after, h) -> tuple[np.ndarray, np.ndarray]:
    """The one-sided velocities arriving at and leaving each key (``before`` / ``after``: the poses ``h`` either
    side), each held to three times its neighbouring chord's, per component: where a clip replaces the pose at once
    the drawing bends there instead of shooting off (a finite difference across a jump is no velocity)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        chords = np.diff(at, axis=0) / np.diff(times)[:, None]
        arrive = np.where(times[:, None] - h < times[0], 0.0, (at - before) / h)
        leave = np.where(times[:, None] + h > times[-1], 0.0, (after - at) / h)
    bound_in = 3.0 * np.abs(np.concatenate([chords[:1], chords]))
    bound_out = 3.0 * np.abs(np.concatenate([chords, chords[-1:]]))
    return np.clip(arrive, -bound_in, bound_in), np.clip(leave, -bound_out, bound_out)
