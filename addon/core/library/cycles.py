"""Loops (rotation ``slerp`` / ``squad``, loop ``cycle``): ``spin``, ``hover``, ``pulse`` and ``orbit``.

Each cycle lasts a whole number of frames at 24 fps that is exact in the files' 6 decimals (``period`` is rounded to
the nearest 1/8 s, see :func:`._common.loop_seconds`); the last key is the seam and repeats the first, with
the same velocity, so the loop is C1 across it. Keys carry the exact velocity (and scale velocity) of the motion
they sample.
"""

from __future__ import annotations

import math

import numpy as np

from ._common import (
    cycle_times,
    loop_seconds,
    make_key,
    make_path_frame,
    make_preset,
    size_param,
    volume_rate,
    volume_scale,
)
from .base import Generator, Param

KEYS_PER_CYCLE = 8
#: The orbit's keys per round: Hermite pieces with the exact tangent keep the circle within 6e-5 of the radius
#: (8 keys: 1e-3).
ORBIT_KEYS = 16


def _period_param(default: float, what: str) -> Param:
    return Param("period", float, default, 0.25, 60.0, "s", f"{what} (rounded to 1/8 s: whole frames)")


HEIGHT = Param("height", float, 1.0, 0.0, 10.0, "m", "the centre's height above the ground")


def _spin(*, period, tilt, clockwise, height, size) -> dict:
    """A quarter turn per segment about the body's own z axis, tilted ``tilt`` about y (Euler ``(0, tilt, angle)``
    in order ZYX: ``R = Ry(tilt) Rz(angle)``): slerp between such keys turns at one constant angular velocity,
    ``A ẑ 2π / period``, the seam included."""
    period = loop_seconds(period)
    sign = -1.0 if clockwise else 1.0
    times = cycle_times(period, 4)
    keys = [
        make_key(t, [0.0, 0.0, height], euler=[0.0, tilt, sign * 90.0 * i], order="ZYX") for i, t in enumerate(times)
    ]
    keys[0]["scale"] = [1.0, 1.0, 1.0]
    direction = "clockwise" if clockwise else "counter-clockwise"
    description = (
        f"A cube spinning {direction} at a constant {360 / period:.4g}°/s (one turn in {period:g} s) about its own z "
        f"axis, tilted {tilt:g}° about y: a quarter turn per segment, slerp between the keys, so the angular velocity "
        "is one constant vector, across the seam too."
    )
    return make_preset("spin", description, keys, shape="cube", size=size, loop=True)


SPIN = Generator(
    "spin",
    "A cube spinning at a constant angular speed about a (tilted) axis, one turn per loop.",
    (
        _period_param(2.0, "the time of one turn"),
        Param("tilt", float, 0.0, 0.0, 90.0, "deg", "the spin axis tilted from +z towards +x"),
        Param("clockwise", bool, False, False, True, "", "turn clockwise seen from above the axis"),
        HEIGHT,
        size_param(0.5, "cube"),
    ),
    _spin,
)


def _hover(*, amplitude, period, sway, height, size) -> dict:
    period = loop_seconds(period)
    times = cycle_times(period, KEYS_PER_CYCLE)
    phase = 2 * math.pi * times / period
    omega = 2 * math.pi / period
    z, vz = height + amplitude * np.sin(phase), amplitude * omega * np.cos(phase)
    roll = sway * np.cos(phase)
    z[-1], roll[-1] = z[0], roll[0]  # the seam repeats the first key exactly
    keys = [
        make_key(t, [0.0, 0.0, h], euler=[r, 0.0, 0.0], velocity=[0.0, 0.0, v])
        for t, h, v, r in zip(times, z, vz, roll, strict=True)
    ]
    keys[0]["scale"] = [1.0, 1.0, 1.0]
    description = (
        f"A cube hovering: it bobs {amplitude:g} m up and down round {height:g} m, a sine of period {period:g} s "
        f"({KEYS_PER_CYCLE} keys with its exact velocity), and sways {sway:g}° about x a quarter period ahead (squad). "
        "Loops seamlessly, the velocity continuous across the seam."
    )
    return make_preset("hover", description, keys, shape="cube", size=size, loop=True, rotation="squad")


HOVER = Generator(
    "hover",
    "A gentle bob up and down (a sine, exact velocities) with a sway, looping seamlessly.",
    (
        Param("amplitude", float, 0.1, 0.0, 2.0, "m", "how far it bobs up and down"),
        _period_param(2.0, "the time of one bob"),
        Param("sway", float, 4.0, 0.0, 45.0, "deg", "how far it rocks about x"),
        HEIGHT,
        size_param(0.5, "cube"),
    ),
    _hover,
)


def _pulse(*, amount, period, keep_volume, height, size) -> dict:
    period = loop_seconds(period)
    times = cycle_times(period, KEYS_PER_CYCLE)
    phase = 2 * math.pi * times / period
    grow = 1 + amount * (1 - np.cos(phase)) / 2
    rate = amount * math.pi / period * np.sin(phase)
    grow[-1], rate[-1] = grow[0], rate[0]
    if keep_volume:
        scales = [volume_scale(s) for s in grow]
        rates = [volume_rate(s, r) for s, r in zip(grow, rate, strict=True)]
    else:
        scales, rates = [[s] * 3 for s in grow], [[r] * 3 for r in rate]
    location = [0.0, 0.0, height]
    keys = [make_key(t, location, scale=s, scale_velocity=r) for t, s, r in zip(times, scales, rates, strict=True)]
    how = "along z with the volume kept (x and y by 1/sqrt)" if keep_volume else "uniformly"
    description = (
        f"A cube pulsing {how}: its scale swells from 1 to {1 + amount:g} and back once every {period:g} s, "
        f"1 + a (1 - cos)/2 ({KEYS_PER_CYCLE} keys with the exact scale velocity). Loops seamlessly."
    )
    return make_preset("pulse", description, keys, shape="cube", size=size, loop=True)


PULSE = Generator(
    "pulse",
    "A swell and shrink of the scale (uniform, or along z with the volume kept), looping seamlessly.",
    (
        Param("amount", float, 0.25, -0.5, 1.0, "1", "the scale at the peak minus 1 (below 0: it shrinks)"),
        _period_param(1.0, "the time of one pulse"),
        Param("keep_volume", bool, False, False, True, "", "stretch along z and thin x, y (volume kept)"),
        HEIGHT,
        size_param(0.5, "cube"),
    ),
    _pulse,
)


def _orbit(*, radius, period, height, incline, clockwise, face_path, size) -> dict:
    period = loop_seconds(period)
    times = cycle_times(period, ORBIT_KEYS)
    sign = -1.0 if clockwise else 1.0
    angle = sign * 2 * math.pi * times / period
    speed = sign * radius * 2 * math.pi / period
    tilt = math.radians(incline)
    ring = np.column_stack([np.cos(angle), np.sin(angle) * math.cos(tilt), np.sin(angle) * math.sin(tilt)])
    along = np.column_stack([-np.sin(angle), np.cos(angle) * math.cos(tilt), np.cos(angle) * math.sin(tilt)])
    locations, velocities = radius * ring + [0.0, 0.0, height], speed * along
    locations[-1], velocities[-1] = locations[0], velocities[0]
    keys = [make_key(t, p, velocity=v) for t, p, v in zip(times, locations, velocities, strict=True)]
    keys[0]["scale"] = [1.4, 0.7, 0.5]  # longer than wide: its heading shows
    frame = {"rotation": "follow_path", "path_frame": make_path_frame()} if face_path else {}
    facing = "faces along its path (follow_path)" if face_path else "keeps its orientation"
    description = (
        f"A cube orbiting a circle of radius {radius:g} m at {height:g} m, inclined {incline:g}°, once every "
        f"{period:g} s at a constant {abs(speed):.3g} m/s ({ORBIT_KEYS} keys with the exact tangent velocity); it "
        f"{facing}. Loops seamlessly."
    )
    return make_preset("orbit", description, keys, shape="cube", size=size, loop=True, **frame)


ORBIT = Generator(
    "orbit",
    "A circle at constant speed (exact tangent velocities), facing along it or not, looping seamlessly.",
    (
        Param("radius", float, 1.5, 0.1, 20.0, "m", "the circle's radius"),
        _period_param(4.0, "the time of one round"),
        HEIGHT,
        Param("incline", float, 0.0, 0.0, 60.0, "deg", "the circle's plane tilted about x"),
        Param("clockwise", bool, False, False, True, "", "go round clockwise seen from above"),
        Param("face_path", bool, True, False, True, "", "face along the path (follow_path), else keep still"),
        size_param(0.4, "cube"),
    ),
    _orbit,
)
