"""Ballistic generators: ``bounce`` (the shipped bouncing ball, :func:`core.examples.bouncing_ball`) and ``jump``.

In flight both are exact parabolas: a parabola is a cubic, so one Hermite piece with the exact velocities at its
ends is the free flight itself (acceleration ``(0, 0, -g)`` at every instant).
"""

from __future__ import annotations

import math

from .. import examples
from ._common import DECIMALS, SPACING, _key, _preset, _r, _volume_scale, size_param
from .base import Generator, Param

GRAVITY = Param("gravity", float, examples.G, 0.5, 50.0, "m/s²", "the acceleration of gravity (9.81 on Earth)")


def _bounce(*, height, bounces, restitution, speed, size, squash, stretch, gravity) -> dict:
    return examples.bouncing_ball(
        height=height,
        restitution=restitution,
        bounces=bounces,
        radius=size / 2,
        drift=speed,
        squash=squash,
        stretch=stretch,
        gravity=gravity,
    )


BOUNCE = Generator(
    "bounce",
    "A ball dropped from rest bouncing on the ground: exact parabolas in flight, apex heights falling by e², a squash "
    "with the volume kept and the bottom on the ground at each contact, a stretch in fast flight.",
    (
        Param("height", float, 2.0, 0.05, 20.0, "m", "the ball's bottom above the ground when it is dropped from rest"),
        Param("bounces", int, 4, 1, 12, "1", "bounces after the drop (one whose flight is under a frame is left out)"),
        Param(
            "restitution",
            float,
            0.7,
            0.0,
            1.0,
            "1",
            "e: each bounce leaves at e times the impact speed",
            open_min=True,
            open_max=True,
        ),
        Param("speed", float, 0.8, -10.0, 10.0, "m/s", "horizontal speed along x, kept through the contacts"),
        size_param(0.5, "sphere"),
        Param("squash", float, 0.35, 0.0, 0.4, "1", "flattening at the first impact, less at later ones (0: rigid)"),
        Param("stretch", float, 0.2, 0.0, 0.4, "1", "stretch along z at the first impact speed, with the speed"),
        GRAVITY,
    ),
    _bounce,
)


def _jump(*, distance, height, gravity, size, squash, anticipation, recovery) -> dict:
    radius = size / 2
    rise = math.sqrt(2 * gravity * height)  # the take-off's vertical speed
    flight = 2 * rise / gravity
    push = radius * squash / rise  # the crouch springs back at the take-off speed (as the bounce's contact does)
    rigid = squash == 0 or push < SPACING
    push = 0.0 if rigid else push
    run = distance / (flight + 2 * push)  # horizontal speed from the push to the landing's squash
    keys = (_rigid_jump_keys if rigid else _crouched_jump_keys)(radius, squash, anticipation, push, flight, run, rise)
    keys.append(_key(keys[-1]["time"] + recovery, [distance, 0.0, radius], velocity=[0, 0, 0], **_still(rigid)))
    description = (
        f"A cube jumping {distance:g} m forward and {height:g} m up under g = {gravity:g} m/s²: the flight is one "
        f"cubic piece with the exact take-off and landing velocities ({run:.3g} m/s forward, {rise:.3g} m/s up), so it "
        f"is the parabola itself and lasts {flight:.3f} s. "
    )
    if rigid:
        description += "No squash: it leaves from rest and stops dead on landing (broken velocities)."
    else:
        description += (
            f"It crouches {squash:g} of its height in {anticipation:g} s, springs up at the take-off speed (linear "
            "segments: its bottom stays on the ground, the volume kept at each key), lands into the same squash and "
            f"stands up in {recovery:g} s."
        )
    return _preset("jump", description, keys, shape="cube", size=size)


def _still(rigid: bool) -> dict:
    return {} if rigid else {"scale": [1, 1, 1], "scale_velocity": [0, 0, 0]}


def _rigid_jump_keys(radius, _squash, anticipation, _push, flight, run, rise) -> list[dict]:
    start = [0.0, 0.0, radius]
    land = [run * flight, 0.0, radius]
    return [
        _key(0.0, start, scale=[1, 1, 1], velocity=[0, 0, 0]),
        _key(anticipation, start, in_velocity=[0, 0, 0], out_velocity=[run, 0.0, rise]),
        _key(anticipation + flight, land, in_velocity=[run, 0.0, -rise], out_velocity=[0, 0, 0]),
    ]


def _crouched_jump_keys(radius, squash, anticipation, push, flight, run, rise) -> list[dict]:
    """Stand, crouch (the Hermite from rest to rest keeps ``z = radius sz``: the bottom on the ground), spring up
    along a linear segment at the take-off velocity, fly, land along a linear segment into the squash, stop."""
    sz = 1 - squash
    low = math.ceil(_r(sz) * radius * 10**DECIMALS) / 10**DECIMALS  # rounded up: never under the ground
    flat, zero = _volume_scale(sz), [0, 0, 0]
    t_off, t_land = anticipation + push, anticipation + push + flight
    x_off, x_land = run * push, run * (push + flight)
    return [
        _key(0.0, [0.0, 0.0, radius], velocity=zero, **_still(False)),
        _key(anticipation, [0.0, 0.0, low], scale=flat, interpolation="linear", in_velocity=zero, scale_velocity=zero),
        _key(t_off, [x_off, 0.0, radius], out_velocity=[run, 0.0, rise], **_still(False)),
        _key(t_land, [x_land, 0.0, radius], interpolation="linear", in_velocity=[run, 0.0, -rise], **_still(False)),
        _key(t_land + push, [x_land + run * push, 0.0, low], scale=flat, out_velocity=zero, scale_velocity=zero),
    ]


JUMP = Generator(
    "jump",
    "A cube jumping forward: a crouch, a spring up at the take-off speed, one exact parabola in flight, a landing "
    "into the same squash and standing up again.",
    (
        Param("distance", float, 1.5, 0.0, 10.0, "m", "how far forward (along x) it lands"),
        Param("height", float, 0.8, 0.05, 5.0, "m", "how high its bottom rises above the ground"),
        GRAVITY,
        size_param(0.5, "cube"),
        Param("squash", float, 0.3, 0.0, 0.4, "1", "how far it crouches before and after, of its height (0: none)"),
        Param("anticipation", float, 0.25, 0.05, 2.0, "s", "the time it takes to crouch"),
        Param("recovery", float, 0.3, 0.05, 2.0, "s", "the time it takes to stand up after landing"),
    ),
    _jump,
)
