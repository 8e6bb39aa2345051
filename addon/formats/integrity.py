"""Whole-file checks run on a writer's temporary file before it gets its final name (``fileio.atomic_output``'s
``verify``): each raises ``ValueError`` naming what is missing. Blender's save and exporters can report success
after a short write (a full disk), so the file itself is the only witness.

They read structure, not meaning: a ``.blend`` is a complete zstd stream (every frame and block present, the seek
table last, decoded and ending with its ``ENDB`` block where the ``zstandard`` module is there, as in the bpy wheel)
or a plain file ending with ``ENDB``; a ``.glb`` is read by the one GLB container (``gltf.container``: the header's
length is the file's, 4-aligned chunks fill it, the first is JSON and parses); an ``.fbx``'s top-level records chain
to the null record, the footer id and the closing magic; a PNG ends with ``IEND``; a GIF's blocks lead to its
trailer.
"""

from __future__ import annotations

import struct
from pathlib import Path

from .gltf import container

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
#: The last 4 bytes of a seekable zstd file (Blender writes its .blend files so): the seek table's footer.
ZSTD_SEEKABLE_MAGIC = b"\xb1\xea\x92\x8f"
FBX_HEAD = b"Kaydara FBX Binary\x20\x20\x00\x1a\x00"
FBX_FOOT_ID = b"\xfa\xbc\xab\x09\xd0\xc8\xd4\x66\xb1\x76\xfb\x83\x1c\xf7\x26\x7e"
FBX_CLOSING = b"\xf8\x5a\x8c\x6a\xde\xf5\xd9\x7e\xec\xe9\x0c\xe3\x75\x8f\x29\x0b"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"


def check_blend(path: str | Path) -> None:
    data = Path(path).read_bytes()
    if data.startswith(ZSTD_MAGIC):
        _walk_zstd(data)
        if not data.endswith(ZSTD_SEEKABLE_MAGIC):
            raise ValueError("no zstd seek table at the end")
        data = _zstd_decoded(data)
        if data is None:
            return  # no decoder here: the complete frame structure is the check
    if not data.startswith(b"BLENDER"):
        raise ValueError("no BLENDER header")
    if b"ENDB" not in data[-32:]:
        raise ValueError("no ENDB block at the end")


def _zstd_decoded(data: bytes) -> bytes | None:
    try:
        import zstandard
    except ImportError:
        return None
    try:
        reader = zstandard.ZstdDecompressor().stream_reader(data, read_across_frames=True)
        return reader.read()
    except zstandard.ZstdError as exc:
        raise ValueError(f"the zstd stream does not decode ({exc})") from None


def _walk_zstd(data: bytes) -> None:
    """Walk every zstd frame (and skippable frame) to the end of ``data`` without decoding: a file cut anywhere
    leaves a frame or block reaching past the end."""
    pos = 0
    while pos < len(data):
        magic = struct.unpack_from("<I", _take(data, pos, 4))[0]
        if 0x184D2A50 <= magic <= 0x184D2A5F:  # skippable frame (Blender's seek table)
            pos += 8 + struct.unpack_from("<I", _take(data, pos + 4, 4))[0]
        elif magic == 0xFD2FB528:
            pos = _zstd_frame_end(data, pos + 4)
        else:
            raise ValueError(f"not a zstd frame at byte {pos}")
        if pos > len(data):
            raise ValueError("the last zstd frame is cut short")


def _zstd_frame_end(data: bytes, pos: int) -> int:
    descriptor = _take(data, pos, 1)[0]
    single_segment = descriptor >> 5 & 1
    content_size_bytes = (1 if single_segment else 0, 2, 4, 8)[descriptor >> 6]
    pos += 1 + (0 if single_segment else 1) + (0, 1, 2, 4)[descriptor & 3] + content_size_bytes
    while True:
        header = int.from_bytes(_take(data, pos, 3), "little")
        kind, size = header >> 1 & 3, header >> 3
        if kind == 3:
            raise ValueError(f"reserved zstd block type at byte {pos}")
        pos += 3 + (1 if kind == 1 else size)
        if header & 1:
            return pos + (4 if descriptor >> 2 & 1 else 0)
        if pos > len(data):
            raise ValueError("a zstd block is cut short")


def _take(data: bytes, pos: int, count: int) -> bytes:
    if pos + count > len(data):
        raise ValueError(f"cut short at byte {len(data)}")
    return data[pos : pos + count]


def check_glb(path: str | Path) -> None:
    """The GLB container whole (:func:`.gltf.container.parse_glb`)."""
    container.parse_glb(Path(path).read_bytes())


def check_fbx(path: str | Path) -> None:
    data = Path(path).read_bytes()
    if not data.startswith(FBX_HEAD) or len(data) < 27 + 160:
        raise ValueError("no binary FBX header")
    version = struct.unpack_from("<I", data, 23)[0]
    wide = version >= 7500  # record offsets are 64-bit from FBX 7.5
    record, pos = (25 if wide else 13), 27
    while True:
        end = struct.unpack_from("<Q" if wide else "<I", _take(data, pos, record))[0]
        if end == 0:  # the null record closes the top level
            pos += record
            break
        if end <= pos or end > len(data):
            raise ValueError(f"a top-level record at byte {pos} reaches past the end")
        pos = end
    if _take(data, pos, 16) != FBX_FOOT_ID:
        raise ValueError("no footer id after the last record")
    if data[-16:] != FBX_CLOSING or struct.unpack_from("<I", data, len(data) - 140)[0] != version:
        raise ValueError("no closing footer")


def check_png(path: str | Path) -> None:
    data = Path(path).read_bytes()
    if not data.startswith(PNG_SIGNATURE) or not data.endswith(PNG_END):
        raise ValueError("no PNG signature or no IEND chunk at the end")


def check_gif(path: str | Path) -> None:
    """Walk the GIF's blocks (extensions and images, each a chain of sub-blocks) to its trailer at the last byte."""
    data = Path(path).read_bytes()
    if data[:6] not in (b"GIF87a", b"GIF89a"):
        raise ValueError("no GIF header")
    pos = 13 + _colour_table(_take(data, 10, 1)[0])
    while (kind := _take(data, pos, 1)[0]) != 0x3B:
        if kind == 0x21:  # extension: label, then sub-blocks
            pos = _sub_blocks_end(data, pos + 2)
        elif kind == 0x2C:  # image: descriptor, local colour table, LZW code size, then sub-blocks
            pos += 10 + _colour_table(_take(data, pos + 9, 1)[0])
            pos = _sub_blocks_end(data, pos + 1)
        else:
            raise ValueError(f"unknown GIF block at byte {pos}")
    if pos != len(data) - 1:
        raise ValueError("bytes after the GIF trailer")


def _colour_table(flags: int) -> int:
    return 3 * 2 ** ((flags & 7) + 1) if flags & 0x80 else 0


def _sub_blocks_end(data: bytes, pos: int) -> int:
    while size := _take(data, pos, 1)[0]:
        pos += 1 + size
    return pos + 1
