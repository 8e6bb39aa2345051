"""What the generator families share: the key and preset writers of :mod:`core.examples` (numbers rounded to its
6 decimals), the frame rate and key spacing every generator keeps, loop durations, a portable random stream and the
parameters most generators take."""

from __future__ import annotations

import math

import numpy as np

from .. import limits
from ..examples import DECIMALS, G, _key, _path_frame, _preset, _r, _volume_rate, _volume_scale, loop_seconds
from .base import Param

__all__ = [
    "DECIMALS",
    "FPS",
    "G",
    "SPACING",
    "_key",
    "_path_frame",
    "_preset",
    "_r",
    "_volume_rate",
    "_volume_scale",
    "cycle_times",
    "loop_seconds",
    "size_param",
    "uniform",
    "unit_vectors",
]

#: Every generated preset runs at this frame rate (the shipped presets' rate).
FPS = 24
#: Consecutive generated keys stay at least this far apart: twice the loader's spacing at FPS (10.4 ms), so rounding
#: the times to DECIMALS never brings two keys under it.
SPACING = 2 * max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / FPS)


def size_param(default: float, shape: str, *, maximum: float = 4.0) -> Param:
    what = "diameter" if shape == "sphere" else "edge"
    return Param("size", float, default, 0.05, maximum, "m", f"the {shape}'s {what}")


def cycle_times(period: float, count: int) -> np.ndarray:
    """``count + 1`` evenly spaced key times over one cycle, the last (the seam) exactly ``period``."""
    return np.arange(count + 1) * (period / count)


# SplitMix64 (Steele, Lea & Flood 2014): a counter-based stream, exactly the same on every machine and numpy version
# (numpy's own generators do not promise one stream across releases, and the same seed must give the same keys).
_GOLDEN, _MIX1, _MIX2, _STREAM = 0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB, 0xD1B54A32D192ED03
_MASK = 2**64 - 1


def uniform(seed: int, stream: int, count: int) -> np.ndarray:
    """``count`` numbers in [0, 1) for ``seed``: SplitMix64 of the counter, one independent ``stream`` per use."""
    base = (seed * _GOLDEN + (stream + 1) * _STREAM) & _MASK  # Python ints: no overflow warnings
    with np.errstate(over="ignore"):
        z = np.uint64(base) + np.arange(1, count + 1, dtype=np.uint64) * np.uint64(_GOLDEN)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(_MIX1)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(_MIX2)
        z ^= z >> np.uint64(31)
    return (z >> np.uint64(11)).astype(np.float64) * 2.0**-53


def unit_vectors(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Unit vectors at polar angle ``theta`` from +z and azimuth ``phi`` (radians), ``(n, 3)``."""
    return np.column_stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


def turned_away(previous: np.ndarray, tilt: float, azimuth: float) -> np.ndarray:
    """The unit vector opposite ``previous`` tilted by ``tilt`` radians towards ``azimuth`` (round that axis)."""
    back = -previous
    helper = np.array([1.0, 0.0, 0.0]) if abs(back[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    side = np.cross(back, helper)
    side /= np.linalg.norm(side)
    other = np.cross(back, side)
    return math.cos(tilt) * back + math.sin(tilt) * (math.cos(azimuth) * side + math.sin(azimuth) * other)
