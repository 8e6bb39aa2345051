"""The core's shared checks: conversion of numeric input to float64 (``as_real_array``: non-numeric input is a
TypeError, numbers beyond float64 a ValueError, never an OverflowError) and of sample arrays (``t`` of bezier,
splines, timing, rotations): a scalar or a 1-D array, non-empty, finite, optionally within [0, 1].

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


_REAL_KINDS = "biuf"  # numpy dtype kinds converted to float64: bool, signed / unsigned integer, floating point


def _first_non_real(arr: np.ndarray) -> str:
    """What the first element of an object array that is no real number is, for the TypeError message."""
    for item in arr.flat:  # only on the error path, and it stops at the first offender
        try:
            float(item)
        except (TypeError, ValueError):
            return type(item).__name__
    return "object"


def as_real_array(value, name: str) -> np.ndarray:
    """``value`` (array-like of real numbers) as a float64 array; NaN / inf are left to the caller's checks.

    Strings, None, complex numbers and other objects raise ``TypeError``; an integer beyond the float64 range (a
    huge Python int) and ragged nestings raise ``ValueError``. No ``OverflowError`` escapes.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind in _REAL_KINDS:
        return value.astype(np.float64, copy=False)
    try:
        arr = np.asarray(value)
    except ValueError as exc:  # ragged nesting (numpy's message names the shapes)
        raise ValueError(f"{name} must be a regular array of numbers: {exc}") from None
    kind = arr.dtype.kind
    if kind in _REAL_KINDS:
        return arr.astype(np.float64, copy=False)
    if kind == "O":  # Python ints beyond int64, Fractions, Decimals, None, arbitrary objects
        if np.equal(arr, None).any():  # numpy would make None a NaN
            raise TypeError(f"{name} must hold real numbers, got None")
        try:
            return arr.astype(np.float64)
        except OverflowError:
            raise ValueError(f"{name} must hold numbers within float64 range, got one beyond ±1.8e308") from None
        except (TypeError, ValueError):
            raise TypeError(f"{name} must hold real numbers, got {_first_non_real(arr)}") from None
    what = {"U": "strings", "S": "bytes", "c": "complex numbers"}.get(kind, f"dtype {arr.dtype}")
    raise TypeError(f"{name} must hold real numbers, got {what}")


def as_samples(t, messages: SampleMessages, name: str = "t") -> np.ndarray:
    """``t`` as a float64 ``(m,)`` array (a scalar becomes shape (1,)), checked as ``messages`` asks (and as
    ``as_real_array`` does: TypeError for non-numeric input)."""
    arr = as_real_array(t, name)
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
