"""Impulses that return to where they started, after DOTween's ``DOPunch*`` and ``DOShake*``.

*Punch*: a push along the punch vector that swings back and forth round the start and dies out, ``vibrato`` swings
per second with linearly falling amplitude (DOTween's decay), ``elasticity`` how far past the start each back swing
goes (0: it only falls back to the start, 1: as far the other way). Unlike DOTween, whose later swings get slower,
the swings keep one period, as a damped oscillator's do. The profile (:func:`punch_profile`) is a chain of cubic
pieces between the turning points with velocity 0 there (a swing's extreme), leaving the start as fast as a sine
quarter-wave would: position and scale keys carry these exact velocities; rotation keys sample the same profile at
the turning points and half-way between them (squad, C1).

*Shake*: ``vibrato`` random offsets per second of size ``strength`` (falling linearly to the end with
``fade_out``), each direction turned away from the opposite of the last by at most ``randomness`` degrees (0: it
shakes back and forth along one line), from the seed's own random stream (:func:`._common.uniform`): the same seed
gives the same keys. It starts and ends at rest at the start.
"""

from __future__ import annotations

import math

import numpy as np

from ._common import make_key, make_preset, size_param, turned_away, uniform, unit_vectors
from .base import Generator, Param

HEIGHT = Param("height", float, 1.0, 0.0, 10.0, "m", "the centre's height above the ground at rest")
DURATION = Param("duration", float, 1.0, 0.1, 10.0, "s", "how long it lasts")
VIBRATO = Param("vibrato", float, 10.0, 1.0, 20.0, "Hz", "swings per second")
ELASTICITY = Param("elasticity", float, 1.0, 0.0, 1.0, "1", "how far each back swing goes past the start (0: none)")


def punch_profile(duration: float, vibrato: float, elasticity: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The punch as knots ``(times, values, slopes)``: 0 at the start, ``n = floor(vibrato duration)`` (at least 1)
    turning points ``(1 - i/n)`` (the odd ones ``-elasticity`` times that) half a swing apart with slope 0, and 0 at
    rest at the end, half a swing after the last. The first piece leaves at the slope of a sine quarter-wave."""
    n = max(1, math.floor(vibrato * duration + 1e-9))
    swing = duration / (n + 0.5)
    i = np.arange(n)
    amplitudes = (1 - i / n) * np.where(i % 2 == 0, 1.0, -elasticity)
    times = np.concatenate([[0.0], (i + 0.5) * swing, [duration]])
    values = np.concatenate([[0.0], amplitudes, [0.0]])
    slopes = np.zeros(n + 2)
    slopes[0] = math.pi * amplitudes[0] / swing
    return times, values, slopes


def halfway(times: np.ndarray, values: np.ndarray, slopes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The knots with the midpoint of every cubic piece added: ``(times, values)``."""
    h = np.diff(times)
    mid_t = (times[:-1] + times[1:]) / 2
    mid_v = (values[:-1] + values[1:]) / 2 + h * (slopes[:-1] - slopes[1:]) / 8  # Hermite at u = 1/2
    return _interleave(times, mid_t), _interleave(values, mid_v)


def _interleave(knots: np.ndarray, middles: np.ndarray) -> np.ndarray:
    out = np.empty(len(knots) + len(middles))
    out[0::2], out[1::2] = knots, middles
    return out


def _punch_common(x, y, z, duration, vibrato, elasticity) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    times, values, slopes = punch_profile(duration, vibrato, elasticity)
    return np.array([x, y, z], dtype=float), times, values, slopes


def _punch_description(what: str, unit: str, vector, duration, vibrato, elasticity) -> str:
    shown = ", ".join(f"{c:g}" for c in vector)
    return (
        f"A punch of ({shown}) {unit} in {what} that swings back and forth round the start and dies out in "
        f"{duration:g} s, {vibrato:g} swings per second with the amplitude falling linearly (DOTween's punch), each "
        f"back swing {elasticity:g} of the forward one. Velocity 0 at every turning point (a swing's extreme); it "
        "ends at rest where it started."
    )


def _punch_position(*, x, y, z, duration, vibrato, elasticity, height, size) -> dict:
    punch, times, values, slopes = _punch_common(x, y, z, duration, vibrato, elasticity)
    start = np.array([0.0, 0.0, height])
    keys = [make_key(t, start + f * punch, velocity=df * punch) for t, f, df in zip(times, values, slopes, strict=True)]
    keys[0]["scale"] = [1.0, 1.0, 1.0]
    description = _punch_description("position", "m", punch, duration, vibrato, elasticity)
    return make_preset("punch_position", description, keys, shape="cube", size=size)


def _punch_rotation(*, x, y, z, duration, vibrato, elasticity, height, size) -> dict:
    punch, times, values, slopes = _punch_common(x, y, z, duration, vibrato, elasticity)
    times, values = halfway(times, values, slopes)
    keys = [make_key(t, [0.0, 0.0, height], euler=f * punch) for t, f in zip(times, values, strict=True)]
    description = _punch_description("rotation (Euler XYZ)", "°", punch, duration, vibrato, elasticity)
    description += " Keys at the turning points and half-way between them, squad (C1) between the keys."
    return make_preset("punch_rotation", description, keys, shape="cube", size=size, rotation="squad")


def _punch_scale(*, x, y, z, duration, vibrato, elasticity, height, size) -> dict:
    punch, times, values, slopes = _punch_common(x, y, z, duration, vibrato, elasticity)
    location = [0.0, 0.0, height]
    keys = [
        make_key(t, location, scale=1 + f * punch, scale_velocity=df * punch)
        for t, f, df in zip(times, values, slopes, strict=True)
    ]
    description = _punch_description("scale", "(added to 1)", punch, duration, vibrato, elasticity)
    return make_preset("punch_scale", description, keys, shape="cube", size=size)


def _punch_params(unit: str, default: tuple[float, float, float], limit: float, what: str) -> tuple[Param, ...]:
    axes = tuple(
        Param(axis, float, value, -limit, limit, unit, f"the punch {what} along {axis}")
        for axis, value in zip("xyz", default, strict=True)
    )
    return (*axes, DURATION, VIBRATO, ELASTICITY, HEIGHT, size_param(0.5, "cube"))


PUNCHES = (
    Generator(
        "punch_position",
        "A push that swings back and forth round the start and dies out (DOTween's DOPunchPosition).",
        _punch_params("m", (0.0, 0.0, 0.5), 5.0, "offset"),
        _punch_position,
    ),
    Generator(
        "punch_rotation",
        "A twist that swings back and forth round the start orientation and dies out (DOTween's DOPunchRotation).",
        _punch_params("deg", (0.0, 0.0, 30.0), 180.0, "angle (Euler XYZ)"),
        _punch_rotation,
    ),
    Generator(
        "punch_scale",
        "A swell that swings back and forth round the start size and dies out (DOTween's DOPunchScale).",
        _punch_params("1", (0.5, 0.5, 0.5), 0.9, "added to the scale factor"),
        _punch_scale,
    ),
)


# --------------------------------------------------------------------------------------------------------------------
# shakes


def shake_offsets(*, strength, duration, vibrato, randomness, fade_out, seed, stream) -> tuple[np.ndarray, np.ndarray]:
    """Key times (``n = floor(vibrato duration)`` steps, at least 2) and offsets ``(n + 1, 3)``: 0 at both ends, each
    shake in between ``strength`` long (falling linearly with ``fade_out``) along a direction turned at most
    ``randomness`` degrees away from the opposite of the last one; the first direction is uniform on the sphere."""
    n = max(2, math.floor(vibrato * duration + 1e-9))
    u = uniform(seed, stream, 2 * n)
    first = unit_vectors(np.arccos(1 - 2 * u[:1]), 2 * math.pi * u[1:2])[0]
    tilts, azimuths = math.radians(randomness) * u[2::2], 2 * math.pi * u[3::2]
    directions = [first]
    for tilt, azimuth in zip(tilts[: n - 2], azimuths[: n - 2], strict=True):
        directions.append(turned_away(directions[-1], tilt, azimuth))
    fade = 1 - np.arange(n - 1) / (n - 1) if fade_out else np.ones(n - 1)
    offsets = np.zeros((n + 1, 3))
    offsets[1:-1] = strength * fade[:, None] * np.array(directions)
    return np.arange(n + 1) * (duration / n), offsets


def _shake_description(what: str, unit: str, strength, duration, vibrato, randomness, fade_out, seed) -> str:
    fading = "fading out linearly" if fade_out else "at full strength to the end"
    return (
        f"A {what} shake of {strength:g} {unit}, {vibrato:g} shakes per second for {duration:g} s, {fading} "
        f"(DOTween's shake); each direction turned up to {randomness:g}° from the opposite of the last (seed {seed}: "
        "the same seed gives the same keys). It starts and ends at rest where it started."
    )


def _shake_position(*, strength, duration, vibrato, randomness, fade_out, seed, height, size) -> dict:
    times, offsets = shake_offsets(
        strength=strength,
        duration=duration,
        vibrato=vibrato,
        randomness=randomness,
        fade_out=fade_out,
        seed=seed,
        stream=0,
    )
    locations = offsets + [0.0, 0.0, height]
    keys = [make_key(t, p) for t, p in zip(times, locations, strict=True)]
    keys[0] |= {"scale": [1.0, 1.0, 1.0], "velocity": [0.0, 0.0, 0.0]}
    keys[-1]["velocity"] = [0.0, 0.0, 0.0]
    description = _shake_description("position", "m", strength, duration, vibrato, randomness, fade_out, seed)
    return make_preset("shake_position", description, keys, shape="cube", size=size)


def _shake_rotation(*, strength, duration, vibrato, randomness, fade_out, seed, height, size) -> dict:
    times, offsets = shake_offsets(
        strength=strength,
        duration=duration,
        vibrato=vibrato,
        randomness=randomness,
        fade_out=fade_out,
        seed=seed,
        stream=1,
    )
    keys = [make_key(t, [0.0, 0.0, height], euler=angles) for t, angles in zip(times, offsets, strict=True)]
    description = _shake_description(
        "rotation", "° (Euler XYZ)", strength, duration, vibrato, randomness, fade_out, seed
    )
    return make_preset(
        "shake_rotation", description + " Squad (C1) between the keys.", keys, shape="cube", size=size, rotation="squad"
    )


def _shake_params(unit: str, strength: float, limit: float) -> tuple[Param, ...]:
    return (
        Param("strength", float, strength, 0.0, limit, unit, "how far each shake goes"),
        DURATION,
        Param("vibrato", float, 10.0, 1.0, 30.0, "Hz", "shakes per second"),
        Param("randomness", float, 90.0, 0.0, 180.0, "deg", "how far each direction may turn from straight back"),
        Param("fade_out", bool, True, False, True, "", "the shakes fall linearly to nothing at the end"),
        Param("seed", int, 0, 0, 2**31 - 1, "1", "the random stream: the same seed gives the same keys"),
        HEIGHT,
        size_param(0.5, "cube"),
    )


SHAKES = (
    Generator(
        "shake_position",
        "Random shakes round the start that fade out, from a seed (DOTween's DOShakePosition).",
        _shake_params("m", 0.3, 5.0),
        _shake_position,
    ),
    Generator(
        "shake_rotation",
        "Random twists round the start orientation that fade out, from a seed (DOTween's DOShakeRotation).",
        _shake_params("deg", 15.0, 90.0),
        _shake_rotation,
    ),
)
