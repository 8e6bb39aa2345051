"""Animation clips as plain samplers, and writing them into a GLB.

A :class:`NativeSampler` is one glTF animation sampler as arrays (times, values, tangents for CUBICSPLINE), checked
as the file will hold it (float32 times strictly increasing, finite values); :func:`evaluate_sampler` plays one as
the glTF 2.0 spec says a player does. :func:`append_clips` / :func:`add_animations` write clips (``{animation name:
{(node name, glTF path): sampler}}``) into a file Blender's exporter wrote without animation: the single writer of
the clips that come from the core's motion, sampled per frame or exact (:func:`.exact.native_sampler`). See
docs/engines.md.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from . import container
from .container import Glb

INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
#: Blender's Z up to glTF's Y up as the exporter converts them (a linear map, so tangents map the same way):
#: translation (x, y, z) -> (x, z, -y), scale (x, y, z) -> (x, z, y).
Y_UP = {
    "translation": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    "scale": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
}
#: glTF's quaternions are x, y, z, w in Y-up axes; ours are w, x, y, z in Blender's Z-up: (w, x, y, z) ->
#: (x, z, -y, w), the vector part mapped like a translation.
ROTATION_Y_UP = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0]])


@dataclass(frozen=True)
class NativeSampler:
    """One glTF animation sampler as plain arrays: ``times (n,)`` seconds, ``values (n, d)`` and, for CUBICSPLINE,
    ``in_tangents`` / ``out_tangents (n, d)`` in units per **second** (glTF multiplies them by the piece's duration
    when it evaluates: p(s) = (2s³ − 3s² + 1) v_k + (s³ − 2s² + s) Δt b_k + (−2s³ + 3s²) v_{k+1} + (s³ − s²) Δt a_{k+1},
    with b_k key k's out-tangent and a_{k+1} key k+1's in-tangent).

    ``exact``: every piece is the core's own polynomial (False when an eased piece whose easing is no cubic stands
    as denser cubic pieces within ``fit_error``); ``jumps``: discontinuities written as a change over one float32 tick
    of the time."""

    interpolation: str
    times: np.ndarray
    values: np.ndarray
    in_tangents: np.ndarray | None = None
    out_tangents: np.ndarray | None = None
    exact: bool = True
    fit_error: float = 0.0
    unresolved: float = 0.0
    jumps: int = 0

    def __post_init__(self):
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {self.interpolation!r}")
        times = np.asarray(self.times, dtype=np.float64)
        values = np.asarray(self.values, dtype=np.float64)
        if times.ndim != 1 or times.size == 0 or values.ndim != 2 or values.shape[0] != times.size:
            raise ValueError(f"need times (n,) and values (n, d), got {times.shape} and {values.shape}")
        stored = times.astype(np.float32)
        if not (np.all(np.isfinite(stored)) and np.all(np.diff(stored) > 0)):
            raise ValueError("times must be finite and strictly increasing (also as float32)")
        tangents = (self.in_tangents, self.out_tangents)
        if self.interpolation == "CUBICSPLINE":
            if any(t is None or np.shape(t) != values.shape for t in tangents):
                raise ValueError(f"a CUBICSPLINE sampler needs in and out tangents of shape {values.shape}")
            tangents = tuple(np.asarray(t, dtype=np.float64) for t in tangents)
        elif any(t is not None for t in tangents):
            raise ValueError(f"a {self.interpolation} sampler has no tangents")
        arrays = [values, *(t for t in tangents if t is not None)]
        if not all(np.all(np.isfinite(a.astype(np.float32))) for a in arrays):
            raise ValueError("values and tangents must be finite (also as float32)")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "in_tangents", tangents[0])
        object.__setattr__(self, "out_tangents", tangents[1])

    def __len__(self) -> int:
        return len(self.times)

    def mapped(self, matrix) -> NativeSampler:
        """The sampler with values and tangents mapped by ``matrix (d', d)`` (``Y_UP[path]``)."""
        m = np.asarray(matrix, dtype=np.float64)
        apply = None if self.in_tangents is None else (lambda a: a @ m.T)
        return NativeSampler(
            self.interpolation,
            self.times,
            self.values @ m.T,
            None if apply is None else apply(self.in_tangents),
            None if apply is None else apply(self.out_tangents),
            exact=self.exact,
            fit_error=self.fit_error,
            unresolved=self.unresolved,
            jumps=self.jumps,
        )

    def output(self) -> np.ndarray:
        """The output accessor's elements, float32: ``(n, d)``, or ``(3n, d)`` as in-tangent, value, out-tangent."""
        if self.interpolation != "CUBICSPLINE":
            return self.values.astype(np.float32)
        triplets = np.stack([self.in_tangents, self.values, self.out_tangents], axis=1)
        return triplets.reshape(-1, self.values.shape[1]).astype(np.float32)

    def evaluate(self, t) -> np.ndarray:
        """The sampler at ``t`` (seconds; held outside its keys) as a player reads the file: the glTF 2.0 formulas on
        the float32 data, ``(m, d)``."""
        return evaluate_sampler(
            self.times.astype(np.float32), self.output(), self.interpolation, np.asarray(t, dtype=np.float64)
        )


def evaluate_sampler(times, output, interpolation: str, t) -> np.ndarray:
    """A glTF sampler (``times (n,)``, output accessor ``(n, d)`` or ``(3n, d)``) at ``t (m,)``, per the glTF 2.0
    spec's appendix C, in float64; outside ``times`` the first / last value holds."""
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    output = np.asarray(output, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    n = len(times)
    if interpolation == "CUBICSPLINE":
        triplets = output.reshape(n, 3, -1)
        values, in_t, out_t = triplets[:, 1], triplets[:, 0], triplets[:, 2]
    else:
        values = output
    if n == 1:
        return np.repeat(values[:1], len(t), axis=0)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, n - 2)
    dt = times[k + 1] - times[k]
    s = np.clip((t - times[k]) / dt, 0.0, 1.0)[:, None]
    if interpolation == "STEP":
        return np.where((t >= times[-1])[:, None], values[-1], values[k])
    if interpolation == "LINEAR":
        return values[k] + s * (values[k + 1] - values[k])
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * values[k]
        + (s3 - 2 * s2 + s) * dt[:, None] * out_t[k]
        + (-2 * s3 + 3 * s2) * values[k + 1]
        + (s3 - s2) * dt[:, None] * in_t[k + 1]
    )


_TARGET_TYPES = {"translation": "VEC3", "scale": "VEC3", "rotation": "VEC4"}


def append_clips(glb: Glb, clips: Mapping[str, Mapping[tuple[str, str], NativeSampler]], *, source: str = "") -> None:
    """Append one animation per ``clips`` entry (``{animation name: {(node name, glTF path): sampler}}``, values as
    glTF has them: Y up, rotations xyzw) after any the file has. Equal data (the key times of a clip's channels, a
    rotation both clips share) is stored once. Every node named must exist once and the data must all be in the BIN
    chunk; refuses before changing anything (:class:`container.GlbError`; ValueError for a sampler of the wrong
    width)."""
    container.check_data_in_bin_chunk(glb, source=source)
    nodes = _nodes_by_name(glb.doc, {node for clip in clips.values() for node, _ in clip}, source=source)
    for name, channels in clips.items():
        _check_widths(name, channels, source=source)
    written: dict = {}
    for name, channels in clips.items():
        glb.doc.setdefault("animations", []).append(_animation(glb, name, channels, nodes, written, source=source))


def add_animations(path: str | os.PathLike, clips: Mapping[str, Mapping[tuple[str, str], NativeSampler]]) -> None:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`) with ``clips`` appended (see
    :func:`append_clips`)."""
    container.rewrite_glb(path, lambda glb, source: append_clips(glb, clips, source=source))


def _check_widths(name: str, channels: Mapping[tuple[str, str], NativeSampler], *, source: str) -> None:
    for (node, path), sampler in channels.items():
        kind = _TARGET_TYPES.get(path)
        if kind is None or sampler.values.shape[1] != container.TYPE_WIDTHS[kind]:
            where = f"{source}: " if source else ""
            raise ValueError(f"{where}{name} / {node} / {path}: a {sampler.values.shape[1]}-wide sampler")


def _animation(glb: Glb, name: str, channels: Mapping, nodes: dict[str, int], written: dict, *, source: str) -> dict:
    """One animation's JSON, its samplers' data appended (shared through ``written``)."""
    anim = {"name": name, "channels": [], "samplers": []}
    for (node, path), sampler in channels.items():
        times = sampler.times.astype(np.float32)[:, None]
        kind = _TARGET_TYPES[path]
        anim["samplers"].append(
            {
                "input": container.append_float_accessor(glb, times, "SCALAR", bounds=True, written=written),
                "output": container.append_float_accessor(glb, sampler.output(), kind, bounds=False, written=written),
                "interpolation": sampler.interpolation,
            }
        )
        target = {"node": nodes[node], "path": path}
        anim["channels"].append({"sampler": len(anim["samplers"]) - 1, "target": target})
    return anim


def _nodes_by_name(doc: dict, names: set[str], *, source: str) -> dict[str, int]:
    """``{node name: index}`` for ``names``; refuses a name no node or two nodes have."""
    found: dict[str, list[int]] = {}
    for index, node in enumerate(doc.get("nodes", [])):
        if node.get("name") in names:
            found.setdefault(node["name"], []).append(index)
    bad = sorted(n for n in names if len(found.get(n, ())) != 1)
    if bad:
        raise container.refusal(source, "nodes", f"{', '.join(bad)}: not exactly one node of that name")
    return {name: indices[0] for name, indices in found.items()}
