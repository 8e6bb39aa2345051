"""One compiled motion per animation: its curves built once, sampled by every consumer.

``compile(animation)`` builds the location and scale curves of both variants and the rotation interpolator once (the
curve constructors check the keys there); the bake, the exact keys, the CSV, the guides, the plots and the preview
all take the :class:`Motion` and sample it::

    motion = compile(animation)
    motion.sample_frames()            # {"interpolating": Samples, "approximating": Samples}, once per frame
    motion.sample(times)              # the same at any times (seconds)
    motion.curves["approximating"]    # the location curve (CubicBezierChain or BezierCurve)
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

from . import rotations, splines, timing
from .animation import VARIANTS, Animation, Key, frame_span

__all__ = ["Motion", "Samples", "compile", "frames_of", "of", "sample"]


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


def frames_of(animation: Animation, fps: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The integer frames that cover every key at ``fps`` and their times (``frame / fps``, the player's clock).

    A first or last key between two frames is covered by the frame before / after it, which shows that key's pose
    (sampling holds the first and last poses outside the keys' span), so a clip always starts at the first key's
    pose and comes to rest at the last one's.
    """
    fps = float(animation.fps if fps is None else fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    times = animation.times
    first, last = frame_span(times[0], times[-1], fps)
    frame = np.arange(first, last + 1)
    return frame, frame / fps


class Motion:
    """Both animations of ``animation`` with every curve built once (see the module's docstring)."""

    def __init__(self, animation: Animation):
        self.animation = animation
        self.key_times = animation.times
        self.key_locations = np.array([k.location for k in animation.keys])
        self.easings = [k.easing or animation.easing for k in animation.keys[:-1]]
        self.curves = {v: self._family_curve(v, self.key_locations) for v in VARIANTS}
        scales = np.array([k.scale for k in animation.keys])
        constant = np.ptp(scales, axis=0).max() == 0  # no curve needed (and no overshoot possible)
        self._constant_scale = scales[0] if constant else None
        self.scale_curves = {v: None if constant else self._family_curve(v, scales) for v in VARIANTS}
        self._rotation = _rotation_interpolator(animation)

    def _family_curve(self, variant: str, points: np.ndarray):
        animation = self.animation
        family = animation.family(variant)
        options = {k: v for k, v in animation.options.items() if k in splines.FAMILY_OPTIONS.get(family, ())}
        return splines.make_curve(family, self.key_times, points, closed=animation.loop, **options)

    @property
    def retimed(self) -> bool:
        """True when easing or constant speed change the curves' time law (then no exact Bezier keys)."""
        return self.animation.constant_speed or any(e != "linear" for e in self.easings)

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
        held = np.clip(time, self.key_times[0], self.key_times[-1])
        eased = (
            held
            if all(e == "linear" for e in self.easings)
            else timing.retime_segments(held, self.key_times, self.easings)
        )
        shared_rotation = None if self.animation.constant_speed else self._rotation(eased)
        result = {}
        for variant in VARIANTS:
            path = self.curves[variant]
            warped = timing.constant_speed_times(path, held) if self.animation.constant_speed else eased
            result[variant] = Samples(
                name=self.animation.action_name(variant),
                variant=variant,
                fps=fps,
                frame=frame,
                time=time,
                location=path.position(warped),
                rotation=shared_rotation if shared_rotation is not None else self._rotation(warped),
                scale=self._scale(variant, warped),
            )
        return result

    def _scale(self, variant: str, t: np.ndarray) -> np.ndarray:
        if self._constant_scale is not None:
            return np.broadcast_to(self._constant_scale, (len(t), 3)).copy()
        return self.scale_curves[variant].position(t)

    def exact_location_chains(self) -> dict[str, Any]:
        """Per variant, the location chain that Blender can hold exactly as Bezier keys, or ``None`` when the motion
        must be sampled (a single high-order Bezier, easing or constant-speed re-timing change the curve's time law)."""
        return {
            variant: curve if isinstance(curve, splines.CubicBezierChain) and not self.retimed else None
            for variant, curve in self.curves.items()
        }

    def key_distances(self) -> dict[str, np.ndarray]:
        """Each key's distance from each variant's location curve at the key's time (0 where it passes through)."""
        return {v: splines.key_distances(c, self.key_times, self.key_locations) for v, c in self.curves.items()}

    def control_polygons(self) -> dict[str, np.ndarray]:
        """Each variant's Bezier control points, for drawing (guides, plots)."""
        return {variant: splines.control_polygon(curve) for variant, curve in self.curves.items()}


def compile(animation: Animation) -> Motion:
    """The :class:`Motion` of ``animation``: every curve built (and the keys checked by them) once."""
    return Motion(animation)


def of(animation_or_motion: Animation | Motion) -> Motion:
    """The motion itself, or an animation compiled: for functions that take either."""
    if isinstance(animation_or_motion, Motion):
        return animation_or_motion
    return compile(animation_or_motion)


def sample(animation: Animation, fps: float | None = None) -> dict[str, Samples]:
    """Both animations of ``animation`` once per frame: ``compile(animation).sample_frames(fps)``."""
    return compile(animation).sample_frames(fps)


def _rotation_interpolator(animation: Animation):
    """``f(t) -> (m, 4)``: the keys' orientations at (re-timed) times ``t`` in the animation's rotation mode."""
    euler_keys = None
    if animation.rotation_mode in ("euler", "euler_shortest"):
        euler_keys = np.array([_euler_key(k, animation.euler_order) for k in animation.keys])
    return functools.partial(
        rotations.interpolate_keys,
        animation.times,
        np.array([k.rotation for k in animation.keys]),
        mode=animation.rotation_mode,
        closed=animation.loop,
        euler_keys=euler_keys,
        order=animation.euler_order,
    )


def _euler_key(key: Key, order: str) -> np.ndarray:
    """A key's Euler angles in radians for ``order``: the preset's own angles when it gave them in that order (so the
    naive interpolation shows exactly what the user typed, 359° included), else converted from the quaternion."""
    if key.euler is not None and key.euler_order == order:
        return np.radians(key.euler)
    return rotations.to_euler(np.array(key.rotation), order=order)
