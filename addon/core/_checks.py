"""The core's shared check of sample arrays (``t`` of bezier, splines, timing, rotations): a scalar or a 1-D array,
non-empty, finite, optionally within [0, 1].

Each module keeps its own wording (the messages name the argument and the problem, and callers match on them): it
passes a ``SampleMessages`` whose templates may use the fields ``{name}``, ``{shape}``, ``{lo}`` and ``{hi}``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class SampleMessages(NamedTuple):
    """Error message templates of one caller. ``nonfinite=None``: the caller checks finiteness itself (fused with
    its own range check); ``outside_unit=None``: no [0, 1] check."""

    shape: str  # not a scalar or 1-D; fields {name}, {shape}
    empty: str  # no values; fields {name}, {shape}
    nonfinite: str | None  # NaN or inf; fields {name}, {lo}, {hi}
    outside_unit: str | None = None  # finite but outside [0, 1]; fields {name}, {lo}, {hi}


def as_samples(t, messages: SampleMessages, name: str = "t") -> np.ndarray:
    """``t`` as a float64 ``(m,)`` array (a scalar becomes shape (1,)), checked as ``messages`` asks."""
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(messages.shape.format(name=name, shape=arr.shape))
    if arr.size == 0:
        raise ValueError(messages.empty.format(name=name, shape=arr.shape))
    if messages.nonfinite is None and messages.outside_unit is None:
        return arr
    lo, hi = float(arr.min()), float(arr.max())  # NaN propagates through min / max and inf is an extreme: one pass
    if messages.nonfinite is not None and not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(messages.nonfinite.format(name=name, lo=lo, hi=hi))
    if messages.outside_unit is not None and not (lo >= 0.0 and hi <= 1.0):
        raise ValueError(messages.outside_unit.format(name=name, lo=lo, hi=hi))
    return arr
