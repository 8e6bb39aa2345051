"""Ballistic generators: ``bounce`` (the shipped bouncing ball) and ``jump``.

In flight both are exact parabolas: a parabola is a cubic, so one Hermite piece with the exact velocities at its
ends is the free flight itself (acceleration ``(0, 0, -g)`` at every instant).
"""

from __future__ import annotations

import math

import numpy as np

from .. import limits
from ._common import (
    DECIMALS,
    FPS,
    SPACING,
    make_key,
    make_preset,
    rounded,
    size_param,
    volume_rate,
    volume_scale,
)
from .base import Generator, Param

G = 9.81  # gravity on Earth, m/s²
GRAVITY = Param("gravity", float, G, 0.5, 50.0, "m/s²", "the acceleration of gravity (9.81 on Earth)")
#: The ball's stretch keys sit this share of a fall's time away from each contact.
STRETCH_LEAD = 0.25


def _bounce(*, height, bounces, restitution, speed, size, squash, stretch, gravity) -> dict:
    """A ball (radius ``size / 2``) dropped from rest at ``height`` (its bottom above the ground, metres) bouncing
    ``bounces`` times, every flight an exact parabola under ``g = gravity``: apex heights ``h_k = height e^(2k)``
    (``e = restitution``), the fall from apex k takes ``sqrt(2 h_k / g)``, impact speed ``v_k = sqrt(2 g h_k)``,
    lift-off speed ``e v_k = v_(k+1)``.

    Every flight key carries its ballistic velocity (``velocity``: ``(drift, 0, vz)``), so each cubic piece between
    two flight keys is exactly the parabola (a cubic Hermite reproduces a quadratic from its end values and slopes):
    in flight the acceleration is ``(0, 0, -g)`` at every instant. The first key is the drop from rest (vertical
    velocity 0; the drift, ``speed`` m/s along x, continues all the way, through the contacts too: a frictionless
    floor) and the first flight key after it sits on a whole 1/50 s, where its height and speed are exact in
    :data:`DECIMALS` decimals, so the first piece is the free fall itself.

    Keys per contact k (the origin is the centre, so "on the ground" is ``z = radius``), the two contact segments
    ``linear`` so that location and scale both run straight and the bottom ``z - radius sz`` stays exactly on the
    ground between them:

    - *touch-down* at the instant the ballistic fall ends: ``z = radius``, scale 1, ``in_velocity`` the impact
      velocity ``(drift, 0, -v_k)``;
    - *squash* when the centre, still moving down at ``v_k``, has sunk ``radius squash e^k``: ``z = radius sz``,
      scale ``(1/sqrt(sz), 1/sqrt(sz), sz)`` with ``sz = 1 - squash e^k`` (harder impacts squash more; the contact
      takes ``radius squash / v_0`` whatever the impact). Here the velocity turns: it arrives at ``-v_k`` and leaves
      at ``+e v_k`` (a broken key, the chords of the two linear segments);
    - *lift-off* when the centre is back at ``z = radius`` (``radius squash / (e v_0)`` later), scale 1,
      ``out_velocity`` the launch velocity ``(drift, 0, e v_k)``; the next parabola starts here. After the last
      contact the ball rests on the ground (the final key).

    So the vertical velocity is continuous at touch-down and lift-off and reverses at the squash key. In flight:
    the apex key (scale 1, ``scale_velocity`` 0) and a *stretch* key on the parabola :data:`STRETCH_LEAD` of the
    fall time away from each contact, scale ``(1/sqrt(sz), 1/sqrt(sz), sz)`` with ``sz = 1 + stretch · speed / v_0``
    (the speed there) and ``scale_velocity`` the rate of change of that law (the stretch grows with the speed).
    Every scale key has ``sx·sy·sz = 1`` (volume kept; between keys approximately).

    What keys cannot show is left out (nothing of this applies at the defaults): a flight shorter than one frame
    (the ball comes to rest after the contact before it, so fewer bounces are shown); a squash phase shorter than
    the loader's key spacing (:data:`core.limits.MIN_KEY_SPACING_FRAMES`: 5.2 ms at 24 fps), or ``squash``
    0, makes every contact rigid: one key at the impact whose velocity turns (broken: the impact velocity in, e
    times it out), and the ball keeps its shape (no squash, no stretch); a stretch key that close to a neighbour, or
    whose stretched bottom would be under the ground, is not written (that half flight stays round). The last
    contact's unsquash takes at most a quarter of a second (or the squash's own time, if that is longer).
    """
    ball = _Ball(height=height, e=restitution, radius=size / 2, drift=speed, squash=squash, stretch=stretch, g=gravity)
    shown = ball.bounces_shown(bounces)
    keys = ball.keys(shown)
    description = ball.description(asked=bounces, shown=shown, duration=keys[-1]["time"])
    return make_preset("bounce", description, keys, shape="sphere", size=size)


class _Ball:
    """The bouncing ball's physics and its keys (see :func:`_bounce`)."""

    def __init__(self, *, height, e, radius, drift, squash, stretch, g):
        self.height, self.e, self.radius, self.drift = height, e, radius, drift
        self.squash, self.stretch, self.g = squash, stretch, g
        self.v0 = math.sqrt(2 * g * height)  # the first impact speed
        self.compress, self.rebound = radius * squash / self.v0, radius * squash / (self.v0 * e)  # seconds
        # the loader's key spacing, and room for the rounding of both times to DECIMALS
        self.spacing = max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / FPS) + 2 * 10**-DECIMALS
        self.rigid = squash == 0 or self.compress < self.spacing
        self.law = stretch * g / self.v0  # d sz / dt of sz = 1 + stretch |vz| / v0

    def bounces_shown(self, bounces: int) -> int:
        """Bounces whose flight lasts a frame or more (flights only get shorter)."""
        flights = (2 * math.sqrt(2 * self.height * self.e ** (2 * k) / self.g) for k in range(1, bounces + 1))
        return sum(1 for flight in flights if flight >= 1 / FPS)

    def stretched(self, k: int) -> tuple[float, float]:
        """The stretch keys of flight k: their distance in time from the contact and their ``sz``."""
        fall = math.sqrt(2 * self.height * self.e ** (2 * k) / self.g)
        lead = STRETCH_LEAD * fall
        return lead, 1 + self.stretch * (fall - lead) * self.g / self.v0  # the speed there is g (fall - lead)

    def key(self, t: float, z: float, scale, what: str, **controls) -> dict:
        return _ball_key(t, z, self.drift, scale, self.radius, what, **controls)

    def stretch_key(self, t, t_apex, apex_z, sz, rate, before, after) -> dict | None:
        """The stretch key at (rounded) time ``t`` on the parabola with apex ``(t_apex, apex_z)`` with its velocity,
        or None where it does not fit: a rigid ball, closer than the key spacing to a neighbour, or its stretched
        bottom under the ground anywhere between the neighbours (``before`` / ``after``: their time, ``sz`` and rate
        of ``sz``)."""
        t = rounded(t)
        z, vz = apex_z - self.g * (t - t_apex) ** 2 / 2, -self.g * (t - t_apex)
        if self.rigid or min(t - before[0], after[0] - t) < self.spacing:
            return None
        here = (t, sz, rate)
        if not (self.above_ground(before, here, t_apex, apex_z) and self.above_ground(here, after, t_apex, apex_z)):
            return None
        controls = {"velocity": [self.drift, 0.0, vz], "scale_velocity": volume_rate(sz, rate)}
        return self.key(t, z, volume_scale(sz), "stretch", **controls)

    def above_ground(self, start, end, t_apex: float, apex_z: float) -> bool:
        """Whether the bottom ``z - radius sz`` stays on or above the ground between two flight keys ``(time, sz,
        rate of sz)``: z the parabola, sz the cubic Hermite the scale curve draws between them (at 65 points)."""
        (t0, s0, r0), (t1, s1, r1) = start, end
        u = np.linspace(0.0, 1.0, 65)
        h = t1 - t0
        sz = (2 * u**3 - 3 * u**2 + 1) * s0 + (u**3 - 2 * u**2 + u) * h * r0 + (3 * u**2 - 2 * u**3) * s1
        sz += (u**3 - u**2) * h * r1
        z = apex_z - self.g * (t0 + u * h - t_apex) ** 2 / 2
        return bool(np.min(z - self.radius * sz) >= -0.5 * 10**-DECIMALS)

    def rising_key(self, k: int, t_apex: float) -> dict | None:
        """Flight k's stretch key on the way up (``t_apex``: its apex key's rounded time); the lift-off before it
        leaves along the chord to it."""
        fall = math.sqrt(2 * self.height * self.e ** (2 * k) / self.g)
        lead, sz = self.stretched(k)
        apex_z = self.radius + self.height * self.e ** (2 * k)
        lift, apex = (t_apex - fall, 1.0, (sz - 1) / lead), (t_apex, 1.0, 0.0)
        return self.stretch_key(t_apex - fall + lead, t_apex, apex_z, sz, -self.law, lift, apex)

    def keys(self, bounces: int) -> list[dict]:
        keys, t_apex, rising = [], 0.0, None
        for k in range(bounces + 1):
            t_apex = rounded(t_apex)  # the apex key's time, which this flight's parabola keeps
            keys += [rising] if rising else []
            falling, touch, arrive = self.falling_keys(k, t_apex)
            keys += falling
            contact, t_apex, rising = self.contact_keys(k, touch, arrive, last=k == bounces)
            keys += contact
        return keys

    def falling_keys(self, k: int, t_apex: float) -> tuple[list[dict], float, list[float]]:
        """The apex key, the stretch key on the way down (for the drop on a whole 1/50 s, where its values are exact
        decimals), the touch-down time and the scale velocity the touch-down arrives with (the chord from the
        stretch key: volume kept between them too)."""
        h = self.height * self.e ** (2 * k)
        fall = math.sqrt(2 * h / self.g)
        apex_z = self.radius + h
        apex = self.key(t_apex, apex_z, [1, 1, 1], "apex", velocity=[self.drift, 0.0, 0.0], scale_velocity=[0, 0, 0])
        lead = self.stretched(k)[0]
        offset = fall - lead if k else max(round((fall - lead) * 50) / 50, 0.02)
        sz = 1 + self.stretch * self.g * offset / self.v0
        chord = (1 - sz) / (fall - offset) if fall > offset else 0.0  # (a crowded key is refused anyway)
        touch = (t_apex + fall, 1.0, chord)
        stretch = self.stretch_key(t_apex + offset, t_apex, apex_z, sz, self.law, (t_apex, 1.0, 0.0), touch)
        if stretch is None:
            return [apex], t_apex + fall, [0.0, 0.0, 0.0]
        return [apex, stretch], t_apex + fall, volume_rate(1.0, chord)

    def contact_keys(self, k: int, touch: float, arrive, *, last: bool) -> tuple[list[dict], float, dict | None]:
        """Contact k's keys, the next apex's time and the next flight's rising stretch key (None: none)."""
        h = self.height * self.e ** (2 * k)
        fall, v = math.sqrt(2 * h / self.g), math.sqrt(2 * self.g * h)  # v: the impact speed
        impact, launch = [self.drift, 0.0, -v], [self.drift, 0.0, self.e * v]
        if self.rigid:
            out = {} if last else {"out_velocity": launch}
            contact = self.key(touch, self.radius, [1, 1, 1], "contact", in_velocity=impact, **out)
            return [contact], touch + self.e * fall, None
        down = self.key(
            touch,
            self.radius,
            [1, 1, 1],
            "touch-down",
            interpolation="linear",
            in_velocity=impact,
            scale_velocity=arrive,
        )
        sz = 1 - self.squash * self.e**k
        squashed = (
            math.ceil(rounded(sz) * self.radius * 10**DECIMALS) / 10**DECIMALS
        )  # rounded up: never under the ground
        flat = self.key(touch + self.compress, squashed, volume_scale(sz), "squash", interpolation="linear")
        rebound = min(self.rebound, max(self.compress, 0.25)) if last else self.rebound
        lift_time = touch + self.compress + rebound
        next_apex = lift_time + self.e * fall  # the rise takes e times the fall
        if last:
            return [down, flat, self.key(lift_time, self.radius, [1, 1, 1], "lift-off")], next_apex, None
        rising = self.rising_key(k + 1, rounded(next_apex))
        rate = [0.0, 0.0, 0.0]
        if rising is not None:  # the scale leaves along the chord to the next stretch key
            lead_up, sz_up = self.stretched(k + 1)
            rate = volume_rate(1.0, (sz_up - 1) / lead_up)
        up = self.key(lift_time, self.radius, [1, 1, 1], "lift-off", out_velocity=launch, scale_velocity=rate)
        return [down, flat, up], next_apex, rising

    def description(self, *, asked: int, shown: int, duration: float) -> str:
        fewer = f" (of the {asked} asked: the next flight would be shorter than a frame)" if shown < asked else ""
        head = (
            f"A ball (radius {self.radius:g} m) dropped from rest at {self.height:g} m, bouncing {shown} times{fewer} "
            f"with restitution {self.e:g} and drifting {self.drift:g} m/s along x (a frictionless floor). Every flight "
            f"is an exact parabola under g = {self.g:g} m/s²: each key carries its ballistic velocity, so the curve "
            f"between keys is the free flight itself; apex heights h_k = h_0 e^(2k), first fall sqrt(2 h_0 / g) = "
            f"{math.sqrt(2 * self.height / self.g):.3f} s, {duration:.2f} s in all. "
        )
        if self.rigid:
            return head + (
                "Each contact is rigid (no squash): one key at the impact, where the velocity turns (a broken key: "
                "the impact velocity in, e times it out), and the ball keeps its shape. The approximating B-spline "
                "floats above the contacts and below the apexes."
            )
        return head + (
            f"Each contact: touch-down (round, arriving at the impact speed), a squash {self.compress * 1000:.0f} ms "
            "later with the bottom on the ground and the volume kept, where the velocity turns (a broken key), and "
            f"lift-off at e times the impact speed {self.rebound * 1000:.0f} ms after that; linear segments keep the "
            "bottom exactly on the ground in between. It stretches along z in fast flight. The approximating B-spline "
            "floats above the contacts and below the apexes."
        )


def _ball_key(time: float, z: float, drift: float, scale, radius: float, what: str, **controls) -> dict:
    """A ball key at ``time``; refuses a key whose bottom (``z - radius·sz``) would be below the ground."""
    bottom = z - radius * rounded(scale[2])  # as the file has them
    if bottom < -0.5 * 10**-DECIMALS:
        raise ValueError(
            f"the {what} key at t = {time:.3f} s puts the ball's bottom {-bottom:.3g} m under the ground; "
            "use less stretch or fewer bounces"
        )
    return make_key(time, [drift * rounded(time), 0.0, z], scale=scale, **controls)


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
    keys.append(make_key(keys[-1]["time"] + recovery, [distance, 0.0, radius], velocity=[0, 0, 0], **_still(rigid)))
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
    return make_preset("jump", description, keys, shape="cube", size=size)


def _still(rigid: bool) -> dict:
    return {} if rigid else {"scale": [1, 1, 1], "scale_velocity": [0, 0, 0]}


def _rigid_jump_keys(radius, _squash, anticipation, _push, flight, run, rise) -> list[dict]:
    start = [0.0, 0.0, radius]
    land = [run * flight, 0.0, radius]
    return [
        make_key(0.0, start, scale=[1, 1, 1], velocity=[0, 0, 0]),
        make_key(anticipation, start, in_velocity=[0, 0, 0], out_velocity=[run, 0.0, rise]),
        make_key(anticipation + flight, land, in_velocity=[run, 0.0, -rise], out_velocity=[0, 0, 0]),
    ]


def _crouched_jump_keys(radius, squash, anticipation, push, flight, run, rise) -> list[dict]:
    """Stand, crouch (the Hermite from rest to rest keeps ``z = radius sz``: the bottom on the ground), spring up
    along a linear segment at the take-off velocity, fly, land along a linear segment into the squash, stop."""
    sz = 1 - squash
    low = math.ceil(rounded(sz) * radius * 10**DECIMALS) / 10**DECIMALS  # rounded up: never under the ground
    flat, zero = volume_scale(sz), [0, 0, 0]
    t_off, t_land = anticipation + push, anticipation + push + flight
    x_off, x_land = run * push, run * (push + flight)
    return [
        make_key(0.0, [0.0, 0.0, radius], velocity=zero, **_still(False)),
        make_key(
            anticipation, [0.0, 0.0, low], scale=flat, interpolation="linear", in_velocity=zero, scale_velocity=zero
        ),
        make_key(t_off, [x_off, 0.0, radius], out_velocity=[run, 0.0, rise], **_still(False)),
        make_key(t_land, [x_land, 0.0, radius], interpolation="linear", in_velocity=[run, 0.0, -rise], **_still(False)),
        make_key(t_land + push, [x_land + run * push, 0.0, low], scale=flat, out_velocity=zero, scale_velocity=zero),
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
