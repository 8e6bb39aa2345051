"""The whole-file checks (formats.integrity): whole files pass, every cut of them is caught."""

from __future__ import annotations

import json
import struct
import zlib

import pytest
import zstandard

from canned_animations.formats import integrity

CUTS = 200  # cuts tried per file: every byte position for small files, evenly spread otherwise


def glb_bytes() -> bytes:
    text = json.dumps({"asset": {"version": "2.0"}}).encode()
    text += b" " * (-len(text) % 4)
    binary = b"\0" * 16
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


def fbx_bytes(version: int = 7400) -> bytes:
    wide = version >= 7500
    offset = "<QQQ" if wide else "<III"
    record = 25 if wide else 13
    name = b"FBXHeaderExtension"
    start = 27
    end = start + record + len(name)
    data = integrity.FBX_HEAD + struct.pack("<I", version) + struct.pack(offset, end, 0, 0) + bytes([len(name)]) + name
    data += b"\0" * record + integrity.FBX_FOOT_ID + b"\0" * 4
    data += b"\0" * (((len(data) + 15) & ~15) - len(data) or 16)
    return data + struct.pack("<I", version) + b"\0" * 120 + integrity.FBX_CLOSING


def blend_bytes(*, compressed: bool) -> bytes:
    plain = b"BLENDER-v500" + b"DATA" * 5000 + b"ENDB" + b"\0" * 20
    if not compressed:
        return plain
    # several frames, as Blender's seekable writer makes, and a skippable frame at the end
    chunks = [plain[i : i + 4096] for i in range(0, len(plain), 4096)]
    frames = b"".join(zstandard.ZstdCompressor(write_checksum=True).compress(c) for c in chunks)
    table = b"\0" * 8 * len(chunks) + struct.pack("<IB", len(chunks), 0) + integrity.ZSTD_SEEKABLE_MAGIC
    return frames + struct.pack("<II", 0x184D2A5E, len(table)) + table


def png_bytes() -> bytes:
    def chunk(kind, payload):
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))

    header = struct.pack(">IIBBBBB", 2, 2, 8, 2, 0, 0, 0)
    return (
        integrity.PNG_SIGNATURE
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(b"\0" * 14))
        + chunk(b"IEND", b"")
    )


def gif_bytes() -> bytes:
    screen = struct.pack("<HHBBB", 2, 2, 0x80, 0, 0) + b"\0\0\0\xff\xff\xff"  # 2-colour global table
    control = b"\x21\xf9\x04\x00\x00\x00\x00\x00"
    image = b"\x2c" + struct.pack("<HHHHB", 0, 0, 2, 2, 0) + b"\x02\x02\x44\x01\x00"
    return b"GIF89a" + screen + control + image + b"\x3b"


FILES = {
    "glb": (glb_bytes, integrity.check_glb),
    "fbx 7.4": (fbx_bytes, integrity.check_fbx),
    "fbx 7.5": (lambda: fbx_bytes(7500), integrity.check_fbx),
    "blend zstd": (lambda: blend_bytes(compressed=True), integrity.check_blend),
    "blend plain": (lambda: blend_bytes(compressed=False), integrity.check_blend),
    "png": (png_bytes, integrity.check_png),
    "gif": (gif_bytes, integrity.check_gif),
}


@pytest.mark.parametrize("kind", FILES)
def test_whole_files_pass_and_every_cut_is_caught(tmp_path, kind):
    make, check = FILES[kind]
    data = make()
    path = tmp_path / "file"
    path.write_bytes(data)
    check(path)
    step = max(1, len(data) // CUTS)
    for cut in range(0, len(data), step):
        path.write_bytes(data[:cut])
        with pytest.raises(ValueError):
            check(path)


def test_a_blend_without_a_zstd_decoder_is_still_walked(tmp_path, monkeypatch):
    monkeypatch.setattr(integrity, "_zstd_decoded", lambda data: None)
    data = blend_bytes(compressed=True)
    path = tmp_path / "a.blend"
    for cut in range(1, len(data), 7):
        path.write_bytes(data[:cut])
        with pytest.raises(ValueError):
            integrity.check_blend(path)
