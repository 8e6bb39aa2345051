"""The shipped example animations, computed: one small generator per preset, each returning the preset dict.

Every file in ``presets/`` (except ``schema.json``) is exactly ``preset_text(EXAMPLES[name]())``: the generators are
the one source of truth and ``blender_scripts/make_presets.py`` writes (or ``--check``\\s) the files. Numbers are
rounded to :data:`DECIMALS` places so the files are readable and stable; anything derived from the keys (the bug's
heading) is computed *after* rounding, from the curve the loader will build, so the promise holds for the file.

Conventions (see ``core.animation``): the avatar's origin is its centre; z is up; Euler angles in degrees, mode
``XYZ``; in a loop the last key is the seam and repeats the first key.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np

from . import animation, splines

__all__ = [
    "DECIMALS",
    "EXAMPLES",
    "G",
    "bouncing_ball",
    "crawling_bug",
    "figure_eight",
    "gimbal_lock",
    "heading_angles",
    "pendulum",
    "pendulum_period",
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


def _key(time, location, *, euler=None, scale=None, easing=None, order="XYZ") -> dict:
    """One key as the preset format writes it (``core.animation.to_dict`` order; Euler degrees with their order)."""
    key: dict = {"time": _r(time), "location": _vec(location)}
    if euler is not None:
        key["rotation"] = {"euler": _vec(euler), "order": order}
    if scale is not None:
        key["scale"] = _vec(scale)
    if easing is not None:
        key["easing"] = easing
    return key


def _preset(
    name: str,
    description: str,
    keys: list[dict],
    *,
    shape: str,
    size: float,
    fps: float = 24,
    loop: bool = False,
    interpolating: str = "catmull_rom",
    approximating: str = "bspline",
    options: dict | None = None,
    rotation: str = "slerp",
    easing: str = "linear",
) -> dict:
    """The full preset dict, every field written out, in the layout of ``core.animation.to_dict`` (so that
    ``to_dict(from_dict(p)) == p``: a shipped file is already canonical)."""
    return {
        "format": animation.FORMAT,
        "version": 1,  # the shipped presets use no version-2 field yet
        "name": name,
        "description": description,
        "avatar": {"shape": shape, "size": _r(size)},
        "fps": int(fps) if float(fps).is_integer() else _r(fps),
        "loop": loop,
        "position": {
            "interpolating": interpolating,
            "approximating": approximating,
            "options": {k: _r(v) for k, v in (options or {}).items()},
            "constant_speed": False,
        },
        "rotation": {"interpolation": rotation, "euler_order": "XYZ"},
        "timing": {"easing": easing},
        "keys": keys,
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
    contact_time: float | None = None,
    squash: float = 0.35,
    stretch: float = 0.2,
    stretch_lead: float = 0.25,
) -> dict:
    """A ball dropped from ``height`` (its bottom above the ground, metres) bouncing ``bounces`` times, times from
    the physics of a fall (``G``): apex heights ``h_k = height e^(2k)`` (``e = restitution``), the fall from apex k
    takes ``sqrt(2 h_k / g)`` (so a bounce's airtime is ``2 sqrt(2 h_k / g)``), impact speed ``sqrt(2 g h_k)``.

    Keys per contact k (the origin is the centre, so "on the ground" is ``z = radius``):

    - *touch-down* at the instant the ballistic fall ends: ``z = radius``, scale 1 (undeformed at first contact);
    - *squash* ``contact_time / 2`` later: ``z = radius sz``, scale ``(1/sqrt(sz), 1/sqrt(sz), sz)`` with
      ``sz = 1 - squash e^k`` (harder impacts squash more); the bottom stays on the ground;
    - *lift-off* ``contact_time`` after touch-down: ``z = radius``, scale 1; the next ballistic flight starts here
      (after the last contact the ball stays on the ground: the final key).

    The contact is a linear spring (half-sine squash): its duration does not depend on the impact speed and the
    squash grows with it; the centre's speed stays continuous at touch-down when ``contact_time = π radius squash /
    v_0`` (``v_0`` the first impact speed), the default (``None``). The flights themselves are exact parabolas
    between lift-off and touch-down; each contact adds ``contact_time`` to the schedule.

    In flight: the apex key (scale 1) and a *stretch* key on the parabola ``stretch_lead`` of the fall time away from
    each contact, scale ``(1/sqrt(sz), 1/sqrt(sz), sz)`` with ``sz = 1 + stretch · speed / v_0``. Every scale key has
    ``sx·sy·sz = 1`` (volume kept; between keys only approximately). The ball drifts at ``drift`` m/s along x so the
    path is visible.

    Between keys the curves are splines, not physics: where the bottom stops at touch-down (a kink in the bottom's
    height) the interpolating spline rounds the kink and the bottom dips slightly under the ground for a frame; the
    tests bound it.
    """
    height = _positive(height, "height")
    radius = _positive(radius, "radius")
    fps = _positive(fps, "fps")
    bounces = _count(bounces, "bounces", minimum=1)
    if not 0 < restitution < 1:
        raise ValueError(f"restitution must be between 0 and 1 (exclusive), got {restitution!r}")
    if not 0 <= squash < 1:
        raise ValueError(f"squash must be in [0, 1) (a squash of 1 flattens the ball), got {squash!r}")
    if not stretch >= 0:
        raise ValueError(f"stretch must be 0 or more, got {stretch!r}")
    if not 0 < stretch_lead < 1:
        raise ValueError(f"stretch_lead is a fraction of the fall time and must be in (0, 1), got {stretch_lead!r}")
    if not math.isfinite(drift):
        raise ValueError(f"drift must be a finite speed in m/s, got {drift!r}")

    def volume_scale(sz: float) -> list[float]:
        side = 1.0 / math.sqrt(sz)
        return [side, side, sz]

    v0 = math.sqrt(2 * G * height)  # the first impact speed
    if contact_time is None:
        contact_time = math.pi * radius * squash / v0 if squash > 0 else 1 / fps
    contact_time = _positive(contact_time, "contact_time")
    keys = []
    t = 0.0  # time of the current apex
    for k in range(bounces + 1):
        h = height * restitution ** (2 * k)
        fall = math.sqrt(2 * h / G)
        v = math.sqrt(2 * G * h)
        if k:  # rising from the previous lift-off: stretch key, then the apex
            lead = stretch_lead * fall
            rise = v * lead - G * lead**2 / 2
            sz = 1 + stretch * (v - G * lead) / v0
            keys.append(_ball_key(t - fall + lead, radius + rise, drift, volume_scale(sz), radius, "stretch"))
        keys.append(_ball_key(t, radius + h, drift, [1, 1, 1], radius, "apex"))
        lead = stretch_lead * fall
        drop = v * lead - G * lead**2 / 2  # height above the contact, lead before touch-down (by symmetry)
        sz = 1 + stretch * (v - G * lead) / v0
        touch = t + fall
        keys.append(_ball_key(touch - lead, radius + drop, drift, volume_scale(sz), radius, "stretch"))
        keys.append(_ball_key(touch, radius, drift, [1, 1, 1], radius, "touch-down"))
        sz = 1 - squash * restitution**k
        keys.append(_ball_key(touch + contact_time / 2, radius * sz, drift, volume_scale(sz), radius, "squash"))
        keys.append(_ball_key(touch + contact_time, radius, drift, [1, 1, 1], radius, "lift-off"))
        t = touch + contact_time + fall * restitution  # the next apex: the rise takes e times the fall
    duration = keys[-1]["time"]
    description = (
        f"A ball (radius {radius:g} m) dropped from {height:g} m bouncing {bounces} times with restitution "
        f"{restitution:g}: apex heights h_k = h_0 e^(2k), airtimes 2 sqrt(2 h_k / g) (g = {G:g}), first fall "
        f"sqrt(2 h_0 / g) = {math.sqrt(2 * height / G):.3f} s, {duration:.2f} s in all. Each contact: touch-down "
        f"(centre at z = radius, round), squash {contact_time * 500:.0f} ms later (bottom on the ground, volume "
        f"kept), lift-off {contact_time * 1000:.0f} ms after touch-down (a spring contact); stretched along z in fast "
        "flight. The interpolating curve "
        "passes through every apex and contact; the approximating B-spline floats above the contacts and below the "
        "apexes."
    )
    return _preset("bouncing_ball", description, keys, shape="sphere", size=2 * radius, fps=fps)


def _ball_key(time: float, z: float, drift: float, scale, radius: float, what: str) -> dict:
    """A ball key at ``time``; refuses a key whose bottom (``z - radius·sz``) would be below the ground."""
    bottom = z - radius * scale[2]
    if bottom < -1e-12:
        raise ValueError(
            f"the {what} key at t = {time:.3f} s puts the ball's bottom {-bottom:.3g} m under the ground; "
            "use less stretch, a larger stretch_lead or fewer bounces"
        )
    return _key(time, [drift * time, 0.0, z], scale=scale)


# --------------------------------------------------------------------------------------------------------------------
# crawling bug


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
) -> dict:
    """A small flattened cube (``size`` scaled by ``body``: long along its local x, its forward) crawling once
    around a winding loop on the ground, ``radius (1 + wobble sin(lobes s)) (cos s, sin s)``, at a steady pace.

    The gait: ``strides`` strides per lap, each two steps; the body bobs up by ``bob`` metres once per step
    (``bob sin²``) and sways (rolls about its forward axis) ``sway`` degrees to either side once per stride, so the
    sway leaves the heading alone. The keys sample this at ``keys_per_stride`` evenly spaced times per stride (a
    multiple of 4 puts keys on the top of each bob and the ends of each sway); the last key is the seam and repeats
    the first (``loop``).

    The heading: after rounding, the loader's curve (closed ``catmull_rom`` through the keys) is built and each key's
    yaw is the direction of that curve's analytic velocity at the key's time (unwrapped: the last key has the first
    key's yaw plus 360°). Slerp between keys then keeps the heading within about a degree of the direction of travel
    (the tests measure it at every frame).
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

    n = strides * keys_per_stride
    u = np.arange(n + 1) / n  # fraction of the lap; u = 1 is the seam
    s = 2 * np.pi * u
    rho = radius * (1 + wobble * np.sin(lobes * s))
    centre = np.stack([rho * np.cos(s), rho * np.sin(s)], axis=1)
    z = size * body[2] / 2 + bob * np.sin(2 * np.pi * strides * u) ** 2  # two bobs per stride: one per step
    roll = sway * np.sin(2 * np.pi * strides * u)  # one sway per stride
    locations = np.column_stack([centre, z])
    locations[-1] = locations[0]  # the seam repeats the first key exactly
    times = np.array([_r(t) for t in u * duration])
    locations = np.array([_vec(p) for p in locations])

    curve = splines.make_curve("catmull_rom", times, locations, closed=True)
    yaw, _ = heading_angles(curve, times)
    turns = (yaw[-1] - yaw[0]) / 360
    yaw[-1] = yaw[0] + 360 * round(turns)  # the seam's velocity is the first key's: exact whole turns

    keys = []
    for i in range(n + 1):
        scale = list(body) if i == 0 else None  # the body shape is held by every later key
        keys.append(_key(times[i], locations[i], euler=[roll[i], 0.0, yaw[i]], scale=scale))
    description = (
        f"A small flattened cube crawling once around a winding {lobes}-lobed loop on the ground in {duration:g} s "
        f"({strides} strides: a {bob * 100:g} cm bob per step, a {sway:g}° sway per stride). Its "
        "heading (yaw) at each key is the direction of the interpolating curve's velocity at that key, so it always "
        f"faces where it goes; {n} keys keep slerp within a couple of degrees of it. Loops seamlessly (C1 at the "
        "seam: the last key repeats the first)."
    )
    return _preset("crawling_bug", description, keys, shape="cube", size=size, fps=fps, loop=True)


# --------------------------------------------------------------------------------------------------------------------
# hand-authored presets (generators without parameters: one source of truth for every shipped file)


def tumbling_cube() -> dict:
    """A cube tossed across the floor in three hops, tumbling through Euler keys more than 180° apart
    (0° → 270° about y, then 200° about z, then 250° about x): slerp turns the short way (90°, 160°, 110°)."""
    size = 0.5
    rest = size / 2
    eulers = [[0, 0, 0], [0, 270, 0], [0, 270, 200], [250, 270, 200]]
    locations = [[0, 0, rest], [1.0, 0.3, 1.4], [2.0, -0.2, rest + 0.2], [3.0, 0.0, 1.2], [4.0, 0.2, rest]]
    eulers.append(eulers[-1])  # lands and holds its last orientation
    times = [0.0, 1.0, 2.0, 3.0, 4.0]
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


def pendulum(*, nominal_length: float = 1.5, amplitude: float = 35.0, fps: float = 24) -> dict:
    """A sphere on a rod swinging ``amplitude`` degrees either side, one exact period (``pendulum_period``) per loop.

    A loop must last a whole number of frames to repeat seamlessly in a frame-based player, so the period is rounded
    to whole frames at ``fps`` and the rod length is the one whose exact period that is (the period grows as the
    square root of the length: ``L = L_nominal (T / T(L_nominal))²``; 1.5 m → 1.4816 m for 60 frames at 24 fps).
    Keys at the turning points and the bottom; the sphere is turned with the rod. Segments leaving a turning point
    ``ease_in`` and segments arriving at one ``ease_out``: speed and turn rate go to 0 at the turning points and
    match at the bottom (both easings have slope 2 there)."""
    pivot_z, size = 2.0, 0.3
    period = round(pendulum_period(nominal_length, amplitude) * fps) / fps
    length = _r(nominal_length * (period / pendulum_period(nominal_length, amplitude)) ** 2)
    angles = [amplitude, 0.0, -amplitude, 0.0, amplitude]
    easings = ["ease_in", "ease_out", "ease_in", "ease_out", None]
    keys = []
    for i, (theta, easing) in enumerate(zip(angles, easings, strict=True)):
        th = math.radians(theta)
        location = [length * math.sin(th), 0.0, pivot_z - length * math.cos(th)]
        keys.append(_key(i * period / 4, location, euler=[0.0, -theta, 0.0], easing=easing))
    description = (
        f"A sphere on a {length:g} m rod swinging {amplitude:g}° either side, one period "
        f"({period:.3f} s = {round(period * fps)} frames, exact for that length and amplitude) per loop. Keys at the "
        "turning points and the bottom; the segments leaving a turning point ease in and those arriving ease out, so "
        "the sphere slows to rest at each turning point (the position and the rod's turn alike) and keeps its speed "
        "through the bottom."
    )
    return _preset("pendulum", description, keys, shape="sphere", size=size, fps=fps, loop=True)


def figure_eight() -> dict:
    """A cube flying a closed figure-eight (lemniscate of Gerono ``x = A sin s``, ``y = A sin s cos s``, rising and
    sinking so the crossing has 1 m between its two passes), 8 keys and the seam, Kochanek-Bartels with tension 0.3
    (tighter than Catmull-Rom: the lobes' keys are sharper) and continuity 0 (C1). It faces its direction of travel
    (yaw and pitch from the curve's velocity at the keys, squad between them)."""
    a, height, rise, duration, n = 2.0, 2.0, 0.5, 8.0, 8
    options = {"tension": 0.3, "continuity": 0.0, "bias": 0.0}
    s = 2 * np.pi * np.arange(n + 1) / n
    locations = np.stack([a * np.sin(s), a * np.sin(s) * np.cos(s), height + rise * np.cos(s)], axis=1)
    locations[-1] = locations[0]
    times = np.array([_r(t) for t in np.arange(n + 1) * duration / n])
    locations = np.array([_vec(p) for p in locations])
    curve = splines.make_curve("kochanek_bartels", times, locations, closed=True, **options)
    yaw, pitch = heading_angles(curve, times)
    yaw[-1] = yaw[0] + 360 * round((yaw[-1] - yaw[0]) / 360)
    pitch[-1] = pitch[0]
    keys = [_key(times[0], locations[0], euler=[0.0, -pitch[0], yaw[0]], scale=[1.4, 0.7, 0.3])]
    keys += [_key(times[i], locations[i], euler=[0.0, -pitch[i], yaw[i]]) for i in range(1, n + 1)]
    description = (
        "A flat cube flying a closed figure-eight (a lemniscate, 8 keys) that rises and sinks so the crossing passes "
        "1 m apart. Kochanek-Bartels with tension 0.3 tightens the curve at the keys compared with Catmull-Rom; "
        "continuity 0 keeps it C1, the seam included. It faces its direction of travel (squad between the keys)."
    )
    return _preset(
        "figure_eight",
        description,
        keys,
        shape="cube",
        size=0.4,
        loop=True,
        interpolating="kochanek_bartels",
        options=options,
        rotation="squad",
    )


EXAMPLES: dict[str, Callable[..., dict]] = {
    "bouncing_ball": bouncing_ball,
    "crawling_bug": crawling_bug,
    "tumbling_cube": tumbling_cube,
    "gimbal_lock": gimbal_lock,
    "pendulum": pendulum,
    "figure_eight": figure_eight,
}
