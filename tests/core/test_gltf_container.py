"""The one GLB container (formats.gltf.container) against files put together here byte by byte with ``struct``, so
that the test readers built on it stand on something independent: reading and writing back, each broken container
refused naming what is wrong, accessors read (offsets, strides, component types), viewed in place and appended."""

from __future__ import annotations

import json
import re
import struct

import numpy as np
import pytest

from canned_animations.formats.gltf import container
from canned_animations.formats.gltf.container import Glb, GlbError

JSON, BIN, EXTRA = 0x4E4F534A, 0x004E4942, 0x12345678


def chunk(kind: int, payload: bytes) -> bytes:
    return struct.pack("<II", len(payload), kind) + payload


def glb(doc, *chunks: bytes, magic: int = 0x46546C67, version: int = 2, length: int | None = None) -> bytes:
    """A GLB: header, the JSON chunk (compact, space padded) and ``chunks`` as given."""
    text = json.dumps(doc, separators=(",", ":")).encode()
    body = chunk(JSON, text + b" " * (-len(text) % 4)) + b"".join(chunks)
    return struct.pack("<III", magic, version, 12 + len(body) if length is None else length) + body


DOC = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 8}]}
BINARY = np.array([1.5, -2.0], dtype="<f4").tobytes()


def test_a_file_reads_back_and_writes_the_same_bytes(tmp_path):
    data = glb(DOC, chunk(BIN, BINARY), chunk(EXTRA, b"abcd"))
    parsed = container.parse_glb(data)
    assert parsed.doc == DOC and parsed.binary == BINARY and parsed.extra_chunks == [(EXTRA, b"abcd")]
    assert container.glb_bytes(parsed) == data
    path = container.write_glb(tmp_path / "a.glb", parsed)
    assert path.read_bytes() == data and container.read_glb(path) == parsed
    without_bin = container.parse_glb(glb(DOC))
    assert without_bin.binary is None and container.glb_bytes(without_bin) == glb(DOC)


def test_written_chunks_are_padded_and_the_header_adds_up():
    data = container.glb_bytes(Glb({"asset": {"version": "2.0"}, "x": "é"}, bytearray(b"\1\2\3")))
    json_size = struct.unpack_from("<I", data, 12)[0]
    bin_size, kind = struct.unpack_from("<II", data, 20 + json_size)
    assert json_size % 4 == 0 and data[20 : 20 + json_size].rstrip(b" ").endswith(b"}")
    assert (bin_size, kind) == (4, BIN) and data[28 + json_size :] == b"\1\2\3\0"
    assert struct.unpack_from("<III", data, 0) == (0x46546C67, 2, len(data)) == (0x46546C67, 2, 28 + json_size + 4)


def _cut(data: bytes) -> bytes:
    return data[:-4]


BROKEN = {
    "too short": (glb(DOC)[:16], "too short to be a GLB (16 bytes)"),
    "magic": (glb(DOC, magic=0x46546C68), "not a GLB 2 file (magic 0x46546c68, version 2)"),
    "version": (glb(DOC, version=1), "not a GLB 2 file (magic 0x46546c67, version 1)"),
    "length": (glb(DOC, length=4000), "header says 4000 bytes, the file has"),
    "cut": (_cut(glb(DOC, chunk(BIN, BINARY))), "header says"),
    "unaligned": (glb(DOC, chunk(BIN, b"\0\0\0")), "length 3, not a multiple of 4"),
    "past the end": (glb(DOC, struct.pack("<II", 8, BIN) + b"\0" * 4), "runs past the end of the file"),
    "half a chunk header": (glb(DOC, b"\0\0\0\0"), "truncated chunk header at byte"),
    "BIN first": (struct.pack("<III", 0x46546C67, 2, 20 + 8) + chunk(BIN, BINARY), "the first chunk is not JSON"),
    "bad JSON": (glb(DOC)[:-5] + b"!" + glb(DOC)[-4:], "the JSON chunk does not parse"),
    "JSON list": (glb([1, 2]), "the JSON chunk holds a list, not an object"),
}


@pytest.mark.parametrize("case", BROKEN)
def test_each_broken_container_is_refused_naming_what_is_wrong(tmp_path, case):
    data, words = BROKEN[case]
    with pytest.raises(GlbError) as caught:
        container.parse_glb(data)
    assert words in str(caught.value) and isinstance(caught.value, ValueError)
    path = tmp_path / "broken.glb"
    path.write_bytes(data)
    with pytest.raises(GlbError, match=f"^{re.escape(str(path))}: "):
        container.read_glb(path)


# --------------------------------------------------------------------------------------------------------------------
# Accessors


def interleaved_glb() -> Glb:
    """4 filler bytes, then an interleaved view (stride 16) of a VEC3 float32 and a uint16 SCALAR, then a packed VEC2
    float32 view whose accessor starts 8 bytes in."""
    rows = np.zeros(3, dtype=[("v", "<f4", 3), ("i", "<u2"), ("pad", "<u2")])
    rows["v"] = [[1, 2, 3], [4, 5, 6], [7, 8, 9]]
    rows["i"] = [10, 20, 65535]
    packed = np.arange(8, dtype="<f4")
    binary = b"\xff" * 4 + rows.tobytes() + packed.tobytes()
    doc = {
        "buffers": [{"byteLength": len(binary)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 4, "byteLength": 48, "byteStride": 16},
            {"buffer": 0, "byteOffset": 52, "byteLength": 32},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 0, "byteOffset": 12, "componentType": 5123, "count": 3, "type": "SCALAR"},
            {"bufferView": 1, "byteOffset": 8, "componentType": 5126, "count": 3, "type": "VEC2"},
        ],
    }
    return Glb(doc, bytearray(binary))


def test_read_accessor_honours_offsets_strides_and_component_types():
    file = interleaved_glb()
    vectors = container.read_accessor(file, 0)
    np.testing.assert_array_equal(vectors, [[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert vectors.dtype == np.float32
    indices = container.read_accessor(file, 1)
    assert indices.dtype == np.uint16 and indices[:, 0].tolist() == [10, 20, 65535]
    np.testing.assert_array_equal(container.read_accessor(file, 2), [[2, 3], [4, 5], [6, 7]])
    vectors[:] = 0  # a copy: the file keeps its data
    np.testing.assert_array_equal(container.read_accessor(file, 0)[0], [1, 2, 3])


def _spoil_accessor(**fields):
    def spoil(doc):
        doc["accessors"][2].update(fields)

    return spoil


def _spoil_view(**fields):
    def spoil(doc):
        doc["bufferViews"][1].update(fields)

    return spoil


ACCESSOR_PROBLEMS = {
    "sparse": (_spoil_accessor(sparse={"count": 1}), "accessors[2]: sparse accessor"),
    "no view": (_spoil_accessor(bufferView=None), "accessors[2]: no bufferView"),
    "component": (_spoil_accessor(componentType=5130), "componentType 5130 / type 'VEC2' unknown"),
    "too many": (_spoil_accessor(count=4), "its elements end at byte 92, past its buffer view"),
    "overlap": (_spoil_view(byteStride=4), "byteStride 4 / offset 60 (elements must not overlap)"),
    "other buffer": (_spoil_view(buffer=1), "data in buffers[1], not in the GLB's BIN chunk"),
    "short buffer": (lambda doc: doc["buffers"][0].update(byteLength=80), "past its buffer view or the BIN chunk"),
}


@pytest.mark.parametrize("case", ACCESSOR_PROBLEMS)
def test_read_accessor_refuses_what_it_cannot_read(case):
    spoil, words = ACCESSOR_PROBLEMS[case]
    file = interleaved_glb()
    spoil(file.doc)
    with pytest.raises(GlbError, match="^x.glb: ") as caught:
        container.read_accessor(file, 2, source="x.glb")
    assert words in str(caught.value)
    with pytest.raises(GlbError, match="accessors\\[7\\]: no such accessor"):
        container.read_accessor(file, 7)


def test_float_view_writes_through_into_the_bin_chunk_and_refuses_other_types():
    file = interleaved_glb()
    file.doc["asset"] = {"version": "2.0"}
    view = container.float_view(file, 0, "VEC3", what="the vectors")
    view[1] = [-4, -5, -6]
    again = container.parse_glb(container.glb_bytes(file))
    np.testing.assert_array_equal(container.read_accessor(again, 0)[1], [-4, -5, -6])
    assert container.read_accessor(again, 1)[:, 0].tolist() == [10, 20, 65535]  # the interleaved neighbour kept
    with pytest.raises(GlbError, match="the indices: componentType uint16, not float32; refusing to rewrite"):
        container.float_view(file, 1, "SCALAR", what="the indices")
    with pytest.raises(GlbError, match="the pairs: type VEC2, not VEC4; refusing"):
        container.float_view(file, 2, "VEC4", what="the pairs")


def test_check_not_aliased_counts_bytes_not_views():
    file = interleaved_glb()
    container.check_not_aliased(file, [0], role="the vectors")  # the uint16s sit in the same view, other bytes
    file.doc["accessors"].append({"bufferView": 0, "byteOffset": 8, "componentType": 5126, "count": 1, "type": "VEC2"})
    with pytest.raises(GlbError, match="accessors\\[3\\]: shares bytes with the vectors; refusing"):
        container.check_not_aliased(file, [0], role="the vectors")


def test_append_float_accessor_aligns_shares_equal_data_and_sets_bounds():
    file = Glb({"buffers": [{"byteLength": 6}]}, bytearray(b"\1" * 6))
    data = np.array([[0.0, 1.0], [2.0, -3.0]])
    written: dict = {}
    first = container.append_float_accessor(file, data, "VEC2", bounds=True, written=written)
    assert container.append_float_accessor(file, data.copy(), "VEC2", bounds=True, written=written) == first
    second = container.append_float_accessor(file, data[:, :1], "SCALAR", bounds=False)
    assert file.doc["bufferViews"] == [
        {"buffer": 0, "byteOffset": 8, "byteLength": 16},
        {"buffer": 0, "byteOffset": 24, "byteLength": 8},
    ]
    assert file.doc["accessors"][first] == {
        "bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC2", "min": [0.0, -3.0], "max": [2.0, 1.0]
    }  # fmt: skip
    assert "min" not in file.doc["accessors"][second] and file.doc["buffers"][0]["byteLength"] == len(file.binary) == 32
    assert file.binary[:8] == b"\1" * 6 + b"\0\0"
    np.testing.assert_array_equal(container.read_accessor(file, first), data)


def test_append_float_accessor_refuses_external_buffers_and_the_wrong_width():
    external = Glb({"buffers": [{"byteLength": 0, "uri": "data.bin"}]})
    with pytest.raises(GlbError, match="buffers: the data is not all in the GLB's BIN chunk; refusing"):
        container.append_float_accessor(external, np.zeros((2, 3)), "VEC3", bounds=False)
    with pytest.raises(ValueError, match="VEC3 accessor data must be \\(n, 3\\), got \\(2, 4\\)"):
        container.append_float_accessor(Glb({}), np.zeros((2, 4)), "VEC3", bounds=False)
