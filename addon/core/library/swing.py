"""Damped and undamped swings: ``wobble`` (a damped rotation) and ``pendulum`` (the exact large-amplitude pendulum,
the shipped ``pendulum.json`` at its defaults)."""

from __future__ import annotations

import math

import numpy as np

from ._common import FPS, SPACING, loop_seconds, make_key, make_preset, rounded, size_param
from .ballistic import GRAVITY, G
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
        make_key(t, p, euler=[0.0, th, 0.0], velocity=v)
        for t, p, th, v in zip(times, centre, theta, velocity, strict=True)
    ]
    keys[0]["scale"] = [1.0, 1.0, 1.0]
    about = "its centre" if pivot == 0 else f"a pivot {pivot:g} m below its centre"
    description = (
        f"A cube wobbling about y round {about} after a knock: a damped oscillation θ = A e^(-ζ ω0 t) sin(ωd t) with "
        f"A = {angle:g}°, {frequency:g} Hz and damping ratio {damping:g}, {count // half_swings} keys per half swing "
        f"(squad; the centre's keys carry its exact velocity). It comes to rest upright after {duration:.3g} s, where "
        f"the swing has died down to {SETTLED:.0%}."
    )
    return make_preset("wobble", description, keys, shape="cube", size=size, rotation="squad")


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


# --------------------------------------------------------------------------------------------------------------------
# the exact pendulum

#: The pendulum's keys per period (a multiple of 4: keys at both turning points and the bottom), its pivot's height
#: and the sphere's diameter.
KEYS_PER_PERIOD = 12
PIVOT_Z = 2.0
BOB_SIZE = 0.3


def pendulum_period(length: float, amplitude_deg: float, *, g: float = G) -> float:
    """The exact period of a pendulum of ``length`` swinging ``amplitude_deg`` either side:
    ``4 sqrt(L/g) K(sin(θ0/2))`` (complete elliptic integral of the first kind by the arithmetic-geometric mean,
    ``K(k) = π / (2 AGM(1, sqrt(1 - k²)))``); tends to the small-angle ``2π sqrt(L/g)``."""
    if not length > 0:
        raise ValueError(f"length must be greater than 0, got {length!r}")
    if not 0 < amplitude_deg < 180:
        raise ValueError(f"amplitude_deg must be in (0, 180), got {amplitude_deg!r}")
    k = math.sin(math.radians(amplitude_deg) / 2)
    a, b = 1.0, math.sqrt(1 - k * k)
    while abs(a - b) > 1e-15 * a:
        a, b = (a + b) / 2, math.sqrt(a * b)
    return 4 * math.sqrt(length / g) * math.pi / (2 * a)


def jacobi_sn_cn_dn(u, m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Jacobi's elliptic functions ``sn, cn, dn`` of ``u`` (any shape) for the parameter ``m = k²`` in [0, 1), numpy
    only: the descending Landen transformation by the arithmetic-geometric mean (Abramowitz & Stegun 16.4, the
    algorithm of Cephes' ``ellpj`` and so of ``scipy.special.ellipj``) for the amplitude φ, ``sn = sin φ``,
    ``cn = cos φ``, ``dn = sqrt(1 - m sn²)``."""
    if not 0 <= m < 1:
        raise ValueError(f"m must be in [0, 1), got {m!r}")
    u = np.asarray(u, dtype=float)
    a, b, c = [1.0], math.sqrt(1 - m), [math.sqrt(m)]
    while abs(c[-1]) > 1e-16 * a[-1] and len(a) < 32:  # quadratic convergence: a handful of rounds
        a.append((a[-1] + b) / 2)
        c.append((a[-2] - b) / 2)
        b = math.sqrt(a[-2] * b)
    n = len(a) - 1
    phi = 2.0**n * a[n] * u
    for i in range(n, 0, -1):  # back down the AGM levels (a loop over levels, each vectorised)
        phi = (np.arcsin(c[i] * np.sin(phi) / a[i]) + phi) / 2
    sn = np.sin(phi)
    return sn, np.cos(phi), np.sqrt(1 - m * sn * sn)  # dn >= sqrt(1 - m) > 0


def pendulum_motion(t, length: float, amplitude_deg: float, *, g: float = G) -> tuple[np.ndarray, np.ndarray]:
    """The exact large-amplitude pendulum released from rest at ``+amplitude_deg`` at t = 0: the angle ``θ(t)``
    (radians, from straight down) and its rate ``θ'(t)`` (rad/s). With ``k = sin(θ0/2)`` and ``ω = sqrt(g/L)``:
    ``sin(θ/2) = k sn(K(k) - ω t, k)`` and ``θ' = -2 k ω cn(K(k) - ω t, k)`` (K the quarter period in ``ω t``)."""
    period = pendulum_period(length, amplitude_deg, g=g)
    k = math.sin(math.radians(amplitude_deg) / 2)
    omega = math.sqrt(g / length)
    quarter = period * omega / 4  # K(k)
    sn, cn, _ = jacobi_sn_cn_dn(quarter - omega * np.asarray(t, dtype=float), k * k)
    return 2 * np.arcsin(np.clip(k * sn, -1.0, 1.0)), -2 * k * omega * cn


def pendulum_preset(*, length, amplitude, gravity, keys_per_period) -> dict:
    """A sphere on a rod swinging ``amplitude`` degrees either side, one exact period (:func:`pendulum_period`) per
    loop, ``keys_per_period`` evenly spaced keys (a multiple of 4: keys at the turning points and the bottom) and the
    seam. The generator ``pendulum`` takes :data:`KEYS_PER_PERIOD`; fewer keys show why (the path leaves its circle).

    A loop must last a whole number of frames to repeat seamlessly in a frame-based player, so the period is rounded
    to whole frames (:func:`._common.loop_seconds`) and the rod length is the one whose exact period that is (the
    period grows as the square root of the length: ``L = length (T / T(length))²``; 1.5 m → 1.4816 m for 60 frames
    at 24 fps).

    Each key is the exact pendulum (:func:`pendulum_motion`, Jacobi's elliptic functions): the sphere on its circle
    at ``θ(t)`` with its exact velocity ``L θ' (cos θ, 0, sin θ)`` (``velocity``), so the cubic between keys follows
    the circle and the true time law closely: speed 0 at the turning points, the top speed at the bottom. The sphere
    turns with the rod (Euler ``(0, -θ, 0)``); rotation ``squad`` is C1 and, with the keys symmetric about each
    turning point, comes to rest there too."""
    if keys_per_period % 4:
        raise ValueError(
            f"keys_per_period must be a multiple of 4 (keys at both turning points and the bottom), got "
            f"{keys_per_period!r}"
        )
    exact = pendulum_period(length, amplitude, g=gravity)
    period = loop_seconds(exact)
    rod = rounded(length * (period / exact) ** 2)
    times = np.array([rounded(t) for t in np.arange(keys_per_period + 1) * period / keys_per_period])
    theta, rate = pendulum_motion(times, rod, amplitude, g=gravity)  # the motion at the file's times
    theta[[0, -1]], rate[[0, -1]] = math.radians(amplitude), 0.0  # the turning point at the seam, exactly
    keys = [_pendulum_key(t, th, w, rod) for t, th, w in zip(times, theta, rate, strict=True)]
    description = (
        f"A sphere on a {rod:g} m rod swinging {amplitude:g}° either side, one period "
        f"({period:.3f} s = {round(period * FPS)} frames, exact for that length and amplitude) per loop. "
        f"{keys_per_period} keys per period carry the exact large-amplitude pendulum (Jacobi elliptic functions): "
        "position and velocity, so the sphere keeps to its circle, slows to rest at each turning point and is fastest "
        "at the bottom. It turns with the rod (squad between the keys)."
    )
    return make_preset("pendulum", description, keys, shape="sphere", size=BOB_SIZE, loop=True, rotation="squad")


def _pendulum_key(t: float, theta: float, rate: float, rod: float) -> dict:
    """The sphere at angle ``theta`` from straight down (turning at ``rate``), turned with the rod."""
    location = [rod * math.sin(theta), 0.0, PIVOT_Z - rod * math.cos(theta)]
    velocity = [rod * rate * math.cos(theta), 0.0, rod * rate * math.sin(theta)]
    return make_key(t, location, euler=[0.0, -math.degrees(theta), 0.0], velocity=velocity)


def _pendulum(*, length, amplitude, gravity) -> dict:
    return pendulum_preset(length=length, amplitude=amplitude, gravity=gravity, keys_per_period=KEYS_PER_PERIOD)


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
