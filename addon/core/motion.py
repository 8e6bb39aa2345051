"""One compiled motion per animation: its curves built once, sampled by every consumer.

``compile(animation)`` builds the location and scale curves of both variants and the rotation curve once (the curve
constructors check the keys there); the bake, the exact keys, the CSV, the guides, the plots and the preview
all take the :class:`Motion` and sample it::

    motion = compile(animation)
    motion.sample_frames()            # {"interpolating": Samples, "approximating": Samples}, once per frame
    motion.sample(times)              # the same at any times (seconds)
    motion.curves["approximating"]    # the location curve (CubicBezierChain or BezierCurve)
    motion.rotation_curve             # the keys' rotations (core.rotations.RotationCurve)
    motion.key_distances(), motion.control_polygons(), motion.exact_location_chains()

Timing: easing re-times each segment (position, rotation and scale alike). Constant speed re-times each variant by its
path's arc length, and the rotation and scale follow the same re-timing, so every key's pose stays at its place on
the path (a heading keyed along the path still faces along it); only when things happen changes.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import channels, limits, path_frames, rotations, splines, tangents, timing
from .animation import VARIANTS, Animation, Key, PresetError, frame_span

__all__ = [
    "Motion",
    "NativeChannel",
    "Samples",
    "check_limits",
    "compile",
    "compile_checked",
    "frames_of",
    "of",
    "sample",
]


@dataclass(frozen=True)
class Samples:
    """One animation sampled at ``time`` (once per frame from ``sample_frames``). ``rotation`` is unit and
    sign-continuous (wxyz)."""

    name: str  # the action name, ``<animation>.<variant>``
    variant: str
    fps: float
    frame: np.ndarray  # (N,) int from sample_frames; time * fps (float) from sample(times)
    time: np.ndarray  # (N,) seconds, frame / fps
    location: np.ndarray  # (N, 3)
    rotation: np.ndarray  # (N, 4) wxyz
    scale: np.ndarray  # (N, 3)

    def __len__(self) -> int:
        return len(self.frame)


@dataclass(frozen=True)
class NativeChannel:
    """One 3-component channel (location or scale) of one variant as Blender keys that evaluate to the core's curve
    exactly: one key per piece boundary of ``chain`` (``chain.times`` seconds, handles at 1/3 and 2/3 of each piece).

    ``kinds[i]`` says how piece ``i`` (the segment that starts at key ``i``) is written: ``"curve"`` BEZIER with FREE
    handles at the chain's inner control points; ``"linear"`` LINEAR; ``"step"`` CONSTANT (holds key ``i``'s value);
    ``"eased"`` Blender's easing interpolation from key ``i``'s value to key ``i + 1``'s with ``easings[i]``;
    ``"fitted"`` the artist's channels (``easings[i]`` their ``core.channels.ChannelPath``: a function of time, which
    Blender takes as the F-curves themselves and exporters fit).
    ``corners[k]`` marks a key whose two handles are not aligned (a corner or broken velocities)."""

    chain: Any  # splines.CubicBezierChain
    kinds: tuple[str, ...]
    easings: tuple[Any, ...]  # easing.Easing | None per piece
    corners: tuple[bool, ...]
    #: Some pieces are keys at whole frames of a segment Blender cannot express (the chain is the curve there only).
    dense: bool = False

    @property
    def exact_chain(self) -> bool:
        """The chain itself is the curve everywhere (no dense or fitted pieces)."""
        return not self.dense and "fitted" not in self.kinds


def frames_of(animation: Animation, fps: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The integer frames that cover every key at ``fps`` and their times (``frame / fps``, the player's clock).

    A first or last key between two frames is covered by the frame before / after it, which shows that key's pose
    (sampling holds the first and last poses outside the keys' span), so a clip always starts at the first key's
    pose and comes to rest at the last one's.
    """
    fps = float(animation.fps if fps is None else fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    first, last = frame_span(animation.keys[0].time, animation.clip_end, fps)
    frame = np.arange(first, last + 1)
    return frame, frame / fps


class Motion:
    """Both animations of ``animation`` with every curve built once (see the module's docstring)."""

    def __init__(self, animation: Animation):
        self.animation = animation
        self.key_times = animation.times
        self.key_locations = np.array([k.location for k in animation.keys])
        self.easings = animation.segment_easings()
        self.segments = tuple(k.segment for k in animation.keys[:-1])
        self.controls = _controls(animation, "location")
        #: The artist's own F-curves (format 3): the interpolating motion of the properties they give.
        self.artist = animation.curves
        self.curves = {v: self._family_curve(v, self.key_locations, self.controls) for v in VARIANTS}
        scales = np.array([k.scale for k in animation.keys])
        scale_controls = _controls(animation, "scale")
        constant = np.ptp(scales, axis=0).max() == 0 and not scale_controls.shaped  # no curve, no overshoot
        self._constant_scale = scales[0] if constant else None
        self._scale_signs = np.where(scales[0] < 0, -1.0, 1.0)
        self.scale_curves = {v: None if constant else self._family_curve(v, scales, scale_controls) for v in VARIANTS}
        # the curves go on past the keys over the frames that cover them (their extrapolation, as Blender shows it)
        first, last = frame_span(self.key_times[0], self.key_times[-1], animation.fps)
        span = {"start": min(first / animation.fps, self.key_times[0])}
        span["end"] = max(last / animation.fps, self.key_times[-1])
        #: The keys' location as Blender's F-curves where a key's tangent is Blender's (auto_clamped, vector).
        self.handle_curves = None
        if tangents.uses_blender_handles(self.controls):  # the loader refuses tangents next to the curves' location
            self.handle_curves = self.blender_handle_curves()
            self.curves["interpolating"] = channels.ChannelPath(self.handle_curves, "location", **span)
        for prop, table in (("location", self.curves), ("scale", self.scale_curves)):
            if self.artist is not None and self.artist.given(prop):
                table["interpolating"] = channels.ChannelPath(self.artist, prop, **span)
        self.rotation_curve = _rotation_curve(animation)
        self._quats = rotations.make_sign_continuous(np.array([k.rotation for k in animation.keys]))

    def blender_handle_curves(self) -> channels.ArtistCurves:
        """The keys' interpolating location as Blender's F-curves (``core.tangents.blender_curves``): Blender's own
        handles where a key's tangent is Blender's, FREE handles at thirds along their tangents elsewhere."""
        animation = self.animation
        family = animation.family("interpolating")
        return tangents.blender_curves(
            family,
            self.key_times,
            self.key_locations,
            closed=animation.closed,
            options=_family_options(animation, family),
            controls=self.controls,
            fps=animation.fps,
        )

    def _family_curve(self, variant: str, points: np.ndarray, controls: tangents.KeyControls):
        """The variant's curve through (interpolating) or near (approximating) ``points``; per-key control shapes
        the interpolating one (the approximating one treats the keys as control points)."""
        animation = self.animation
        family = animation.family(variant)
        options = _family_options(animation, family)
        if variant == "interpolating" and (family == "monotone" or controls.shaped):
            return tangents.shaped_chain(
                family, self.key_times, points, closed=animation.closed, options=options, controls=controls
            )
        return splines.make_curve(family, self.key_times, points, closed=animation.closed, **options)

    @property
    def retimed(self) -> bool:
        """True when easing or constant speed change the curves' time law (then no exact Bezier keys)."""
        return self.animation.constant_speed or any(not e.is_linear for e in self.easings)

    def sample_frames(self, fps: float | None = None) -> dict[str, Samples]:
        """Both animations once per frame at ``fps`` (default: the animation's)."""
        frame, time = frames_of(self.animation, fps)
        return self._sample(frame, time, float(self.animation.fps if fps is None else fps))

    def sample(self, times, *, fps: float | None = None) -> dict[str, Samples]:
        """Both animations at ``times`` (seconds; held at the first / last pose outside the keys' span)."""
        fps = float(self.animation.fps if fps is None else fps)
        time = np.asarray(times, dtype=float).reshape(-1)
        return self._sample(time * fps, time, fps)

    def _sample(self, frame: np.ndarray, time: np.ndarray, fps: float) -> dict[str, Samples]:
        base, cycle = self._base_time(time)
        unlooped = base if self.animation.loop_mode == "none" else None  # the artist's curves, unclamped
        poses = self._poses(np.clip(base, self.key_times[0], self.key_times[-1]), unclamped=unlooped)
        result = {}
        for variant in VARIANTS:
            location, rotation, scale = poses[variant]
            if self.animation.loop_mode == "offset" and cycle.max(initial=0) > 0:
                location, rotation = self._offset_cycles(variant, location, rotation, cycle)
            result[variant] = Samples(
                name=self.animation.action_name(variant),
                variant=variant,
                fps=fps,
                frame=frame,
                time=time,
                location=location,
                rotation=rotation,
                scale=scale,
            )
        return result

    def _base_time(self, time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each clock time's time in the keys' span and its cycle: cycle and offset repeat the span, ping_pong plays
        it forward then backward."""
        animation = self.animation
        if animation.loop_mode == "none":
            return time, np.zeros(len(time), dtype=int)
        start, span = self.key_times[0], self.key_times[-1] - self.key_times[0]
        u = (time - start) / span
        cycle = np.clip(np.floor(u), 0, animation.cycles - 1).astype(int)
        phase = np.clip(u - cycle, 0.0, 1.0)
        if animation.loop_mode == "ping_pong":
            phase = np.where(cycle % 2 == 1, 1.0 - phase, phase)
            cycle = cycle // 2
        return start + phase * span, cycle

    def _poses(self, held: np.ndarray, *, unclamped=None) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``(location, rotation, scale)`` of each variant at held key-span times; the artist's curves at the
        ``unclamped`` times where given (outside the keys' span they go on as Blender's F-curves do: their
        extrapolation and Cycles, what the exact bake's keys show there)."""
        if self.animation.constant_speed:  # no easing, steps or velocities with it (the loader says so)
            poses = {}
            for variant in VARIANTS:
                warped = timing.constant_speed_times(self.curves[variant], held)
                timeline = _Timeline.plain(warped)
                key_rotation = None if self._no_offsets else self._key_rotation(variant, warped)
                rotation = self._oriented(variant, timeline, key_rotation)
                poses[variant] = (self.curves[variant].position(warped), rotation, self._scale(variant, timeline))
            return poses
        timeline = self._timeline(held)
        shared = None if self._no_offsets else self._rotation_along(timeline)
        artist_t = timeline.retimed if unclamped is None else unclamped
        return {
            variant: (
                self._location(variant, timeline, artist_t),
                self._oriented(variant, timeline, self._artist_rotation(variant, artist_t, shared)),
                self._scale(variant, timeline, artist_t),
            )
            for variant in VARIANTS
        }

    def _location(self, variant: str, timeline: _Timeline, artist_t: np.ndarray) -> np.ndarray:
        if self._artists(variant, "location"):
            return self.curves[variant].position(artist_t)
        return self._along(self.curves[variant], variant, timeline)

    def _artists(self, variant: str, prop: str) -> bool:
        """True where the artist's curves give ``prop`` of ``variant`` (only ever the interpolating one)."""
        return variant == "interpolating" and self.artist is not None and self.artist.given(prop)

    def _artist_rotation(self, variant: str, t: np.ndarray, shared: np.ndarray | None) -> np.ndarray | None:
        """The artist's rotation channels at ``t`` where they give it, else the keys' ``shared`` rotation."""
        if not self._artists(variant, "rotation"):
            return shared
        return rotations.make_sign_continuous(self.artist.rotation_at(t))

    def _key_rotation(self, variant: str, t: np.ndarray) -> np.ndarray:
        """The rotation at (re-timed) ``t``: the artist's channels, or the keys' rotation curve."""
        if self._artists(variant, "rotation"):
            return self._artist_rotation(variant, t, None)
        return self.rotation_curve.evaluate(t)

    def _oriented(self, variant: str, timeline: _Timeline, key_rotation: np.ndarray) -> np.ndarray:
        """The rotation: the keys' own, or with follow_path the path's frame with the keys' as offsets in it."""
        frame = self.animation.path_frame
        if frame is None:
            return key_rotation
        curve = self.curves[variant]
        t = np.clip(timeline.retimed, curve.start, curve.end) if not curve.closed else timeline.retimed
        ordered = len(t) < 2 or bool((t[1:] >= t[:-1]).all())
        order = slice(None) if ordered else np.argsort(t, kind="stable")  # headings hold in time order at rests
        ts = t[order]
        velocity = curve.velocity(ts)
        forward = path_frames.tangents(curve, ts, scale=self._scale_of_path, velocity=velocity)
        if frame.frame == "minimal":
            normal = self._minimal_frame(variant).normals_at(curve, ts, scale=self._scale_of_path, tangent=forward)
        else:
            normal = path_frames.up_frame_normals(forward, frame.up)
        warp = self._warp_rate(timeline.held)[order]
        roll = path_frames.bank_angles(curve, ts, warp, frame, velocity=velocity)
        oriented = path_frames.orientations(forward, normal, roll, frame)
        if not ordered:
            oriented[order] = oriented.copy()
        if key_rotation is None:  # no key gives an offset
            return oriented
        return rotations.make_sign_continuous(rotations.normalize(rotations.multiply(oriented, key_rotation)))

    @functools.cached_property
    def _no_offsets(self) -> bool:
        """follow_path with every key at the identity: the path's frame alone (no offset rotation to compose)."""
        identity = np.abs(np.abs(self._quats[:, 0]) - 1.0).max() == 0.0
        return self.animation.path_frame is not None and bool(identity)

    @functools.cached_property
    def _scale_of_path(self) -> float:
        extent = float(np.ptp(self.key_locations, axis=0).max())
        return max(extent / max(self.key_times[-1] - self.key_times[0], 1e-9), 1e-12)

    @functools.lru_cache(maxsize=2)  # noqa: B019 - one per variant, for the motion's life
    def _minimal_frame(self, variant: str) -> path_frames.MinimalFrame:
        frame = self.animation.path_frame
        return path_frames.MinimalFrame.build(
            self.curves[variant],
            self.key_times,
            up=frame.up,
            fps=self.animation.fps,
            closed=self.animation.closed,
            scale=self._scale_of_path,
        )

    def _warp_rate(self, held: np.ndarray) -> np.ndarray:
        """d(path time)/d(clock time): 1 unless easing or constant speed re-time the path (by a central difference of
        the time map, not of the path)."""
        if not self.retimed:
            return np.ones(len(held))
        delta = 1e-6 * max(self.key_times[-1] - self.key_times[0], 1e-9)
        lo = np.clip(held - delta, self.key_times[0], self.key_times[-1])
        hi = np.clip(held + delta, self.key_times[0], self.key_times[-1])
        if self.animation.constant_speed:
            curve = self.curves["interpolating"]
            mapped = timing.constant_speed_times(curve, np.concatenate([lo, hi]))
        else:
            mapped = np.concatenate([self._timeline(lo).retimed, self._timeline(hi).retimed])
        with np.errstate(divide="ignore", invalid="ignore"):
            rate = (mapped[len(held) :] - mapped[: len(held)]) / (hi - lo)
        return np.where(hi > lo, rate, 0.0)

    def _offset_cycles(self, variant, location, rotation, cycle) -> tuple[np.ndarray, np.ndarray]:
        """Cycle k moved by T^k, T the rigid transform from the first pose to the last (location and rotation
        together, so a turning avatar keeps facing along its path)."""
        ends = self._poses(self.key_times[[0, -1]])[variant]
        (p0, p1), (q0, q1) = ends[0], ends[1]
        turn = rotations.normalize(rotations.multiply(q1, rotations.conjugate(q0)))
        shift = p1 - rotations.rotate_vectors(turn, p0)
        location, rotation = location.copy(), rotation.copy()
        power, offset = np.array([1.0, 0, 0, 0]), np.zeros(3)
        for k in range(1, int(cycle.max()) + 1):  # a loop over cycles (few), each vectorised
            power = rotations.normalize(rotations.multiply(turn, power))
            offset = rotations.rotate_vectors(turn, offset) + shift
            mask = cycle == k
            location[mask] = rotations.rotate_vectors(power, location[mask]) + offset
            rotation[mask] = rotations.multiply(power, rotation[mask])
        return location, rotations.make_sign_continuous(rotations.normalize(rotation))

    def _timeline(self, held: np.ndarray) -> _Timeline:
        """Each sample's segment and its eased local parameter (a step segment holds its start: u = 0)."""
        times = self.key_times
        seg = np.clip(np.searchsorted(times, held, side="right") - 1, 0, len(times) - 2)
        h = np.diff(times)
        u = (held - times[seg]) / h[seg]
        plain = all(e.is_linear for e in self.easings) and all(s != "step" for s in self.segments)
        if plain:
            return _Timeline(seg, u, held, held)
        eased = u.copy()
        for index in np.unique(seg):  # a loop over the segments present, each vectorised
            mask = seg == index
            kind = self.segments[index]
            # a step holds its start until the next key's time, where the next pose shows (as a CONSTANT key does)
            eased[mask] = np.where(u[mask] >= 1.0, 1.0, 0.0) if kind == "step" else self.easings[index](u[mask])
        return _Timeline(seg, eased, times[seg] + eased * h[seg], held)

    def _along(self, curve, variant: str, timeline: _Timeline) -> np.ndarray:
        """``curve`` at the timeline: through the keys, a segment's own cubic (overshooting easings run it past its
        ends); near them, the whole curve at the re-timed time, clamped to its span at the open ends."""
        t = timeline.retimed
        if variant == "approximating":
            if not curve.closed:
                t = np.clip(t, curve.start, curve.end)
            return curve.position(t)
        outside = (timeline.u < 0.0) | (timeline.u > 1.0)
        inside_t = np.clip(t, self.key_times[0], self.key_times[-1])
        out = np.array(curve.position(inside_t))
        if outside.any():
            out[outside] = tangents.evaluate_pieces(curve, timeline.segment[outside], timeline.u[outside])
        return out

    def _scale(self, variant: str, timeline: _Timeline, artist_t: np.ndarray | None = None) -> np.ndarray:
        if self.scale_curves[variant] is None:
            return np.broadcast_to(self._constant_scale, (len(timeline.retimed), 3)).copy()
        if self._artists(variant, "scale"):
            scale = self.scale_curves[variant].position(timeline.retimed if artist_t is None else artist_t)
        else:
            scale = self._along(self.scale_curves[variant], variant, timeline)
        # Every key of a component has one sign (the loader says so); a curve that overshoots towards 0 between
        # keys stops at MIN_SCALE of that sign, so the avatar never collapses or turns inside out.
        floor = limits.MIN_SCALE * self._scale_signs
        return np.where(np.abs(scale) < limits.MIN_SCALE, floor, np.where(scale * floor < 0, floor, scale))

    def _rotation_along(self, timeline: _Timeline) -> np.ndarray:
        """The animation's rotation mode at the re-timed times; ``linear`` segments and overshooting easings in slerp
        mode by per-segment slerp (which extrapolates), other modes clamped to their segment."""
        segments = np.array(self.segments)[timeline.segment]
        overshoot = (timeline.u < 0.0) | (timeline.u > 1.0)
        own = segments == "linear"
        if self.animation.rotation_mode == "slerp":
            own |= overshoot
        t = np.clip(timeline.retimed, self.key_times[0], self.key_times[-1])
        out = np.array(self.rotation_curve.evaluate(t))
        if own.any():
            q0, q1 = self._quats[timeline.segment[own]], self._quats[timeline.segment[own] + 1]
            out[own] = rotations.slerp_rows(q0, q1, timeline.u[own])
        return rotations.make_sign_continuous(out) if own.any() else out

    def exact_location_chains(self) -> dict[str, Any]:
        """Per variant, the location chain of :meth:`native_channels` where it is the curve itself (None where the
        location is sampled, dense in a segment, or the artist's channels)."""
        return {
            v: (c.chain if (c := self.native_channels(v)["location"]) and c.exact_chain else None) for v in VARIANTS
        }

    def native_channels(self, variant: str) -> dict[str, NativeChannel | None]:
        """Location and scale of ``variant`` as Blender keys that evaluate to the core's curve exactly, or None for a
        channel that must be sampled: a single high-order Bezier, constant-speed re-timing, a curve segment with an
        easing (Blender cannot re-time a Bezier segment), an easing Blender has not (smoothstep), or any re-timing
        of the approximating curve (its pieces do not start at the keys)."""
        curves = {"location": self.curves[variant], "scale": self.scale_curves[variant]}
        native = {name: self._native(curve, variant, name) for name, curve in curves.items()}
        for name, curve in curves.items():
            if self._artists(variant, name) and not (self.animation.constant_speed or self._repeated):
                native[name] = _fitted(curve)
        if self.scale_curves[variant] is None:  # two keys hold it (not one per frame)
            span = self.key_times[[0, -1]]
            held = splines.CubicBezierChain(
                span, np.tile(self._constant_scale, (1, 4, 1)), closed=self.animation.closed
            )
            native["scale"] = NativeChannel(held, ("linear",), (None,), (False, False))
        return native

    def artist_channels(self, variant: str) -> dict[str, tuple]:
        """``{data path: channels}`` of ``variant`` that are the artist's own F-curves (core.channels.Channel), to be
        written back as Blender's keys as they are: location, scale and the rotation in ``curves.rotation_mode``'s
        data path. Empty for the approximating variant, and where the motion re-times or repeats them. The keys'
        location with Blender's tangents (``handle_curves``) is written the same way where nothing re-times it."""
        if variant != "interpolating" or self._repeated:
            return {}
        out = {}
        if self.handle_curves is not None and not self.retimed:
            out["location"] = self.handle_curves.location
        if self.artist is None or self.animation.constant_speed:
            return out
        paths = {"location": "location", "rotation": _ROTATION_PATHS.get(self.artist.rotation_mode, "rotation_euler")}
        paths["scale"] = "scale"
        return out | {path: getattr(self.artist, prop) for prop, path in paths.items() if self.artist.given(prop)}

    @property
    def _repeated(self) -> bool:
        return self.animation.loop_mode not in ("none", "cycle") or self.animation.repeat != 1

    def _native(self, curve, variant: str, prop: str) -> NativeChannel | None:
        if not isinstance(curve, splines.CubicBezierChain) or self.animation.constant_speed or self._repeated:
            return None
        if variant == "approximating":
            if self.retimed or "step" in self.segments:
                return None
            pieces = len(curve.times) - 1
            return NativeChannel(curve, ("curve",) * pieces, (None,) * pieces, _corners(curve))
        kinds = []
        for kind, easing in zip(self.segments, self.easings, strict=True):
            if kind == "step" or easing.is_linear:
                kinds.append(kind)
            elif kind == "linear" and easing.blender_native:
                kinds.append("eased")
            else:
                kinds.append("dense")  # Blender cannot re-time a curve segment: keys at its frames, there only
        easings = tuple(e if k == "eased" else None for k, e in zip(kinds, self.easings, strict=True))
        if "dense" in kinds:
            return self._densified(curve, prop, kinds, easings)
        return NativeChannel(curve, tuple(kinds), easings, _corners(curve))

    def _densified(self, chain, prop: str, kinds: list[str], easings: tuple) -> NativeChannel:
        """``chain`` with each ``"dense"`` piece replaced by linear pieces through the motion's values at the whole
        frames inside it (the segment Blender cannot express natively, and only it, becomes dense keys)."""
        fps, times, cps = float(self.animation.fps), chain.times, chain.control_points
        dense = [i for i, kind in enumerate(kinds) if kind == "dense"]
        inner = {i: _inner_frames(times[i], times[i + 1], fps) for i in dense}
        wanted = np.concatenate([inner[i] for i in dense]) if dense else np.zeros(0)
        values = getattr(self.sample(wanted)["interpolating"], prop) if len(wanted) else np.zeros((0, 3))
        new_times, new_cps, new_kinds, new_easings, at = [times[0]], [], [], [], 0
        for i, kind in enumerate(kinds):
            if kind != "dense":
                new_times.append(times[i + 1])
                new_cps.append(cps[i])
                new_kinds.append(kind)
                new_easings.append(easings[i])
                continue
            count = len(inner[i])
            points = np.concatenate([cps[i, :1], values[at : at + count], cps[i, 3:]])
            at += count
            new_times.extend([*inner[i], times[i + 1]])
            new_cps.extend(_linear_piece(a, b) for a, b in zip(points[:-1], points[1:], strict=True))
            new_kinds.extend(["linear"] * (count + 1))
            new_easings.extend([None] * (count + 1))
        dense_chain = splines.CubicBezierChain(np.array(new_times), np.array(new_cps), closed=chain.closed)
        return NativeChannel(dense_chain, tuple(new_kinds), tuple(new_easings), _corners(dense_chain), dense=True)

    def key_distances(self) -> dict[str, np.ndarray]:
        """Each key's distance from each variant's location curve at the key's time (0 where it passes through)."""
        return {v: splines.key_distances(c, self.key_times, self.key_locations) for v, c in self.curves.items()}

    def control_polygons(self) -> dict[str, np.ndarray]:
        """Each variant's Bezier control points, for drawing (guides, plots)."""
        return {variant: splines.control_polygon(curve) for variant, curve in self.curves.items()}


#: The data path of a rotation mode's channels (an Euler order's: rotation_euler).
_ROTATION_PATHS = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}


@dataclass(frozen=True)
class _Timeline:
    """Where each sample is: its key segment, the eased local parameter ``u`` (may leave [0, 1] for an overshooting
    easing), the re-timed global time and the held (clamped) clock time."""

    segment: np.ndarray
    u: np.ndarray
    retimed: np.ndarray
    held: np.ndarray

    @classmethod
    def plain(cls, t: np.ndarray) -> _Timeline:
        zeros = np.zeros(len(t), dtype=int)
        return cls(zeros, np.full(len(t), 0.5), t, t)


def _fitted(path: channels.ChannelPath) -> NativeChannel:
    """The artist's channels of a property as pieces between their key times, each the channels' own function of
    time (``"fitted"``: exporters write it as cubics where it is one, else fit it; Blender takes the F-curves
    themselves, ``Motion.artist_channels``)."""
    chain = splines.CubicBezierChain(path.times, path.control_points)
    pieces = len(path.times) - 1
    return NativeChannel(chain, ("fitted",) * pieces, (path,) * pieces, (True,) * (pieces + 1))


def _family_options(animation: Animation, family: str) -> dict:
    """The animation's curve options that ``family`` takes."""
    return {k: v for k, v in animation.options.items() if k in splines.FAMILY_OPTIONS.get(family, ())}


def _inner_frames(start: float, end: float, fps: float) -> np.ndarray:
    """The times (seconds) of the whole frames between ``start`` and ``end``, a thousandth of a frame clear of both
    (a key's own frame is its key)."""
    frames = np.arange(math.ceil(start * fps), math.floor(end * fps) + 1, dtype=float)
    frames = frames[(frames - start * fps > 1e-3) & (end * fps - frames > 1e-3)]
    return frames / fps


def _linear_piece(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A straight piece from ``a`` to ``b`` at constant speed: control points at its thirds."""
    return np.stack([a, (2.0 * a + b) / 3.0, (a + 2.0 * b) / 3.0, b])


def _corners(chain: splines.CubicBezierChain) -> tuple[bool, ...]:
    """Keys whose arriving and leaving handles are not aligned (a corner, broken velocities, a linear or step
    neighbour)."""
    cp = chain.control_points
    leave = np.concatenate([cp[:, 1] - cp[:, 0], cp[-1:, 3] - cp[-1:, 2]])
    arrive = np.concatenate([cp[:1, 1] - cp[:1, 0], cp[:, 3] - cp[:, 2]])
    cross = np.linalg.norm(np.cross(leave, arrive), axis=1)
    scale = np.linalg.norm(leave, axis=1) * np.linalg.norm(arrive, axis=1)
    aligned = (cross <= 1e-9 * np.maximum(scale, 1e-300)) & (np.sum(leave * arrive, axis=1) >= 0)
    return tuple(bool(x) for x in ~aligned)


def _controls(animation: Animation, channel: str) -> tangents.KeyControls:
    """The keys' per-key control of the location (tangents, velocities, TCB) or the scale (scale velocities) curve;
    in a loop the seam key takes keys[0]'s."""
    keys = animation.keys
    n = len(keys)
    blank = np.full(3, np.nan)
    if channel == "location":
        tangent = tuple(k.tangent for k in keys)
        v_in = np.array([k.in_velocity if k.in_velocity is not None else blank for k in keys], dtype=float)
        v_out = np.array([k.out_velocity if k.out_velocity is not None else blank for k in keys], dtype=float)
    else:
        tangent = (None,) * n
        v_in = np.array([k.scale_velocity if k.scale_velocity is not None else blank for k in keys], dtype=float)
        v_out = v_in.copy()
    tcb = np.array([[np.nan if x is None else x for x in k.tcb] for k in keys], dtype=float)
    if animation.closed:
        tangent = (*tangent[:-1], tangent[0])
        for array in (v_in, v_out, tcb):
            array[-1] = array[0]
    return tangents.KeyControls(tangent, v_in, v_out, tcb, tuple(k.segment for k in keys[:-1]))


def compile(animation: Animation) -> Motion:
    """The :class:`Motion` of ``animation``: every curve built (and the keys checked by them) once; a timeline's is
    its composed motion (``animation.timeline.compile``, the same interface)."""
    if animation.timeline is not None:
        return animation.timeline.compile(animation)
    return Motion(animation)


def of(animation_or_motion: Animation | Motion) -> Motion:
    """The motion itself, or an animation compiled: for functions that take either."""
    if isinstance(animation_or_motion, Motion):
        return animation_or_motion
    return compile(animation_or_motion)


def sample(animation: Animation, fps: float | None = None) -> dict[str, Samples]:
    """Both animations of ``animation`` once per frame: ``compile(animation).sample_frames(fps)``."""
    return compile(animation).sample_frames(fps)


#: What the sampled motion must keep, per quantity: |component| at most this (core.limits; scale is a factor).
MOTION_LIMITS = {"location": (limits.MAX_COORDINATE, " m"), "scale": (limits.MAX_SCALE, "")}


def compile_checked(animation: Animation) -> tuple[Motion, dict[str, Samples]]:
    """``compile(animation)`` and its samples once per frame, refused (PresetError) when they go past the limits
    (:func:`check_limits`): what the bake, Live and Apply to Selected take."""
    motion = compile(animation)
    samples = motion.sample_frames()
    check_limits(motion, samples)
    return motion, samples


def check_limits(motion: Motion, samples: dict[str, Samples] | None = None) -> None:
    """PresetError (``FILE: FIELD: reason``) when the motion, as sampled (``samples``, default once per frame), goes
    past the limits a key must keep (core.limits): whatever the keys, velocities, repeats and offset loops make of the
    curves. The field named is the one that carries it there: the offset loop's ``repeat`` (or ``loop``), else the
    velocity given on the segment, else the key nearest the place."""
    samples = motion.sample_frames() if samples is None else samples
    for variant, sampled in samples.items():
        for quantity, (limit, unit) in MOTION_LIMITS.items():
            values = getattr(sampled, quantity)
            found = limits.first_past(values, limit, slack=1e-12)  # a limit hit exactly, to rounding, is kept
            if found is not None:
                row, axis = found
                time, value = float(sampled.time[row]), float(values[row, axis])
                field, cause = _carried_by(motion, time, quantity)
                reason = (
                    f"the {variant} motion's {quantity}[{axis}] reaches {value:.6g}{unit} at {time:.6g} s{cause}; "
                    f"the limit is ±{limit:g}{unit}"
                )
                raise PresetError(motion.animation.source, field, reason)


def _carried_by(motion: Motion, time: float, quantity: str) -> tuple[str, str]:
    """(field, why) of the preset that carries ``quantity`` past its limit at ``time``."""
    own = getattr(motion, "limit_field", None)
    if own is not None:  # a timeline names its clip (core.timeline.TimelineMotion.limit_field)
        return own(time, quantity)
    animation = motion.animation
    base, cycle = motion._base_time(np.array([time]))
    if animation.loop_mode == "offset" and cycle[0] > 0:
        field = "repeat" if animation.repeat > 1 else "loop"
        return field, f" in cycle {int(cycle[0]) + 1} of the offset loop (each cycle moves on by the last key's pose)"
    keys, times = animation.keys, motion.key_times
    segment = int(np.clip(np.searchsorted(times, base[0], side="right") - 1, 0, len(keys) - 2))
    for index, side in ((segment, "out"), (segment + 1, "in")):
        key = keys[index]
        if quantity == "scale" and key.scale_velocity is not None:
            return f"keys[{index}].scale_velocity", " (the scale velocity given there)"
        given = key.out_velocity if side == "out" else key.in_velocity
        if quantity == "location" and given is not None:
            name = f"{side}_velocity" if key.velocity_broken else "velocity"
            return f"keys[{index}].{name}", " (the velocity given there)"
    nearest = segment if base[0] - times[segment] <= times[segment + 1] - base[0] else segment + 1
    return f"keys[{nearest}].{quantity}", f" (the curve between keys[{segment}] and keys[{segment + 1}])"


def _rotation_curve(animation: Animation) -> rotations.RotationCurve:
    """The keys' orientations in the animation's rotation mode (with follow_path: the offsets in the path's frame,
    in ``offset_interpolation``), evaluated at the (re-timed) times."""
    mode = animation.rotation_mode
    if animation.path_frame is not None:
        mode = animation.path_frame.offset_interpolation
    euler_keys = None
    if mode in ("euler", "euler_shortest"):
        euler_keys = np.array([_euler_key(k, animation.euler_order) for k in animation.keys])
    return rotations.RotationCurve(
        animation.times,
        np.array([k.rotation for k in animation.keys]),
        mode=mode,
        closed=animation.closed,
        euler_keys=euler_keys,
        order=animation.euler_order,
    )


def _euler_key(key: Key, order: str) -> np.ndarray:
    """A key's Euler angles in radians for ``order``: the preset's own angles when it gave them in that order (so the
    naive interpolation shows exactly what the user typed, 359° included), else converted from the quaternion."""
    if key.euler is not None and key.euler_order == order:
        return np.radians(key.euler)
    return rotations.to_euler(np.array(key.rotation), order=order)
