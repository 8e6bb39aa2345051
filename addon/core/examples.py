"""The shipped example animations, computed: one small generator per preset, each returning the preset dict.

Every file in ``presets/`` (except ``schema.json``) is exactly ``preset_text(EXAMPLES[name]())``: the generators are
the one source of truth and ``blender_scripts/make_presets.py`` writes (or ``--check``\\s) the files. Numbers are
rounded to :data:`DECIMALS` places so the files are readable and stable; anything derived from the keys (the yaw keys
of ``crawling_bug(heading="keys")``, the roll that gives back the loop-the-loop's holonomy) is computed *after*
rounding, from the curve the loader will build, so the promise holds for the file.

Conventions (see ``core.animation``): the avatar's origin is its centre; z is up; Euler angles in degrees, mode
``XYZ``; in a loop the last key is the seam and repeats the first key.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np

from . import animation, limits, motion, rotations, splines
from .easing import V1_KINDS as V1_EASINGS

__all__ = [
    "BUG_HEADINGS",
    "DECIMALS",
    "EXAMPLES",
    "FIGURE_EIGHT_MAX_BANK",
    "G",
    "bouncing_ball",
    "crawling_bug",
    "crawling_bug_offset",
    "figure_eight",
    "gimbal_lock",
    "heading_angles",
    "jacobi_sn_cn_dn",
    "loop_seconds",
    "KEY_TOUR_EASINGS",
    "key_tour",
    "loop_the_loop",
    "pendulum",
    "pendulum_motion",
    "pendulum_period",
    "ping_pong_platform",
    "preset_text",
    "tumbling_cube",
]

G = 9.81  # gravity, m/s²
DECIMALS = 6  # every number in a shipped file is rounded to this many decimals


# --------------------------------------------------------------------------------------------------------------------
# helpers


def _r(x: float) -> float:
    """``x`` rounded to :data:`DECIMALS` places as a Python float (no ``-0.0``)."""
    return float(round(float(x), DECIMALS)) + 0.0


def _vec(v) -> list[float]:
    return [_r(c) for c in v]


#: The version-2 per-key fields in the order ``core.animation.to_dict`` writes them; vectors are rounded.
_CONTROLS = animation.CONTROL_FIELDS
_VECTOR_CONTROLS = (*animation.VELOCITY_FIELDS, "scale_velocity")


def _key(time, location, *, euler=None, scale=None, easing=None, order="XYZ", **controls) -> dict:
    """One key as the preset format writes it (``core.animation.to_dict`` order; Euler degrees with their order);
    ``controls`` are version-2 per-key fields (``interpolation="linear"``, ``velocity=[...]``, ``tension=0.5`` …)."""
    unknown = sorted(set(controls) - set(_CONTROLS))
    if unknown:
        raise ValueError(f"unknown per-key field {unknown[0]!r} (valid: {', '.join(_CONTROLS)})")
    key: dict = {"time": _r(time), "location": _vec(location)}
    if euler is not None:
        key["rotation"] = {"euler": _vec(euler), "order": order}
    if scale is not None:
        key["scale"] = _vec(scale)
    if easing is not None:
        key["easing"] = easing
    for name in _CONTROLS:
        value = controls.get(name)
        if value is not None:
            key[name] = _vec(value) if name in _VECTOR_CONTROLS else (_r(value) if name in animation.TCB else value)
    return key


def _uses_version_2(keys: list[dict], easing) -> bool:
    """True when a key uses a version-2 field or easing (a v2 kind, or the object form with parameters)."""
    easings = [easing, *(k["easing"] for k in keys if "easing" in k)]
    v1 = all(isinstance(e, str) and e in V1_EASINGS for e in easings)
    return not v1 or any(name in k for k in keys for name in _CONTROLS)


def _preset(
    name: str,
    description: str,
    keys: list[dict],
    *,
    shape: str,
    size: float,
    fps: float = 24,
    loop: bool | str = False,
    repeat: int = 1,
    interpolating: str = "catmull_rom",
    approximating: str = "bspline",
    options: dict | None = None,
    rotation: str = "slerp",
    path_frame: dict | None = None,
    easing: str | dict = "linear",
) -> dict:
    """The full preset dict, every field written out, in the layout of ``core.animation.to_dict`` (so that
    ``to_dict(from_dict(p)) == p``: a shipped file is already canonical). ``loop`` is False, True (a cycle) or a loop
    mode of format version 2 (``"ping_pong"``, ``"offset"``) and ``repeat`` its cycles; ``path_frame`` the options
    of ``rotation="follow_path"`` (:func:`_path_frame`)."""
    if (rotation == "follow_path") != (path_frame is not None):
        raise ValueError("rotation follow_path and path_frame go together")
    version_2 = _uses_version_2(keys, easing) or interpolating == "monotone" or rotation == "follow_path"
    version_2 = version_2 or not isinstance(loop, bool) or repeat != 1
    return {
        "format": animation.FORMAT,
        "version": 2 if version_2 else 1,
        "name": name,
        "description": description,
        "avatar": {"shape": shape, "size": _r(size)},
        "fps": int(fps) if float(fps).is_integer() else _r(fps),
        "loop": loop,
        **({"repeat": repeat} if repeat != 1 else {}),
        "position": {
            "interpolating": interpolating,
            "approximating": approximating,
            "options": {k: _r(v) for k, v in (options or {}).items()},
            "constant_speed": False,
        },
        "rotation": {"interpolation": rotation, "euler_order": "XYZ", **(path_frame or {})},
        "timing": {"easing": easing},
        "keys": keys,
    }


def _path_frame(
    forward_axis: str = "X",
    *,
    frame: str = "up",
    bank: float = 0.0,
    max_bank: float = 90.0,
    offset_interpolation: str = "slerp",
) -> dict:
    """The ``follow_path`` options of a preset, every one written out (``core.animation.to_dict``'s order); the
    world up is +z."""
    return {
        "forward_axis": forward_axis,
        "up": [0.0, 0.0, 1.0],
        "frame": frame,
        "bank": _r(bank),
        "max_bank": _r(max_bank),
        "offset_interpolation": offset_interpolation,
    }


def preset_text(preset: dict) -> str:
    """The text of a shipped preset file: ``json.dumps(preset, indent=2)`` and a final newline."""
    return json.dumps(preset, indent=2) + "\n"


def _positive(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number greater than 0, got {value!r}")
    return float(value)


def _count(value, name: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer of at least {minimum}, got {value!r}")
    return int(value)


def loop_seconds(seconds: float, fps: float, *, minimum_frames: int = 1) -> float:
    """The loop duration nearest ``seconds``: a whole number of frames at ``fps`` (a frame-based player repeats a
    loop after whole frames) that is also exact in :data:`DECIMALS` decimals, so the seam's rounded time stays on its
    frame (the loader allows 1e-6 frame): at 24 fps a multiple of 3 frames, 1/8 s; at least ``minimum_frames``."""
    fps = _positive(fps, "fps")
    step = 1
    if float(fps).is_integer():
        step = int(fps) // math.gcd(int(fps), 10**DECIMALS)
    count = max(math.ceil(minimum_frames / step), round(_positive(seconds, "seconds") * fps / step))
    return count * step / fps


def heading_angles(curve, times) -> tuple[np.ndarray, np.ndarray]:
    """Yaw and pitch in degrees of the direction of travel of ``curve`` at ``times``: ``yaw = atan2(vy, vx)``
    (unwrapped, so consecutive keys never differ by a turn) and ``pitch = atan2(vz, |v_xy|)``. Uses the curve's
    analytic ``velocity``; raises ``ValueError`` where the curve stands still (no direction)."""
    v = curve.velocity(np.asarray(times, dtype=float))
    horizontal = np.hypot(v[:, 0], v[:, 1])
    if np.any(horizontal < 1e-9):
        bad = int(np.argmin(horizontal))
        raise ValueError(f"the path stands still (horizontally) at t = {times[bad]:g}: no heading to follow")
    yaw = np.degrees(np.unwrap(np.arctan2(v[:, 1], v[:, 0])))
    pitch = np.degrees(np.arctan2(v[:, 2], horizontal))
    return yaw, pitch


# --------------------------------------------------------------------------------------------------------------------
# bouncing ball


def bouncing_ball(
    *,
    height: float = 2.0,
    restitution: float = 0.7,
    bounces: int = 4,
    radius: float = 0.25,
    fps: float = 24,
    drift: float = 0.8,
    squash: float = 0.35,
    stretch: float = 0.2,
    stretch_lead: float = 0.25,
    gravity: float = G,
) -> dict:
    """A ball dropped from rest at ``height`` (its bottom above the ground, metres) bouncing ``bounces`` times, every
    flight an exact parabola under ``g = gravity``: apex heights ``h_k = height e^(2k)`` (``e = restitution``), the
    fall from apex k takes ``sqrt(2 h_k / g)``, impact speed ``v_k = sqrt(2 g h_k)``, lift-off speed
    ``e v_k = v_(k+1)``.

    Every flight key carries its ballistic velocity (``velocity``: ``(drift, 0, vz)``), so each cubic piece between
    two flight keys is exactly the parabola (a cubic Hermite reproduces a quadratic from its end values and slopes):
    in flight the acceleration is ``(0, 0, -g)`` at every instant. The first key is the drop from rest (vertical
    velocity 0; the drift ``drift`` m/s along x continues all the way, through the contacts too: a frictionless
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
    the apex key (scale 1, ``scale_velocity`` 0) and a *stretch* key on the parabola ``stretch_lead`` of the fall
    time away from each contact, scale ``(1/sqrt(sz), 1/sqrt(sz), sz)`` with ``sz = 1 + stretch · speed / v_0`` and
    ``scale_velocity`` the rate of change of that law (the stretch grows with the speed). Every scale key has
    ``sx·sy·sz = 1`` (volume kept; between keys approximately).

    What keys cannot show is left out (nothing of this applies at the defaults): a flight shorter than one frame
    (the ball comes to rest after the contact before it, so fewer bounces are shown); a squash phase shorter than
    the loader's key spacing (:data:`core.limits.MIN_KEY_SPACING_FRAMES`: 5.2 ms at 24 fps), or ``squash``
    0, makes every contact rigid: one key at the impact whose velocity turns (broken: the impact velocity in, e
    times it out), and the ball keeps its shape (no squash, no stretch); a stretch key that close to a neighbour, or
    whose stretched bottom would be under the ground, is not written (that half flight stays round). The last
    contact's unsquash takes at most a quarter of a second (or the squash's own time, if that is longer).
    """
    height = _positive(height, "height")
    radius = _positive(radius, "radius")
    fps = _positive(fps, "fps")
    gravity = _positive(gravity, "gravity")
    bounces = _count(bounces, "bounces", minimum=1)
    if not 0 < restitution < 1:
        raise ValueError(f"restitution must be between 0 and 1 (exclusive), got {restitution!r}")
    if not 0 <= squash < 1:
        raise ValueError(f"squash must be in [0, 1) (0 is a rigid ball, 1 flattens it), got {squash!r}")
    if not stretch >= 0:
        raise ValueError(f"stretch must be 0 or more, got {stretch!r}")
    if not 0 < stretch_lead < 1:
        raise ValueError(f"stretch_lead is a fraction of the fall time and must be in (0, 1), got {stretch_lead!r}")
    if not math.isfinite(drift):
        raise ValueError(f"drift must be a finite speed in m/s, got {drift!r}")
    ball = _Ball(
        height=height, e=restitution, radius=radius, drift=drift, squash=squash, stretch=stretch, g=gravity, fps=fps
    )
    ball.lead = stretch_lead
    shown = ball.bounces_shown(bounces)
    keys = ball.keys(shown)
    description = ball.description(asked=bounces, shown=shown, duration=keys[-1]["time"])
    return _preset("bouncing_ball", description, keys, shape="sphere", size=2 * radius, fps=fps)


class _Ball:
    """The bouncing ball's physics and its keys (see :func:`bouncing_ball`)."""

    def __init__(self, *, height, e, radius, drift, squash, stretch, g, fps):
        self.height, self.e, self.radius, self.drift = height, e, radius, drift
        self.squash, self.stretch, self.g, self.fps = squash, stretch, g, fps
        self.lead = 0.25
        self.v0 = math.sqrt(2 * g * height)  # the first impact speed
        self.compress, self.rebound = radius * squash / self.v0, radius * squash / (self.v0 * e)  # seconds
        # the loader's key spacing, and room for the rounding of both times to DECIMALS
        self.spacing = max(limits.MIN_KEY_SPACING, limits.MIN_KEY_SPACING_FRAMES / fps) + 2 * 10**-DECIMALS
        self.rigid = squash == 0 or self.compress < self.spacing
        self.law = stretch * g / self.v0  # d sz / dt of sz = 1 + stretch |vz| / v0

    def bounces_shown(self, bounces: int) -> int:
        """Bounces whose flight lasts a frame or more (flights only get shorter)."""
        flights = (2 * math.sqrt(2 * self.height * self.e ** (2 * k) / self.g) for k in range(1, bounces + 1))
        return sum(1 for flight in flights if flight >= 1 / self.fps)

    def stretched(self, k: int) -> tuple[float, float]:
        """The stretch keys of flight k: their distance in time from the contact and their ``sz``."""
        fall = math.sqrt(2 * self.height * self.e ** (2 * k) / self.g)
        lead = self.lead * fall
        return lead, 1 + self.stretch * (fall - lead) * self.g / self.v0  # the speed there is g (fall - lead)

    def key(self, t: float, z: float, scale, what: str, **controls) -> dict:
        return _ball_key(t, z, self.drift, scale, self.radius, what, **controls)

    def stretch_key(self, t, t_apex, apex_z, sz, rate, before, after) -> dict | None:
        """The stretch key at (rounded) time ``t`` on the parabola with apex ``(t_apex, apex_z)`` with its velocity,
        or None where it does not fit: a rigid ball, closer than the key spacing to a neighbour, or its stretched
        bottom under the ground anywhere between the neighbours (``before`` / ``after``: their time, ``sz`` and rate
        of ``sz``)."""
        t = _r(t)
        z, vz = apex_z - self.g * (t - t_apex) ** 2 / 2, -self.g * (t - t_apex)
        if self.rigid or min(t - before[0], after[0] - t) < self.spacing:
            return None
        here = (t, sz, rate)
        if not (self.above_ground(before, here, t_apex, apex_z) and self.above_ground(here, after, t_apex, apex_z)):
            return None
        controls = {"velocity": [self.drift, 0.0, vz], "scale_velocity": _volume_rate(sz, rate)}
        return self.key(t, z, _volume_scale(sz), "stretch", **controls)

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
            t_apex = _r(t_apex)  # the apex key's time, which this flight's parabola keeps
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
        return [apex, stretch], t_apex + fall, _volume_rate(1.0, chord)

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
        squashed = math.ceil(_r(sz) * self.radius * 10**DECIMALS) / 10**DECIMALS  # rounded up: never under the ground
        flat = self.key(touch + self.compress, squashed, _volume_scale(sz), "squash", interpolation="linear")
        rebound = min(self.rebound, max(self.compress, 0.25)) if last else self.rebound
        lift_time = touch + self.compress + rebound
        next_apex = lift_time + self.e * fall  # the rise takes e times the fall
        if last:
            return [down, flat, self.key(lift_time, self.radius, [1, 1, 1], "lift-off")], next_apex, None
        rising = self.rising_key(k + 1, _r(next_apex))
        rate = [0.0, 0.0, 0.0]
        if rising is not None:  # the scale leaves along the chord to the next stretch key
            lead_up, sz_up = self.stretched(k + 1)
            rate = _volume_rate(1.0, (sz_up - 1) / lead_up)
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


def _volume_scale(sz: float) -> list[float]:
    """``(1/sqrt(sz), 1/sqrt(sz), sz)``: stretched or squashed along z with the volume kept."""
    side = 1.0 / math.sqrt(sz)
    return [side, side, sz]


def _volume_rate(sz: float, rate: float) -> list[float]:
    """The scale velocity of :func:`_volume_scale` when ``sz`` changes at ``rate`` (1/s): volume kept to first order."""
    side = -rate / (2 * sz**1.5)
    return [side, side, rate]


def _ball_key(time: float, z: float, drift: float, scale, radius: float, what: str, **controls) -> dict:
    """A ball key at ``time``; refuses a key whose bottom (``z - radius·sz``) would be below the ground."""
    bottom = z - radius * _r(scale[2])  # as the file has them
    if bottom < -0.5 * 10**-DECIMALS:
        raise ValueError(
            f"the {what} key at t = {time:.3f} s puts the ball's bottom {-bottom:.3g} m under the ground; "
            "use less stretch, a larger stretch_lead or fewer bounces"
        )
    return _key(time, [drift * _r(time), 0.0, z], scale=scale, **controls)


# --------------------------------------------------------------------------------------------------------------------
# crawling bug


#: How the crawling bug faces along its path: the path's own frame (follow_path), or yaw keys (the previous release).
BUG_HEADINGS = ("follow_path", "keys")


def crawling_bug(
    *,
    radius: float = 1.2,
    lobes: int = 3,
    wobble: float = 0.25,
    strides: int = 12,
    keys_per_stride: int = 8,
    duration: float = 12.0,
    bob: float = 0.01,
    sway: float = 6.0,
    size: float = 0.2,
    body: tuple[float, float, float] = (1.5, 0.8, 0.35),
    fps: float = 24,
    heading: str = "follow_path",
) -> dict:
    """A small flattened cube (``size`` scaled by ``body``: long along its local x, its forward) crawling once
    around a winding loop on the ground, ``radius (1 + wobble sin(lobes s)) (cos s, sin s)``, at a steady pace.

    The gait: ``strides`` strides per lap, each two steps; the body bobs up by ``bob`` metres once per step
    (``bob sin²``, in the location) and sways (rolls about its forward axis) ``sway`` degrees to either side once per
    stride. The keys sample this at ``keys_per_stride`` evenly spaced times per stride (a multiple of 4 puts keys on
    the top of each bob and the ends of each sway); the last key is the seam and repeats the first (a cycle loop).

    The heading (``heading="follow_path"``, the shipped preset): rotation ``follow_path`` with the body's forward
    axis X, so the body faces along the curve's analytic velocity at every instant by construction; each key's
    rotation is only its sway, a roll about local X (an offset in the path's frame), interpolated by squad (C1, and
    rolls about one axis stay about it, so the sway never tilts the heading). ``heading="keys"`` is the previous
    release's construction, kept to measure against: each key's yaw is the direction of the loader's (rounded)
    curve's velocity at the key's time, slerp between keys (within 0.65° of the direction of travel).
    """
    radius = _positive(radius, "radius")
    duration = _positive(duration, "duration")
    size = _positive(size, "size")
    lobes = _count(lobes, "lobes", minimum=0)
    strides = _count(strides, "strides", minimum=1)
    keys_per_stride = _count(keys_per_stride, "keys_per_stride", minimum=4)
    if not 0 <= wobble < 0.5:
        raise ValueError(f"wobble must be in [0, 0.5) (more makes the loop cross itself), got {wobble!r}")
    if len(body) != 3 or not all(b > 0 for b in body):
        raise ValueError(f"body must be 3 positive scale factors, got {body!r}")
    if heading not in BUG_HEADINGS:
        raise ValueError(f"heading must be one of {', '.join(BUG_HEADINGS)}, got {heading!r}")

    n = strides * keys_per_stride
    u = np.arange(n + 1) / n  # fraction of the lap; u = 1 is the seam
    s = 2 * np.pi * u
    rho = radius * (1 + wobble * np.sin(lobes * s))
    centre = np.stack([rho * np.cos(s), rho * np.sin(s)], axis=1)
    z = size * body[2] / 2 + bob * np.sin(2 * np.pi * strides * u) ** 2  # two bobs per stride: one per step
    roll = sway * np.sin(2 * np.pi * strides * u)  # one sway per stride
    roll[-1] = roll[0]  # the seam repeats the first key exactly
    locations = np.column_stack([centre, z])
    locations[-1] = locations[0]
    times = np.array([_r(t) for t in u * duration])
    locations = np.array([_vec(p) for p in locations])

    yaw = np.zeros(n + 1)
    if heading == "keys":
        curve = splines.make_curve("catmull_rom", times, locations, closed=True)
        yaw, _ = heading_angles(curve, times)
        turns = (yaw[-1] - yaw[0]) / 360
        yaw[-1] = yaw[0] + 360 * round(turns)  # the seam's velocity is the first key's: exact whole turns

    keys = []
    for i in range(n + 1):
        scale = list(body) if i == 0 else None  # the body shape is held by every later key
        keys.append(_key(times[i], locations[i], euler=[roll[i], 0.0, yaw[i]], scale=scale))
    gait = (
        f"A small flattened cube crawling once around a winding {lobes}-lobed loop on the ground in {duration:g} s "
        f"({strides} strides: a {bob * 100:g} cm bob per step, a {sway:g}° sway per stride)."
    )
    if heading == "keys":
        description = (
            f"{gait} Its heading (yaw) at each key is the direction of the interpolating curve's velocity at that "
            f"key, so it faces where it goes; {n} keys keep slerp within a degree of it. Loops seamlessly (C1 at "
            "the seam: the last key repeats the first)."
        )
        return _preset("crawling_bug", description, keys, shape="cube", size=size, fps=fps, loop=True)
    description = (
        f"{gait} Rotation follow_path: its forward axis (local x) is along the curve's velocity at every instant, so "
        "it always faces where it goes; the keys hold only the sway, a roll about that axis in the path's frame "
        "(squad between them). Loops seamlessly (C1 at the seam: the last key repeats the first)."
    )
    frame = _path_frame("X", offset_interpolation="squad")
    return _preset(
        "crawling_bug",
        description,
        keys,
        shape="cube",
        size=size,
        fps=fps,
        loop=True,
        rotation="follow_path",
        path_frame=frame,
    )


def crawling_bug_offset(
    *,
    radius: float = 1.2,
    turn: float = 30.0,
    stride_time: float = 1.0,
    repeat: int = 6,
    keys_per_stride: int = 8,
    bob: float = 0.01,
    sway: float = 6.0,
    size: float = 0.2,
    body: tuple[float, float, float] = (1.5, 0.8, 0.35),
    fps: float = 24,
) -> dict:
    """The crawling bug's gait on one stride that turns ``turn`` degrees to the left on a circle of ``radius``, played
    ``repeat`` times with loop ``offset``: each cycle starts where the last ended, moved by the rigid transform from
    the first pose to the last (a turn of ``turn`` about z and the shift along the arc), so the strides chain into a
    longer crawl (6 × 30°: half a circle) that keeps facing along its path (rotation ``follow_path``).

    The stride runs from the middle of the first step's rise to the same phase one stride later (``keys_per_stride``
    keys, a multiple of 8, and the end key): the bob ``bob sin²(2π φ)`` and the sway ``sway sin(2π φ)`` (φ in
    strides) are periodic, so the first and last poses differ by the turn and the shift alone, and at mid-rise the
    bob is odd-symmetric about the end keys: the first two keys rise as much as the last two, so even the
    approximating B-spline (whose ends leave along the chord to the next key) starts and ends at one pitch and its
    chain stays on the ground too. The first and last keys carry the arc's exact velocity (the arc's speed and the
    bob's rise), the last one the first's turned by ``turn``: the interpolating chain is C1 across every joint.
    """
    radius = _positive(radius, "radius")
    stride_time = _positive(stride_time, "stride_time")
    size = _positive(size, "size")
    fps = _positive(fps, "fps")
    repeat = _count(repeat, "repeat", minimum=1)
    count = _count(keys_per_stride, "keys_per_stride", minimum=8)
    if count % 8:
        raise ValueError(f"keys_per_stride must be a multiple of 8 (keys on each bob's top and foot), got {count!r}")
    if not 0 < turn < 180:
        raise ValueError(f"turn must be in (0, 180) degrees, got {turn!r}")
    if abs(stride_time * fps - round(stride_time * fps)) > 1e-9:
        raise ValueError(f"stride_time must be a whole number of frames at {fps:g} fps, got {stride_time!r}")
    if len(body) != 3 or not all(b > 0 for b in body):
        raise ValueError(f"body must be 3 positive scale factors, got {body!r}")

    theta = math.radians(turn)
    fraction = np.arange(count + 1) / count  # along the stride
    phase = 1 / 8 + fraction  # the gait's phase in strides: mid-rise of the first step
    angle = theta * fraction
    speed = radius * theta / stride_time
    z = size * body[2] / 2 + bob * np.sin(2 * np.pi * phase) ** 2
    locations = np.column_stack([radius * np.sin(angle), -radius * np.cos(angle), z])
    rise = bob * 2 * np.pi * np.sin(4 * np.pi * phase[0]) / stride_time  # d/dt of the bob at mid-rise
    roll = sway * np.sin(2 * np.pi * phase)
    roll[-1] = roll[0]
    times = fraction * stride_time
    keys = []
    for i in range(count + 1):
        controls = {}
        if i in (0, count):
            controls["velocity"] = [speed * math.cos(angle[i]), speed * math.sin(angle[i]), rise]
        scale = list(body) if i == 0 else None
        keys.append(_key(times[i], locations[i], euler=[roll[i], 0.0, 0.0], scale=scale, **controls))
    description = (
        f"The crawling bug's gait (a {bob * 100:g} cm bob per step, a {sway:g}° sway per stride) on one stride "
        f"that turns {turn:g}° to the left, played {repeat} times with loop offset: each cycle starts where the last "
        f"ended, turned and moved by the transform from the first pose to the last, so the strides chain into one "
        f"crawl round {turn * repeat:g}° of a {radius:g} m circle. Rotation follow_path: it faces along its path all "
        "the way, across the joints too (the end keys carry the arc's velocity, so the chain is C1)."
    )
    return _preset(
        "crawling_bug_offset",
        description,
        keys,
        shape="cube",
        size=size,
        fps=fps,
        loop="offset",
        repeat=repeat,
        rotation="follow_path",
        path_frame=_path_frame("X", offset_interpolation="squad"),
    )


# --------------------------------------------------------------------------------------------------------------------
# hand-authored presets (generators without parameters: one source of truth for every shipped file)


def tumbling_cube(*, size: float = 0.5, distance: float = 4.0, duration: float = 4.0, height: float = 1.15) -> dict:
    """A cube tossed across the floor in three hops, tumbling through Euler keys more than 180° apart
    (0° → 270° about y, then 200° about z, then 250° about x): slerp turns the short way (90°, 160°, 110°).
    ``distance`` along x in ``duration`` seconds; the first hop's top is ``height`` above the resting centre (the
    others in proportion)."""
    size, distance = _positive(size, "size"), _positive(distance, "distance")
    duration, height = _positive(duration, "duration"), _positive(height, "height")
    rest = size / 2
    x, hops = distance / 4, height / 1.15  # the hand-made keys' steps and heights at the defaults, scaled
    eulers = [[0, 0, 0], [0, 270, 0], [0, 270, 200], [250, 270, 200]]
    locations = [
        [0, 0, rest],
        [x, 0.3, rest + 1.15 * hops],
        [2 * x, -0.2, rest + 0.2 * hops],
        [3 * x, 0.0, rest + 0.95 * hops],
        [4 * x, 0.2, rest],
    ]
    eulers.append(eulers[-1])  # lands and holds its last orientation
    times = [i * duration / 4 for i in range(5)]
    keys = [_key(t, p, euler=e) for t, p, e in zip(times, locations, eulers, strict=True)]
    description = (
        "A cube tumbling across the floor with Euler keys more than 180° apart (0° → 270° about y, a further 200° "
        "about z, then 250° about x). Slerp interpolates the quaternions along the shortest arc, so it turns 90°, "
        "160° and 110° the other way round instead; switch rotation to 'euler' to see the long way."
    )
    return _preset("tumbling_cube", description, keys, shape="cube", size=size)


def gimbal_lock() -> dict:
    """A flattened cube pitching over the top, keyed as an Euler read-out would report it (mode ``XYZ``): pitch
    0° → 90° (y = 90°: gimbal lock) → 135° written as (180°, 45°, 180°) → 180° written as (180°, 0°, 180°).
    Interpolated in Euler angles (the preset's choice) x and z swing through 180° after the lock: a flip."""
    size = 0.6
    eulers = [[0, 0, 0], [0, 45, 0], [0, 90, 0], [180, 45, 180], [180, 0, 180]]
    times = [0.0, 1.0, 2.0, 3.0, 4.0]
    locations = [[0.8 * t, 0.0, 1.5] for t in times]
    keys = [_key(t, p, euler=e) for t, p, e in zip(times, locations, eulers, strict=True)]
    keys[0]["scale"] = [1.6, 1.0, 0.3]  # a flat board: its orientation is easy to read
    description = (
        "A flat board pitching smoothly over the top (0°, 45°, 90°, 135°, 180° about y), keyed the way an Euler "
        "read-out reports it in XYZ mode: 90° is gimbal lock, after it the same pitch reads (180°, 45°, 180°). "
        "Interpolated in Euler angles (this preset's choice) the board flips over about a second axis while passing "
        "the lock; switch rotation to 'slerp' and it pitches evenly."
    )
    return _preset("gimbal_lock", description, keys, shape="cube", size=size, rotation="euler")


def pendulum_period(length: float, amplitude_deg: float, *, g: float = G) -> float:
    """The exact period of a pendulum of ``length`` swinging ``amplitude_deg`` either side:
    ``4 sqrt(L/g) K(sin(θ0/2))`` (complete elliptic integral of the first kind by the arithmetic-geometric mean,
    ``K(k) = π / (2 AGM(1, sqrt(1 - k²)))``); tends to the small-angle ``2π sqrt(L/g)``."""
    length = _positive(length, "length")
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
    omega = math.sqrt(g / _positive(length, "length"))
    quarter = period * omega / 4  # K(k)
    sn, cn, _ = jacobi_sn_cn_dn(quarter - omega * np.asarray(t, dtype=float), k * k)
    return 2 * np.arcsin(np.clip(k * sn, -1.0, 1.0)), -2 * k * omega * cn


def pendulum(
    *,
    nominal_length: float = 1.5,
    amplitude: float = 35.0,
    fps: float = 24,
    keys_per_period: int = 12,
    gravity: float = G,
) -> dict:
    """A sphere on a rod swinging ``amplitude`` degrees either side, one exact period (``pendulum_period``) per loop,
    ``keys_per_period`` evenly spaced keys (a multiple of 4: keys at the turning points and the bottom) and the seam.

    A loop must last a whole number of frames to repeat seamlessly in a frame-based player, so the period is rounded
    to whole frames at ``fps`` and the rod length is the one whose exact period that is (the period grows as the
    square root of the length: ``L = L_nominal (T / T(L_nominal))²``; 1.5 m → 1.4816 m for 60 frames at 24 fps).

    Each key is the exact pendulum (:func:`pendulum_motion`, Jacobi's elliptic functions): the sphere on its circle
    at ``θ(t)`` with its exact velocity ``L θ' (cos θ, 0, sin θ)`` (``velocity``), so the cubic between keys follows
    the circle and the true time law closely: speed 0 at the turning points, the top speed at the bottom. The sphere
    turns with the rod (Euler ``(0, -θ, 0)``); rotation ``squad`` is C1 and, with the keys symmetric about each
    turning point, comes to rest there too."""
    pivot_z, size = 2.0, 0.3
    count = _count(keys_per_period, "keys_per_period", minimum=4)
    if count % 4:
        raise ValueError(
            f"keys_per_period must be a multiple of 4 (keys at both turning points and the bottom), got {count!r}"
        )
    gravity = _positive(gravity, "gravity")
    exact = pendulum_period(nominal_length, amplitude, g=gravity)
    period = loop_seconds(exact, fps)
    length = _r(nominal_length * (period / exact) ** 2)
    times = np.array([_r(t) for t in np.arange(count + 1) * period / count])  # the motion at the file's times
    theta, rate = pendulum_motion(times, length, amplitude, g=gravity)
    theta[[0, -1]], rate[[0, -1]] = math.radians(amplitude), 0.0  # the turning point at the seam, exactly
    keys = []
    for t, th, w in zip(times, theta, rate, strict=True):
        location = [length * math.sin(th), 0.0, pivot_z - length * math.cos(th)]
        velocity = [length * w * math.cos(th), 0.0, length * w * math.sin(th)]
        keys.append(_key(t, location, euler=[0.0, -math.degrees(th), 0.0], velocity=velocity))
    description = (
        f"A sphere on a {length:g} m rod swinging {amplitude:g}° either side, one period "
        f"({period:.3f} s = {round(period * fps)} frames, exact for that length and amplitude) per loop. {count} keys "
        "per period carry the exact large-amplitude pendulum (Jacobi elliptic functions): position and velocity, so "
        "the sphere keeps to its circle, slows to rest at each turning point and is fastest at the bottom. It turns "
        "with the rod (squad between the keys)."
    )
    return _preset("pendulum", description, keys, shape="sphere", size=size, fps=fps, loop=True, rotation="squad")


#: The figure-eight's banking: the whole coordinated-turn roll atan(v² κ / g), capped at this many degrees.
FIGURE_EIGHT_MAX_BANK = 15.0


def figure_eight(
    *,
    width: float = 2.0,
    height: float = 2.0,
    rise: float = 0.5,
    duration: float = 8.0,
    max_bank: float = FIGURE_EIGHT_MAX_BANK,
    size: float = 0.4,
) -> dict:
    """A flat cube flying a closed figure-eight (lemniscate of Gerono ``x = A sin s``, ``y = A sin s cos s`` with
    ``A = width``, at ``height`` rising and sinking ``rise`` so the crossing has ``2 rise`` between its two passes:
    1 m at the defaults) once in ``duration`` seconds, 8 keys and the seam, through a periodic ``natural``
    spline: C2, the seam included, so the curvature, and with it the bank, is continuous (a C1 family's curvature
    jumps at every key, and so would the roll). Rotation ``follow_path``: it faces its direction of travel (local x
    along the velocity) and banks into the turns like a coordinated turn, ``atan(v² κ / g)`` (v the horizontal speed,
    κ the curvature of the path seen from above), capped at :data:`FIGURE_EIGHT_MAX_BANK` degrees at the lobes' tips.
    """
    a, n = _positive(width, "width"), 8
    duration, size = _positive(duration, "duration"), _positive(size, "size")
    s = 2 * np.pi * np.arange(n + 1) / n
    locations = np.stack([a * np.sin(s), a * np.sin(s) * np.cos(s), height + rise * np.cos(s)], axis=1)
    locations[-1] = locations[0]
    times = np.arange(n + 1) * duration / n
    keys = [_key(times[0], locations[0], scale=[1.4, 0.7, 0.3])]
    keys += [_key(times[i], locations[i]) for i in range(1, n + 1)]
    description = (
        "A flat cube flying a closed figure-eight (a lemniscate, 8 keys) that rises and sinks so the crossing passes "
        f"{2 * rise:g} m apart. A periodic natural spline keeps it C2, the seam included. Rotation follow_path: it "
        "faces its direction of travel and banks into the turns as a coordinated turn does, atan(v² κ / g), capped "
        f"at {max_bank:g}° at the tips of the lobes; the bank is continuous because the curvature is."
    )
    return _preset(
        "figure_eight",
        description,
        keys,
        shape="cube",
        size=size,
        loop=True,
        interpolating="natural",
        rotation="follow_path",
        path_frame=_path_frame("X", bank=1.0, max_bank=max_bank),
    )


def _loop_track(transition: float, grid: int) -> dict[str, np.ndarray]:
    """The vertical loop's shape on a fine grid of its fraction ``u`` in [0, 1] (of its length in its plane), for a
    loop of unit length: the heading angle in the x-z plane ``φ(u)`` climbs 0 → 2π with the curvature ``φ'`` easing in
    over the first ``transition`` of the loop (sin², as a clothoid entry does: no jump of curvature from the straight),
    constant in the middle and easing out symmetrically; ``x, z`` its integrals; ``y`` the sideways shift, 0 → 1 with
    ``dy/du`` sin² over the middle, where the curvature is constant."""
    u = np.linspace(0.0, 1.0, grid)
    du = u[1] - u[0]

    def integral(f: np.ndarray) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum((f[1:] + f[:-1]) / 2) * du])

    ease = np.ones(grid)
    ramp = u < transition
    ease[ramp] = np.sin(np.pi * u[ramp] / (2 * transition)) ** 2
    ease[u > 1 - transition] = ease[::-1][u > 1 - transition]
    curvature = 2 * np.pi * ease / integral(ease)[-1]
    heading = integral(curvature)
    middle = (u > transition) & (u < 1 - transition)
    side = np.where(middle, np.sin(np.pi * (u - transition) / (1 - 2 * transition)) ** 2, 0.0)
    return {
        "u": u,
        "heading": heading,
        "curvature": curvature,
        "x": integral(np.cos(heading)),
        "z": integral(np.sin(heading)),
        "y": integral(side) / integral(side)[-1],
    }


def loop_the_loop(
    *,
    length: float = 9.5,
    transition: float = 0.2,
    shift: float = 0.6,
    approach: float = 4.0,
    top_speed_margin: float = 1.25,
    key_spacing: float = 0.4,
    size: float = 0.5,
    body: tuple[float, float, float] = (1.6, 0.8, 0.6),
    fps: float = 24,
) -> dict:
    """A cart riding a roller-coaster loop: ``approach`` metres of straight track along +x, a vertical loop
    ``length`` metres long (in its plane), and the straight out again, shifted ``shift`` metres sideways so the track
    does not run into itself (as real loops are built). Rotation ``follow_path`` with the ``minimal`` frame (local x
    forward, local z up): a rotation-minimising frame never flips where the track passes vertical, so the cart rides
    over the top upside down (the ``up`` frame would turn it right side up there, half a turn in an instant).

    The loop's curvature eases in and out over ``transition`` of its length (sin², as a clothoid entry does: no
    jump of curvature from the straight) and is constant in between, where the sideways shift happens (sin²). A loop
    that is not planar brings a rotation-minimising frame back rolled about the track by its holonomy (for this one
    about the shift times the top's curvature, 28°): the generator measures that roll on the loader's own curve
    (:mod:`core.motion`) and gives it back as key rotations (rolls about local x, offsets in the path's frame) spread
    over the loop's round part in proportion to its turning, so the cart leaves upright; the twist adds at most
    half a percent to the frame's turning rate there.

    The time law is the energy's: frictionless, ``v² = v₀² − 2 g Δz``, with ``v₀`` chosen so that the speed over
    the top is ``top_speed_margin`` times the least that keeps the cart on the track (``v² κ ≥ g``). The keys sit
    about ``key_spacing`` metres apart, timed by that law, on a ``natural`` (C2) spline: the curvature, and with it
    the frame's turning, is continuous.
    """
    length = _positive(length, "length")
    approach = _positive(approach, "approach")
    key_spacing = _positive(key_spacing, "key_spacing")
    size = _positive(size, "size")
    fps = _positive(fps, "fps")
    if not 0 < transition < 0.5:
        raise ValueError(f"transition is a share of the loop and must be in (0, 0.5), got {transition!r}")
    if len(body) != 3 or not all(b > 0 for b in body):
        raise ValueError(f"body must be 3 positive scale factors, got {body!r}")
    if not shift >= body[1] * size:
        raise ValueError(f"shift must clear the cart's width ({body[1] * size:g} m), got {shift!r}")
    if not top_speed_margin >= 1:
        raise ValueError(f"top_speed_margin below 1 lets the cart fall off the top, got {top_speed_margin!r}")

    track = _loop_track(transition, 20001)
    u = track["u"]
    rest = size * body[2] / 2
    loop_points = np.column_stack([length * track["x"], shift * track["y"], rest + length * track["z"]])
    exit_x = loop_points[-1, 0]
    height = loop_points[:, 2].max() - rest

    # the keys: about key_spacing apart round the loop (in its plane) and twice that along the straights
    n_loop = max(8, round(length / key_spacing))
    n_straight = max(2, round(approach / (2 * key_spacing)))
    fraction = np.arange(n_loop + 1) / n_loop
    entry_x = np.linspace(-approach, 0.0, n_straight + 1)[:-1]
    exit_at = np.linspace(exit_x, exit_x + approach, n_straight + 1)[1:]
    points = np.concatenate(
        [
            np.column_stack([entry_x, np.zeros(n_straight), np.full(n_straight, rest)]),
            np.column_stack([np.interp(fraction, u, loop_points[:, k]) for k in range(3)]),
            np.column_stack([exit_at, np.full(n_straight, shift), np.full(n_straight, rest)]),
        ]
    )

    # the time law: energy conservation along the track (its 3-D length on the fine grid)
    kappa_top = track["curvature"][len(u) // 2] / length
    v_top = math.sqrt(top_speed_margin * G / kappa_top)
    v0 = math.sqrt(v_top**2 + 2 * G * height)
    speed = np.sqrt(v0**2 - 2 * G * (loop_points[:, 2] - rest))
    ds = np.linalg.norm(np.diff(loop_points, axis=0), axis=1)
    clock = np.concatenate([[0.0], np.cumsum(ds * (1 / speed[1:] + 1 / speed[:-1]) / 2)])
    in_loop = approach / v0 + np.interp(fraction, u, clock)
    times = np.concatenate([(entry_x + approach) / v0, in_loop, in_loop[-1] + (exit_at - exit_x) / v0])

    # the roll the minimal frame comes out with (its holonomy), measured on the loader's curve, given back as offsets
    # over the round part (constant curvature) in proportion to the turning there
    turning = np.interp(fraction, u, track["heading"])
    a, b = np.interp([transition, 1 - transition], u, track["heading"])
    share = np.concatenate([np.zeros(n_straight), np.clip((turning - a) / (b - a), 0, 1), np.ones(n_straight)])

    def preset(roll: np.ndarray, description: str) -> dict:
        keys = [_key(times[0], points[0], euler=[roll[0], 0.0, 0.0], scale=list(body))]
        keys += [_key(t, p, euler=[r, 0.0, 0.0]) for t, p, r in zip(times[1:], points[1:], roll[1:], strict=True)]
        return _preset(
            "loop_the_loop",
            description,
            keys,
            shape="cube",
            size=size,
            fps=fps,
            interpolating="natural",
            rotation="follow_path",
            path_frame=_path_frame("X", frame="minimal", offset_interpolation="slerp"),
        )

    bare = motion.compile(animation.from_dict(preset(np.zeros(len(times)), "")))
    q = bare.sample(times[-1:])["interpolating"].rotation
    forward = rotations.rotate_vectors(q, np.array([1.0, 0.0, 0.0]))[0]
    up = rotations.rotate_vectors(q, np.array([0.0, 0.0, 1.0]))[0]
    level = np.array([0.0, 0.0, 1.0]) - forward[2] * forward
    level /= np.linalg.norm(level)
    holonomy = math.degrees(math.atan2(np.dot(forward, np.cross(up, level)), np.dot(up, level)))
    description = (
        f"A cart riding a roller-coaster loop {height:.2f} m high: {approach:g} m of straight track, the loop "
        f"(its curvature easing in and out like a clothoid's) and the straight out again, {shift:g} m to the side so "
        "the track does not meet itself. Rotation follow_path with the minimal (rotation-minimising) frame: it rides "
        "over the top upside down, no flip. The loop is not planar, so that frame alone would leave it rolled "
        f"{abs(holonomy):.1f}° (its holonomy); the keys roll that back over the loop's round part, so it leaves "
        f"upright. Timed by energy: {v0:.2f} m/s on the flat, {v_top:.2f} m/s over the top ({top_speed_margin:g} "
        "times the least that keeps it on the track)."
    )
    return preset(holonomy * share, description)


def ping_pong_platform(
    *,
    start: tuple[float, float, float] = (-1.5, 0.0, 0.1),
    stop: tuple[float, float, float] = (1.5, 0.0, 1.6),
    travel: float = 2.5,
    wait: float = 1.0,
    repeat: int = 2,
    fps: float = 24,
) -> dict:
    """A platform shuttling between two stops with loop ``ping_pong`` (each cycle there and back, ``repeat``
    cycles): it waits ``wait`` seconds at each stop (half at each end of the keys' span: the span plays forward then
    backward, so the two halves meet at a turnaround) and travels in ``travel`` seconds. All four keys carry
    ``velocity`` 0, so it leaves and arrives at rest (the Hermite cubic from rest to rest) and the turnarounds, where
    the playback reverses, are C1: the velocity is 0 on both sides. Rotation slerp (``follow_path`` would have to
    turn the platform round in one frame at each end, and is refused with ping_pong): the platform does not turn."""
    travel = _positive(travel, "travel")
    wait = _positive(wait, "wait")
    repeat = _count(repeat, "repeat", minimum=1)
    fps = _positive(fps, "fps")
    half = wait / 2
    span = 2 * half + travel
    for name, value in (("wait / 2", half), ("wait + travel", span)):
        if abs(value * fps - round(value * fps)) > 1e-9:
            raise ValueError(f"{name} must be a whole number of frames at {fps:g} fps (ping_pong turns on frames)")
    rest = [0.0, 0.0, 0.0]
    times = [0.0, half, half + travel, span]
    locations = [start, start, stop, stop]
    keys = [_key(times[0], locations[0], scale=[1.0, 1.0, 0.1], velocity=rest)]
    keys += [_key(t, p, velocity=rest) for t, p in zip(times[1:], locations[1:], strict=True)]
    distance = float(np.linalg.norm(np.subtract(stop, start)))
    description = (
        f"A platform shuttling {distance:.2f} m between two stops with loop ping_pong, {repeat} times there and "
        f"back: it waits {wait:g} s at each stop and travels in {travel:g} s, leaving and arriving at rest (every key "
        "has velocity 0), so it is C1 where the playback turns round. The approximating B-spline treats the four "
        "keys as control points: one smooth run from rest to rest, no waiting."
    )
    return _preset(
        "ping_pong_platform", description, keys, shape="cube", size=1.0, fps=fps, loop="ping_pong", repeat=repeat
    )


#: key_tour's eased segments: one easing of each of Blender's families, each on a linear segment (native easing keys).
KEY_TOUR_EASINGS = (
    "sine_in_out",
    "quad_in",
    "cubic_out",
    "quart_in_out",
    "quint_in",
    "expo_out",
    "circ_in_out",
    {"kind": "back_out", "overshoot": 2.5},
    "bounce_out",
    {"kind": "elastic_out", "amplitude": 1.0, "period": 0.25},
)


def key_tour() -> dict:
    """A cube touring every per-key field of format version 2 once, one field per key or segment (the test bed for
    exact key mode): family ``kochanek_bartels`` so that a key can carry its own TCB.

    Curve part (1 s per segment): ``tangent: clamped`` at a local extreme in y (no overshoot), per-key
    ``tension`` / ``continuity`` / ``bias``, a ``velocity``, a ``scale_velocity`` on a scale key, ``tangent:
    corner``, broken ``in_velocity`` / ``out_velocity``; then a ``step`` (the whole pose holds, then jumps), a plain
    ``linear`` segment, and ten ``linear`` segments of 2 s, each with one easing family of :data:`KEY_TOUR_EASINGS`
    (``back`` and ``elastic`` with parameters, in the object form): as easings of linear segments they are Blender's
    own easing interpolation in exact key mode. No explicit velocity touches an eased segment (it would be refused).
    """
    y0, z = -2.0, 0.5
    rows = [  # time, location, key fields (rotation / scale / per-key controls)
        (0, [0.0, 0.0, z], {"euler": [0, 0, 0], "scale": [1, 1, 1]}),
        (1, [1.0, 1.0, z], {"tangent": "clamped"}),
        (2, [2.0, 0.6, z], {"tension": 0.5, "continuity": 0.3, "bias": -0.4}),
        (3, [3.0, 0.0, 0.9], {"velocity": [1.5, -0.5, 0.8]}),
        (4, [4.0, 0.8, 1.0], {"scale": [1.5, 1.5, 0.6], "scale_velocity": [0.8, 0.8, -0.4]}),
        (5, [5.0, 0.0, z], {"scale": [1, 1, 1], "tangent": "corner"}),
        (6, [6.0, -1.0, z], {"in_velocity": [0.0, -2.0, 0.0], "out_velocity": [-2.0, 0.0, 1.0]}),
        (7, [5.0, y0, 0.8], {"euler": [0, 0, 45], "interpolation": "step"}),
        (8, [4.5, y0, z], {"euler": [0, 0, 90], "interpolation": "linear"}),
    ]
    stations = [  # the eased segments' ends: round a rectangle, then up and down
        [3.0, y0, z],
        [1.5, y0, z],
        [0.0, y0, z],
        [-1.5, y0, z],
        [-1.5, -0.5, z],
        [-1.5, 1.0, z],
        [-1.5, 2.5, z],
        [0.0, 2.5, z],
        [1.5, 2.5, 2.0],  # back_out arrives here, overshooting up and on
        [1.5, 2.5, z],  # bounce_out: the drop bounces
        [3.0, 2.5, z],  # elastic_out: a springy arrival
    ]
    t = 9.0
    for i, location in enumerate(stations):
        fields: dict = {}
        if i < len(KEY_TOUR_EASINGS):
            fields = {"interpolation": "linear", "easing": KEY_TOUR_EASINGS[i]}
        if i == 8:
            fields["euler"] = [0, 0, 180]  # back_out overshoots the turn too (slerp runs past its key)
        rows.append((t, location, fields))
        t += 2.0
    keys = []
    for time, location, fields in rows:
        fields = dict(fields)
        euler, scale, easing = fields.pop("euler", None), fields.pop("scale", None), fields.pop("easing", None)
        keys.append(_key(time, location, euler=euler, scale=scale, easing=easing, **fields))
    families = ", ".join(e if isinstance(e, str) else e["kind"] for e in KEY_TOUR_EASINGS)
    description = (
        "A cube touring every per-key field of format version 2, one per key or segment (the test bed for exact "
        "keys). 0-6 s, Kochanek-Bartels curve: a clamped key at 1 s (its y extreme, no overshoot), per-key tension "
        "0.5 / continuity 0.3 / bias -0.4 at 2 s (a kink), a chosen velocity at 3 s, a scale key with "
        "scale_velocity at 4 s (it swells flat), a corner at 5 s and broken in/out velocities at 6 s. 7-8 s a step "
        "(the whole pose holds, then jumps), 8-9 s a plain linear segment; then ten linear 2 s segments, one "
        f"Blender easing family each ({families}; back with overshoot 2.5 turns past its key, elastic with period "
        "0.25), which exact key mode writes as Blender's own easing interpolation."
    )
    return _preset(
        "key_tour", description, keys, shape="cube", size=0.4, interpolating="kochanek_bartels", rotation="slerp"
    )


EXAMPLES: dict[str, Callable[..., dict]] = {
    "bouncing_ball": bouncing_ball,
    "crawling_bug": crawling_bug,
    "tumbling_cube": tumbling_cube,
    "gimbal_lock": gimbal_lock,
    "pendulum": pendulum,
    "figure_eight": figure_eight,
    "key_tour": key_tour,
    "crawling_bug_offset": crawling_bug_offset,
    "loop_the_loop": loop_the_loop,
    "ping_pong_platform": ping_pong_platform,
}
