"""Samples as CSV: an engine-neutral canned animation any tool can read.

Header exactly ``frame,time,x,y,z,qw,qx,qy,qz,sx,sy,sz``; one row per frame; quaternions wxyz; floats written with
``repr`` precision (17 significant digits) so that reading back is exact.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np

from ..core.fileio import write_text_atomic
from ..core.motion import Samples

HEADER = ("frame", "time", "x", "y", "z", "qw", "qx", "qy", "qz", "sx", "sy", "sz")


def to_csv_text(samples: Samples) -> str:
    table = np.column_stack([samples.frame, samples.time, samples.location, samples.rotation, samples.scale])
    out = io.StringIO()
    # %.17g keeps every bit of a float64, so reading back is exact.
    np.savetxt(
        out, table, fmt=["%d"] + ["%.17g"] * (len(HEADER) - 1), delimiter=",", header=",".join(HEADER), comments=""
    )
    return out.getvalue()


def write_csv(samples: Samples, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write ``samples`` to ``path`` atomically (temp + rename); an existing file is kept unless ``overwrite``."""
    return write_text_atomic(path, to_csv_text(samples), overwrite=overwrite)


def read_csv(
    path: str | os.PathLike, *, name: str | None = None, variant: str = "", fps: float | None = None
) -> Samples:
    """Read a samples CSV back. ``fps`` defaults to the one implied by the frame and time columns."""
    path = Path(path)
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        header = next(reader, None)
        if header is None or tuple(header) != HEADER:
            raise ValueError(f"{path}: header must be {','.join(HEADER)}, got {header}")
        rows = [row for row in reader if row]
    if not rows:
        raise ValueError(f"{path}: no samples")
    try:
        table = np.array(rows, dtype=float)
    except ValueError as exc:
        raise ValueError(f"{path}: not a table of numbers ({exc})") from None
    if table.shape[1] != len(HEADER):
        raise ValueError(f"{path}: expected {len(HEADER)} columns, got {table.shape[1]}")
    frame = table[:, 0].astype(int)
    time = table[:, 1]
    if fps is None:
        nonzero = time != 0
        fps = float(np.median(frame[nonzero] / time[nonzero])) if nonzero.any() else 24.0
    stem = path.name.split(".")[0]
    return Samples(
        name=name or (f"{stem}.{variant}" if variant else stem),
        variant=variant,
        fps=fps,
        frame=frame,
        time=time,
        location=table[:, 2:5],
        rotation=table[:, 5:9],
        scale=table[:, 9:12],
    )
