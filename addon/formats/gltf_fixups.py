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

- **Clips from the motion** (:func:`add_animations`). For a baked avatar :func:`export.export_glb` has Blender's
  exporter write the file without animation and appends the clips itself, from the core's samples (LINEAR, one key
  a frame, times ``frame / fps``) or, in exact key mode, with :func:`native_sampler`'s samplers for location and
  scale: a core native channel (``motion.native_channels``) as a CUBICSPLINE sampler (LINEAR / STEP where the whole
  channel is so) that plays the core's curve between the frames too. It runs before :func:`fix_glb`. See
  docs/engines.md.
- **One clip for several objects** (:func:`merge_animations`). Blender's exporter writes one animation per action;
  an animation applied to several objects (``blender.apply``: one action per object and variant) is merged into
  one clip per variant, named like a single bake's (``NAME.interpolating``), so that an engine plays the group as
  one clip. Channels and samplers are concatenated; the key times may differ between objects (a stagger).

Sign continuity applies to rotation samplers only, LINEAR, STEP and CUBICSPLINE alike (a CUBICSPLINE key's tangents
are negated with its value, never recomputed); other samplers are not touched.

Pure ``struct`` / ``json`` / numpy (no bpy), so it can be tested on hand-made files. Anything it does not understand
(sparse or quantised rotations or times, a CUBICSPLINE output without three elements a key, external buffers,
compressed views, times that are not whole frames at any candidate rate) is refused with a :class:`GlbFixupError`
naming the file and the accessor, never half-fixed.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Iterable, Mapping, Sequence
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
    cubic: dict[int, bool] = {}  # output accessor -> whether it holds (in-tangent, value, out-tangent) triplets
    for a, anim in enumerate(doc.get("animations", [])):
        for c, channel in enumerate(anim.get("channels", [])):
            if channel.get("target", {}).get("path") != "rotation":
                continue
            sampler = anim["samplers"][channel["sampler"]]
            interpolation = sampler.get("interpolation", "LINEAR")
            what = f"animations[{a}].channels[{c}]"
            if interpolation not in INTERPOLATIONS:
                _refuse(source, what, f"unknown interpolation {interpolation!r}")
            is_cubic = interpolation == "CUBICSPLINE"
            if cubic.setdefault(sampler["output"], is_cubic) != is_cubic:
                _refuse(source, what, f"output accessors[{sampler['output']}] is shared with another interpolation")
            if is_cubic:
                keys = int(doc["accessors"][sampler["input"]].get("count", 0))
                count = int(doc["accessors"][sampler["output"]].get("count", 0))
                if count != 3 * keys:
                    _refuse(
                        source,
                        what,
                        f"CUBICSPLINE sampler with {count} output elements for {keys} times, not 3 × {keys} "
                        "(in-tangent, value, out-tangent per key)",
                    )
            if sampler["output"] not in rotations:
                rotations.append(sampler["output"])
    views = {index: _rotation_view(doc, binary, index, source=source) for index in rotations}
    _check_not_aliased(doc, binary, rotations, source=source)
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
# Merging animations: several objects' clips as one


def _group_members(animations: list[dict], groups: Mapping[str, Sequence[str]], *, source: str) -> dict[str, int]:
    """``{old name: animation index}`` of every name ``groups`` lists; refuses a group without names, a name listed
    twice, a name no animation or two animations have, and a new name an animation left alone already has."""
    positions: dict[str, list[int]] = {}
    for index, anim in enumerate(animations):
        positions.setdefault(anim.get("name", ""), []).append(index)
    listed: dict[str, str] = {}
    for new, olds in groups.items():
        if isinstance(olds, str) or not olds:
            raise ValueError(f"{source}: merge into {new!r}: give a list of animation names, got {olds!r}")
        for old in olds:
            if old in listed:
                raise ValueError(f"{source}: animation {old!r}: listed for {listed[old]!r} and {new!r}")
            listed[old] = new
    bad = [f"{old!r}" for old in listed if len(positions.get(old, ())) != 1]
    if bad:
        _refuse(source, "animations", f"{', '.join(bad)}: not exactly one animation of that name")
    clashes = [new for new in groups if new in positions and new not in listed]
    if clashes:
        _refuse(source, "animations", f"{', '.join(map(repr, clashes))}: already the name of an animation not merged")
    return {old: positions[old][0] for old in listed}


def _target_key(target: dict) -> tuple:
    """What a channel animates: its node and path (and any extension's pointer, as text)."""
    return target.get("node"), target.get("path"), json.dumps(target.get("extensions"), sort_keys=True)


def _node_label(nodes: list[dict], index) -> str:
    known = isinstance(index, int) and 0 <= index < len(nodes) and "name" in nodes[index]
    return f"node {nodes[index]['name']!r}" if known else f"node {index}"


def _merged(name: str, members: list[dict], nodes: list[dict], *, source: str) -> dict:
    """One animation ``name`` with the channels and samplers of ``members`` (the first one's other fields), each
    channel's sampler index moved past the samplers before its own; refuses two channels with one target."""
    merged = {key: value for key, value in members[0].items() if key not in ("channels", "samplers")}
    merged.update(name=name, channels=[], samplers=[])
    seen: dict[tuple, str] = {}
    for anim in members:
        offset = len(merged["samplers"])
        for channel in anim.get("channels", []):
            key = _target_key(channel.get("target", {}))
            if key in seen:
                what = f"{_node_label(nodes, key[0])} {key[1]}"
                _refuse(source, f"merge into {name!r}", f"{anim.get('name')!r} and {seen[key]!r} both animate {what}")
            seen[key] = anim.get("name", "")
            merged["channels"].append(channel | {"sampler": channel["sampler"] + offset})
        merged["samplers"].extend(anim.get("samplers", []))
    return merged


def merge_animations_bytes(
    data: bytes | bytearray, groups: Mapping[str, Sequence[str]], *, source: str = "GLB"
) -> bytes:
    """The file's bytes with each group's animations (``{new name: [old names]}``) made one animation named
    ``new name``: their channels and samplers, in the order named (sampler indices renumbered; accessors and binary
    data untouched, so channels with different key times are fine), where the group's first animation was; the other
    animations keep their places. A single name renames. Raises (:class:`GlbFixupError` for what the file holds,
    ValueError for the groups) before changing anything: a name no animation or two animations have, a name in two
    groups, an empty group, a new name an animation outside the groups has, two channels of a group with one target
    (node and path)."""
    doc, binary, rest = split_glb(data, source=source)
    animations = doc.get("animations", [])
    members = _group_members(animations, groups, source=source)
    nodes = doc.get("nodes", [])
    placed = {}  # the position of each group's first animation -> the group's merged animation
    for new, olds in groups.items():
        placed[members[olds[0]]] = _merged(new, [animations[members[old]] for old in olds], nodes, source=source)
    merged_away = set(members.values()) - set(placed)
    doc["animations"] = [placed.get(i, anim) for i, anim in enumerate(animations) if i not in merged_away]
    return join_glb(doc, binary, rest)


def merge_animations(path: str | os.PathLike, groups: Mapping[str, Sequence[str]]) -> None:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`) with each group's animations merged
    into one (see :func:`merge_animations_bytes`)."""
    path = Path(path)
    path.write_bytes(merge_animations_bytes(path.read_bytes(), groups, source=str(path)))


# --------------------------------------------------------------------------------------------------------------------
# Exact samplers: the core's native channels as CUBICSPLINE (or LINEAR / STEP) samplers

INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
#: Blender's Z up to glTF's Y up as the exporter converts them (a linear map, so tangents map the same way):
#: translation (x, y, z) -> (x, z, -y), scale (x, y, z) -> (x, z, y).
Y_UP = {
    "translation": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
    "scale": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
}
#: Largest deviation (value units: metres, scale factors) of an eased piece whose easing is not a cubic from the
#: denser cubic pieces that stand for it.
DENSE_TOLERANCE = 1e-6
#: Bisections of such a piece (per stretch between its breakpoints) before giving up: the channel stays sampled.
DENSE_MAX_DEPTH = 24
#: A value change at a time where the core's curve is discontinuous (a step's end, elastic's resting end) bigger than
#: this (relative to the values) is written as a jump over one float32 tick of the time.
_JUMP_TOL = 1e-7
#: A fitted piece is exact (its easing is a cubic there) when it is off by at most this fraction of its change.
_EXACT_FIT = 1e-10
#: Check points per fitted piece (inside it, ends excluded).
_CHECKS = np.linspace(0.0, 1.0, 18)[1:-1]
#: The parabolas of Blender's bounce (``BLI_easing_bounce_ease_out``) meet at these v.
_BOUNCE_OUT_JOINTS = (1.0 / 2.75, 2.0 / 2.75, 2.5 / 2.75)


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


@dataclass
class _Stretch:
    """One cubic stretch of a channel between two times: values (right limit at ``t0``, left limit at ``t1``) and
    velocities per second there."""

    t0: float
    t1: float
    v0: np.ndarray
    v1: np.ndarray
    d0: np.ndarray
    d1: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The stretch's cubic and its velocity at ``t`` (beyond its ends too: a key on a float32 time next to them)."""
        h = self.t1 - self.t0
        s = (t - self.t0) / h
        value = (
            (2 * s**3 - 3 * s**2 + 1) * self.v0
            + (s**3 - 2 * s**2 + s) * h * self.d0
            + (-2 * s**3 + 3 * s**2) * self.v1
            + (s**3 - s**2) * h * self.d1
        )
        velocity = (
            (6 * s**2 - 6 * s) * self.v0 / h
            + (3 * s**2 - 4 * s + 1) * self.d0
            + (-6 * s**2 + 6 * s) * self.v1 / h
            + (3 * s**2 - 2 * s) * self.d1
        )
        return value, velocity


def _easing_breaks(easing) -> list[float]:
    """Where ``easing`` (a ``core.easing.Easing``) is not smooth inside (0, 1): its in-out half-way point, bounce's
    parabola joints, elastic's damping ramp (amplitude < 1). A missing one only costs bisections."""
    family, direction = getattr(easing, "family", None), getattr(easing, "direction", None)
    if direction is None:
        return []
    kind = getattr(easing, "kind", "")
    if family == "bounce":
        ins = [1.0 - v for v in _BOUNCE_OUT_JOINTS]
        outs = list(_BOUNCE_OUT_JOINTS)
    elif family == "elastic" and getattr(easing, "amplitude", 1.0) < 1.0:
        ins, outs = [1.0 - easing.period / 4.0], [easing.period / 4.0]
    else:
        ins, outs = [], []
    if direction == "in":
        breaks = ins
    elif direction == "out":
        breaks = outs
    else:
        breaks = [b / 2.0 for b in ins] + [0.5] + [0.5 + b / 2.0 for b in outs]
    if kind == "smoothstep":  # one cubic over the whole segment
        breaks = []
    return sorted(b for b in set(breaks) if 0.0 < b < 1.0)


def _slope(f, u: float, step: float) -> float:
    """f'(u) by the fourth-order one-sided difference towards ``u + 4 step`` (``step`` signed): exact for a quartic,
    and it reads the side of a discontinuity it looks into."""
    f0, f1, f2, f3, f4 = f(u + step * np.arange(5.0))
    return float((-25.0 * f0 + 48.0 * f1 - 36.0 * f2 + 16.0 * f3 - 3.0 * f4) / (12.0 * step))


def _fit_eased(easing, ua: float, ub: float, tolerance: float, depth: int, shortest: float, out: list):
    """Append to ``out`` the (u0, u1, e0, e1, slope0, slope1) of cubic stretches that follow ``easing`` over
    [ua, ub] within ``tolerance`` (normalised units), bisecting down to ``shortest``; returns ``(largest deviation,
    width over the tolerance)``, None past ``depth`` bisections.

    A stretch no longer than ``shortest`` (two ticks of float32 time) is kept even when it is off by more: float32
    times cannot place keys closer. Only an infinite slope needs that (circ's vertical tangent at its in-out middle)."""

    def f(u):
        return np.asarray(easing(np.clip(u, 0.0, 1.0)), dtype=np.float64)

    width = ub - ua
    inside = (np.nextafter(ua, ub), np.nextafter(ub, ua))  # the limits from inside (elastic's ends jump)
    e0, e1 = float(f(inside[0])), float(f(inside[1]))
    m0, m1 = _slope(f, inside[0], 1e-3 * width / 4.0), _slope(f, inside[1], -1e-3 * width / 4.0)
    s = _CHECKS
    hermite = (
        (2 * s**3 - 3 * s**2 + 1) * e0
        + (s**3 - 2 * s**2 + s) * width * m0
        + (-2 * s**3 + 3 * s**2) * e1
        + (s**3 - s**2) * width * m1
    )
    error = float(np.abs(hermite - f(ua + s * width)).max())
    if error <= tolerance:
        out.append((ua, ub, e0, e1, m0, m1))
        return error, 0.0
    if width <= shortest:  # the chord: an infinite slope's finite difference would overshoot
        chord = (e1 - e0) / width
        out.append((ua, ub, e0, e1, chord, chord))
        return float(np.abs(e0 + s * (e1 - e0) - f(ua + s * width)).max()), width
    if depth <= 0:
        return None
    mid = 0.5 * (ua + ub)
    left = _fit_eased(easing, ua, mid, tolerance, depth - 1, shortest, out)
    right = None if left is None else _fit_eased(easing, mid, ub, tolerance, depth - 1, shortest, out)
    return None if right is None else (max(left[0], right[0]), left[1] + right[1])


def _stretches(channel, tolerance: float, max_depth: int):
    """The channel's cubic stretches in time order, whether all are exact, the largest fit error and the seconds
    over the tolerance; None when an eased piece needs more than ``max_depth`` bisections."""
    times = np.asarray(channel.chain.times, dtype=np.float64)
    cps = np.asarray(channel.chain.control_points, dtype=np.float64)
    stretches: list[_Stretch] = []
    exact, worst, unresolved = True, 0.0, 0.0
    for i, kind in enumerate(channel.kinds):
        t0, t1 = times[i], times[i + 1]
        h = t1 - t0
        p0, p1, p2, p3 = cps[i]
        zero = np.zeros_like(p0)
        if kind == "curve":
            stretches.append(_Stretch(t0, t1, p0, p3, 3.0 * (p1 - p0) / h, 3.0 * (p3 - p2) / h))
        elif kind == "linear":  # on its chord at constant speed; its own control points all the same
            stretches.append(_Stretch(t0, t1, p0, p3, 3.0 * (p1 - p0) / h, 3.0 * (p3 - p2) / h))
        elif kind == "step":  # holds its start; the next key's value shows from the next key's time
            stretches.append(_Stretch(t0, t1, p0, p0, zero, zero))
        elif kind == "eased":  # a linear piece re-timed: p0 + (p3 - p0) * easing(u)
            change = p3 - p0
            size = float(np.abs(change).max())
            if size == 0.0:
                stretches.append(_Stretch(t0, t1, p0, p0, zero, zero))
                continue
            easing = channel.easings[i]
            if easing is None:
                raise ValueError(f"piece {i} is eased but has no easing")
            tick = float(np.spacing(np.float32(max(abs(t0), abs(t1)))))
            pieces: list = []
            bounds = [0.0, *_easing_breaks(easing), 1.0]
            for ua, ub in zip(bounds[:-1], bounds[1:], strict=True):
                fit = _fit_eased(easing, ua, ub, tolerance / size, max_depth, 2.0 * tick / h, pieces)
                if fit is None:
                    return None
                worst = max(worst, fit[0] * size)
                unresolved += fit[1] * h
                exact &= fit[0] <= _EXACT_FIT
            for ua, ub, e0, e1, m0, m1 in pieces:
                stretches.append(
                    _Stretch(
                        t0 + ua * h, t0 + ub * h, p0 + e0 * change, p0 + e1 * change, m0 * change / h, m1 * change / h
                    )
                )
        else:
            raise ValueError(f"piece {i}: unknown kind {kind!r}")
    return stretches, exact, (0.0 if exact else worst), unresolved


def _float32_time(t: float, side: int, *, strict: bool = False) -> float:
    """A float32 time next to ``t``: the nearest (``side`` 0), the nearest at or before it (-1) or at or after it
    (+1); ``strict``: the next float32 beyond ``t`` (itself a float32) on that side."""
    t32 = np.float32(t)
    toward = np.float32(-np.inf if side < 0 else np.inf)
    if strict:
        return float(np.nextafter(t32, toward))
    if (side < 0 and float(t32) > t) or (side > 0 and float(t32) < t):
        t32 = np.nextafter(t32, toward)
    return float(t32)


def native_sampler(
    channel, *, tolerance: float = DENSE_TOLERANCE, max_depth: int = DENSE_MAX_DEPTH
) -> NativeSampler | None:
    """``channel`` (a ``core.motion.NativeChannel``: chain times in seconds, control points ``(K, 4, d)``, a kind and
    an easing per piece) as a glTF sampler that plays the core's curve (Blender's Z up; map with
    ``NativeSampler.mapped(Y_UP[path])``).

    - only ``"linear"`` pieces, no jump: LINEAR, one key per piece boundary; only ``"step"`` pieces: STEP (exact);
    - otherwise CUBICSPLINE with a key at every piece boundary: ``"curve"`` and ``"linear"`` pieces are their own
      cubic Hermite (tangents = the piece's velocities there), ``"step"`` a hold (equal values, zero tangents);
    - ``"eased"`` (a linear piece re-timed by an easing): a cubic Hermite per stretch between the easing's breakpoints
      where the easing is a cubic there (quad, cubic, back and bounce families, the v1 ``ease_*``, smoothstep): exact;
      for the others (sine, quart, quint, expo, circ, elastic) the stretches are bisected until the cubic is within
      ``tolerance`` (value units) of the easing at 16 points of each (``exact`` False, ``fit_error`` the largest
      deviation found); None when that takes more than ``max_depth`` bisections (then sample the channel). Circ's
      infinite slope (its in-out middle, its resting end) cannot be followed closer than float32 times allow: the
      last two ticks (µs) next to it stay off by more (``unresolved``: their seconds, ``fit_error`` includes them);
    - where the core's curve jumps (a step's end, an elastic's resting end) the key at the time holds the core's
      value there and one more key one float32 tick (2⁻²⁴ relative) to the other side holds the limit: the jump takes
      that tick (``jumps`` counts them). Such a key sits on the float32 time at or before (a jump into it) or at or
      after (a jump out of it) the core's key time, so the key time itself reads the key's value; other keys at the
      nearest float32 time.

    What is left: float32 rounding of values and tangents (~1e-7 relative) and of key times the float32 cannot hold
    (a time off by up to half a tick moves the curve by velocity × that, ~3e-6 m at 4 m/s next to 25.7 s)."""
    found = _stretches(channel, tolerance, max_depth)
    if found is None:
        return None
    stretches, exact, worst, unresolved = found
    cps = np.asarray(channel.chain.control_points, dtype=np.float64)
    kinds = tuple(channel.kinds)
    values_at_keys = np.concatenate([cps[:, 0], cps[-1:, 3]])
    key_times = np.asarray(channel.chain.times, dtype=np.float64)
    if set(kinds) == {"step"}:  # each key at or before its time, so that the time itself shows the key's pose
        return NativeSampler("STEP", np.array([_float32_time(t, -1) for t in key_times]), values_at_keys)
    scale = 1.0 + float(np.abs(values_at_keys).max())

    def differs(a, b) -> bool:
        return bool(np.abs(a - b).max() > _JUMP_TOL * scale)

    # The core's value at each key time: key i's (P0 of piece i; the last key P3 of the last piece).
    key_value = {float(t): v for t, v in zip(key_times, values_at_keys, strict=True)}
    rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []  # (time, value, in-tangent, out-tangent)
    jumps = 0
    zero = np.zeros(cps.shape[2])

    def side(stretch: _Stretch | None, t: float, fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (fallback, zero) if stretch is None else stretch.at(t)

    # Every key sits on a float32 time and holds the core's curve there: the mean of its two stretches' cubics there
    # (one value where the curve is smooth, so a key time float32 cannot hold costs nothing; at a corner each side
    # is off by at most half the velocity jump times the time's rounding), with each stretch's own velocity there as
    # the tangents.
    for j in range(len(stretches) + 1):
        left = stretches[j - 1] if j else None
        right = stretches[j] if j < len(stretches) else None
        t = right.t0 if right is not None else left.t1
        value = key_value.get(float(t), right.v0 if left is None else left.v1)
        arrive = left is not None and differs(left.v1, value)  # a jump into the key's value (a step's end)
        leave = right is not None and differs(value, right.v0)  # a jump out of it (elastic's resting start)
        if not (arrive or leave):
            at = _float32_time(t, 0)
            v_left, d_in = side(left, at, value)
            v_right, d_out = side(right, at, value)
            rows.append((at, 0.5 * (v_left + v_right), d_in, d_out))
            continue
        # The jump takes one float32 tick on its side of the key; the key itself goes to the float32 time on the
        # key's side of t (at or before it for a jump into it, at or after it for one out of it), so that t itself,
        # in float64, reads the key's value.
        if arrive:
            at = _float32_time(t, -1)
            before = _float32_time(at, -1, strict=True)
            rows.append((before, *left.at(before), zero))
            v_right, d_out = (value, zero) if leave else side(right, at, value)
            rows.append((at, v_right, zero, d_out))
            jumps += 1
        if leave:
            at = _float32_time(t, +1)
            if not arrive:
                v_left, d_in = side(left, at, value)
                rows.append((at, v_left, d_in, zero))
            elif at != rows[-1][0]:
                rows.append((at, value, zero, zero))
            after = _float32_time(at, +1, strict=True)
            v_after, d_after = right.at(after)
            rows.append((after, v_after, zero, d_after))
            jumps += 1
    times = np.array([r[0] for r in rows])
    stored = times.astype(np.float32)
    if not np.all(np.diff(stored) > 0):  # stretches shorter than float32 can tell apart
        return None
    thirds = np.stack([2.0 * cps[:, 0] + cps[:, 3], cps[:, 0] + 2.0 * cps[:, 3]], axis=1) / 3.0
    straight = np.abs(cps[:, 1:3] - thirds).max() <= _JUMP_TOL * scale  # LINEAR draws the chord
    if set(kinds) == {"linear"} and jumps == 0 and straight:
        return NativeSampler("LINEAR", key_times, values_at_keys)
    return NativeSampler(
        "CUBICSPLINE",
        times,
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        np.array([r[3] for r in rows]),
        exact=exact,
        fit_error=worst,
        unresolved=unresolved,
        jumps=jumps,
    )


_TARGET_WIDTH = {"translation": "VEC3", "scale": "VEC3", "rotation": "VEC4"}


def _append_accessor(
    doc: dict, binary: bytearray, data: np.ndarray, kind: str, *, bounds: bool, written: dict | None = None
) -> int:
    """Append ``data`` (float32 ``(n, width)``) to ``binary`` in a view of its own and an accessor for it; ``written``
    (``{(kind, bytes): accessor}``) shares one accessor among equal data (the key times of a clip's channels)."""
    payload = np.ascontiguousarray(data, dtype="<f4").tobytes()
    if written is not None and (kind, payload) in written:
        return written[(kind, payload)]
    binary += b"\0" * (-len(binary) % 4)
    doc.setdefault("bufferViews", []).append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(payload)})
    binary += payload
    acc = {"bufferView": len(doc["bufferViews"]) - 1, "componentType": FLOAT, "count": len(data), "type": kind}
    if bounds:
        acc["min"] = [float(v) for v in data.min(axis=0)]
        acc["max"] = [float(v) for v in data.max(axis=0)]
    doc.setdefault("accessors", []).append(acc)
    if written is not None:
        written[(kind, payload)] = len(doc["accessors"]) - 1
    return len(doc["accessors"]) - 1


#: glTF's quaternions are x, y, z, w in Y-up axes; ours are w, x, y, z in Blender's Z-up: (w, x, y, z) ->
#: (x, z, -y, w), the vector part mapped like a translation.
ROTATION_Y_UP = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0]])


def add_animations_bytes(
    data: bytes | bytearray, clips: Mapping[str, Mapping[tuple[str, str], NativeSampler]], *, source: str = "GLB"
) -> bytes:
    """The file's bytes with one animation per ``clips`` entry (``{animation name: {(node name, glTF path):
    sampler}}``, values as glTF has them: Y up, rotations xyzw) appended after any it has. Equal data (the key times
    of a clip's channels, a rotation both clips share) is stored once. Every node named must exist once; raises
    :class:`GlbFixupError` before changing anything it cannot."""
    doc, binary, rest = split_glb(data, source=source)
    buffers = doc.get("buffers", [])
    if len(buffers) > 1 or (buffers and "uri" in buffers[0]):
        _refuse(source, "buffers", "the data is not all in the GLB's BIN chunk")
    nodes = _nodes_by_name(doc, {node for clip in clips.values() for node, _ in clip}, source=source)
    binary = bytearray() if binary is None else binary
    written: dict = {}
    for name, channels in clips.items():
        anim = {"name": name, "channels": [], "samplers": []}
        for (node, path), sampler in channels.items():
            kind = _TARGET_WIDTH.get(path)
            if kind is None or sampler.values.shape[1] != _WIDTH[kind]:
                raise ValueError(f"{source}: {name} / {node} / {path}: a {sampler.values.shape[1]}-wide sampler")
            times = sampler.times.astype(np.float32)[:, None]
            anim["samplers"].append(
                {
                    "input": _append_accessor(doc, binary, times, "SCALAR", bounds=True, written=written),
                    "output": _append_accessor(doc, binary, sampler.output(), kind, bounds=False, written=written),
                    "interpolation": sampler.interpolation,
                }
            )
            target = {"node": nodes[node], "path": path}
            anim["channels"].append({"sampler": len(anim["samplers"]) - 1, "target": target})
        doc.setdefault("animations", []).append(anim)
    if not buffers:
        doc["buffers"] = [{}]
    doc["buffers"][0]["byteLength"] = len(binary)
    return join_glb(doc, binary, rest)


def _nodes_by_name(doc: dict, names: set[str], *, source: str) -> dict[str, int]:
    """``{node name: index}`` for ``names``; refuses a name no node or two nodes have."""
    found: dict[str, list[int]] = {}
    for index, node in enumerate(doc.get("nodes", [])):
        if node.get("name") in names:
            found.setdefault(node["name"], []).append(index)
    bad = sorted(n for n in names if len(found.get(n, ())) != 1)
    if bad:
        _refuse(source, "nodes", f"{', '.join(bad)}: not exactly one node of that name")
    return {name: indices[0] for name, indices in found.items()}


def add_animations(path: str | os.PathLike, clips: Mapping[str, Mapping[tuple[str, str], NativeSampler]]) -> None:
    """Rewrite the GLB at ``path`` (a temporary file of :func:`export.export_glb`) with ``clips`` appended (see
    :func:`add_animations_bytes`)."""
    path = Path(path)
    path.write_bytes(add_animations_bytes(path.read_bytes(), clips, source=str(path)))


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
