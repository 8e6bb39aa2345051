"""Damped and undamped swings: ``wobble`` (a damped rotation) and ``pendulum`` (the shipped exact pendulum,
:func:`core.examples.pendulum`)."""

from __future__ import annotations

import math

import numpy as np

from .. import examples
from ._common import SPACING, _key, _preset, size_param
from .ballistic import GRAVITY
from .base import Generator, Param

#: The wobble ends where its envelope has fallen to this share of the first swing's.
SETTLED = 0.01
#: Keys per half swing (a key at every zero crossing), and at least MIN_KEYS in all (a heavily damped wobble is one
#: half swing, a quick rise and a slow return): squad through them stays within 1.4 % of the amplitude (measured).
KEYS_PER_HALF_SWING = 6
MIN_KEYS = 24


def wobble_angle(t, *, angle, frequency, damping) -> tuple[np.ndarray, np.ndarray]:
    """The damped oscillator hit from rest at t = 0, in degrees and degrees per second:
    ``θ = A exp(-ζ ω0 t) sin(ωd t)``, ``ωd = ω0 sqrt(1 - ζ²)``, ``ω0 = 2π frequency``."""
    t = np.asarray(t, dtype=float)
    omega0 = 2 * math.pi * frequency
    decay, omega = damping * omega0, omega0 * math.sqrt(1 - damping**2)
    envelope = angle * np.exp(-decay * t)
    return envelope * np.sin(omega * t), envelope * (omega * np.cos(omega * t) - decay * np.sin(omega * t))


def wobble_duration(*, frequency, damping) -> float:
    """The first zero crossing after the envelope has fallen to :data:`SETTLED`."""
    omega0 = 2 * math.pi * frequency
    half = math.pi / (omega0 * math.sqrt(1 - damping**2))
    return math.ceil(math.log(1 / SETTLED) / (damping * omega0) / half) * half


def _wobble(*, angle, frequency, damping, pivot, height, size) -> dict:
    duration = wobble_duration(frequency=frequency, damping=damping)
    half_swings = round(duration * 2 * frequency * math.sqrt(1 - damping**2))
    per_half = max(KEYS_PER_HALF_SWING, math.ceil(MIN_KEYS / half_swings))
    per_half = max(1, min(per_half, math.floor(duration / half_swings / SPACING)))  # keys stay SPACING apart
    count = half_swings * per_half
    times = np.linspace(0.0, duration, count + 1)
    theta, rate = wobble_angle(times, angle=angle, frequency=frequency, damping=damping)
    theta[-1] = rate[-1] = 0.0  # at rest upright (the residual swing there is under SETTLED of the first)
    radians, rad_rate = np.radians(theta), np.radians(rate)
    # the centre swings round a pivot `pivot` below it: pivot + Ry(θ) (0, 0, pivot)
    centre = np.column_stack([pivot * np.sin(radians), np.zeros(count + 1), height - pivot + pivot * np.cos(radians)])
    velocity = pivot * rad_rate[:, None] * np.column_stack([np.cos(radians), np.zeros(count + 1), -np.sin(radians)])
    keys = [
        _key(t, p, euler=[0.0, th, 0.0], velocity=v) for t, p, th, v in zip(times, centre, theta, velocity, strict=True)
    ]
    keys[0]["scale"] = [1.0, 1.0, 1.0]
    about = "its centre" if pivot == 0 else f"a pivot {pivot:g} m below its centre"
    description = (
        f"A cube wobbling about y round {about} after a knock: a damped oscillation θ = A e^(-ζ ω0 t) sin(ωd t) with "
        f"A = {angle:g}°, {frequency:g} Hz and damping ratio {damping:g}, {count // half_swings} keys per half swing "
        f"(squad; the centre's keys carry its exact velocity). It comes to rest upright after {duration:.3g} s, where "
        f"the swing has died down to {SETTLED:.0%}."
    )
    return _preset("wobble", description, keys, shape="cube", size=size, rotation="squad")


WOBBLE = Generator(
    "wobble",
    "A damped rotation after a knock, about the centre or a pivot below it, coming to rest upright.",
    (
        Param(
            "angle", float, 15.0, 0.0, 60.0, "deg", "the swing's envelope at the knock (the first peak is a bit less)"
        ),
        Param("frequency", float, 2.0, 0.2, 8.0, "Hz", "the undamped swings per second"),
        Param("damping", float, 0.15, 0.02, 0.9, "1", "the damping ratio ζ (how fast it dies down)"),
        Param("pivot", float, 0.0, 0.0, 2.0, "m", "how far below the centre it turns (0: about its centre)"),
        Param("height", float, 1.0, 0.0, 10.0, "m", "the centre's height at rest"),
        size_param(0.5, "cube"),
    ),
    _wobble,
)


def _pendulum(*, length, amplitude, gravity) -> dict:
    return examples.pendulum(nominal_length=length, amplitude=amplitude, gravity=gravity)


PENDULUM = Generator(
    "pendulum",
    "The exact large-amplitude pendulum (Jacobi elliptic functions), one period per loop.",
    (
        Param("length", float, 1.5, 0.1, 10.0, "m", "the rod (adjusted so that a period is whole 1/8 s)"),
        Param("amplitude", float, 35.0, 1.0, 120.0, "deg", "the swing either side of straight down"),
        GRAVITY,
    ),
    _pendulum,
)
