"""The one GLB 2 container (binary glTF) of the add-on: every reader and writer of a .glb goes through it.

- :func:`parse_glb` / :func:`read_glb`: the file as a :class:`Glb` (JSON document, BIN chunk, any further chunks),
  checked whole: header magic, version and length, 4-aligned chunks that fill the file, a JSON chunk first that
  parses to an object. :func:`glb_bytes` / :func:`write_glb` write one back (JSON compact and space padded, the other
  chunks zero padded, the header's lengths to match).
- :func:`read_accessor`: an accessor's elements as a typed ``(count, width)`` numpy array (strides honoured);
  :func:`float_view`: a writable float32 view into the BIN chunk, for a rewrite in place; :func:`check_not_aliased`:
  no other accessor reads the bytes about to change; :func:`append_float_accessor`: new data in a view of its own.

Anything wrong raises :class:`GlbError` (a ``ValueError``) naming the file (``source``; "" leaves it to the caller)
and what is wrong. Pure ``struct`` / ``json`` / numpy, no bpy.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

GLB_MAGIC = 0x46546C67  # "glTF"
GLB_VERSION = 2
CHUNK_JSON = 0x4E4F534A  # "JSON"
CHUNK_BIN = 0x004E4942  # "BIN\0"
FLOAT = 5126
#: An accessor's componentType as a little-endian numpy dtype.
COMPONENT_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", FLOAT: "<f4"}
#: Components per element of each accessor type.
TYPE_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

_HEADER = struct.Struct("<III")  # magic, version, length of the whole file
_CHUNK_HEADER = struct.Struct("<II")  # length of the payload, chunk type


class GlbError(ValueError):
    """The file is no GLB this container reads, or holds something it cannot rewrite safely."""


def problem(source: str, what: str, reason: str) -> GlbError:
    """The error for ``what`` (an accessor, a chunk; "" for the file) of the file ``source``."""
    text = f"{what}: {reason}" if what else reason
    return GlbError(f"{source}: {text}" if source else text)


def refusal(source: str, what: str, reason: str) -> GlbError:
    """The error of a rewrite that would not be safe (raised before anything changed)."""
    return problem(source, what, f"{reason}; refusing to rewrite the file")


@dataclass
class Glb:
    """A GLB in memory: the JSON document, the BIN chunk's payload (None when the file has none) and any chunks after
    it as ``(type, payload)``, written back as they were."""

    doc: dict
    binary: bytearray | bytes | None = None
    extra_chunks: list[tuple[int, bytes]] = field(default_factory=list)


# --------------------------------------------------------------------------------------------------------------------
# The file


def parse_glb(data: bytes | bytearray, *, source: str = "") -> Glb:
    """The GLB in ``data``, checked whole; its BIN chunk is the second chunk when that is one."""
    chunks = _chunks(data, source=source)
    doc = _json_object(chunks[0][1], source=source)
    rest = chunks[1:]
    if rest and rest[0][0] == CHUNK_BIN:
        return Glb(doc, rest[0][1], rest[1:])
    return Glb(doc, None, rest)


def read_glb(path: str | os.PathLike) -> Glb:
    path = Path(path)
    return parse_glb(path.read_bytes(), source=str(path))


def glb_bytes(glb: Glb) -> bytes:
    """The file: JSON chunk (compact, padded with spaces), BIN chunk if any, the other chunks (padded with zeros)."""
    text = json.dumps(glb.doc, ensure_ascii=False, allow_nan=False, separators=(",", ":")).encode("utf-8")
    chunks = [(CHUNK_JSON, text + b" " * (-len(text) % 4))]
    if glb.binary is not None:
        chunks.append((CHUNK_BIN, glb.binary))
    body = b"".join(_chunk_bytes(kind, payload) for kind, payload in chunks + list(glb.extra_chunks))
    return _HEADER.pack(GLB_MAGIC, GLB_VERSION, _HEADER.size + len(body)) + body


def write_glb(path: str | os.PathLike, glb: Glb) -> Path:
    path = Path(path)
    path.write_bytes(glb_bytes(glb))
    return path


def rewrite_glb(path: str | os.PathLike, change: Callable[[Glb, str], object]):
    """Read the GLB at ``path``, ``change(glb, source)`` it in memory and write it back; returns what ``change``
    returns. When ``change`` raises, the file is left as it was."""
    glb = read_glb(path)
    result = change(glb, str(path))
    write_glb(path, glb)
    return result


def _chunks(data: bytes | bytearray, *, source: str) -> list[tuple[int, bytearray]]:
    length = _checked_header(data, source=source)
    chunks, offset = [], _HEADER.size
    while offset < length:
        chunks.append(_chunk_at(data, offset, source=source))
        offset += _CHUNK_HEADER.size + len(chunks[-1][1])
    if chunks[0][0] != CHUNK_JSON:
        raise problem(source, "", "the first chunk is not JSON")
    return chunks


def _checked_header(data: bytes | bytearray, *, source: str) -> int:
    if len(data) < _HEADER.size + _CHUNK_HEADER.size:
        raise problem(source, "", f"too short to be a GLB ({len(data)} bytes)")
    magic, version, length = _HEADER.unpack_from(data, 0)
    if magic != GLB_MAGIC or version != GLB_VERSION:
        raise problem(source, "", f"not a GLB 2 file (magic {magic:#x}, version {version})")
    if length != len(data):
        raise problem(source, "", f"header says {length} bytes, the file has {len(data)}")
    return length


def _chunk_at(data: bytes | bytearray, offset: int, *, source: str) -> tuple[int, bytearray]:
    if offset + _CHUNK_HEADER.size > len(data):
        raise problem(source, "", f"truncated chunk header at byte {offset}")
    size, kind = _CHUNK_HEADER.unpack_from(data, offset)
    start = offset + _CHUNK_HEADER.size
    if size % 4:  # glTF 2.0: every chunk starts and ends on a 4-byte boundary
        raise problem(source, f"chunk {kind:#x} at byte {offset}", f"length {size}, not a multiple of 4")
    if start + size > len(data):
        raise problem(source, f"chunk {kind:#x} at byte {offset}", "runs past the end of the file")
    return kind, bytearray(data[start : start + size])


def _json_object(payload: bytes | bytearray, *, source: str) -> dict:
    try:
        doc = json.loads(bytes(payload).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise problem(source, "", f"the JSON chunk does not parse ({exc})") from None
    if not isinstance(doc, dict):
        raise problem(source, "", f"the JSON chunk holds a {type(doc).__name__}, not an object")
    return doc


def _chunk_bytes(kind: int, payload: bytes | bytearray) -> bytes:
    payload = bytes(payload) + b"\0" * (-len(payload) % 4)
    return _CHUNK_HEADER.pack(len(payload), kind) + payload


# --------------------------------------------------------------------------------------------------------------------
# Accessors


@dataclass(frozen=True)
class _Span:
    """Where an accessor's elements lie in its buffer (bytes)."""

    buffer: int
    start: int
    stride: int
    size: int
    count: int

    @property
    def end(self) -> int:
        return self.start + (self.count - 1) * self.stride + self.size if self.count else self.start

    def mask(self, length: int) -> np.ndarray:
        """The bytes the elements hold, as a mask over ``length`` bytes."""
        mask = np.zeros(length, dtype=bool)
        idx = (self.start + self.stride * np.arange(self.count)[:, None] + np.arange(self.size)[None, :]).ravel()
        mask[idx[idx < length]] = True
        return mask


def read_accessor(glb: Glb, index: int, *, source: str = "") -> np.ndarray:
    """Accessor ``index`` as a ``(count, width)`` array of its componentType (a copy; strides honoured, normalised
    integers as stored). The data is ``glb.binary``: buffer 0, a GLB's BIN chunk (or a .gltf's .bin read beside it).
    Refuses a sparse accessor, one without a bufferView, and elements past their view or the data."""
    what = f"accessors[{index}]"
    acc = _accessor(glb.doc, index, what=what, fail=problem, source=source)
    if acc.get("componentType") not in COMPONENT_DTYPES or acc.get("type") not in TYPE_WIDTHS:
        raise problem(source, what, f"componentType {acc.get('componentType')} / type {acc.get('type')!r} unknown")
    dtype, width = np.dtype(COMPONENT_DTYPES[acc["componentType"]]), TYPE_WIDTHS[acc["type"]]
    span = _checked_span(glb, acc, width * dtype.itemsize, align=1, what=what, fail=problem, source=source)
    if span.count == 0:
        return np.zeros((0, width), dtype=dtype)
    shape, strides = (span.count, width), (span.stride, dtype.itemsize)
    return np.ndarray(shape, dtype=dtype, buffer=glb.binary, offset=span.start, strides=strides).copy()


def float_view(glb: Glb, index: int, kind: str, *, what: str, source: str = "") -> np.ndarray:
    """A writable ``(count, width)`` float32 view into the BIN chunk of accessor ``index`` of type ``kind``, for a
    rewrite in place; refuses (``what`` names the accessor's role) anything else: sparse, another componentType or
    type, normalised, a view with extensions (compression), data outside the BIN chunk, elements that are not
    4-aligned or overlap, or that run past their view or the chunk."""
    acc = _accessor(glb.doc, index, what=what, fail=refusal, source=source)
    if acc.get("componentType") != FLOAT or acc.get("normalized", False):
        raise refusal(source, what, f"componentType {_component_name(acc)}, not float32")
    if acc.get("type") != kind:
        raise refusal(source, what, f"type {acc.get('type')}, not {kind}")
    extensions = _view(glb.doc, acc, what=what, fail=refusal, source=source).get("extensions")
    if extensions:
        raise refusal(source, what, f"bufferViews[{acc['bufferView']}] has extensions {sorted(extensions)}")
    _check_in_bin_chunk(glb, what=what, source=source)
    span = _checked_span(glb, acc, 4 * TYPE_WIDTHS[kind], align=4, what=what, fail=refusal, source=source)
    shape, strides = (span.count, TYPE_WIDTHS[kind]), (span.stride, 4)
    return np.ndarray(shape, dtype="<f4", buffer=_writable_binary(glb), offset=span.start, strides=strides)


def check_not_aliased(glb: Glb, indices: Iterable[int], *, role: str, source: str = "") -> None:
    """Refuse when another accessor reads any byte the accessors ``indices`` (about to be rewritten, ``role``) hold.
    Interleaved views are fine: only the bytes themselves count. Byte masks are built only where extents meet."""
    indices = list(indices)
    spans = [s for s in (_loose_span(glb.doc, i, source=source) for i in indices) if s is not None]
    if not spans:
        return
    low, high = min(s.start for s in spans), max(s.end for s in spans)
    length = len(glb.binary or b"")
    mine = None
    for index in range(len(glb.doc.get("accessors", []))):
        other = None if index in indices else _loose_span(glb.doc, index, source=source)
        if other is None or other.buffer != 0 or other.count == 0 or other.start >= high or other.end <= low:
            continue
        mine = _union_mask(spans, length) if mine is None else mine
        if (mine & other.mask(length)).any():
            raise refusal(source, f"accessors[{index}]", f"shares bytes with {role}")


def append_float_accessor(
    glb: Glb, data: np.ndarray, kind: str, *, bounds: bool, written: dict | None = None, source: str = ""
) -> int:
    """Append ``data`` (``(n, width)``, stored as float32) to the BIN chunk in a buffer view of its own, 4-aligned,
    and an accessor of type ``kind`` for it (with ``min`` / ``max`` when ``bounds``); its index. ``written``
    (``{(kind, bytes): accessor}``) shares one accessor among equal data (the key times of a clip's channels)."""
    data = np.asarray(data)
    if data.ndim != 2 or data.shape[1] != TYPE_WIDTHS.get(kind):
        raise ValueError(f"{kind} accessor data must be (n, {TYPE_WIDTHS.get(kind)}), got {data.shape}")
    payload = np.ascontiguousarray(data, dtype="<f4").tobytes()
    if written is not None and (kind, payload) in written:
        return written[(kind, payload)]
    acc = {"bufferView": _append_view(glb, payload, source=source), "componentType": FLOAT, "count": len(data)}
    acc["type"] = kind
    if bounds:
        acc["min"] = [float(v) for v in data.min(axis=0)]
        acc["max"] = [float(v) for v in data.max(axis=0)]
    accessors = glb.doc.setdefault("accessors", [])
    accessors.append(acc)
    if written is not None:
        written[(kind, payload)] = len(accessors) - 1
    return len(accessors) - 1


def check_data_in_bin_chunk(glb: Glb, *, source: str = "") -> None:
    """Refuse a file whose buffers are not all the BIN chunk (external .bin files, several buffers): data appended
    there would not be where its views say."""
    buffers = glb.doc.get("buffers", [])
    if len(buffers) > 1 or (buffers and "uri" in buffers[0]):
        raise refusal(source, "buffers", "the data is not all in the GLB's BIN chunk")


def _accessor(doc: dict, index: int, *, what: str, fail, source: str) -> dict:
    accessors = doc.get("accessors", [])
    if not (isinstance(index, (int, np.integer)) and 0 <= index < len(accessors)):
        raise fail(source, what, "no such accessor")
    if "sparse" in accessors[index]:
        raise fail(source, what, "sparse accessor")
    return accessors[index]


def _view(doc: dict, acc: dict, *, what: str, fail, source: str) -> dict:
    index, views = acc.get("bufferView"), doc.get("bufferViews", [])
    if not (isinstance(index, (int, np.integer)) and 0 <= index < len(views)):
        raise fail(source, what, "no bufferView")
    return views[index]


def _checked_span(glb: Glb, acc: dict, size: int, *, align: int, what: str, fail, source: str) -> _Span:
    """The accessor's span, checked: in buffer 0 (the data at hand), elements ``size`` bytes long that do not
    overlap, start on multiples of ``align`` and lie inside their view and the data."""
    view = _view(glb.doc, acc, what=what, fail=fail, source=source)
    if view.get("buffer", 0) != 0 or glb.binary is None:
        raise fail(source, what, f"data in buffers[{view.get('buffer', 0)}], not in the GLB's BIN chunk")
    span = _span_of(acc, view, size)
    if span.stride < size or span.stride % align or span.start % align:
        rule = "be 4-aligned and not overlap" if align == 4 else "not overlap"
        raise fail(source, what, f"byteStride {span.stride} / offset {span.start} (elements must {rule})")
    view_end = int(view.get("byteOffset", 0)) + int(view.get("byteLength", 0))
    buffers = glb.doc.get("buffers", [])
    declared = int(buffers[0].get("byteLength", 0)) if buffers else 0
    if span.end > view_end or view_end > min(declared, len(glb.binary)):
        raise fail(source, what, f"its elements end at byte {span.end}, past its buffer view or the BIN chunk")
    return span


def _span_of(acc: dict, view: dict, size: int) -> _Span:
    start = int(view.get("byteOffset", 0)) + int(acc.get("byteOffset", 0))
    stride = int(view.get("byteStride") or size)
    return _Span(int(view.get("buffer", 0)), start, stride, size, int(acc.get("count", 0)))


def _loose_span(doc: dict, index: int, *, source: str) -> _Span | None:
    """Accessor ``index``'s span as written (None without a bufferView; any buffer), for the aliasing check."""
    acc = doc["accessors"][index]
    if acc.get("bufferView") is None:
        return None
    views = doc.get("bufferViews", [])
    known = acc.get("componentType") in COMPONENT_DTYPES and acc.get("type") in TYPE_WIDTHS
    if not 0 <= acc["bufferView"] < len(views) or not known:
        raise refusal(source, f"accessors[{index}]", "bad bufferView, componentType or type")
    itemsize = np.dtype(COMPONENT_DTYPES[acc["componentType"]]).itemsize
    return _span_of(acc, views[acc["bufferView"]], itemsize * TYPE_WIDTHS[acc["type"]])


def _union_mask(spans: list[_Span], length: int) -> np.ndarray:
    mine = np.zeros(length, dtype=bool)
    for span in spans:
        mine |= span.mask(length)
    return mine


def _component_name(acc: dict) -> str:
    kind = acc.get("componentType")
    name = np.dtype(COMPONENT_DTYPES[kind]).name if kind in COMPONENT_DTYPES else str(kind)
    return name + (" normalized" if acc.get("normalized") else "")


def _check_in_bin_chunk(glb: Glb, *, what: str, source: str) -> None:
    buffers = glb.doc.get("buffers", [])
    if not buffers or "uri" in buffers[0] or glb.binary is None:
        raise refusal(source, what, "data in buffers[0], not in the GLB's BIN chunk")


def _append_view(glb: Glb, payload: bytes, *, source: str) -> int:
    """Append ``payload`` to the BIN chunk, 4-aligned, in a buffer view of its own (buffer 0's length to match)."""
    binary = _growable_binary(glb, source=source)
    binary += b"\0" * (-len(binary) % 4)
    views = glb.doc.setdefault("bufferViews", [])
    views.append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(payload)})
    binary += payload
    glb.doc.setdefault("buffers", [{}])[0]["byteLength"] = len(binary)
    return len(views) - 1


def _growable_binary(glb: Glb, *, source: str) -> bytearray:
    check_data_in_bin_chunk(glb, source=source)
    return _writable_binary(glb)


def _writable_binary(glb: Glb) -> bytearray:
    """The BIN chunk as a bytearray (made one, and one made, when the file has none or holds ``bytes``)."""
    if not isinstance(glb.binary, bytearray):
        glb.binary = bytearray(glb.binary or b"")
    return glb.binary
