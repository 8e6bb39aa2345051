"""The whole-file check of a binary USD (``.usdc``, Pixar's "crate" format), without USD or Blender.

A crate file starts with an 88-byte bootstrap: the magic ``PXR-USDC``, the version (major, minor, patch and five
padding bytes) and the offset of its table of contents. USD writes the value data and the sections first, the table
of contents last, and only then goes back to put the table's offset into the bootstrap; so a file cut short anywhere
has a zero offset, an offset past its end, or a table that does not reach its last byte. Like
:mod:`canned_animations.formats.integrity`, this reads structure, not meaning (``fileio.atomic_output``'s ``verify``).
"""

from __future__ import annotations

import struct
from itertools import pairwise
from pathlib import Path

USDC_MAGIC = b"PXR-USDC"
#: magic (8), version (8), table-of-contents offset (int64), reserved (8 x int64).
BOOTSTRAP_SIZE = 88
#: One table entry: the section's name (16 bytes, zero-padded), its start and size (int64 each).
SECTION = struct.Struct("<16sqq")
#: The sections every crate file has (USD 20.x to 26.x).
REQUIRED_SECTIONS = ("TOKENS", "STRINGS", "FIELDS", "FIELDSETS", "PATHS", "SPECS")
MAX_SECTIONS = 64


def check_usdc(path: str | Path) -> None:
    """Raise ``ValueError`` naming what is missing unless ``path`` is a whole crate file: its bootstrap, a table of
    contents at the offset it gives that ends at the file's last byte, and every required section inside the file,
    between the bootstrap and the table, none overlapping another."""
    data = Path(path).read_bytes()
    if len(data) < BOOTSTRAP_SIZE or not data.startswith(USDC_MAGIC):
        raise ValueError("no PXR-USDC header")
    major, minor, patch = data[8:11]
    if major != 0:
        raise ValueError(f"crate version {major}.{minor}.{patch} is not one this check knows")
    (toc,) = struct.unpack_from("<q", data, 16)
    if not BOOTSTRAP_SIZE <= toc <= len(data) - 8:
        raise ValueError(f"the table of contents is at byte {toc}; the file has {len(data)} (cut short?)")
    (count,) = struct.unpack_from("<Q", data, toc)
    end = toc + 8 + SECTION.size * count
    if not 0 < count <= MAX_SECTIONS or end != len(data):
        raise ValueError(f"a table of {count} sections at byte {toc} does not end at the file's end ({len(data)})")
    sections = {}
    for index in range(count):
        raw, start, size = SECTION.unpack_from(data, toc + 8 + SECTION.size * index)
        name = raw.rstrip(b"\0").decode("ascii", "replace")
        if start < BOOTSTRAP_SIZE or size < 0 or start + size > toc:
            raise ValueError(f"section {name} (bytes {start} to {start + size}) lies outside the data")
        sections[name] = (start, start + size)
    missing = [name for name in REQUIRED_SECTIONS if name not in sections]
    if missing:
        raise ValueError(f"no {', '.join(missing)} section")
    spans = sorted(sections.values())
    if any(later[0] < earlier[1] for earlier, later in pairwise(spans)):
        raise ValueError("two sections overlap")
