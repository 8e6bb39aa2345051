"""What the generator families share: the key, preset and path-frame writers (``core.animation``'s, with every
number rounded to :data:`DECIMALS` first), the frame rate and key spacing every generator keeps, loop durations, a
portable random stream and the parameters most generators take."""

from __future__ import annotations

import math

import numpy as np

from .. import animation, limits
from .base import PARSED_AT_ONCE, Param

__all__ = [
    "DECIMALS",
    "FPS",
    "SPACING",
    "cycle_times",
    "loop_seconds",
    "make_key",
    "make_path_frame",
    "make_preset",
    "rounded",
    "rounded_vector",
    "size_param",
    "turned_away",
    "uniform",
    "unit_vectors",
    "volume_rate",
    "volume_scale",
]

#: Every number in a generated preset (and so in a shipped file) is rounded to this many decimals: readable, stable.
DECIMALS = 6
#: Every generated preset runs at this frame rate (the shipped presets' rate).
FPS = 24
#: Consecutive generated keys stay at least this far apart: twice the loader's spacing at FPS (10.4 ms), so rounding
#: the times to DECIMALS never brings two keys under it.
SPACING = 2 * max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / FPS)

#: The per-key fields that are vectors (rounded component by component).
VECTOR_CONTROLS = (*animation.VELOCITY_FIELDS, "scale_velocity")


def rounded(x: float) -> float:
    """``x`` rounded to :data:`DECIMALS` places as a Python float (no ``-0.0``)."""
    return float(round(float(x), DECIMALS)) + 0.0


def rounded_vector(v) -> list[float]:
    return [rounded(c) for c in v]


def make_key(time, location, *, euler=None, scale=None, easing=None, order="XYZ", **controls) -> dict:
    """One key as ``core.animation.key_dict`` writes it, its numbers rounded; ``controls`` are the version-2 per-key
    fields (``interpolation="linear"``, ``velocity=[...]``, ``tension=0.5`` …)."""
    return animation.key_dict(
        rounded(time),
        rounded_vector(location),
        euler=None if euler is None else rounded_vector(euler),
        order=order,
        scale=None if scale is None else rounded_vector(scale),
        easing=easing,
        **{name: _rounded_control(name, value) for name, value in controls.items()},
    )


def _rounded_control(name: str, value):
    if value is None or name not in (*VECTOR_CONTROLS, *animation.TCB):
        return value  # a word (interpolation, tangent), or a field key_dict refuses by name
    return rounded_vector(value) if name in VECTOR_CONTROLS else rounded(value)


def make_preset(
    name: str,
    description: str,
    keys: list[dict],
    *,
    shape: str,
    size: float,
    loop: bool | str = False,
    repeat: int = 1,
    interpolating: str = "catmull_rom",
    rotation: str = "slerp",
    path_frame: dict | None = None,
) -> dict:
    """The full preset dict (``core.animation.preset_dict``) at :data:`FPS`, the size rounded; every generated
    preset writes Euler order XYZ, constant speed off, linear timing and the B-spline as its approximating curve."""
    return animation.preset_dict(
        name,
        keys,
        description=description,
        shape=shape,
        size=rounded(size),
        fps=FPS,
        loop=loop,
        repeat=repeat,
        interpolating=interpolating,
        approximating="bspline",
        options={},
        constant_speed=False,
        rotation=rotation,
        euler_order="XYZ",
        path_frame=path_frame,
        easing="linear",
        version=animation.VERSION if PARSED_AT_ONCE.get() else None,
    )


def make_path_frame(*, frame: str = "up", bank: float = 0.0, max_bank: float = 90.0, offset: str = "slerp") -> dict:
    """The ``follow_path`` options (``core.animation.path_frame_dict``): the body's local x forward, the world up
    +z, the angles rounded; ``offset`` interpolates the keys' rotations in the path's frame."""
    return animation.path_frame_dict(
        "X",
        up=(0.0, 0.0, 1.0),
        frame=frame,
        bank=rounded(bank),
        max_bank=rounded(max_bank),
        offset_interpolation=offset,
    )


def volume_scale(sz: float) -> list[float]:
    """``(1/sqrt(sz), 1/sqrt(sz), sz)``: stretched or squashed along z with the volume kept."""
    side = 1.0 / math.sqrt(sz)
    return [side, side, sz]


def volume_rate(sz: float, rate: float) -> list[float]:
    """The scale velocity of :func:`volume_scale` when ``sz`` changes at ``rate`` (1/s): volume kept to first order."""
    side = -rate / (2 * sz**1.5)
    return [side, side, rate]


def loop_seconds(seconds: float) -> float:
    """The loop duration nearest ``seconds``: a whole number of frames at :data:`FPS` (a frame-based player repeats
    a loop after whole frames) that is also exact in :data:`DECIMALS` decimals, so the seam's rounded time stays on
    its frame (the loader allows 1e-6 frame): a multiple of 3 frames, 1/8 s; at least one such step."""
    step = FPS // math.gcd(FPS, 10**DECIMALS)
    return max(1, round(seconds * FPS / step)) * step / FPS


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
    side = _cross(back, helper)
    side /= np.linalg.norm(side)
    other = _cross(back, side)
    return math.cos(tilt) * back + math.sin(tilt) * (math.cos(azimuth) * side + math.sin(azimuth) * other)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors, term for term (the same bits), without its per-call cost (a shake's loop)."""
    (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
