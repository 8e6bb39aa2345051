"""Paths and tumbles: ``figure_eight``, ``crawl`` and ``tumble``; at their defaults they give the shipped
``figure_eight.json``, ``crawling_bug.json`` and ``tumbling_cube.json`` (but for the name)."""

from __future__ import annotations

import numpy as np

from .. import splines
from ._common import loop_seconds, make_key, make_path_frame, make_preset, rounded, rounded_vector, size_param
from .base import Generator, Param

# --------------------------------------------------------------------------------------------------------------------
# figure-eight

#: The figure-eight's keys per figure (and the seam).
FIGURE_EIGHT_KEYS = 8


def _figure_eight(*, width, height, rise, duration, max_bank, size) -> dict:
    """A flat cube flying a closed figure-eight (lemniscate of Gerono ``x = A sin s``, ``y = A sin s cos s`` with
    ``A = width``, at ``height`` rising and sinking ``rise`` so the crossing has ``2 rise`` between its two passes:
    1 m at the defaults) once in ``duration`` seconds (whole frames: :func:`._common.loop_seconds`), 8 keys and the
    seam, through a periodic ``natural`` spline: C2, the seam included, so the curvature, and with it the bank, is
    continuous (a C1 family's curvature jumps at every key, and so would the roll). Rotation ``follow_path``: it
    faces its direction of travel (local x along the velocity) and banks into the turns like a coordinated turn,
    ``atan(v² κ / g)`` (v the horizontal speed, κ the curvature of the path seen from above), capped at ``max_bank``
    degrees at the lobes' tips."""
    duration, n = loop_seconds(duration), FIGURE_EIGHT_KEYS
    s = 2 * np.pi * np.arange(n + 1) / n
    locations = np.stack([width * np.sin(s), width * np.sin(s) * np.cos(s), height + rise * np.cos(s)], axis=1)
    locations[-1] = locations[0]
    times = np.arange(n + 1) * duration / n
    keys = [make_key(times[0], locations[0], scale=[1.4, 0.7, 0.3])]
    keys += [make_key(times[i], locations[i]) for i in range(1, n + 1)]
    description = (
        "A flat cube flying a closed figure-eight (a lemniscate, 8 keys) that rises and sinks so the crossing passes "
        f"{2 * rise:g} m apart. A periodic natural spline keeps it C2, the seam included. Rotation follow_path: it "
        "faces its direction of travel and banks into the turns as a coordinated turn does, atan(v² κ / g), capped "
        f"at {max_bank:g}° at the tips of the lobes; the bank is continuous because the curvature is."
    )
    frame = make_path_frame(bank=1.0, max_bank=max_bank)
    return make_preset(
        "figure_eight",
        description,
        keys,
        shape="cube",
        size=size,
        loop=True,
        interpolating="natural",
        rotation="follow_path",
        path_frame=frame,
    )


FIGURE_EIGHT = Generator(
    "figure_eight",
    "A flat cube flying a closed figure-eight, facing along it and banking into the turns (C2, seam included).",
    (
        Param("width", float, 2.0, 0.2, 20.0, "m", "half the figure's length along x"),
        Param("height", float, 2.0, 1.2, 20.0, "m", "the flight's mean height"),
        Param("rise", float, 0.5, 0.0, 1.0, "m", "how far it rises and sinks (the crossing passes twice this apart)"),
        Param("duration", float, 8.0, 1.0, 120.0, "s", "the time of one figure (rounded to 1/8 s: whole frames)"),
        Param("max_bank", float, 15.0, 0.0, 60.0, "deg", "the most it banks in a turn"),
        size_param(0.4, "cube"),
    ),
    _figure_eight,
)


# --------------------------------------------------------------------------------------------------------------------
# crawling bug

#: How the crawling bug faces along its path: the path's own frame (follow_path, the generator's), or yaw keys (the
#: previous release's construction, kept to measure against).
BUG_HEADINGS = ("follow_path", "keys")
#: The bug's body: the cube scaled long along its local x (its forward), narrow and flat.
BUG_BODY = (1.5, 0.8, 0.35)
#: Keys per stride the generator takes (a multiple of 4 puts keys on the top of each bob and the ends of each sway).
KEYS_PER_STRIDE = 8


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


def crawl_preset(*, radius, lobes, wobble, strides, duration, bob, sway, size, keys_per_stride, heading) -> dict:
    """A small flattened cube (``size`` scaled by :data:`BUG_BODY`: long along its local x, its forward) crawling
    once around a winding loop on the ground, ``radius (1 + wobble sin(lobes s)) (cos s, sin s)``, at a steady pace,
    in ``duration`` seconds (whole frames: :func:`._common.loop_seconds`).

    The gait: ``strides`` strides per lap, each two steps; the body bobs up by ``bob`` metres once per step
    (``bob sin²``, in the location) and sways (rolls about its forward axis) ``sway`` degrees to either side once per
    stride. The keys sample this at ``keys_per_stride`` evenly spaced times per stride (the generator's
    :data:`KEYS_PER_STRIDE`); the last key is the seam and repeats the first (a cycle loop).

    The heading (``heading="follow_path"``, the generator's): rotation ``follow_path`` with the body's forward axis
    X, so the body faces along the curve's analytic velocity at every instant by construction; each key's rotation is
    only its sway, a roll about local X (an offset in the path's frame), interpolated by squad (C1, and rolls about
    one axis stay about it, so the sway never tilts the heading). ``heading="keys"`` is the previous release's
    construction, kept to measure against: each key's yaw is the direction of the loader's (rounded) curve's velocity
    at the key's time, slerp between keys (within 0.65° of the direction of travel).
    """
    if heading not in BUG_HEADINGS:
        raise ValueError(f"heading must be one of {', '.join(BUG_HEADINGS)}, got {heading!r}")
    duration, n = loop_seconds(duration), strides * keys_per_stride
    times, locations, roll = _gait(radius, lobes, wobble, strides, n, duration, bob, sway, size)
    yaw = _yaw_keys(times, locations) if heading == "keys" else np.zeros(n + 1)
    keys = [make_key(times[0], locations[0], euler=[roll[0], 0.0, yaw[0]], scale=list(BUG_BODY))]
    keys += [make_key(times[i], locations[i], euler=[roll[i], 0.0, yaw[i]]) for i in range(1, n + 1)]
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
        return make_preset("crawl", description, keys, shape="cube", size=size, loop=True)
    description = (
        f"{gait} Rotation follow_path: its forward axis (local x) is along the curve's velocity at every instant, so "
        "it always faces where it goes; the keys hold only the sway, a roll about that axis in the path's frame "
        "(squad between them). Loops seamlessly (C1 at the seam: the last key repeats the first)."
    )
    frame = make_path_frame(offset="squad")
    return make_preset(
        "crawl", description, keys, shape="cube", size=size, loop=True, rotation="follow_path", path_frame=frame
    )


def _gait(radius, lobes, wobble, strides, n, duration, bob, sway, size) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The key times, locations (both rounded as the file has them) and sway rolls of ``n`` keys over one lap."""
    u = np.arange(n + 1) / n  # fraction of the lap; u = 1 is the seam
    s = 2 * np.pi * u
    rho = radius * (1 + wobble * np.sin(lobes * s))
    centre = np.stack([rho * np.cos(s), rho * np.sin(s)], axis=1)
    z = size * BUG_BODY[2] / 2 + bob * np.sin(2 * np.pi * strides * u) ** 2  # two bobs per stride: one per step
    roll = sway * np.sin(2 * np.pi * strides * u)  # one sway per stride
    roll[-1] = roll[0]  # the seam repeats the first key exactly
    locations = np.column_stack([centre, z])
    locations[-1] = locations[0]
    times = np.array([rounded(t) for t in u * duration])
    return times, np.array([rounded_vector(p) for p in locations]), roll


def _yaw_keys(times: np.ndarray, locations: np.ndarray) -> np.ndarray:
    """Each key's yaw: the direction of the loader's curve through the (rounded) keys at the key's time."""
    curve = splines.make_curve("catmull_rom", times, locations, closed=True)
    yaw, _ = heading_angles(curve, times)
    turns = (yaw[-1] - yaw[0]) / 360
    yaw[-1] = yaw[0] + 360 * round(turns)  # the seam's velocity is the first key's: exact whole turns
    return yaw


def _crawl(**params) -> dict:
    return crawl_preset(**params, keys_per_stride=KEYS_PER_STRIDE, heading="follow_path")


CRAWL = Generator(
    "crawl",
    "A bug crawling round a winding loop on the ground, facing along its path, bobbing and swaying with its gait.",
    (
        Param("radius", float, 1.2, 0.2, 10.0, "m", "the loop's mean radius"),
        Param("lobes", int, 3, 0, 6, "1", "the loop's bulges (0: a circle)"),
        Param("wobble", float, 0.25, 0.0, 0.45, "1", "how far the bulges reach, of the radius"),
        Param("strides", int, 12, 2, 24, "1", "strides per lap (two steps each)"),
        Param("duration", float, 12.0, 2.0, 120.0, "s", "the time of one lap (rounded to 1/8 s: whole frames)"),
        Param("bob", float, 0.01, 0.0, 0.05, "m", "how far the body rises with each step"),
        Param("sway", float, 6.0, 0.0, 30.0, "deg", "how far it rolls to either side with each stride"),
        size_param(0.2, "cube", maximum=2.0),
    ),
    _crawl,
)


# --------------------------------------------------------------------------------------------------------------------
# tumbling cube


def _tumble(*, size, distance, duration, height) -> dict:
    """A cube tossed across the floor in three hops, tumbling through Euler keys more than 180° apart
    (0° → 270° about y, then 200° about z, then 250° about x): slerp turns the short way (90°, 160°, 110°).
    ``distance`` along x in ``duration`` seconds; the first hop's top is ``height`` above the resting centre (the
    others in proportion)."""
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
    keys = [make_key(t, p, euler=e) for t, p, e in zip(times, locations, eulers, strict=True)]
    description = (
        "A cube tumbling across the floor with Euler keys more than 180° apart (0° → 270° about y, a further 200° "
        "about z, then 250° about x). Slerp interpolates the quaternions along the shortest arc, so it turns 90°, "
        "160° and 110° the other way round instead; switch rotation to 'euler' to see the long way."
    )
    return make_preset("tumble", description, keys, shape="cube", size=size)


TUMBLE = Generator(
    "tumble",
    "A cube tossed across the floor in three hops, tumbling through Euler keys more than 180° apart (slerp turns "
    "the short way).",
    (
        size_param(0.5, "cube", maximum=2.0),
        Param("distance", float, 4.0, 0.5, 20.0, "m", "how far it goes along x"),
        Param("duration", float, 4.0, 0.5, 20.0, "s", "how long it takes"),
        Param("height", float, 1.15, 0.2, 5.0, "m", "the first hop's top above the resting centre"),
    ),
    _tumble,
)
