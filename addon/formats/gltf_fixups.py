"""Post-processing of the binary glTF that Blender's exporter writes, before :func:`export.export_glb` publishes it.

- **Sign-continuous rotations.** The exporter canonicalises every quaternion sample on its own, so a channel can flip
  from q to -q between two frames although our actions are continuous. Engines that interpolate the components
  (Unity's curves without EnsureQuaternionContinuity) then spin for a frame. Each rotation channel's output accessor
  is rewritten in place in the BIN chunk so that consecutive samples have a non-negative dot product (q and -q are one
  rotation: the pose at every key is unchanged).
- **Clip order.** ``NAME.interpolating`` comes first (three.js' ``gltf.animations[0]``, engines' default clip), then
  ``NAME.approximating``; the JSON chunk is re-serialised (space padded) and the header lengths fixed.
- **Exact clock** (:func:`retime_glb`, a pass of its own). Blender's scene rate is an integer ``render.fps`` over a
  float ``render.fps_base`` (12.5 fps is 12 / 0.96), and the glTF exporter (4.1 and later) turns frames into seconds
  with ``frame / (fps * fps_base)`` instead of ``frame / (fps / fps_base)``: every rate whose base is not 1 plays at
  the wrong speed. Each sampler's input accessor is rewritten in place as ``frame / true fps``: the integer frames
  are recovered from the written times at the rate the exporter used (the slowest of the candidate rates at which
  every time is a whole frame, so a file already right is only re-rounded), and the accessors' min/max set to match.

Pure ``struct`` / ``json`` / numpy (no bpy), so it can be tested on hand-made files. Anything it does not understand
(sparse or quantised rotations or times, CUBICSPLINE samplers, external buffers, compressed views, times that are not
whole frames at any candidate rate) is refused with a
:class:`GlbFixupError` naming the file and the accessor, never half-fixed.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.rotations import sign_continuity_flips

GLB_MAGIC = 0x46546C67  # "glTF"
CHUNK_JSON = 0x4E4F534A  # "JSON"
CHUNK_BIN = 0x004E4942  # "BIN\0"
FLOAT = 5126
#: The variants' order in the file: the through-the-keys clip first.
VARIANT_ORDER = ("interpolating", "approximating")

_COMPONENT_NAMES = {5120: "int8", 5121: "uint8", 5122: "int16", 5123: "uint16", 5125: "uint32", 5126: "float32"}
_COMPONENT_SIZE = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


class GlbFixupError(ValueError):
    """The file holds something the fix-ups cannot rewrite safely."""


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
# GLB container


def split_glb(data: bytes | bytearray, *, source: str = "GLB") -> tuple[dict, bytearray | None, list]:
    """``(json document, BIN chunk payload or None, [(type, payload), ...] of any further chunks)``."""
    if len(data) < 20:
        raise GlbFixupError(f"{source}: too short to be a GLB ({len(data)} bytes)")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != GLB_MAGIC or version != 2:
        raise GlbFixupError(f"{source}: not a GLB 2 file (magic {magic:#x}, version {version})")
    if length != len(data):
        raise GlbFixupError(f"{source}: header says {length} bytes, the file has {len(data)}")
    chunks, offset = [], 12
    while offset < length:
        if offset + 8 > length:
            raise GlbFixupError(f"{source}: truncated chunk header at byte {offset}")
        size, kind = struct.unpack_from("<II", data, offset)
        if offset + 8 + size > length:
            raise GlbFixupError(f"{source}: chunk at byte {offset} runs past the end of the file")
        chunks.append((kind, bytearray(data[offset + 8 : offset + 8 + size])))
        offset += 8 + size
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise GlbFixupError(f"{source}: the first chunk is not JSON")
    try:
        doc = json.loads(bytes(chunks[0][1]).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise GlbFixupError(f"{source}: the JSON chunk does not parse ({exc})") from None
    binary = None
    rest = chunks[1:]
    if rest and rest[0][0] == CHUNK_BIN:
        binary, rest = rest[0][1], rest[1:]
    return doc, binary, rest


def join_glb(doc: dict, binary: bytes | bytearray | None, rest: list = ()) -> bytes:
    """A GLB 2 file: JSON chunk padded with spaces, BIN chunk (if any) padded with zeros, header lengths to match."""
    text = json.dumps(doc, ensure_ascii=False, allow_nan=False, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    parts = [struct.pack("<II", len(text), CHUNK_JSON), text]
    for kind, payload in ([(CHUNK_BIN, binary)] if binary is not None else []) + list(rest):
        payload = bytes(payload) + b"\0" * (-len(payload) % 4)
        parts += [struct.pack("<II", len(payload), kind), payload]
    body = b"".join(parts)
    return struct.pack("<III", GLB_MAGIC, 2, 12 + len(body)) + body


# --------------------------------------------------------------------------------------------------------------------
# Rotations


def _refuse(source: str, what: str, reason: str):
    raise GlbFixupError(f"{source}: {what}: {reason}; refusing to rewrite the file")


def _accessor_span(doc: dict, index: int, *, source: str) -> tuple[int, int, int, int, int] | None:
    """``(buffer index, first byte, stride, element size, count)`` of accessor ``index``; None without a bufferView."""
    acc = doc["accessors"][index]
    view_index = acc.get("bufferView")
    if view_index is None:
        return None
    views = doc.get("bufferViews", [])
    if (
        not 0 <= view_index < len(views)
        or acc.get("componentType") not in _COMPONENT_SIZE
        or acc.get("type") not in _WIDTH
    ):
        _refuse(source, f"accessors[{index}]", "bad bufferView, componentType or type")
    view = views[view_index]
    size = _COMPONENT_SIZE[acc["componentType"]] * _WIDTH[acc["type"]]
    start = int(view.get("byteOffset", 0)) + int(acc.get("byteOffset", 0))
    return int(view.get("buffer", 0)), start, int(view.get("byteStride") or size), size, int(acc.get("count", 0))


def _byte_mask(length: int, start: int, stride: int, size: int, count: int) -> np.ndarray:
    mask = np.zeros(length, dtype=bool)
    idx = (start + stride * np.arange(count)[:, None] + np.arange(size)[None, :]).ravel()
    mask[idx[idx < length]] = True
    return mask


def _rotation_view(doc: dict, binary: bytearray | None, index: int, *, source: str) -> np.ndarray:
    """A writable ``(count, 4)`` float32 view into ``binary`` of rotation output accessor ``index`` (checked)."""
    return _float_view(doc, binary, index, "VEC4", what=f"rotation output accessors[{index}]", source=source)


def _float_view(doc: dict, binary: bytearray | None, index: int, shape: str, *, what: str, source: str) -> np.ndarray:
    """A writable ``(count, width)`` float32 view into ``binary`` of accessor ``index`` of type ``shape`` (checked:
    plain float32 in the BIN chunk, inside its buffer view, 4-aligned elements that do not overlap)."""
    width = _WIDTH[shape]
    size = 4 * width
    accessors = doc.get("accessors", [])
    if not 0 <= index < len(accessors):
        _refuse(source, what, "no such accessor")
    acc = accessors[index]
    if "sparse" in acc:
        _refuse(source, what, "sparse accessor")
    if acc.get("componentType") != FLOAT or acc.get("normalized", False):
        kind = _COMPONENT_NAMES.get(acc.get("componentType"), acc.get("componentType"))
        _refuse(source, what, f"componentType {kind}{' normalized' if acc.get('normalized') else ''}, not float32")
    if acc.get("type") != shape:
        _refuse(source, what, f"type {acc.get('type')}, not {shape}")
    view_index = acc.get("bufferView")
    if view_index is None or not 0 <= view_index < len(doc.get("bufferViews", [])):
        _refuse(source, what, "no bufferView to rewrite")
    view = doc["bufferViews"][view_index]
    if view.get("extensions"):
        _refuse(source, what, f"bufferViews[{view_index}] has extensions {sorted(view['extensions'])}")
    buffer_index = view.get("buffer", 0)
    buffers = doc.get("buffers", [])
    if buffer_index != 0 or not buffers or "uri" in buffers[0] or binary is None:
        _refuse(source, what, f"data in buffers[{buffer_index}], not in the GLB's BIN chunk")
    count = int(acc.get("count", 0))
    stride = int(view.get("byteStride") or size)
    start = int(view.get("byteOffset", 0)) + int(acc.get("byteOffset", 0))
    if stride < size or stride % 4 or start % 4:
        _refuse(source, what, f"byteStride {stride} / offset {start} (elements must be 4-aligned and not overlap)")
    end = start + (count - 1) * stride + size if count else start
    view_end = int(view.get("byteOffset", 0)) + int(view["byteLength"])
    if end > view_end or view_end > min(int(buffers[0].get("byteLength", 0)), len(binary)):
        _refuse(source, what, f"its elements end at byte {end}, past its buffer view or the BIN chunk")
    return np.ndarray((count, width), dtype="<f4", buffer=binary, offset=start, strides=(stride, 4))


def _check_not_aliased(
    doc: dict, binary: bytearray, rotations: list[int], *, source: str, role: str = "a rotation output accessor"
) -> None:
    """Refuse when another accessor reads any byte one of ``rotations`` (the accessors about to be rewritten, ``role``)
    holds (interleaved views are fine: only the bytes themselves count). Byte masks are built only where the
    accessors' extents meet."""
    spans = [_accessor_span(doc, index, source=source) for index in rotations]
    if not spans:
        return
    lo = min(s[1] for s in spans)
    hi = max(s[1] + max(s[4] - 1, 0) * s[2] + s[3] for s in spans)
    mine = None
    for index in range(len(doc.get("accessors", []))):
        span = None if index in rotations else _accessor_span(doc, index, source=source)
        if span is None or span[0] != 0 or span[4] == 0:
            continue
        _, start, stride, size, count = span
        if start >= hi or start + (count - 1) * stride + size <= lo:
            continue
        if mine is None:
            mine = np.zeros(len(binary), dtype=bool)
            for s in spans:
                mine |= _byte_mask(len(binary), s[1], s[2], s[3], s[4])
        if (mine & _byte_mask(len(binary), start, stride, size, count)).any():
            _refuse(source, f"accessors[{index}]", f"shares bytes with {role}")


def _fix_rotations(doc: dict, binary: bytearray | None, *, source: str) -> tuple[int, int, float]:
    rotations: list[int] = []
    for a, anim in enumerate(doc.get("animations", [])):
        for c, channel in enumerate(anim.get("channels", [])):
            if channel.get("target", {}).get("path") != "rotation":
                continue
            sampler = anim["samplers"][channel["sampler"]]
            interpolation = sampler.get("interpolation", "LINEAR")
            if interpolation not in ("LINEAR", "STEP"):
                _refuse(source, f"animations[{a}].channels[{c}]", f"{interpolation} sampler (tangents)")
            if sampler["output"] not in rotations:
                rotations.append(sampler["output"])
    views = {index: _rotation_view(doc, binary, index, source=source) for index in rotations}
    _check_not_aliased(doc, binary, rotations, source=source)
    flipped, min_dot = 0, 1.0
    for index, values in views.items():
        if len(values) > 1:
            q = values.astype(np.float64)
            min_dot = min(min_dot, float(np.einsum("ij,ij->i", q[1:], q[:-1]).min()))
        signs = sign_continuity_flips(values)
        negative = signs < 0
        if negative.any():
            values[negative] *= np.float32(-1.0)  # exact; writes through the strided view into the BIN chunk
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


def _fix_times(
    doc: dict, binary: bytearray | None, fps: float, written_rates: Iterable[float], *, source: str
) -> RetimeReport:
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"{source}: fps must be a positive number, got {fps!r}")
    inputs: list[int] = []
    for anim in doc.get("animations", []):
        for sampler in anim.get("samplers", []):
            if sampler["input"] not in inputs:
                inputs.append(sampler["input"])
    views = {
        index: _float_view(doc, binary, index, "SCALAR", what=f"sampler input accessors[{index}]", source=source)
        for index in inputs
    }
    _check_not_aliased(doc, binary, inputs, source=source, role="a sampler input accessor")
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
        _refuse(
            source, "sampler input accessors", f"sample times are not whole frames (to float32) at any rate of {tried}"
        )
    new = {index: (fits[index][0] / fps).astype(np.float32) for index in views}
    for index, values in new.items():
        if len(values) > 1 and not (np.diff(values) > 0).all():
            _refuse(source, f"sampler input accessors[{index}]", "frames do not strictly increase")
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
# The whole fix


def fix_glb_bytes(data: bytes | bytearray, *, source: str = "GLB") -> tuple[bytes, FixupReport]:
    """The fixed file's bytes and what changed. Raises :class:`GlbFixupError` before changing anything it cannot."""
    doc, binary, rest = split_glb(data, source=source)
    count, flipped, min_dot = _fix_rotations(doc, binary, source=source)
    if doc.get("animations"):
        doc["animations"] = order_animations(doc["animations"])
    order = tuple(a.get("name", "") for a in doc.get("animations", []))
    return join_glb(doc, binary, rest), FixupReport(count, flipped, min_dot, order)


def fix_glb(path: str | os.PathLike) -> FixupReport:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`): rotations sign-continuous, the
    interpolating clip first."""
    path = Path(path)
    fixed, report = fix_glb_bytes(path.read_bytes(), source=str(path))
    path.write_bytes(fixed)
    return report


def retime_glb_bytes(
    data: bytes | bytearray, fps: float, *, written_rates: Iterable[float] = (), source: str = "GLB"
) -> tuple[bytes, RetimeReport]:
    """The file's bytes with every sampler input time ``frame / fps`` exactly (float32), and what changed.

    ``written_rates``: the rates the exporter may have divided frames by (:func:`exporter_rates`); ``fps`` itself is
    always a candidate. Raises :class:`GlbFixupError` before changing anything it cannot."""
    doc, binary, rest = split_glb(data, source=source)
    report = _fix_times(doc, binary, fps, written_rates, source=source)
    return join_glb(doc, binary, rest), report


def retime_glb(path: str | os.PathLike, fps: float, *, written_rates: Iterable[float] = ()) -> RetimeReport:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`) so that its clips play at ``fps``
    (see :func:`retime_glb_bytes`)."""
    path = Path(path)
    fixed, report = retime_glb_bytes(path.read_bytes(), fps, written_rates=written_rates, source=str(path))
    path.write_bytes(fixed)
    return report
