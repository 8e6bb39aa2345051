"""Repairs of the clips Blender's glTF exporter samples, in the file before :func:`export.export_glb` publishes it.

- **Sign-continuous rotations** (:func:`fix_glb`). The exporter canonicalises every quaternion sample on its own, so
  a channel can flip from q to -q between two frames although our actions are continuous. Engines that interpolate
  the components (Unity's curves without EnsureQuaternionContinuity) then spin for a frame. Each rotation channel's
  output accessor is rewritten in place in the BIN chunk so that consecutive samples have a non-negative dot product
  (q and -q are one rotation: the pose at every key is unchanged). LINEAR, STEP and CUBICSPLINE samplers alike (a
  CUBICSPLINE key's tangents are negated with its value, never recomputed); other samplers are not touched.
- **Clip order** (:func:`fix_glb` too). ``NAME.interpolating`` comes first (three.js' ``gltf.animations[0]``,
  engines' default clip), then ``NAME.approximating``.
- **Exact clock** (:func:`retime_glb`). Blender's scene rate is an integer ``render.fps`` over a float
  ``render.fps_base`` (12.5 fps is 12 / 0.96), and the glTF exporter (4.1 and later) turns frames into seconds with
  ``frame / (fps * fps_base)`` instead of ``frame / (fps / fps_base)``: every rate whose base is not 1 plays at the
  wrong speed. Each sampler's input accessor is rewritten in place as ``frame / true fps``: the integer frames are
  recovered from the written times at the rate the exporter used (the slowest of the candidate rates at which every
  time is a whole frame, so a file already right is only re-rounded), and the accessors' min/max set to match.

Each works on a :class:`container.Glb` in memory (``fix_clips``, ``retime_clips``) or rewrites a
file. Anything it does not understand (sparse or quantised rotations or times, a CUBICSPLINE output without three
elements a key, external buffers, compressed views, times that are not whole frames at any candidate rate) is
refused with a :class:`.container.GlbError` naming the file and the accessor, never half-fixed.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ...core.animation import VARIANTS
from ...core.rotations import sign_continuity_flips
from .clips import INTERPOLATIONS
from .container import Glb, check_not_aliased, float_view, refusal, rewrite_glb

#: The variants' order in the file: the through-the-keys clip first.
VARIANT_ORDER = VARIANTS


@dataclass(frozen=True)
class FixupReport:
    """What :func:`fix_glb` changed."""

    #: Rotation output accessors made sign-continuous (each once, however many channels share it).
    rotation_accessors: int
    #: Samples negated, over all of them.
    flipped_samples: int
    #: Smallest dot product of consecutive samples before the fix (1.0 when there were none).
    min_dot_before: float
    #: The animations' names in the order written.
    animation_order: tuple[str, ...]


@dataclass(frozen=True)
class RetimeReport:
    """What :func:`retime_glb` changed."""

    #: Sampler input accessors rewritten (each once, however many samplers share it).
    input_accessors: int
    #: The frame rate the times were written at (one of the candidates), or None when there were no samples.
    written_fps: float | None
    #: The rate the times are now written at.
    fps: float
    #: Largest change of a sample time, seconds.
    max_shift: float
    #: The last sample's time now (the longest clip's end), seconds; 0.0 when there were no samples.
    end_time: float


# --------------------------------------------------------------------------------------------------------------------
# Rotations


def _checked_views(glb: Glb, indices: list[int], kind: str, *, what: str, source: str) -> dict:
    """``{accessor index: writable float view}`` of ``indices`` (each ``kind``), refused when two share bytes (a
    rewrite of one would change the other)."""
    views = {index: float_view(glb, index, kind, what=f"{what} accessors[{index}]", source=source) for index in indices}
    check_not_aliased(glb, indices, role=f"a {what} accessor", source=source)
    return views


def _fix_rotations(glb: Glb, *, source: str) -> tuple[int, int, float]:
    doc = glb.doc
    rotations: list[int] = []
    cubic: dict[int, bool] = {}  # output accessor -> whether it holds (in-tangent, value, out-tangent) triplets
    for a, anim in enumerate(doc.get("animations", [])):
        for c, channel in enumerate(anim.get("channels", [])):
            if channel.get("target", {}).get("path") != "rotation":
                continue
            sampler = anim["samplers"][channel["sampler"]]
            interpolation = sampler.get("interpolation", "LINEAR")
            what = f"animations[{a}].channels[{c}]"
            if interpolation not in INTERPOLATIONS:
                raise refusal(source, what, f"unknown interpolation {interpolation!r}")
            is_cubic = interpolation == "CUBICSPLINE"
            if cubic.setdefault(sampler["output"], is_cubic) != is_cubic:
                raise refusal(
                    source, what, f"output accessors[{sampler['output']}] is shared with another interpolation"
                )
            if is_cubic:
                keys = int(doc["accessors"][sampler["input"]].get("count", 0))
                count = int(doc["accessors"][sampler["output"]].get("count", 0))
                if count != 3 * keys:
                    raise refusal(
                        source,
                        what,
                        f"CUBICSPLINE sampler with {count} output elements for {keys} times, not 3 × {keys} "
                        "(in-tangent, value, out-tangent per key)",
                    )
            if sampler["output"] not in rotations:
                rotations.append(sampler["output"])
    views = _checked_views(glb, rotations, "VEC4", what="rotation output", source=source)
    flipped, min_dot = 0, 1.0
    for index, values in views.items():
        keys = values[1::3] if cubic[index] else values  # the key values; a CUBICSPLINE key's tangents follow it
        if len(keys) > 1:
            q = keys.astype(np.float64)
            min_dot = min(min_dot, float(np.einsum("ij,ij->i", q[1:], q[:-1]).min()))
        signs = sign_continuity_flips(keys)
        negative = signs < 0
        if negative.any():
            # exact; writes through the strided view into the BIN chunk. A negated CUBICSPLINE key's tangents are
            # negated with it (not recomputed): where both ends of a piece flip, the piece is -q(t), one rotation.
            values[np.repeat(negative, 3) if cubic[index] else negative] *= np.float32(-1.0)
            flipped += int(negative.sum())
            acc = doc["accessors"][index]
            if "min" in acc or "max" in acc:
                acc["min"] = [float(v) for v in values.min(axis=0)]
                acc["max"] = [float(v) for v in values.max(axis=0)]
    return len(rotations), flipped, min_dot


# --------------------------------------------------------------------------------------------------------------------
# Sample times


def exporter_rates(fps: int, fps_base: float) -> tuple[float, ...]:
    """The rates Blender's glTF exporters have divided frames by for a scene playing ``fps / fps_base``:
    ``fps * fps_base`` (4.1 to 5.0 at least, ``io_scene_gltf2/blender/exp/animation/keyframes.py``), ``fps`` (before
    4.1, which ignored the base) and ``fps / fps_base`` (right)."""
    fps, fps_base = float(fps), float(fps_base)
    return (fps * fps_base, fps, fps / fps_base)


def _whole_frames(times: np.ndarray, rate: float) -> tuple[np.ndarray, float] | None:
    """``(frames, worst residual in units of the tolerance)`` when every time is a whole frame at ``rate`` up to the
    float32 rounding of the time (twice its half-ulp); None when one is not."""
    frames = times.astype(np.float64) * rate
    whole = np.rint(frames)
    tolerance = np.maximum(np.spacing(np.abs(times)).astype(np.float64) * rate, 1e-6)
    if (tolerance > 0.25).any():  # float32 cannot tell neighbouring frames apart any more
        return None
    worst = float((np.abs(frames - whole) / tolerance).max()) if len(times) else 0.0
    return (whole, worst) if worst <= 1.0 else None


def _fix_times(glb: Glb, fps: float, written_rates: Iterable[float], *, source: str) -> RetimeReport:
    doc = glb.doc
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    inputs: list[int] = []
    for anim in doc.get("animations", []):
        for sampler in anim.get("samplers", []):
            if sampler["input"] not in inputs:
                inputs.append(sampler["input"])
    views = _checked_views(glb, inputs, "SCALAR", what="sampler input", source=source)
    times = {index: view[:, 0].copy() for index, view in views.items()}
    if not any(len(t) for t in times.values()):
        return RetimeReport(len(inputs), None, fps, 0.0, 0.0)
    candidates = sorted({float(r) for r in (*written_rates, fps) if np.isfinite(r) and r > 0})
    # The slowest rate at which every time is a whole frame: a faster one fits only frames that are all multiples of
    # some step, never the consecutive frames the exporter samples.
    for rate in candidates:
        fits = {index: _whole_frames(t, rate) for index, t in times.items()}
        if all(f is not None for f in fits.values()):
            break
    else:
        tried = ", ".join(f"{r:.9g}" for r in candidates)
        reason = f"sample times are not whole frames (to float32) at any rate of {tried}"
        raise refusal(source, "sampler input accessors", reason)
    new = {index: (fits[index][0] / fps).astype(np.float32) for index in views}
    for index, values in new.items():
        if len(values) > 1 and not (np.diff(values) > 0).all():
            raise refusal(source, f"sampler input accessors[{index}]", "frames do not strictly increase")
    shift, end = 0.0, 0.0
    for index, values in new.items():
        if len(values):
            shift = max(shift, float(np.abs(values.astype(np.float64) - times[index]).max()))
            end = max(end, float(values.max()))
            views[index][:, 0] = values  # writes through the strided view into the BIN chunk
            acc = doc["accessors"][index]
            acc["min"], acc["max"] = [float(values.min())], [float(values.max())]
    return RetimeReport(len(inputs), rate, fps, shift, end)


# --------------------------------------------------------------------------------------------------------------------
# Animation order


def _variant_split(name: str) -> tuple[str, int]:
    base, dot, variant = name.rpartition(".")
    if dot and variant in VARIANT_ORDER:
        return base, VARIANT_ORDER.index(variant)
    return name, len(VARIANT_ORDER)


def order_animations(animations: list[dict]) -> list[dict]:
    """Each preset's clips together, in order of the preset's first appearance; within one, ``interpolating``,
    ``approximating``, then anything else (stable)."""
    first: dict[str, int] = {}
    keyed = []
    for position, anim in enumerate(animations):
        base, rank = _variant_split(anim.get("name", ""))
        first.setdefault(base, position)
        keyed.append((first[base], rank, position, anim))
    return [anim for *_, anim in sorted(keyed, key=lambda k: k[:3])]


# --------------------------------------------------------------------------------------------------------------------
# Merging animations: several objects' clips as one


def fix_clips(glb: Glb, *, source: str = "") -> FixupReport:
    """Rotations sign-continuous, each preset's interpolating clip first; what changed."""
    count, flipped, min_dot = _fix_rotations(glb, source=source)
    if glb.doc.get("animations"):
        glb.doc["animations"] = order_animations(glb.doc["animations"])
    order = tuple(a.get("name", "") for a in glb.doc.get("animations", []))
    return FixupReport(count, flipped, min_dot, order)


def fix_glb(path: str | os.PathLike) -> FixupReport:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`) as :func:`fix_clips` says."""
    return rewrite_glb(path, lambda glb, source: fix_clips(glb, source=source))


def retime_clips(glb: Glb, fps: float, *, written_rates: Iterable[float] = (), source: str = "") -> RetimeReport:
    """Every sampler input time made ``frame / fps`` exactly (float32); what changed. ``written_rates``: the rates
    the exporter may have divided frames by (:func:`exporter_rates`); ``fps`` itself is always a candidate."""
    return _fix_times(glb, fps, written_rates, source=source)


def retime_glb(path: str | os.PathLike, fps: float, *, written_rates: Iterable[float] = ()) -> RetimeReport:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`) so that its clips play at ``fps``
    (see :func:`retime_clips`)."""
    return rewrite_glb(path, lambda glb, source: retime_clips(glb, fps, written_rates=written_rates, source=source))
