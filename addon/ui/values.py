"""The panel's values as the core reads them, and the switch that keeps the property callbacks quiet while values
are set in bulk: shared by the property groups (:mod:`.properties`) and the preset conversion
(:mod:`.preset_conversion`), which do not import each other both ways."""

from __future__ import annotations

import contextlib

import numpy as np

from ..core import rotations

_quiet = 0


@contextlib.contextmanager
def quiet():
    """Suspend the update callbacks (sorting, Euler/quaternion sync) while properties are set in bulk."""
    global _quiet
    _quiet += 1
    try:
        yield
    finally:
        _quiet -= 1


def quieted() -> bool:
    """True inside :func:`quiet` (the callbacks then do nothing)."""
    return _quiet > 0


def euler_degrees(quaternion, order: str) -> list[float]:
    """Euler angles (degrees, Blender's convention) of a quaternion, for display; the identity for a zero one."""
    q = np.array(tuple(quaternion), dtype=float)
    if not np.linalg.norm(q) > 1e-12:
        return [0.0, 0.0, 0.0]
    return np.degrees(rotations.to_euler(rotations.normalize(q), order=order)).tolist()


def animation_fps(settings) -> float:
    """The animation's frame rate as the bake reads it (``settings.fps``, float32 shortened: 29.97 stays 29.97). Key
    times and frames convert with this, never with the scene's rate, which only follows it at the bake."""
    return float_value(settings.fps)


def float_value(value) -> float:
    """A float32 property value as the shortest decimal that reads back the same (0.1 stays 0.1, not 0.10000000149)."""
    return float(str(np.float32(value)))


def float_values(values) -> list[float]:
    return [float_value(v) for v in values]
